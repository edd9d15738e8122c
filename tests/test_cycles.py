"""Limit-cycle branches by shooting continuation (fistage.cycles, Fig. 23): the trivial multiplier, the
monodromy matrix against finite differences, period and amplitude against a direct simulation, the start
at the Hopf point, a period doubling on branch (a), refused input, and Fig. 23 through the pipeline."""

import math

import numpy as np
import pytest

from fistage import cycles, integrator, simulation, stability, systems
from fistage.params import Params
from fistage.simulation import SolverOptions
from pipeline import api
from pipeline.spec import ConfigError

#: Branch (a) from its Hopf point (ki ≈ 1.633e6) just past the onset of sticking and the first period doubling.
A = cycles.CycleOptions(parameter="ki", start=1e6, stop=1.81e6, max_points=30, samples=400)
#: Branch (b) under PD along kd from its Hopf point (kd ≈ 158) past its period doubling at kd ≈ 97, and the
#: period-2 branch born there.
B = cycles.CycleOptions(parameter="kd", start=200.0, stop=90.0, max_points=14, samples=400, doublings=1)


@pytest.fixture(scope="module")
def branch_a():
    return cycles.branches(systems.BETA, Params(), A)[0]


def test_the_trivial_multiplier_is_one_and_the_branch_starts_at_the_hopf_point(branch_a):
    smooth = [orb for orb in branch_a.points if orb.min_v > 0]
    assert len(smooth) >= 5
    assert max(orb.trivial_error for orb in smooth) < 1e-6
    hopf = branch_a.special[0]
    assert hopf.kind == cycles.HOPF
    assert float(stability.margin(systems.BETA, Params(ki=hopf.value * (1 - 1e-6)))) < 0
    assert float(stability.margin(systems.BETA, Params(ki=hopf.value * (1 + 1e-6)))) > 0
    first, later = branch_a.points[0], branch_a.points[4]
    t_hopf = 2 * math.pi / hopf.multiplier.imag
    # toward the Hopf point the period tends to 2π/ω and the amplitude to 0 (supercritical: μ − μ_H ∝ a²)
    assert abs(first.period / t_hopf - 1) < abs(later.period / t_hopf - 1) and abs(first.period / t_hopf - 1) < 1e-4
    assert first.amplitudes["deps"] < 0.1 * later.amplitudes["deps"]
    ratio = (later.value - hopf.value) / (first.value - hopf.value)
    assert ratio == pytest.approx((later.amplitudes["deps"] / first.amplitudes["deps"]) ** 2, rel=0.3)


def test_a_period_doubling_is_detected_with_a_multiplier_at_minus_one(branch_a):
    kinds = [s.kind for s in branch_a.special]
    assert cycles.STICKING in kinds and cycles.PERIOD_DOUBLING in kinds
    pd = next(s for s in branch_a.special if s.kind == cycles.PERIOD_DOUBLING)
    assert abs(pd.multiplier + 1) < 1e-3 and abs(pd.multiplier.imag) < 1e-9
    assert 1.63e6 < pd.value < 1.81e6
    before, after = branch_a.points[pd.index - 1], branch_a.points[pd.index]
    assert before.stable and not after.stable     # the cycle loses stability there


def test_the_switch_at_a_period_doubling_finds_the_doubled_cycle_not_the_old_one_twice():
    p = Params(ki=0.0)
    parent, child = cycles.branches(systems.BETA, p, B, name="b")
    assert child.level == 1 and parent.switches[-1] == (child.special[0].value, f"followed: {child.name}")
    at = next(s for s in parent.special if s.kind == cycles.PERIOD_DOUBLING and s.value == child.special[0].value)
    assert at in cycles.losses(parent) and abs(at.multiplier + 1) < 1e-3
    first = child.points[0]
    assert abs(first.value / at.value - 1) < 0.02
    assert first.period == pytest.approx(2 * at.period, rel=2e-3)      # twice the parent's period at the switch
    assert first.min_v < 0 and first.trivial_error < 1e-4     # past the onset of sticking: the kinks cost accuracy
    prob = cycles._Problem(systems.BETA, p, B, SolverOptions(), 2 * math.pi / parent.special[0].multiplier.imag)
    # the parent traversed twice closes after half its period; the doubled cycle does not
    twice = prob.pack_u(at.orbit.x0, 2 * at.orbit.period, at.orbit.u[-1])
    assert cycles.half_closure(prob, twice) < cycles.DOUBLE_COVER
    assert cycles.half_closure(prob, first.u) > 100 * cycles.DOUBLE_COVER
    assert child.half_closure == pytest.approx(cycles.half_closure(prob, first.u), rel=1e-6)
    # and farther along, the doubled cycle moves away from its parent: a real period-2 orbit
    assert cycles.half_closure(prob, child.points[-1].u) > cycles.half_closure(prob, first.u)


def _flow_one_column_at_a_time(prob, x0, T, mu, samples):
    """The flow as it was computed before the columns shared the state: one run of integrator.integrate on the
    pair (x, δ) per column of D0 (δ out of the step control, log‖δ‖ summed over every step)."""
    n = prob.system.n
    D0 = np.zeros((n, len(prob.free)))
    for j, i in enumerate(prob.free):
        D0[i, j] = prob.scale_all[i]
    s, none = prob.solver, np.empty(0)
    ts = np.linspace(0.0, T, samples) if samples else np.empty(0)
    out = np.empty((samples, n))
    phi = np.full(D0.shape, np.nan)
    for j in range(D0.shape[1]):
        d = D0[:, j].copy()
        ws = integrator.workspace(n, prob.tableau[2].shape[0], True)
        st, acc, rej, _, log_sum = integrator.integrate(
            prob.sid, prob.packed(mu), np.ascontiguousarray(x0, float), float(T), ts if j == 0 else none,
            out if j == 0 else np.empty((0, n)), prob.atol, float(prob.o.rtol), min(s.h0, T), T / 50.0,
            int(s.max_steps), prob.i_eps, prob.i_deps, prob.bounds[0], prob.bounds[1], *prob.tableau, True, False,
            d, np.ascontiguousarray(prob.scale_all), -1.0, none, none, ws)
        if st != integrator.FINISHED:
            return st, None, None, None
        y_end = ws[0].copy()
        phi[:, j] = math.exp(log_sum) * d       # libm's exp, as the compiled code's (not NumPy's SIMD one)
    return st, y_end, phi, out


@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("system, p, parameter, value", [
    (systems.BETA, Params(), "ki", 1.7e6), (systems.BETA, Params(ki=0.0), "kd", 120.0),
    (systems.ALPHA, Params(), "ki", 1e6)])
def test_the_flow_advances_the_state_once_for_every_column_with_the_same_numbers(system, p, parameter, value,
                                                                                  method):
    o = cycles.CycleOptions(parameter=parameter, start=value / 2, stop=value * 2, rtol=1e-8, atol=1e-8)
    prob = cycles._Problem(system, p, o, SolverOptions(method=method), 1.0)
    mu = prob.mu(value)
    rng = np.random.default_rng(5)
    x0 = np.asarray(system.equilibrium(prob.params(mu), pid=prob.pid), float).copy()
    x0[prob.free] += 0.3 * prob.scale * rng.standard_normal(len(prob.free))
    wn = float(system.omega_n(prob.params(mu)))
    for T, samples in ((40.0 / wn, 0), (25.0 / wn, 300)):
        st, y_ref, phi_ref, out_ref = _flow_one_column_at_a_time(prob, x0, T, mu, samples)
        assert st == integrator.FINISHED
        y_end, M, out = prob.flow(x0, T, mu, True, samples)
        assert np.array_equal(y_end, y_ref)
        assert np.array_equal(M, phi_ref[np.ix_(prob.free, range(len(prob.free)))] / prob.scale_all[prob.free][None, :])
        assert np.array_equal(out, out_ref, equal_nan=True)
    # a run that diverges is refused by both
    far = x0.copy()
    far[prob.i_deps] = 0.9 * prob.bounds[1]
    far[prob.i_eps] = 0.9 * prob.bounds[0]
    st_ref = _flow_one_column_at_a_time(prob, far, 400.0 / wn, mu, 0)[0]
    assert (st_ref == integrator.FINISHED) == (prob.flow(far, 400.0 / wn, mu, True)[0] is not None)


def test_the_monodromy_matrix_matches_finite_differences(branch_a):
    orb = branch_a.points[5]
    assert orb.min_v > 0                          # before sticking: a smooth vector field
    hopf = branch_a.special[0]
    prob = cycles._Problem(systems.BETA, Params(), A, SolverOptions(), 2 * math.pi / hopf.multiplier.imag)
    x0, T, mu = prob.unpack(orb.u)
    _, M, _ = prob.flow(x0, T, mu, True)
    fd = np.zeros_like(M)
    for j, i in enumerate(prob.free):
        h = 1e-5 * prob.scale_all[i]
        ends = []
        for sign in (1, -1):
            x = x0.copy()
            x[i] += sign * h
            ends.append(prob.flow(x, T, mu, False)[0][prob.free])
        fd[:, j] = (ends[0] - ends[1]) / (2 * h)
    scaled = (M - fd) * prob.scale[None, :] / prob.scale[:, None]
    assert np.abs(scaled).max() < 1e-6 * np.abs(M * prob.scale[None, :] / prob.scale[:, None]).max()


def test_period_and_amplitude_match_a_long_simulation(branch_a):
    orb = branch_a.points[6]
    assert orb.stable and orb.min_v > 0
    p = Params(ki=orb.value)
    wn = float(systems.BETA.omega_n(p))
    horizon = 3000.0
    tn = np.linspace(horizon - 60 * orb.period * wn, horizon, 60001)
    r = simulation.simulate(systems.BETA, p, tn, horizon, SolverOptions(rtol=1e-10, atol=1e-10, max_steps=2_000_000))
    assert int(r["status"]) == 0
    de = r["x"][:, systems.BETA.index("deps")]
    up = np.flatnonzero((de[:-1] < 0) & (de[1:] >= 0))
    t_up = (tn[up] - de[up] * (tn[up + 1] - tn[up]) / (de[up + 1] - de[up])) / wn
    period = (t_up[-1] - t_up[0]) / (len(t_up) - 1)
    assert period == pytest.approx(orb.period, rel=1e-3)
    amplitude = 0.5 * (de.max() - de.min())
    assert amplitude == pytest.approx(orb.amplitudes["deps"], rel=1e-3)


def _stand_in(name: str, level: int, losses: list[float]) -> cycles.Branch:
    """A stand-in branch (no continuation) that loses stability at a period doubling at each of ``losses``: its
    points carry one more multiplier outside the unit circle after each."""
    def orbit(unstable):
        mult = np.array([1.0, *([-1.5] * unstable), 0.5], complex)
        return cycles.Orbit(np.zeros(3), 0.0, 1.0, np.zeros(2), np.zeros((1, 2)), np.eye(2), mult, np.eye(2), {},
                            1.0, 1.0, 1)
    br = cycles.Branch(name, "beta", "ki", points=[orbit(i) for i in range(len(losses) + 1)], level=level)
    br.special = [cycles.Special(cycles.HOPF, 0.0, 1.0, 0.0, complex(0.0, 1.0), 0)]
    br.special += [cycles.Special(cycles.PERIOD_DOUBLING, v, 1.0, 0.0, complex(-1.0), i + 1, br.points[i + 1])
                   for i, v in enumerate(losses)]
    return br


def _switches(table: dict):
    """A stand-in for the switch: ``table`` maps the period doubling's value to the doubled branch's own losses,
    or to None where the switch fails; every call is recorded."""
    calls = []

    def switch_to(parent, at, name):
        calls.append((parent.name, at.value, name))
        if table[at.value] is None:
            raise cycles.ContinuationError(f"{name}: the first orbit does not converge")
        return _stand_in(name, parent.level + 1, table[at.value])
    return switch_to, calls


def test_the_cascade_passes_over_failed_switches_and_bubbles_and_follows_the_chain_that_keeps_doubling():
    # as along ki in Fig. 23 (a): a bubble at the grazing region's first loss, a failed switch at its second, the
    # cascade from the third; the period-8 branch (the deepest level asked for) need not double again
    a = _stand_in("a", 0, [1.8027e6, 1.8044e6, 5.5795e6, 8.829e6])
    switch_to, calls = _switches({1.8027e6: [], 1.8044e6: None, 5.5795e6: [6.405e6], 6.405e6: [6.572e6],
                                  6.572e6: []})
    found = cycles.cascade(a, 3, switch_to)
    assert [br.name for br in found] == ["a", "a-pd1-side1", "a-pd1", "a-pd2", "a-pd3"]
    assert [br.cascade for br in found] == [True, False, True, True, True]
    assert [br.level for br in found] == [0, 1, 1, 2, 3]
    assert [c[1] for c in calls] == [1.8027e6, 1.8044e6, 5.5795e6, 6.405e6, 6.572e6]     # 8.829e6 not tried
    assert [c[0] for c in calls] == ["a", "a", "a", "a-pd1", "a-pd2"]
    assert [v for v, _ in a.switches] == [1.8027e6, 1.8044e6, 5.5795e6]
    assert a.switches[0][1].startswith("followed: a-pd1-side1, a side branch")
    assert a.switches[1][1] == "the first orbit does not converge"
    assert a.switches[2][1] == "followed: a-pd1"
    assert found[2].switches == [(6.405e6, "followed: a-pd2")] and found[4].switches == []


def test_the_cascade_ends_where_no_doubled_branch_doubles_again_and_the_deepest_level_takes_the_first():
    a = _stand_in("a", 0, [1.0, 2.0, 3.0])
    switch_to, calls = _switches({1.0: [], 2.0: None, 3.0: []})
    found = cycles.cascade(a, 2, switch_to)
    assert [(br.name, br.cascade) for br in found] == [("a", True), ("a-pd1-side1", False), ("a-pd1-side2", False)]
    assert len(calls) == 3 and len(a.switches) == 3
    # asked for one level only, the first doubled branch found is it, bubble or not
    a = _stand_in("a", 0, [1.0, 2.0, 3.0])
    switch_to, calls = _switches({1.0: [], 2.0: None, 3.0: []})
    assert [(br.name, br.cascade) for br in cycles.cascade(a, 1, switch_to)] == [("a", True), ("a-pd1", True)]
    assert len(calls) == 1
    assert cycles.cascade(_stand_in("a", 0, [1.0]), 0, switch_to)[0].switches == []


@pytest.mark.parametrize("change, field", [
    ({"parameter": "mass"}, "parameter"), ({"scale": "cubic"}, "scale"), ({"ds": 1.0}, "ds"),
    ({"tol": -1.0}, "tol"), ({"start": 0.0}, "start"), ({"stop": 1e6}, "stop"), ({"samples": 2.5}, "samples"),
    ({"past_sticking": "maybe"}, "past_sticking"), ({"rtol": float("nan")}, "rtol"),
])
def test_bad_options_are_refused_naming_the_field(change, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        cycles.CycleOptions(**{**A.__dict__, **change}).check()


def test_no_hopf_point_in_the_range_and_ki_from_pd_are_refused():
    with pytest.raises(cycles.ContinuationError, match="does not change sign"):
        cycles.branches(systems.BETA, Params(), cycles.CycleOptions(start=1e5, stop=1e6))
    with pytest.raises(ValueError, match="^parameter: ki cannot be continued"):
        cycles.branches(systems.BETA, Params(ki=0.0), cycles.CycleOptions(start=1e5, stop=1e6))


def test_fig23_zoom_windows_are_checked_by_name():
    assert api.resolve("fig23").view.panels["b"].zoom[0][0][0] < 100
    with pytest.raises(ConfigError, match=r"figure.panels.a.zoom.0.window: must be \[lo, hi\], lo < hi"):
        api.resolve("fig23", ["figure.panels.a.zoom=[{window: [2e6, 1e6], at: [0, 0, 0.3, 0.3]}]"])
    with pytest.raises(ConfigError, match="figure.panels.b.zoom.0.at: must be"):
        api.resolve("fig23", ["figure.panels.b.zoom=[{window: [90, 99], at: [0, 0, 1.3, 0.3]}]"])


def test_fig23_through_the_pipeline(figure):
    panels = figure("fig23")
    a, b = panels["a"], panels["b"]
    for ds in (a, b):
        assert ds.attrs["role"] == "cycles" and str(ds.special_kind.values[0]) == "hopf"
        smooth = ~ds.sticking.values
        assert smooth.sum() >= 3 and float(ds.trivial_error.values[smooth].max()) < 1e-6
        assert ds.multiplier_real.sizes["multiplier"] == (6 if ds is a else 5)    # PD: ε_i's multiplier left out
        assert np.all(np.diff(np.hypot(ds.multiplier_real, ds.multiplier_imag).values[:, 1:], axis=1) <= 1e-12)
    # (b): the Hopf point is the lower end of Fig. 3's stable kd range of β under PD, born supercritical
    kd_h = float(b.special_kd.values[0])
    assert 150 < kd_h < 165
    assert float(stability.margin(systems.BETA, Params(ki=0.0, kd=kd_h * 1.001))) < 0
    assert np.all(b.kd.values < kd_h) and bool(b.stable.values[0])
    kinds = list(a.special_kind.values)
    assert "period_doubling" in kinds and "sticking" in kinds
    pd = kinds.index("period_doubling")
    assert abs(float(a.special_multiplier_real.values[pd]) + 1) < 1e-3
    # the stability intervals and the losses of stability, as a cross-check reads them
    assert a.attrs["level"] == 0 and a.attrs["period_multiple"] == 1
    assert float(a.stable_from.values[0]) == float(a.special_ki.values[0])        # stable from the Hopf point
    loses = (a.special_kind.values == "period_doubling") & (a.special_unstable_after.values
                                                            > a.special_unstable_before.values)
    assert float(a.stable_to.values[0]) == float(a.special_ki.values[loses][0])  # … to the first loss
    inside = (a.ki.values >= float(a.stable_from.values[0])) & (a.ki.values <= float(a.stable_to.values[0]))
    assert np.all(a.stable.values[inside])
