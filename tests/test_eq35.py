"""Eq. 35 measured (fistage.eq35, Fig. 29): the critical k_d under PD, its σ0 → ∞ limit and the worst-case v_r,
checked against independent computations; the report's claims on the stored dataset, and their failure on a
flipped value."""

import numpy as np
import pytest

from fistage import eq35, friction, stability, systems
from fistage.params import Params
from pipeline import claims

from test_boundary import alpha_pd_boundary_kd

PD = Params(ki=0.0)


def test_the_negative_slope_is_minus_the_stribeck_curves_derivative():
    v = np.linspace(0.002, 0.04, 9)
    h = 1e-8
    fd = -(friction.stribeck(v + h, 6.5, 5.1, 0.0167) - friction.stribeck(v - h, 6.5, 5.1, 0.0167)) / (2 * h)
    np.testing.assert_allclose(eq35.negative_slope(v, 6.5, 5.1, 0.0167), fd, rtol=1e-6)
    # as printed, Eq. 35 carries half of it
    p = PD.replace(vr=v)
    np.testing.assert_allclose(eq35.eq35_derived(p) + p.sigma2, 2 * (eq35.eq35_printed(p) + p.sigma2), rtol=1e-14)


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA], ids=["alpha", "beta"])
def test_the_limit_polynomial_has_the_slow_roots_of_the_model_at_a_huge_sigma0(system):
    p = PD.replace(sigma0=2.2e12, kd=120.0)
    full = np.sort_complex(stability.eigenvalues(system, p, pid=False))[1:]     # drop the bristle pole ≈ −a_z
    limit = np.sort_complex(np.roots(eq35.limit_charpoly(system, p)))
    np.testing.assert_allclose(full, limit, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("vr", [0.005, 0.010, 0.0167 / np.sqrt(2), 0.02])
def test_alphas_critical_kd_is_the_closed_form_root_of_b1_b2_equal_b3(vr):
    p = PD.replace(vr=vr)
    for route in ("margin", "routh"):
        kd = float(eq35.critical_kd(systems.ALPHA, p, route))
        assert kd == pytest.approx(float(alpha_pd_boundary_kd(p, [p.kp])[0]), rel=1e-9)
    assert float(eq35.critical_kd(systems.ALPHA, p, "limit")) == pytest.approx(float(eq35.eq35_derived(p)), rel=1e-9)


def test_the_critical_kd_separates_unstable_from_stable_and_converges_in_sigma0():
    for system in (systems.ALPHA, systems.BETA):
        kd = float(eq35.critical_kd(system, PD))
        assert not stability.is_stable(system, PD.replace(kd=kd * (1 - 1e-6)))
        assert stability.is_stable(system, PD.replace(kd=kd * (1 + 1e-6)))
        sigma0 = PD.sigma0 * np.array([1e2, 1e3, 1e4])
        seq = eq35.critical_kd(system, PD.replace(sigma0=sigma0))
        limit = float(eq35.critical_kd(system, PD, "limit"))
        assert abs(seq[-1] - limit) < abs(seq[0] - limit)
        assert eq35.extrapolate(sigma0, seq) == pytest.approx(limit, rel=1e-7)
        assert float(eq35.critical_kd(system, PD, "limit_roots")) == pytest.approx(limit, rel=1e-9)


def test_the_optimised_worst_case_vr_beats_every_value_of_a_dense_scan():
    for system in (systems.ALPHA, systems.BETA):
        vr, kd, _, _ = eq35.worst_case_vr(system, PD, lo=0.005, hi=0.025, seeds=11)
        dense = np.linspace(0.9 * vr, 1.1 * vr, 201)
        scan = eq35.critical_kd(system, PD.replace(vr=dense))
        assert kd >= scan.max() * (1 - 1e-9)
        assert abs(dense[np.argmax(scan)] - vr) <= dense[1] - dense[0]
    vr, _, _, _ = eq35.worst_case_vr(systems.ALPHA, PD, "limit", lo=0.005, hi=0.025)
    assert vr == pytest.approx(PD.vs / np.sqrt(2), rel=1e-6)


def test_bad_ranges_are_refused_in_one_line():
    with pytest.raises(ValueError, match="kd range"):
        eq35.critical_kd(systems.ALPHA, PD, kd_min=0.0)
    with pytest.raises(ValueError, match="route"):
        eq35.critical_kd(systems.ALPHA, PD, "moon")
    with pytest.raises(ValueError, match="vr range"):
        eq35.worst_case_vr(systems.ALPHA, PD, lo=0.02, hi=0.01)


def test_a_bad_option_is_refused_naming_its_key():
    from pipeline import api
    from pipeline.spec import ConfigError

    with pytest.raises(ConfigError, match="figure.options.eq35.sigma0_factors"):
        api.resolve("fig29", ["figure.options.eq35.sigma0_factors=[1,1e3,10]"])
    with pytest.raises(ConfigError, match="figure.options.eq35.vr_range"):
        api.resolve("fig29", ["figure.options.eq35.vr_range=[0.02,0.01]"])


EQ35_CLAIMS = (claims.eq35_limit_as_derived, claims.eq35_converges, claims.eq35_sigma1_drops_out,
               claims.eq35_alpha_worst_vr, claims.eq35_beta_worst_vr)


def test_the_eq35_claims_hold_on_the_stored_dataset_and_fail_on_a_flipped_value(figure):
    stores = {"fig29": figure("fig29")}
    for fn in EQ35_CLAIMS:
        assert fn(stores).holds, fn.__name__

    def flipped(var, scale, **where):
        ds = stores["fig29"]["eq35"].copy(deep=True).load()
        ds[var].loc[where] = ds[var].loc[where] * scale
        return {"fig29": {"eq35": ds}}

    # the model's limit equal to the printed formula, a σ0 sequence that does not converge to it, σ1 mattering at
    # σ0 → ∞, a worst case 2 % (α) or 6 % (β) away from v_s/√2
    printed = float(stores["fig29"]["eq35"].attrs["eq35_printed_at_vr"])
    alpha_limit = float(stores["fig29"]["eq35"].kd_limit.sel(system="alpha"))
    assert not claims.eq35_limit_as_derived(flipped("kd_limit", printed / alpha_limit, system="alpha")).holds
    assert not claims.eq35_converges(flipped("kd_extrapolated", 1 + 1e-4, system="beta")).holds
    assert not claims.eq35_converges(flipped("kd_crit_routh", 1 + 1e-6, system="alpha")).holds
    assert not claims.eq35_sigma1_drops_out(flipped("kd_sigma1", 1.001, system="beta", regime="limit",
                                                    sigma1=0.0)).holds
    assert not claims.eq35_alpha_worst_vr(flipped("vr_worst", 1.02, system="alpha", regime="sigma0")).holds
    assert not claims.eq35_alpha_worst_vr(flipped("vr_worst", 1 + 1e-4, system="alpha", regime="limit")).holds
    assert not claims.eq35_beta_worst_vr(flipped("vr_worst", 1.06 / 1.0368, system="beta", regime="sigma0")).holds
