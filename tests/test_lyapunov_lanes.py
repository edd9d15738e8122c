"""The Lyapunov integrator in lanes (integrator.integrate_tangent_many, what lyapunov.largest_exponent runs)
against integrate_tangent one row after the other: every output equal to the last bit."""

import numpy as np
import pytest

from fistage import integrator, lyapunov, simulation, systems
from fistage.params import Params

SYSTEMS = [systems.ALPHA, systems.BETA]


def _rows(m, seed):
    """m parameter sets: random points of Fig. 21's kp–ki plane (settling, cycling, chaotic for β), then runaways
    (ki far past the Hopf point, a negative kd), a kd that settles slowly and a very stiff bristle (σ0 = 1e15:
    steps that underflow or exceed a budget)."""
    rng = np.random.default_rng(seed)
    kp = np.exp(rng.uniform(np.log(5e3), np.log(2e5), m))
    ki = np.exp(rng.uniform(np.log(1e5), np.log(3e7), m))
    kd = np.full(m, 2e2)
    sigma0 = np.full(m, Params().sigma0)
    special = [("ki", 5e7), ("ki", 1e8), ("kd", -500.0), ("kd", -50.0), ("sigma0", 1e15)]
    for j, (name, value) in enumerate(special[: max(0, m - 3)]):
        {"ki": ki, "kd": kd, "sigma0": sigma0}[name][3 + j] = value
    return Params(kp=kp, ki=ki, kd=kd, sigma0=sigma0)


def _inputs(system, p, opts, perturbation=0.0, seed=0):
    k = simulation.run_inputs(system, p, 60.0, opts)
    return list(lyapunov.tangent_inputs(k, system, 20.0, 5, seed, perturbation))


def _assert_lanes_equal_rows(args):
    """integrate_tangent_many (vectorised exp and pow where they are libm's) and integrate_tangent_lanes with
    libm's exp and pow against integrate_tangent row by row: status, steps, time reached, Σ log‖δ‖, running
    estimates, NaN where NaN."""
    each = integrator.integrate_tangent_each(*args)
    for lanes in (integrator.integrate_tangent_many(*args), integrator.integrate_tangent_lanes(*args, False, False)):
        for name, a, b in zip(("status", "steps", "t_reached", "log_sum", "running"), lanes, each):
            assert a.dtype == b.dtype and a.shape == b.shape, name
            assert np.array_equal(a, b, equal_nan=True), (name, a, b)
    return each


@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_the_tangent_lanes_equal_integrate_tangent_row_by_row_bit_for_bit(system, method):
    p = _rows(19, 1)
    args = _inputs(system, p, simulation.SolverOptions(method=method, max_steps=400_000))
    d0 = args[3]
    d0[12] = 0.0                     # δ = 0: ‖δ_new‖ = 0 after the first accepted step (not finite)
    d0[14, 1] = np.inf               # δ not finite: every step retried until it underflows (not finite)
    status, steps, *_ = _assert_lanes_equal_rows(args)
    got = set(status.tolist())
    assert {integrator.FINISHED, integrator.DIVERGED, integrator.NOT_FINITE} <= got, got
    assert {integrator.STEP_UNDERFLOW, integrator.BUDGET} & got, got          # the stiff bristle's row
    # a step budget that half of them exhaust
    args[11] = int(np.median(steps.sum(axis=1)))
    status, *_ = _assert_lanes_equal_rows(args)
    assert integrator.BUDGET in status.tolist()


@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_fewer_rows_than_lanes_from_perturbed_starts_and_underflowing_steps(system, method):
    """5 rows from rest perturbed by 0.1 natural units at tolerances too tight to meet (RODAS4's steps underflow;
    RODAS5 meets them or runs away), and one row alone (a lane of its own)."""
    tight = simulation.SolverOptions(method=method, rtol=1e-13, atol=1e-13)
    p = Params(ki=np.array([1e6, 8e6, 3e6, 5e7, 1e5]), kp=np.array([2e4, 2e4, 1e5, 2e4, 5e3]))
    status, *_ = _assert_lanes_equal_rows(_inputs(system, p, tight, perturbation=0.1, seed=3))
    assert (integrator.STEP_UNDERFLOW if method == "rodas4" else integrator.FINISHED) in status.tolist()
    one = _inputs(system, Params(ki=1e6), simulation.SolverOptions(method=method), perturbation=0.1, seed=4)
    status, *_ = _assert_lanes_equal_rows(one)
    assert status.tolist() == [integrator.FINISHED]


def test_no_rows():
    args = _inputs(systems.BETA, Params(kp=np.empty(0)), simulation.SolverOptions())
    out = integrator.integrate_tangent_many(*args)
    assert [a.shape for a in out] == [(0,), (0, 2), (0,), (0,), (0, 5)]
