"""Every claim of the report (pipeline/claims.py) on the coarse datasets the tests build: it holds there
(or on the stated edit of them), and one change of the stored values makes it fail.

FLIPS holds, per claim, ``(base, flip)``: ``base`` turns the coarse stores into stores on which the claim
holds (the identity for almost every claim), ``flip`` changes a stored value so that a wrong result is
stored. A claim without an entry here fails its test."""

import numpy as np
import pytest
from test_atlas import SMALL as SMALL_ATLAS

from fistage import integrator
from pipeline import claims
from pipeline import dataset as D


def edit(stores, fig, panel, change):
    """A copy of ``stores`` with ``change(ds)`` applied to a loaded deep copy of one panel (the others shared)."""
    out = {f: dict(panels) for f, panels in stores.items()}
    ds = stores[fig][panel].copy(deep=True).load()
    change(ds)
    out[fig][panel] = ds
    return out


def _index(da, sel: dict) -> tuple:
    """Positional index of a label selection (``case`` is positional); dimensions not named are whole."""
    out = []
    for d in da.dims:
        if d not in sel:
            out.append(slice(None))
        elif d == "case":
            out.append(int(sel[d]))
        elif da[d].dtype.kind in "fc":
            out.append(int(np.flatnonzero(np.isclose(da[d].values, sel[d], rtol=1e-9))[0]))
        else:
            out.append(list(da[d].values).index(sel[d]))
    return tuple(out)


def _replace(ds, var, fn):
    arr = np.array(ds[var].values)
    fn(arr, ds[var])
    ds.variables[var].values = arr


def set_values(var, value, **sel):
    """A change: ``var`` at the selection set to ``value`` (or to ``value(old)``)."""
    def fn(arr, da):
        idx = _index(da, sel)
        arr[idx] = value(arr[idx]) if callable(value) else value
    return lambda ds: _replace(ds, var, fn)


def reverse_family(fig, panel, system="beta"):
    """Reverse a family panel's members: every trend along the family turns round."""
    def change(ds):
        fam = D.families(ds)[0]

        def fn(arr, da):
            idx = _index(da, {"system": system})
            rest = [d for d, i in zip(da.dims, idx) if isinstance(i, slice)]
            arr[idx] = np.flip(arr[idx], axis=rest.index(fam))
        _replace(ds, "stable", fn)
    return lambda s: edit(s, fig, panel, change)


def same_as(var, fig, panel, dest: dict, source: dict):
    """Copy ``var`` at selection ``source`` onto selection ``dest``."""
    def fn(arr, da):
        arr[_index(da, dest)] = arr[_index(da, source)]
    return lambda s: edit(s, fig, panel, lambda ds: _replace(ds, var, fn))


def shift_velocity(fig, panel, system, case, by):
    """Add ``by`` × v_r to the sliding-velocity state of one trajectory."""
    state = "x_deps_b" if system == "beta" else "x_deps"

    def change(ds):
        vr = float(D.params(ds).vr)

        def fn(arr, da):
            arr[_index(da, {"system": system, "case": case})] += by * vr
        _replace(ds, state, fn)
    return lambda s: edit(s, fig, panel, change)


def _first_stable(ds):
    def fn(arr, da):
        arr[_index(da, {"system": "beta"})][0] = True
    _replace(ds, "stable", fn)


def _first_clear_point(s):
    ds = s["fig05"]["kp_ki"]
    return edit(s, "fig05", "kp_ki", set_values("stable_isolated", True, system="alpha",
                                                kp=float(ds.kp[0]), ki=float(ds.ki[-1])))


def _unstable_map_point_still(s):
    sim = D.role(s["fig12"], "map")
    name = next(k for k, v in s["fig12"].items() if v is sim)
    a = sim.sel(system="alpha")
    finished = a.status.transpose("kp", "kd").values == integrator.FINISHED
    i, j = np.argwhere(~a.linear_stable.transpose("kp", "kd").values & finished)[0]
    return edit(s, "fig12", name, set_values("amp_deps", 1e-8, system="alpha", kp=float(a.kp[i]), kd=float(a.kd[j])))


def _settled_map_point_moving(s):
    """Every linearly stable map point of α oscillating: the judged ones among them must fail the claim."""
    assert claims.fig12_judgement(s)["alpha"]["stable"] > 0
    sim = D.role(s["fig12"], "map")
    name = next(k for k, v in s["fig12"].items() if v is sim)

    def fn(arr, da):
        idx = _index(da, {"system": "alpha"})
        arr[idx] = np.where(sim.linear_stable.sel(system="alpha").transpose(*da.dims[1:]).values, 1e-3, arr[idx])
    return edit(s, "fig12", name, lambda ds: _replace(ds, "amp_deps", fn))


def _invert_map_linear(s):
    sim = D.role(s["fig12"], "map")
    name = next(k for k, v in s["fig12"].items() if v is sim)
    return edit(s, "fig12", name, set_values("linear_stable", lambda v: ~v))


def _section_a_point(panel):
    """Fig. 20's section of one panel returned to a single point."""
    def change(ds):
        n = int(ds.n_crossings.sel(system="beta").isel(case=0))

        def fn(arr, da):
            row = arr[_index(da, {"system": "beta", "case": 0})]
            row[:n] = row[0]
        _replace(ds, "section_eps", fn)
    return lambda s: edit(s, "fig20", panel, change)


def _estimate_off(fig, role, parameter):
    def flip(s):
        name = next(k for k, v in s[fig].items() if v.attrs.get(D.ROLE) == role)
        return edit(s, fig, name, set_values("estimate", lambda v: v * 1.2, parameter=parameter))
    return flip


def _alpha_default_ki_as_pd(s):
    return same_as("stable", "fig06", "main", {"system": "alpha", "ki": 1e6}, {"system": "alpha", "ki": 0.0})(s)


def change_all(fig, panel, var, fn):
    """A flip: ``fn(array, dataset)`` rewrites the whole of ``var`` (all systems) of one panel."""
    return lambda s: edit(s, fig, panel, lambda ds: _replace(ds, var, lambda arr, da: fn(arr, ds)))


def _first_finite(arr, ds, value=1e-3):
    arr.flat[int(np.flatnonzero(np.isfinite(arr))[0])] = value


def _pd_to(ki_of_index):
    """Fig. 23's branch (a): its period doublings moved to ``ki_of_index(fig24's k_i)`` (one per doubling)."""
    def flip(s):
        ki = s["fig24"]["orbit"].ki.values

        def fn(arr, ds):
            pd = np.flatnonzero(ds.special_kind.values == "period_doubling")
            arr[pd] = ki_of_index(ki)[: len(pd)]
        return edit(s, "fig23", "a", lambda ds: _replace(ds, "special_ki", lambda arr, da: fn(arr, ds)))
    return flip


#: where Fig. 24's coarse orbit diagram changes its count (0 → 1, 1 → 92 between the grid's k_i)
_AT_SPLITS = lambda ki: np.array([np.sqrt(ki[5] * ki[6]), np.sqrt(ki[1] * ki[2])])           # noqa: E731
_OFF_SPLITS = lambda ki: np.array([np.sqrt(ki[5] * ki[6]), np.sqrt(ki[3] * ki[4])])          # noqa: E731


def _orbits(pattern: dict):
    """Fig. 24's section at k_i index i made a period-m orbit (m distinct points), ``pattern`` {i: m}."""
    def base(s):
        def fn(arr, da):
            for i, m in pattern.items():
                row = arr[_index(da, {"system": "beta"})][i]
                n = int(np.isfinite(row).sum())
                assert n >= 2 * m
                row[:n] = 0.005 + 1e-3 * (np.arange(n) % m)
        return edit(s, "fig24", "orbit", lambda ds: _replace(ds, "section_deps", fn))
    return base


def scaled(fig, panel, var, factor, **where):
    """A flip: ``var`` at the label selection ``where`` multiplied by ``factor`` (or by ``factor(ds)``)."""
    def change(ds):
        ds[var].loc[where] = ds[var].loc[where] * (factor(ds) if callable(factor) else factor)
    return lambda s: edit(s, fig, panel, change)


def _printed_over_model(ds):
    return float(ds.attrs["eq35_printed_at_vr"]) / float(ds.kd_limit.sel(system="alpha"))


def _fig24_cycle_off_zero(s):
    """λ at k_i ≈ 3e6 (the period-1 cycle) moved 4 standard errors off zero."""
    def change(ds):
        i = int(np.argmin(np.abs(np.log(ds.ki.values / 3e6))))
        ds["lyapunov"][..., i] = ds["lyapunov"].values[..., i] + 4 * ds["lyapunov_stderr"].values[..., i]
    return edit(s, "fig24", "lyapunov", change)


def _fig20_two_standard_errors(s):
    def change(ds):
        ds["lyapunov_stderr"][...] = ds["lyapunov"].values / 2
    return edit(s, "fig20", "lyapunov", change)


def _atlas_turned_round(s):
    """The design atlas with every stored flag the other way."""
    def change(ds):
        ds["stable"] = ~ds.stable
    return edit(s, "fig26", "main", change)


def _fig09_member_off(s):
    """One member of Fig. 9 (its first panel, β) stored with its flags the other way."""
    panel = next(iter(s["fig09"]))
    return edit(s, "fig09", panel, set_values("stable", lambda v: ~v, system="beta"))


def _each_fig27_panel(change):
    """A flip: ``change(ds)`` on every panel of Fig. 27."""
    def flip(s):
        for panel in s["fig27"]:
            s = edit(s, "fig27", panel, change)
        return s
    return flip


def _set(var, value_of):
    def change(ds):
        ds[var] = value_of(ds)
    return change


def _front_last_at_best(ds, cost=None):
    """Each front's last (widest-band) point at the front's best margin, or ``cost`` 1/s above the best of the
    others."""
    for f in ds.front.values:
        m = ds.margin_worst.sel(front=f)
        best = float(m.min()) if cost is None else float(m.isel(point=slice(None, -1)).min()) + cost
        ds["margin_worst"].loc[{"front": f, "point": ds.point.values[-1]}] = best


def _fronts_costing(s):
    """The coarse fronts (3 kp values) may end at their best margin: the base has each end 5 1/s above it."""
    return edit(s, "fig28", "pareto", lambda ds: _front_last_at_best(ds, 5.0))


def _design_beyond_front(ds):
    """β's design optimum 1 1/s better than its front's best point."""
    ds["design_margin"].loc[{"front": "beta"}] = float(ds.margin_worst.sel(front="beta").min()) - 1.0


def _front_zigzag(ds):
    """β's front with a hump: its second point 1 1/s above both neighbours."""
    m = ds.margin_worst.sel(front="beta").values
    ds["margin_worst"].loc[{"front": "beta", "point": ds.point.values[1]}] = max(m[0], m[2]) + 1.0


IDENTITY = None

#: claim name → [(base, flip), …]: ``base`` (None: the coarse stores) makes stores the claim holds on,
#: ``flip`` stores a wrong result.
FLIPS = {
    "fi_shrinks_pd": [(IDENTITY, same_as("stable", "fig03", "main", {"system": "beta"}, {"system": "alpha"}))],
    "alpha_worst_case_vr": [(IDENTITY, lambda s: edit(s, "fig04", "main", set_values(
        "boundary_y", lambda v: 1.5 * v, system="alpha", vr=0.015)))],
    "fig04_beta_narrower": [(IDENTITY, lambda s: edit(s, "fig04", "main", set_values(
        "stable", True, system="beta", vr=0.01)))],
    "fi_shrinks_pid": [(IDENTITY, same_as("stability_class", "fig05", "kp_ki", {"system": "beta"},
                                          {"system": "alpha"}))],
    "alpha_isolated_criterion": [(IDENTITY, _first_clear_point)],
    "fig06_ki_shrinks": [(IDENTITY, lambda s: edit(s, "fig06", "main", set_values(
        "stable", True, system="alpha", ki=5e6)))],
    "fig06_ki_shifts_centre": [(IDENTITY, lambda s: same_as("stable", "fig06", "main", {"ki": 5e6}, {"ki": 0.0})(s))],
    # α's boundary does move at the default ki (the corner kp(kd + σ2) < m_α·ki): the base keeps it where PD has it
    "fig06_default_ki_hardly_moves_alpha": [(_alpha_default_ki_as_pd, lambda s: edit(s, "fig06", "main", set_values(
        "stable", lambda v: ~v, system="alpha", ki=1e6)))],
    "fig06_default_ki_hardly_moves_beta": [(IDENTITY, lambda s: edit(s, "fig06", "main", set_values(
        "stable", lambda v: ~v, system="beta", ki=1e6)))],
    "c1_pid_decided_by_pd": [(IDENTITY, lambda s: edit(s, "fig06", "main", set_values(
        "stable", lambda v: ~v, system="beta", ki=1e5)))],
    # β loses everything where α is near its best and is stable everywhere at α's worst v_r
    "c1_same_patterns": [(IDENTITY, lambda s: edit(edit(s, "fig04", "main", set_values(
        "stable", False, system="beta", vr=0.002)), "fig04", "main", set_values(
        "stable", True, system="beta", vr=float(s["fig04"]["main"].vr[4]))))],
    "fig07_vs_stabilises": [(IDENTITY, reverse_family("fig07", "vs"))],
    "fig07_fC_destabilises": [(IDENTITY, reverse_family("fig07", "fC"))],
    "fig07_sigma1_destabilises": [(IDENTITY, reverse_family("fig07", "sigma1"))],
    "fig07_sigma2_stabilises": [(IDENTITY, reverse_family("fig07", "sigma2"))],
    "fig07_sigma0_saturates": [(IDENTITY, same_as("stable", "fig07", "sigma0", {"sigma0": 2.2e8}, {"sigma0": 2.2e4}))],
    "beta_usu_transition": [(IDENTITY, lambda s: edit(s, "fig08", next(iter(s["fig08"])), _first_stable))],
    "fi_stiffness_damping_widen": [(IDENTITY, reverse_family("fig09", "uk"))],
    "fig10_stiffer_damper_fi_is_more_stable": [(IDENTITY, lambda s: edit(s, "fig10", "uk_uc", set_values(
        "stable", lambda v: v[::-1, ::-1], system="beta")))],
    "fig10_pid_narrows_masses": [(IDENTITY, lambda s: edit(s, "fig10", "ut_ub", set_values("stable", True)))],
    "fig11_lower_ki_widens": [(IDENTITY, reverse_family("fig11", "ki"))],
    "fig11_more_damping_widens": [(IDENTITY, reverse_family("fig11", "uc"))],
    "fig12_agreement": [(IDENTITY, _unstable_map_point_still), (IDENTITY, _settled_map_point_moving),
                        (IDENTITY, _invert_map_linear)],
    "fig13_cases": [(IDENTITY, lambda s: edit(s, "fig13", "main", set_values(
        "status", integrator.FINISHED, system="alpha", case=1))),
                    (IDENTITY, lambda s: edit(s, "fig13", "main", set_values(
                        "amp_deps", 1e-8, system="beta", case=3)))],
    "fig13_stick_slip": [(IDENTITY, shift_velocity("fig13", "main", "beta", 3, 0.5))],
    "fig13_case4_smallest_error": [(IDENTITY, lambda s: edit(s, "fig13", "main", set_values(
        "amp_deps", 1.0, system="beta", case=3)))],
    "fig14_linear_predicts": [(IDENTITY, lambda s: edit(s, "fig14", "fi", set_values(
        "linear_stable", True, system="beta", case=0)))],
    "fig14_fi_case4_smooth": [(IDENTITY, shift_velocity("fig14", "fi", "beta", 3, -1.0))],
    "fig14_only_ut_half": [(IDENTITY, lambda s: edit(s, "fig14", "masses", set_values(
        "amp_deps", 1e-8, system="beta", case=0)))],
    "fig15_cycle_ratio": [(IDENTITY, lambda s: edit(s, "fig15", "p2", set_values(
        "amp_deps", float(s["fig15"]["p1"].amp_deps.sel(system="alpha").isel(case=0)), system="beta")))],
    # the coarse run of Fig. 20 is too short for its limit cycle to close: the base returns it to one point
    "fig15_chaos": [(_section_a_point("cycle"), _section_a_point("chaos"))],
    "fig15_bearing_stick_slip": [(IDENTITY, shift_velocity("fig15", "p4", "beta", 0, 0.5))],
    "c3_fi_bounds_and_shrinks_cycles": [(IDENTITY, lambda s: edit(s, "fig16", "beta", set_values(
        "amp_deps", 1.0, system="beta"))),
                                        (IDENTITY, lambda s: edit(s, "fig13", "main", set_values(
                                            "status", integrator.DIVERGED, system="beta", case=1)))],
    "c3_linear_reliable": [(IDENTITY, _invert_map_linear)],
    "fig18_recovers": [(IDENTITY, _estimate_off("fig18", "steady_state", "fS"))],
    "fig19_recovers": [(IDENTITY, _estimate_off("fig19", "frf", "sigma0"))],
    "fig22_curves_match_boundary": [(IDENTITY, change_all("fig22", "kp_kd", "boundary_hopf_distance", _first_finite))],
    "fig22_boundary_supercritical": [(IDENTITY, change_all("fig22", "kp_kd", "hopf_criticality", lambda arr, ds:
                                                          arr.__setitem__(ds.hopf_on_boundary.values, 1)))],
    "fig22_subcritical_stretches": [(IDENTITY, lambda s: change_all("fig22", "vr20", "hopf_criticality", lambda arr, ds:
                                     arr.fill(-1))(change_all("fig22", "vr5", "hopf_criticality", lambda arr, ds:
                                                              arr.fill(-1))(s)))],
    "fig23_trivial_multiplier": [(IDENTITY, change_all("fig23", "a", "trivial_error", _first_finite))],
    "fig23_starts_at_hopf": [(IDENTITY, change_all("fig23", "a", "amp_deps", lambda arr, ds:
                                                   arr.__setitem__(0, np.nanmax(arr))))],
    "fig23_period_doubling_below_chaos": [(IDENTITY, change_all("fig23", "a", "special_ki", lambda arr, ds:
                                           arr.__setitem__(ds.special_kind.values == "period_doubling", 9e6)))],
    "fig24_exponents": [(IDENTITY, lambda s: edit(s, "fig24", "lyapunov", set_values(
        "lyapunov_n", 0.0, system="beta", ki=float(s["fig24"]["lyapunov"].ki[6]))))],
    "fig24_branches": [(IDENTITY, change_all("fig24", "lyapunov", "lyapunov_n", lambda arr, ds: arr.fill(0.0)))],
    # the coarse diagram (8 k_i) has no room for the cascade: the base stores period 2 and 4 before the chaos
    "fig24_route": [(_orbits({3: 2, 4: 4, 5: 4}), lambda s: edit(s, "fig24", "lyapunov", set_values(
        "lyapunov_n", 0.05, system="beta", ki=float(s["fig24"]["lyapunov"].ki[2]))))],
    "fig25_coexistence": [(IDENTITY, lambda s: edit(s, "fig25", next(k for k, v in s["fig25"].items()
                                                                     if v.attrs.get(D.ROLE) == "coexistence"),
                                                    set_values("coexist", False)))],
    # the coarse branch (a) doubles twice within a grid step (not resolved): the base moves them onto the splits
    "fig23_doublings_split_fig24": [(_pd_to(_AT_SPLITS), _pd_to(_OFF_SPLITS))],
    "fig25_coexistence_is_subcritical": [(IDENTITY, lambda s: edit(s, "fig25", next(
        k for k, v in s["fig25"].items() if v.attrs.get(D.ROLE) == "hopf"), set_values("hopf_criticality", -1)))],
    # Eq. 35 measured (Fig. 29): the model's limit equal to the printed formula, a σ0 sequence that does not
    # converge to it, σ1 mattering at σ0 → ∞, a worst case 2 % (α) or 6 % (β) away from v_s/√2
    "eq35_limit_as_derived": [(IDENTITY, scaled("fig29", "eq35", "kd_limit", _printed_over_model, system="alpha"))],
    "eq35_converges": [(IDENTITY, scaled("fig29", "eq35", "kd_extrapolated", 1 + 1e-4, system="beta")),
                       (IDENTITY, scaled("fig29", "eq35", "kd_crit_routh", 1 + 1e-6, system="alpha"))],
    "eq35_sigma1_drops_out": [(IDENTITY, scaled("fig29", "eq35", "kd_sigma1", 1.001, system="beta", regime="limit",
                                                sigma1=0.0))],
    "eq35_alpha_worst_vr": [(IDENTITY, scaled("fig29", "eq35", "vr_worst", 1.02, system="alpha", regime="sigma0")),
                            (IDENTITY, scaled("fig29", "eq35", "vr_worst", 1 + 1e-4, system="alpha", regime="limit"))],
    "eq35_beta_worst_vr": [(IDENTITY, scaled("fig29", "eq35", "vr_worst", 1.06 / 1.0368, system="beta",
                                             regime="sigma0"))],
    "fig15_chaotic_by_exponent": [(IDENTITY, _fig20_two_standard_errors)],
    "fig24_exponents_beyond_error": [(IDENTITY, _fig24_cycle_off_zero)],
    "atlas_kd_rises_then_falls": [(IDENTITY, _atlas_turned_round)],
    "atlas_ki_narrows": [(IDENTITY, _atlas_turned_round)],
    "atlas_fi_widens": [(IDENTITY, _atlas_turned_round)],
    "atlas_default_design_usu": [(IDENTITY, _atlas_turned_round)],
    "atlas_matches_fig09": [(IDENTITY, _fig09_member_off)],
    "fig27_robust_inside_nominal": [(IDENTITY, _each_fig27_panel(_set("margin_worst", lambda ds: ds.margin - 1.0)))],
    "fig27_robust_smaller_for_beta": [(IDENTITY, _each_fig27_panel(_set("stable_robust", lambda ds: ds.stable)))],
    "fig27_worst_velocity_inside": [(IDENTITY, _each_fig27_panel(_set("worst_vr", lambda ds: 3.0 * ds.worst_vs)))],
    "fig28_fi_scalings_help": [(IDENTITY, scaled("fig28", "pareto", "margin_worst", 0.0, front="beta_fi"))],
    "fig28_bandwidth_costs_margin": [(_fronts_costing, lambda s: edit(s, "fig28", "pareto", _front_last_at_best))],
    "fig28_design_not_beyond_front": [(IDENTITY, lambda s: edit(s, "fig28", "pareto", _design_beyond_front))],
    "fig28_fronts_monotone": [(IDENTITY, lambda s: edit(s, "fig28", "pareto", _front_zigzag))],
}


#: figures whose coarse store for the claims is not the conftest one: the atlas at test_atlas's small grid, which
#: holds Fig. 9's axes and members (so the slices can be compared)
COARSE = {"fig26": SMALL_ATLAS}


def coarse_stores(figure, c):
    return {f: figure(f, *COARSE.get(f, ())) for f in c.figures}


@pytest.mark.parametrize("claim", claims.CLAIMS, ids=lambda c: c.name)
def test_each_claim_holds_on_the_coarse_data_and_fails_when_a_stored_value_is_wrong(figure, claim):
    assert claim.name in FLIPS, f"{claim.name}: no flip case in tests/test_claims.py FLIPS"
    stores = coarse_stores(figure, claim)
    before = claim.evaluate(stores).evidence
    for base, flip in FLIPS[claim.name]:
        good = base(stores) if base else stores
        right = claim.evaluate(good)
        assert right.holds, (claim.name, right)
        assert right.threshold and np.isfinite(right.evidence), right
        wrong = claim.evaluate(flip(good))
        assert not wrong.holds, (claim.name, wrong)
    np.testing.assert_equal(claim.evaluate(stores).evidence, before)   # the stored data were not changed in place


def test_every_claim_is_named_once_and_every_flip_case_has_its_claim():
    names = [c.name for c in claims.CLAIMS]
    assert len(names) == len(set(names)) and len(names) >= 25
    assert set(FLIPS) <= set(names), set(FLIPS) - set(names)


def test_a_threshold_judges_both_ways_and_a_failed_condition_is_named():
    assert claims.within(1.0, 2.0).test(1.5) and not claims.within(1.0, 2.0).test(2.5)
    assert not claims.within(1.0, 2.0).test(0.5) and not claims.below(1.0).test(np.nan)
    v = claims.judge(0.5, "x", claims.below(1.0), (False, "y holds"))
    assert not v.holds and v.meaning == "x; not met: y holds" and v.threshold == "< 1"


def test_the_worst_case_is_read_between_samples_not_at_one():
    vs = 0.0167
    x = np.array([0.002, 0.005, 0.008, 0.010, 0.015, 0.020, 0.030])     # no v_s/√2 in the family
    for peak in (vs / np.sqrt(2), 0.0125, vs):
        y = -((x - peak) / 0.01) ** 2 + 50
        vertex, lo, hi = claims.parabola_peak(x, y)
        assert vertex == pytest.approx(peak, rel=1e-9) and lo <= peak <= hi
    assert np.isnan(claims.parabola_peak(x, x)[0])                       # the largest at an end: no peak


def test_fig23_a_side_branch_is_not_judged_as_a_doubling_of_the_cascade(figure):
    """A doubled branch that does not double again (a period-2 bubble, stored with ``cascade`` 0) is off the
    route to chaos: its period doublings are not held against Fig. 24's splits; as a level of the cascade they are."""
    claim = next(c for c in claims.CLAIMS if c.name == "fig23_doublings_split_fig24")
    stores = coarse_stores(figure, claim)
    good = _pd_to(_AT_SPLITS)(stores)
    off = _pd_to(_OFF_SPLITS)(stores)["fig23"]["a"]
    for cascade, holds in ((0, True), (1, False)):
        side = off.assign_attrs(branch="a-pd1-side1", level=1, period_multiple=2, cascade=cascade)
        with_side = {**good, "fig23": {**good["fig23"], "a-pd1-side1": side}}
        assert claim.evaluate(with_side).holds is holds
        assert claims.fig23_period_doubling_below_chaos(with_side).holds


def test_fig12_reads_a_stored_settled_flag_when_there_is_one(figure):
    stores = {"fig12": figure("fig12")}
    sim = D.role(stores["fig12"], "map")
    name = next(k for k, v in stores["fig12"].items() if v is sim)

    def with_settled(ds):
        ds["settled"] = ds.linear_stable.copy()                      # every stable point says it settled
    good = edit(stores, "fig12", name, with_settled)
    j = claims.fig12_judgement(good)
    assert all(v["not_judged"] == 0 and v["stable_ok"] == v["stable"] > 0 for v in j.values())
    assert claims.fig12_agreement(good).holds

    def unstable_settled(ds):
        a = ds.sel(system="beta")
        i, k = np.argwhere(~a.linear_stable.transpose("kp", "kd").values)[0]
        ds.settled.loc[{"system": "beta", "kp": float(a.kp[i]), "kd": float(a.kd[k])}] = True
    assert not claims.fig12_agreement(edit(good, "fig12", name, unstable_settled)).holds
