"""Figs. 3–11 (linear analysis): every figure's dataset, computed from its own config on a coarse grid,
and the paper's claims that these figures support, asserted from the data."""


import numpy as np
import pytest

from fistage.params import DEFAULTS
from pipeline import dataset

from test_boundary import alpha_pd_boundary_kd


def stable_fraction(ds, system, **sel):
    return float(ds.stable.sel(system=system, **sel).mean())


def family_fractions(ds, system="beta"):
    fam = [d for d in ds.stable.dims if d != "system"][0]
    others = [d for d in ds.stable.dims if d not in ("system", fam)]
    return ds[fam].values, ds.stable.sel(system=system).mean(others).values


def test_fig03_the_friction_isolator_shrinks_the_stable_pd_region(figure):
    ds = figure("fig03")["main"]
    assert float(ds.ki) == 0.0
    a, b = stable_fraction(ds, "alpha"), stable_fraction(ds, "beta")
    assert b < 0.2 * a, (a, b)
    assert ds.stable.sel(system="beta").sum() > 0            # β still has a stable region, around the defaults


def test_fig05_the_friction_isolator_shrinks_the_stable_pid_region_in_both_planes(figure):
    panels = figure("fig05")
    for ds in panels.values():
        both = ds.stability_class == 0
        assert float(both.sel(system="beta").mean()) < 0.5 * float(both.sel(system="alpha").mean())


def test_fig05_alpha_isolated_is_stable_iff_kp_times_kd_plus_sigma2_exceeds_m_alpha_ki(figure):
    panels = figure("fig05")
    p = DEFAULTS
    for name, ds in panels.items():
        a = ds.sel(system="alpha")
        kp = a.kp if "kp" in a.dims else p.kp
        kd = a.kd if "kd" in a.dims else p.kd
        lhs, rhs = kp * (kd + p.sigma2), p.m_alpha * a.ki
        criterion = (lhs > rhs).transpose(*a.stable_isolated.dims)
        clear = (abs(lhs - rhs) > 1e-6 * rhs).transpose(*a.stable_isolated.dims)
        assert clear.sum() > 0.9 * clear.size
        np.testing.assert_array_equal(a.stable_isolated.values[clear.values], criterion.values[clear.values])


def test_fig05_classes_follow_the_two_flags(figure):
    ds = figure("fig05")["kp_ki"]
    k = ds.stability_class.values
    s, si = ds.stable.values, ds.stable_isolated.values
    assert np.array_equal(k == 0, s & si) and np.array_equal(k == 1, ~s & si) and np.array_equal(k == 2, ~s & ~si)
    assert {0, 1, 2} <= set(np.unique(k))


def test_fig04_alpha_worst_case_reference_velocity_is_vs_over_root_2_not_vs(figure):
    # Eq. 35: with σ0 large, the kd that α needs peaks at v_r = v_s/√2
    ds = figure("fig04", "params.sigma0=1e10", "figure.axes.vr.points=[0.008,0.0118087,0.0167,0.022]")["main"]
    a = ds.sel(system="alpha")
    kd_needed = [float(np.nanmax(a.boundary_y.isel(vr=i).where(a.boundary_x.isel(vr=i) < 1e4)))
                 for i in range(a.sizes["vr"])]
    assert int(np.argmax(kd_needed)) == 1, kd_needed
    assert kd_needed[1] > kd_needed[2]                        # v_s itself is not the worst case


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


def test_fig06_larger_ki_shrinks_the_stable_kp_kd_region_and_the_default_hardly_moves_it(figure):
    ds = figure("fig06")["main"]
    for system in ("alpha", "beta"):
        ki, frac = family_fractions(ds, system)
        assert ki[0] == 0.0 and np.all(np.diff(frac) <= 0), frac
    a = ds.stable.sel(system="alpha")
    same = float((a.sel(ki=0.0) == a.sel(ki=1e6)).mean())
    assert same > 0.9


def test_fig07_larger_vs_and_sigma2_and_smaller_fC_stabilise_beta_and_sigma0_saturates(figure):
    panels = figure("fig07")
    _, vs = family_fractions(panels["vs"])
    _, fc = family_fractions(panels["fC"])
    _, s1 = family_fractions(panels["sigma1"])
    _, s2 = family_fractions(panels["sigma2"])
    s0_values, s0 = family_fractions(panels["sigma0"])
    assert np.all(np.diff(vs) >= 0) and vs[-1] > vs[0]
    assert np.all(np.diff(fc) <= 0) and fc[0] > fc[-1]
    assert np.all(np.diff(s2) >= 0) and s2[-1] > s2[0]
    assert s1[-1] < s1[0]                                      # σ1 plays a negative role
    assert abs(s0[-1] - s0[-2]) < 0.2 * abs(s0[0] - s0[-1])    # the boundary stops changing for large σ0
    assert dataset.derived(panels["fC"]) == {"fS": "fC * 6.5 / 5.1"} and dataset.derived(panels["vs"]) == {"vr": "vs"}


def test_fig08_beta_is_unstable_stable_unstable_along_kp_and_along_kd(figure):
    for name, ds in figure("fig08").items():
        s = ds.stable.sel(system="beta").values
        changes = np.flatnonzero(np.diff(s.astype(int)))
        assert not s[0] and not s[-1] and s.any(), name
        assert len(changes) == 2, (name, changes)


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
    panels = figure("fig09")
    for name in ("uk", "uc"):
        _, frac = family_fractions(panels[name])
        assert np.all(np.diff(frac) >= 0) and frac[-1] > 3 * frac[1], (name, frac)


def test_fig10_default_design_is_stable_and_stiffer_damper_fi_is_more_stable(figure):
    panels = figure("fig10")
    k = panels["uk_uc"].stable.sel(system="beta")
    assert bool(k.sel(uk=1.0, uc=1.0, method="nearest"))
    assert float(k.where(k.uk > 1).where(k.uc > 1).mean()) > float(k.where(k.uk < 1).where(k.uc < 1).mean())
    m = panels["ut_ub"].stable.sel(system="beta")
    assert 0.02 < float(m.mean()) < 0.5                           # PID narrows the stable mass range
    assert np.isfinite(panels["ut_ub"].boundary_x.values).sum() > 10


def test_fig11_lower_ki_or_more_fi_damping_allows_more_mass_combinations(figure):
    panels = figure("fig11")
    _, ki = family_fractions(panels["ki"])
    _, uc = family_fractions(panels["uc"])
    assert np.all(np.diff(ki) <= 0) and ki[0] > 2 * ki[-1]
    assert np.all(np.diff(uc) >= 0) and uc[-1] > 2 * uc[0]
