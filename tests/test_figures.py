"""Figs. 3–11 (linear analysis): every figure's dataset, computed from its own config on a coarse grid,
and the paper's claims that these figures support, asserted from the data."""


import numpy as np
import pytest

from fistage.params import DEFAULTS
from pipeline import claims, dataset

from test_boundary import alpha_pd_boundary_kd


def holds(claim, **stores):
    """A claim of the report (pipeline/claims.py) on these stores: its verdict, asserted to hold."""
    v = claim(stores)
    assert v.holds, (claim.__name__, v)
    return v


def test_fig03_the_friction_isolator_shrinks_the_stable_pd_region(figure):
    panels = figure("fig03")
    assert float(panels["main"].ki) == 0.0
    holds(claims.fi_shrinks_pd, fig03=panels)                  # β smaller, and still with a stable region


def test_fig05_the_friction_isolator_shrinks_the_stable_pid_region_in_both_planes(figure):
    holds(claims.fi_shrinks_pid, fig05=figure("fig05"))


def test_fig05_alpha_isolated_is_stable_iff_kp_times_kd_plus_sigma2_exceeds_m_alpha_ki(figure):
    v = holds(claims.alpha_isolated_criterion, fig05=figure("fig05"))
    assert "disagrees at 0 of" not in v.meaning                  # the printed form, without m_α, is wrong somewhere


def test_fig05_classes_follow_the_two_flags(figure):
    ds = figure("fig05")["kp_ki"]
    k = ds.stability_class.values
    s, si = ds.stable.values, ds.stable_isolated.values
    assert np.array_equal(k == 0, s & si) and np.array_equal(k == 1, ~s & si) and np.array_equal(k == 2, ~s & ~si)
    assert {0, 1, 2} <= set(np.unique(k))


def test_fig04_alpha_worst_case_reference_velocity_is_vs_over_root_2_not_vs(figure):
    holds(claims.alpha_worst_case_vr, fig04=figure("fig04"))
    holds(claims.fig04_beta_narrower, fig04=figure("fig04"))
    holds(claims.c1_same_patterns, fig04=figure("fig04"))
    # Eq. 35: with σ0 large, the parabola through the top three of a family without v_s/√2 still finds it
    ds = figure("fig04", "params.sigma0=1e10", "figure.axes.vr.points=[0.008,0.0105,0.0135,0.0167,0.022]")["main"]
    need = claims.kd_needed(ds, "alpha")
    peak, lo, hi = claims.parabola_peak(ds.vr.values, need)
    assert abs(peak / (0.0167 / np.sqrt(2)) - 1) < claims.WORST_VR_RTOL, (peak, need)
    assert need[3] < need.max()                                   # v_s itself is not the worst case


def test_alpha_kd_requirement_peaks_at_vs_over_root_2_as_sigma0_grows():
    p = DEFAULTS.replace(ki=0.0, sigma0=1e12)
    vr = np.linspace(0.5, 1.5, 201) * p.vs / np.sqrt(2)
    need = np.array([alpha_pd_boundary_kd(p.replace(vr=v), np.array([1e4]))[0] for v in vr])
    assert vr[np.argmax(need)] == pytest.approx(p.vs / np.sqrt(2), rel=0.01)


def test_fig04_red_and_black_members_are_the_configured_vr_and_vs_over_root_2(figure, view):
    ds = figure("fig04")["main"]
    assert dataset.family_default(ds, "vr") == 0.01 and dataset.families(ds) == ["vr"]
    assert view("fig04").panels["main"].marks["black"] == pytest.approx(0.0167 / np.sqrt(2))
    assert np.isclose(ds.vr.values, 0.0167 / np.sqrt(2)).sum() == 1


def test_fig06_larger_ki_shrinks_and_shifts_the_stable_kp_kd_region_and_the_default_hardly_moves_betas(figure):
    panels = figure("fig06")
    for claim in (claims.fig06_ki_shrinks, claims.fig06_ki_shifts_centre, claims.fig06_default_ki_hardly_moves_beta,
                  claims.c1_pid_decided_by_pd):
        holds(claim, fig06=panels)
    alpha = claims.fig06_default_ki_hardly_moves_alpha({"fig06": panels})      # α's corner kp(kd + σ2) < m_α·ki moves
    assert np.isfinite(alpha.evidence) and alpha.threshold == f"<= {claims.HARDLY:g}"


def test_fig07_larger_vs_and_sigma2_and_smaller_fC_stabilise_beta_and_sigma0_saturates(figure):
    panels = figure("fig07")
    for claim in (claims.fig07_vs_stabilises, claims.fig07_fC_destabilises, claims.fig07_sigma1_destabilises,
                  claims.fig07_sigma2_stabilises, claims.fig07_sigma0_saturates):
        holds(claim, fig07=panels)
    assert dataset.derived(panels["fC"]) == {"fS": "fC * 6.5 / 5.1"} and dataset.derived(panels["vs"]) == {"vr": "vs"}


def test_fig08_beta_is_unstable_stable_unstable_along_kp_and_along_kd(figure):
    holds(claims.beta_usu_transition, fig08=figure("fig08"))


def test_fig08_eigenvalue_branches_are_continuous_and_lambda_z_is_singled_out(figure):
    for ds in figure("fig08").values():
        for system, n in (("alpha", 4), ("beta", 6)):
            sub = ds.sel(system=system)
            lam = sub.eig_re.values[:, :n] + 1j * sub.eig_im.values[:, :n]
            assert np.all(np.isfinite(lam)) and np.all(np.isnan(sub.eig_re.values[:, n:]))
            assert int(sub.lambda_z.sum()) == 1
            z = int(np.flatnonzero(sub.lambda_z.values)[0])
            assert np.all(lam[:, z].real < -1.0) and np.allclose(lam[:, z].imag, 0.0)
            # tracking: each branch moves by less than the gap to the nearest other eigenvalue
            step = np.abs(np.diff(lam, axis=0))
            typical = np.median(step) + 1e-12
            assert np.quantile(step / (1 + np.abs(lam[:-1])), 0.99) < 0.2, typical
            # stable exactly where every non-dimensional eigenvalue has Re < 0
            np.testing.assert_array_equal(sub.stable.values, lam.real.max(axis=1) < 0)


def test_fig08_lambda_z_is_the_mode_living_in_z_across_alphas_avoided_crossing(figure):
    """Along k_d, α's −k_d/m_α pole meets −a_z/ω_n near k_d ≈ 5e3 in an avoided crossing: by eigenvalue
    distance alone the drawn branch would end on λ_z. Tracked by eigenvector character, λ_z is the branch
    with the largest participation of z at every step, and the drawn real branch ends at −k_d/(m_α ω_n)."""
    ds = figure("fig08")["kd"]
    for system, n in (("alpha", 4), ("beta", 6)):
        sub = ds.sel(system=system)
        z = int(np.flatnonzero(sub.lambda_z.values)[0])
        pz = sub.participation_z.values[:, :n]
        assert np.all(pz[:, z] >= pz.max(axis=1)) and np.all(pz[:, z] > 0.4)
        np.testing.assert_allclose(pz.sum(axis=1), 1.0, atol=0.02)      # z's participations over the modes
    sub = ds.sel(system="alpha")
    z = int(np.flatnonzero(sub.lambda_z.values)[0])
    kd = float(ds.kd[-1])
    wn = np.sqrt(DEFAULTS.kp / DEFAULTS.m_alpha)
    end = np.delete(sub.eig_re.values[-1, :4], z)
    assert np.min(np.abs(end / (-kd / (DEFAULTS.m_alpha * wn)) - 1)) < 0.02, end     # the −k_d/m_α pole is drawn
    assert abs(float(sub.eig_re.values[-1, z]) / float(sub.eig_re.values[0, z]) - 1) < 0.05   # λ_z stays ≈ −a_z/ω_n


def test_fig09_larger_fi_stiffness_or_damping_widens_the_stable_gain_range(figure):
    holds(claims.fi_stiffness_damping_widen, fig09=figure("fig09"))


def test_fig10_default_design_is_stable_and_stiffer_damper_fi_is_more_stable(figure):
    panels = figure("fig10")
    holds(claims.fig10_stiffer_damper_fi_is_more_stable, fig10=panels)
    holds(claims.fig10_pid_narrows_masses, fig10=panels, fig11=figure("fig11"))
    assert np.isfinite(panels["ut_ub"].boundary_x.values).sum() > 10


def test_fig11_lower_ki_or_more_fi_damping_allows_more_mass_combinations(figure):
    for claim in (claims.fig11_lower_ki_widens, claims.fig11_more_damping_widens):
        holds(claim, fig11=figure("fig11"))
