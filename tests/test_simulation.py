"""The nonlinear simulation engine: compiled model, RODAS4 against scipy, statuses, metrics."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fistage import integrator, kernels, simulation, systems
from fistage.params import Params
from fistage.systems import state_scales

from strategies import parameter_sets

SYSTEMS = [systems.ALPHA, systems.BETA]
TN = np.linspace(0.0, 150.0, 3001)
TAIL = TN >= 75.0


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=60, deadline=None)
@given(p=parameter_sets(), u=st.lists(st.floats(-1, 1), min_size=6, max_size=6))
def test_compiled_rhs_and_jacobian_equal_the_numpy_model(system, p, u):
    x = system.equilibrium(p) + 0.5 * state_scales(system, p) * np.array(u[: system.n])
    P = kernels.pack(p)
    sid = kernels.SYSTEM_ID[system.name]
    f = np.empty(system.n)
    J = np.empty((system.n, system.n))
    kernels.rhs(sid, x, P, f)
    kernels.jacobian(sid, x, P, J)
    np.testing.assert_allclose(f, system.rhs(x, p), rtol=1e-12, atol=1e-12 * np.abs(system.rhs(x, p)).max())
    np.testing.assert_allclose(J, system.jacobian_at(x, p), rtol=1e-12, atol=1e-9)


def test_rodas4_tableau_is_stiffly_accurate_and_consistent():
    A, C, B, E = integrator.RODAS4.arrays()
    np.testing.assert_allclose(A[5, :5], B[:5])          # stage 6 point = y5 + k5; y_new = y6 + k6
    assert B[4] == 1.0 and B[5] == 1.0 and E.tolist() == [0, 0, 0, 0, 0, 1]
    assert integrator.RODAS4.gamma == 0.25


def fixed_step_error(system, p, x0, h, t_end, tableau=integrator.RODAS4):
    """Final-state error of a Rosenbrock method and of its embedded solution with a fixed step h."""
    A, C, B, E = tableau.arrays()
    n_steps = int(round(t_end / h))
    errs = []
    for weights in (B, B - E):                 # the solution, and the embedded order-3 solution
        P = kernels.pack(p)[None, :]
        out, status, _, _ = integrator.integrate_many(
            kernels.SYSTEM_ID[system.name], P, x0[None, :], np.array([t_end]), np.array([[t_end]]),
            np.full((1, system.n), 1e30), 1e30, np.array([h]), np.array([h]), n_steps + 5, system.index("eps"),
            system.index("deps"), np.array([1e30]), np.array([1e30]), A, C, weights, E, tableau.gamma)
        assert int(status[0]) == integrator.FINISHED
        errs.append(out[0, 0])
    return errs


@pytest.mark.parametrize("tableau, order", [(integrator.RODAS4, 4), (integrator.RODAS5, 5)], ids=["RODAS4", "RODAS5"])
def test_the_rosenbrock_method_converges_with_its_order_and_the_embedded_one_with_one_less(tableau, order):
    system, p = systems.ALPHA, Params(kd=1e3)
    scales = state_scales(system, p)
    x0 = system.equilibrium(p) + 0.2 * scales * np.array([1, -1, 1, 0.5])   # sliding throughout: v stays > 0
    t_end = 0.02
    from scipy.integrate import solve_ivp

    exact = solve_ivp(lambda t, y: system.rhs(y, p), (0, t_end), x0, method="Radau", rtol=1e-13,
                      atol=1e-13 * scales, jac=lambda t, y: system.jacobian_at(y, p)).y[:, -1]
    errors = [fixed_step_error(system, p, x0, t_end / n, t_end, tableau) for n in (40, 80, 160)]
    main = [np.max(np.abs(e[0] - exact) / scales) for e in errors]
    embedded = [np.max(np.abs(e[1] - exact) / scales) for e in errors]
    order_main = np.log2(main[1] / main[2])
    order_embedded = np.log2(embedded[1] / embedded[2])
    # observed orders approach the classical ones from below on this stiff problem
    assert order - 0.5 < order_main < order + 0.6, main
    assert order - 1.6 < order_embedded < order + 0.6, embedded


def reference(system, p, method="Radau"):
    return simulation.simulate_reference(system, p, TN, 150.0, method=method, rtol=1e-10, atol=1e-10)


def metrics(system, r, p):
    return simulation.tail_metrics(system, r["x"][..., TAIL, :], TN[TAIL], p, stick_velocity=1e-4,
                                   status=r["status"])


def test_error_falls_with_the_tolerance():
    p = Params(kd=1e3)            # α converges smoothly after the start
    ref = reference(systems.ALPHA, p)["x"]
    errs = []
    for rtol in (1e-4, 1e-6, 1e-8):
        x = simulation.simulate(systems.ALPHA, p, TN, 150.0, simulation.SolverOptions(rtol=rtol, atol=rtol))["x"]
        errs.append(np.nanmax(np.abs(x - ref)[:, 2]) / 0.01)
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-6 and errs[0] / errs[2] > 1e2, errs


CASES = [
    ("converges to the slipping equilibrium", systems.ALPHA, Params()),
    ("limit cycle with stick-slip", systems.ALPHA, Params(ki=1e5, kd=20.0)),
    ("limit cycle with stick-slip", systems.BETA, Params(ki=1e5, kd=20.0)),
    ("small limit cycle", systems.BETA, Params(kd=1e3)),
    ("runs away", systems.ALPHA, Params(ki=4.5e6)),
]


@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("regime, system, p", CASES, ids=[f"{c[1].name}: {c[0]}" for c in CASES])
def test_rosenbrock_agrees_with_solve_ivp_at_tight_tolerance(regime, system, p, method):
    ours = simulation.simulate(system, p, TN, 150.0, simulation.SolverOptions(method=method))
    ref = reference(system, p, method="LSODA")
    assert int(ours["status"]) == int(ref["status"])
    m, mr = metrics(system, ours, p), metrics(system, ref, p)
    if int(ref["status"]) == integrator.DIVERGED:
        assert regime == "runs away" and np.isnan(m["amp_eps"])
        # both leave through the same bound at nearly the same time
        assert ours["t_reached"] == pytest.approx(ref["t_reached"], rel=0.01)
        return
    oscillating = float(mr["amp_deps"]) > 1e-4
    assert oscillating == (regime != "converges to the slipping equilibrium")
    scales = state_scales(system, p)
    for key in m:
        a, b = float(m[key]), float(mr[key])
        if key == "period" and not oscillating:
            continue
        size = {"eps": scales[system.index("eps")], "deps": abs(p.vr)}.get(key.split("_", 1)[-1], 0.0)
        # the stuck fraction counts samples below a threshold: it moves in steps of one sample
        one_sample = 2.0 / TAIL.sum() if key == "stuck" else 0.0
        assert abs(a - b) <= 0.01 * abs(b) + 1e-4 * size + one_sample, (key, a, b)


def test_a_trajectory_ends_with_a_status_and_never_hangs():
    p = Params(ki=np.array([1e6, 4.5e6, 1e6]))
    r = simulation.simulate(systems.ALPHA, p, TN, 150.0)
    assert r["status"].tolist() == [integrator.FINISHED, integrator.DIVERGED, integrator.FINISHED]
    short = simulation.simulate(systems.ALPHA, p, TN, 150.0, simulation.SolverOptions(max_steps=50))
    assert set(short["status"].tolist()) == {integrator.BUDGET}
    assert np.all(short["steps"].sum(axis=-1) <= 50)
    m = metrics(systems.ALPHA, r, p)
    assert np.isnan(m["amp_eps"][1]) and np.isfinite(m["amp_eps"][[0, 2]]).all()
    # samples after a run away are NaN, before it they are finite
    x = r["x"][1]
    assert np.isnan(x[-1]).all() and np.isfinite(x[0]).all()


def test_tail_metrics_of_a_known_signal():
    tn = np.linspace(0, 100, 20001)
    p = Params()
    w = systems.ALPHA.omega_n(p)
    x = np.zeros((len(tn), 4))
    x[:, 1] = 1e-5 + 3e-6 * np.sin(2 * np.pi * tn / 10.0)
    x[:, 2] = 2e-3 * np.cos(2 * np.pi * tn / 10.0)          # ε̇: period 10 in t_n
    m = simulation.tail_metrics(systems.ALPHA, x, tn, p, stick_velocity=1e-4)
    assert m["amp_eps"] == pytest.approx(3e-6, rel=1e-4) and m["mean_eps"] == pytest.approx(1e-5, rel=1e-3)
    assert m["amp_deps"] == pytest.approx(2e-3, rel=1e-4)
    assert m["period"] == pytest.approx(10.0 / w, rel=1e-4)
    assert m["stuck"] == 0.0
    x[:, 2] = -p.vr                                            # at rest against the moving reference
    assert simulation.tail_metrics(systems.ALPHA, x, tn, p, stick_velocity=1e-4)["stuck"] == 1.0


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=40, deadline=None)
@given(p=parameter_sets(), u=st.lists(st.floats(-1, 1), min_size=6, max_size=6),
       log_h=st.floats(-9, -2), r=st.lists(st.floats(-1, 1), min_size=6, max_size=6))
def test_the_structured_solve_of_w_equals_a_dense_solve(system, p, u, log_h, r):
    """W = I/(γh) − J is solved by eliminating the position and bristle rows; that relies on the
    Jacobian's sparsity, checked here at random states, and must equal numpy's dense solve."""
    x = system.equilibrium(p) + 0.5 * state_scales(system, p) * np.array(u[: system.n])
    sid = kernels.SYSTEM_ID[system.name]
    P = kernels.pack(p)
    J = np.empty((system.n, system.n))
    W = np.empty((system.n, system.n))
    h = 10.0 ** log_h
    assert integrator.factor_w(sid, x, P, h, integrator.RODAS4.gamma, J, W)
    pattern = {"alpha": {(0, 1), (1, 2), (2, 0), (2, 1), (2, 2), (2, 3), (3, 2), (3, 3)},
               "beta": {(0, 1), (1, 3), (2, 4), (3, 0), (3, 1), (3, 2), (3, 3), (3, 4), (4, 1), (4, 2), (4, 3),
                        (4, 4), (4, 5), (5, 4), (5, 5)}}[system.name]
    outside = [J[i, j] for i in range(system.n) for j in range(system.n) if (i, j) not in pattern]
    assert np.all(np.array(outside) == 0.0)
    rhs = np.array(r[: system.n]) * state_scales(system, p) / h
    dense = np.linalg.solve(np.eye(system.n) / (integrator.RODAS4.gamma * h) - J, rhs)
    ours = rhs.copy()
    integrator.solve_w(sid, J, W, ours)
    residual = (np.eye(system.n) / (integrator.RODAS4.gamma * h) - J) @ ours - rhs
    scale = (np.abs(np.eye(system.n) / (integrator.RODAS4.gamma * h) - J) @ np.abs(ours)) + np.abs(rhs)
    assert np.all(np.abs(residual) <= 1e-9 * scale + 1e-300)
    np.testing.assert_allclose(ours, dense, rtol=1e-6, atol=1e-9 * np.abs(dense).max())


# -- divergence on the declared states ------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_a_runaway_ends_diverged_at_the_first_state_past_the_bound_on_eps_or_deps(system):
    p = Params(ki=np.array([1e6, 5e7]))        # default gains settle; k_i = 5e7 runs away, α and β alike
    r = simulation.simulate(system, p, TN, 150.0)
    assert r["status"].tolist() == [integrator.FINISHED, integrator.DIVERGED]
    # Rerun the runaway sampled at the time it stopped: that sample is the last accepted state.
    opts = simulation.SolverOptions()
    k = simulation.run_inputs(system, Params(ki=5e7), 150.0, opts)
    assert (k.i_eps, k.i_deps) == (system.index("eps"), system.index("deps"))
    out, status, _, _ = integrator.integrate_many(
        k.system_id, k.P, k.y0, k.t_end, np.array([[float(r["t_reached"][1])]]), k.atol, k.rtol, k.h0, k.hmax,
        k.max_steps, k.i_eps, k.i_deps, k.eps_bound, k.deps_bound, *k.tableau)
    last = out[0, 0]
    scales = state_scales(system, Params(ki=5e7))
    assert int(status[0]) == integrator.DIVERGED
    assert (abs(last[system.index("eps")]) > opts.divergence * scales[system.index("eps")]
            or abs(last[system.index("deps")]) > opts.divergence * scales[system.index("deps")])


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_the_divergence_bound_is_tested_on_exactly_the_indices_passed(system):
    """Bounding one state at a time — each index of the system in turn as ε's and ε̇'s — at half the
    largest |x_j| of a settling run ends it diverged, at twice that it finishes."""
    k = simulation.run_inputs(system, Params(), 20.0, simulation.SolverOptions())
    ts = np.linspace(0.0, 20.0, 2001)[None, :] / k.wn[:, None]

    def run(index, bound):
        b = np.array([bound])
        out, status, _, _ = integrator.integrate_many(k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0,
                                                      k.hmax, k.max_steps, index, index, b, b, *k.tableau)
        return out[0], int(status[0])

    x, status = run(0, np.inf)
    assert status == integrator.FINISHED
    peak = np.abs(x).max(axis=0)
    for j, name in enumerate(system.states):
        assert peak[j] > 0, name
        assert run(j, 0.5 * peak[j])[1] == integrator.DIVERGED, name
        assert run(j, 2.0 * peak[j])[1] == integrator.FINISHED, name


# -- solver options -------------------------------------------------------------------------------

BAD_OPTIONS = [
    ("method", "rodas3"), ("method", None),
    ("rtol", 0.0), ("rtol", 1.0), ("rtol", -1e-6), ("rtol", np.nan), ("rtol", "1e-6"),
    ("atol", 0.0), ("atol", -1e-6), ("atol", np.inf),
    ("max_steps", 0), ("max_steps", 2.5), ("max_steps", np.inf),
    ("divergence", 1.0), ("divergence", 0.5), ("divergence", np.inf),
    ("h0", 0.0), ("h0", -1e-7), ("h0", np.nan),
    ("horizon_tn", 0.0), ("horizon_tn", -300.0), ("horizon_tn", np.inf), ("horizon_tn", np.nan),
    ("tail", 0.0), ("tail", 1.5), ("tail", -np.inf),
    ("tail_samples", 2), ("tail_samples", 3000.5),
    ("samples", 1), ("samples", True),
    ("stick_velocity", -1e-4), ("stick_velocity", np.inf),
    ("lyapunov_transient_tn", np.inf), ("lyapunov_transient_tn", np.nan),
    ("lyapunov_checkpoints", 1),
    ("poincare_points", 0),
    ("settle", 0.0), ("settle", np.nan), ("steady_rtol", 0.0), ("steady_rtol", 1.0),
    ("decay_folds", 0.0), ("decay_folds", -1.0), ("max_horizon_tn", 0.0), ("max_horizon_tn", np.inf),
]


@pytest.mark.parametrize("field, value", BAD_OPTIONS, ids=[f"{f}={v!r}" for f, v in BAD_OPTIONS])
def test_solver_options_refuse_each_bad_value_naming_the_field(field, value):
    opts = simulation.SolverOptions(**{field: value})
    with pytest.raises(ValueError, match=rf"^{field}: "):
        opts.check()


def test_solver_options_defaults_are_the_solver_configs_valid_and_frozen():
    opts = simulation.SolverOptions()
    assert dataclasses.asdict(opts) == {
        "method": "rodas4", "rtol": 1e-6, "atol": 1e-6, "max_steps": 400000, "divergence": 1e4, "h0": 1e-7,
        "horizon_tn": 300.0, "tail": 0.5, "tail_samples": 3000, "samples": 3001, "stick_velocity": 1e-4,
        "lyapunov_transient_tn": 200.0, "lyapunov_checkpoints": 20, "poincare_points": 4000,
        "settle": 1e-3, "steady_rtol": 0.02, "decay_folds": 10.0, "max_horizon_tn": 20000.0}
    opts.check()
    opts.check(lyapunov=True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.rtol = 1e-3
    # the edges of every range that are allowed
    simulation.SolverOptions(method="rodas5", max_steps=1, tail=1.0, tail_samples=3, samples=2, stick_velocity=0.0,
                             lyapunov_checkpoints=2, poincare_points=1, lyapunov_transient_tn=0.0).check(lyapunov=True)


def test_the_lyapunov_transient_must_lie_inside_the_horizon_only_where_exponents_are_computed():
    short = simulation.SolverOptions(horizon_tn=150.0)      # Fig. 13's horizon, the default transient (200)
    short.check()
    for opts in (short, simulation.SolverOptions(lyapunov_transient_tn=-1.0)):
        with pytest.raises(ValueError, match=r"^lyapunov_transient_tn: "):
            opts.check(lyapunov=True)


def test_simulate_and_largest_exponent_check_their_options_first():
    from fistage import lyapunov

    with pytest.raises(ValueError, match=r"^rtol: "):
        simulation.simulate(systems.ALPHA, Params(), TN, 150.0, simulation.SolverOptions(rtol=2.0))
    with pytest.raises(ValueError, match=r"^method: "):
        lyapunov.largest_exponent(systems.BETA, Params(), 300.0, 100.0, simulation.SolverOptions(method="euler"))


# -- the ensemble in lanes --------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@pytest.mark.parametrize("m", [1, 3, integrator.LANES + 5])
def test_the_ensemble_in_lanes_equals_one_trajectory_after_the_other_bit_for_bit(system, method, m):
    """integrate_many (lanes, refilled and compacted as trajectories end; the vectorised exp where it is
    libm's) and integrate_lanes with libm's exp against integrate_each, the one-trajectory loop: every
    sample, status, step count and end time equal to the last bit, on a mix of settling, oscillating and
    runaway points and a step budget that some exhaust."""
    rng = np.random.default_rng(m)
    p = Params(kp=np.exp(rng.uniform(np.log(3e3), np.log(3e6), m)), kd=np.exp(rng.uniform(np.log(10), np.log(1e4), m)),
               ki=np.where(np.arange(m) % 4 == 3, 5e7, 1e6))
    budget = None
    for max_steps in (400_000, None):                # then a budget that the longer half exhausts
        opts = simulation.SolverOptions(method=method, max_steps=max_steps or budget)
        k = simulation.run_inputs(system, p, 60.0, opts)
        ts = np.ascontiguousarray(np.linspace(0.0, 60.0, 301)[None, :] / k.wn[:, None])
        args = (k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps, k.i_deps,
                k.eps_bound, k.deps_bound, *k.tableau)
        lanes, each = integrator.integrate_many(*args), integrator.integrate_each(*args)
        for a, b in zip(lanes, each):
            np.testing.assert_array_equal(a, b)
        # libm's exp and pow, one lane at a time: both flags passed, so this is the specialisation integrate_many
        # runs (an omitted flag is another argument type to numba: the whole kernel compiled again, ≈ 26 s of CPU)
        for a, b in zip(integrator.integrate_lanes(*args, False, False), each):
            np.testing.assert_array_equal(a, b)
        assert len(integrator.integrate_lanes.signatures) == 1, integrator.integrate_lanes.signatures
        short = list(args)                           # fewer than 4 states: refused (samples go four states at a time)
        short[2] = np.ascontiguousarray(k.y0[:, :3])
        with pytest.raises(ValueError, match="fewer than 4 states"):
            integrator.integrate_lanes(*short, False, False)
        assert len(integrator.integrate_lanes.signatures) == 1, integrator.integrate_lanes.signatures
        budget = max(int(np.median(each[2].sum(axis=1))), 1)
        if m > integrator.LANES and max_steps:
            assert {integrator.FINISHED, integrator.DIVERGED} <= set(each[1].tolist())
        elif m > integrator.LANES:
            assert integrator.BUDGET in each[1].tolist()


def test_the_tableau_shortcuts_are_found_where_the_tableau_allows_them():
    for tab in (integrator.RODAS4, integrator.RODAS5):
        A, C, B, E = tab.arrays()
        chain, last, unit = integrator.shortcuts(A, B, E)
        assert last and unit                # stiffly accurate: y_new = last stage point + k_s, error k_s
        chained = {"RODAS4": [5], "RODAS5": [6, 7]}[tab.name]   # stage points that are the previous + k
        assert np.flatnonzero(chain).tolist() == chained
    A, C, B, E = integrator.RODAS4.arrays()
    B2, E2 = B.copy(), E.copy()
    B2[0] += 1e-3
    E2[0] = 0.5
    _, last, unit = integrator.shortcuts(A, B2, E2)
    assert not last and not unit


def test_a_run_to_the_end_state_starts_as_the_fixed_horizon_run_and_goes_on_only_where_undecided():
    """Its first window is the fixed-horizon run's tail bit for bit; a point decided there stops; one still
    decaying goes on from where it stopped and agrees with one long run; the horizon follows the slowest mode."""
    opts = simulation.SolverOptions()
    # α: a stick-slip cycle (steady at once), the default gains (settles), kp = 3e6 (decays slowly: ki/kp)
    p = Params(kp=np.array([2e4, 2e4, 3e6]), kd=np.array([20.0, 200.0, 200.0]), ki=np.array([1e5, 1e6, 1e6]))
    r = simulation.run_to_end_state(systems.ALPHA, p, opts)
    tn = np.linspace(150.0, 300.0, 3000)
    fixed = simulation.simulate(systems.ALPHA, p, tn, 300.0, opts)
    assert list(r["outcome"]) == [simulation.STEADY, simulation.SETTLED, simulation.DECAYING]
    np.testing.assert_array_equal(r["x"][:2], fixed["x"][:2])
    wn = systems.ALPHA.omega_n(p)
    np.testing.assert_allclose(r["t_end"][:2], 300.0 / wn[:2], rtol=1e-12)
    assert r["t_end"][2] > 0.5 * r["horizon"][2] and r["horizon"][2] > 50 * 300.0 / wn[2]
    np.testing.assert_allclose(r["horizon"][2], min(10 / simulation.slowest_rate(systems.ALPHA, p)[2],
                                                     20000 / wn[2]), rtol=1e-12)
    # the slowest mode of α at kp = 3e6 is the integral pole ≈ −ki/kp, and the decay is measured at its rate
    assert abs(simulation.slowest_rate(systems.ALPHA, p)[2] / (1e6 / 3e6) - 1) < 0.05
    margin = simulation.stability.margin(systems.ALPHA, p)[2]
    assert abs(r["decay_rate"][2] / -margin - 1) < 0.05
    # window after window from the last state: the same trajectory as one run to that time, within tolerance
    q = Params(kp=3e6)
    t_end_tn = float(r["t_end"][2] * wn[2])
    w = t_end_tn - 150.0 + np.linspace(0.0, 150.0, 3000)
    one = simulation.simulate(systems.ALPHA, q, w, t_end_tn, opts)["x"]
    dev = np.abs(one - simulation.equilibrium_states(systems.ALPHA, q)).max()
    np.testing.assert_allclose(r["x"][2], one, atol=0.02 * dev, rtol=0)


def _windows(rng, kind, m, t, n):
    """Windows of samples of each kind the tail test meets: noise at any scale, settled, periodic, with NaN,
    with ±inf, rounded (ties and zeros)."""
    x = rng.normal(size=(m, t, n)) * 10.0 ** rng.integers(-8, 3)
    if kind == "settled":
        x *= 1e-6
    elif kind == "periodic":
        x = np.sin(0.7 * np.arange(t)[None, :, None] + rng.normal(size=(m, 1, n))) * rng.uniform(0, 1, (m, 1, n))
    elif kind == "nan":
        x[rng.random(x.shape) < 0.05] = np.nan
    elif kind == "inf":
        x[rng.random(x.shape) < 0.05] = rng.choice([-np.inf, np.inf])
    elif kind == "rounded":
        x = np.round(x, 1)
    return x


@pytest.mark.parametrize("kind", ["noise", "settled", "periodic", "nan", "inf", "rounded"])
def test_the_compiled_tail_test_equals_its_numpy_definition_bit_for_bit(kind):
    """end_state (compiled, reading each sample once) against end_state_reference (NumPy): the same outcomes and
    the same decay rates to the bit, NaN where it is NaN, on whole ensembles, on rows picked out of one (as the
    run to the end state picks the undecided ones, without copying them) and on a single trajectory."""
    rng = np.random.default_rng(["noise", "settled", "periodic", "nan", "inf", "rounded"].index(kind))
    outcomes = set()
    for _ in range(300):
        m, t, n = int(rng.integers(1, 6)), int(rng.integers(2, 40)), int(rng.integers(1, 7))
        x = _windows(rng, kind, m, t, n)
        eq = rng.normal(size=(m, n)) * (kind != "periodic")
        sc = rng.uniform(0.1, 2.0, (m, n))
        sc[:, 0] = np.inf if rng.random() < 0.2 else sc[:, 0]            # ε_i under PD: never compared
        if rng.random() < 0.2:                                            # a zero size (v_r = 0): ±inf and 0/0
            sc[:, -1] = 0.0
            x[..., -1] = np.where(rng.random(x.shape[:-1]) < 0.5, eq[:, None, -1], x[..., -1])
        dt = rng.uniform(0.01, 1.0, m)
        kw = {"settle": 10.0 ** rng.uniform(-4, 0), "steady_rtol": float(rng.choice([0.02, 0.2, 1.0]))}
        idx = rng.permutation(m)[: int(rng.integers(1, m + 1))]
        with np.errstate(all="ignore"):
            got = simulation.end_state(x, eq, sc, dt, **kw)
            want = simulation.end_state_reference(x, eq, sc, dt, **kw)
            o, d1, d2 = simulation._tail_test_rows(x, idx, eq[idx], sc[idx], kw["settle"], kw["steady_rtol"])
            rows = (o, simulation._decay_rate(d1, d2, t, dt[idx]))
            rows_want = simulation.end_state_reference(x[idx], eq[idx], sc[idx], dt[idx], **kw)
            one = simulation.end_state(x[0], eq[0], sc[0], dt[0], **kw)
            one_want = simulation.end_state_reference(x[0], eq[0], sc[0], dt[0], **kw)
        for (go, gr), (wo, wr) in ((got, want), (rows, rows_want), (one, one_want)):
            assert go.dtype == np.int8 and np.shape(go) == np.shape(wo)
            np.testing.assert_array_equal(go, wo)
            np.testing.assert_array_equal(gr, wr)                     # NaN where NaN, equal bits elsewhere
            np.testing.assert_array_equal(np.signbit(gr), np.signbit(wr))
        outcomes |= set(np.ravel(want[0]).tolist())
    assert len(outcomes) >= (1 if kind == "settled" else 2)           # the cases reach more than one outcome


def test_the_tail_test_broadcasts_the_equilibrium_and_sizes_as_numpy_does():
    """One window against two equilibria (and sizes): two results, those of the NumPy definition."""
    rng = np.random.default_rng(7)
    x, eq, sc = rng.normal(size=(30, 3)), rng.normal(size=(2, 3)), rng.uniform(0.5, 2.0, (2, 1, 3))
    kw = {"settle": 0.5, "steady_rtol": 0.2}
    got, want = simulation.end_state(x, eq, sc, 0.1, **kw), simulation.end_state_reference(x, eq, sc, 0.1, **kw)
    assert got[0].shape == want[0].shape == (2, 2)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


def test_the_tail_test_refuses_a_window_without_two_halves():
    with pytest.raises(ValueError, match="at least 2 samples"):
        simulation.end_state(np.zeros((3, 1, 4)), np.zeros(4), np.ones(4), 0.1, settle=1e-3, steady_rtol=0.02)
