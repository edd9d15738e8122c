"""Largest Lyapunov exponents: negative at a stable equilibrium (= max Re λ there), zero on a
limit cycle, positive for the paper's chaotic case (Fig. 15 (3))."""

import numpy as np
import pytest

from fistage import integrator, lyapunov, simulation, stability, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

OPTS = SolverOptions(max_steps=5_000_000)


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA], ids=lambda s: s.name)
def test_at_a_stable_equilibrium_the_exponent_is_the_jacobians_largest_real_part(system):
    p = Params()
    r = lyapunov.largest_exponent(system, p, 1500.0, 300.0, OPTS)
    assert int(r["status"]) == 0
    assert float(r["lyapunov"]) == pytest.approx(float(stability.margin(system, p)), rel=0.01)
    assert float(r["lyapunov"]) < 0


CYCLES = [("Fig. 15 (1)", systems.ALPHA, Params(kp=6.5e5, kd=20.0)),
          ("Fig. 15 (4)", systems.BETA, Params(ki=1e7)),
          ("Fig. 13 (3)", systems.ALPHA, Params(ki=1e5, kd=20.0))]


@pytest.mark.parametrize("name, system, p", CYCLES, ids=[c[0] for c in CYCLES])
def test_on_a_limit_cycle_the_exponent_is_near_zero(name, system, p):
    r = lyapunov.largest_exponent(system, p, 2000.0, 200.0, OPTS)
    assert int(r["status"]) == 0
    assert abs(float(r["lyapunov_n"])) < 0.004, float(r["lyapunov_n"])


def test_the_papers_chaotic_case_has_a_positive_exponent_far_from_the_cycles():
    chaos = lyapunov.largest_exponent(systems.BETA, Params(ki=8e6), 2000.0, 200.0, OPTS)
    cycle = lyapunov.largest_exponent(systems.BETA, Params(ki=1e7), 2000.0, 200.0, OPTS)
    lam, lam_cycle = float(chaos["lyapunov_n"]), float(cycle["lyapunov_n"])
    assert lam > 0.02 and lam > 10 * abs(lam_cycle)
    assert float(chaos["spread"]) < 0.25 * float(chaos["lyapunov"])     # the running estimate has settled
    assert np.all(chaos["running"][-5:] > 0)


def test_the_estimate_does_not_depend_on_the_initial_tangent_vector():
    """Different initial tangent vectors agree within the estimates' own convergence spread."""
    p = Params(ki=8e6)
    a = lyapunov.largest_exponent(systems.BETA, p, 4000.0, 200.0, OPTS, seed=1)
    b = lyapunov.largest_exponent(systems.BETA, p, 4000.0, 200.0, OPTS, seed=7)
    gap = abs(float(a["lyapunov"]) - float(b["lyapunov"]))
    assert gap <= float(a["spread"]) + float(b["spread"]), (float(a["lyapunov"]), float(b["lyapunov"]))
    assert float(a["spread"]) < 0.1 * float(a["lyapunov"])


SHARED = [("α default", systems.ALPHA, Params()),
          ("α Fig. 13 (3) stick-slip", systems.ALPHA, Params(ki=1e5, kd=20.0)),
          ("β Fig. 15 (3) chaotic", systems.BETA, Params(ki=8e6)),
          ("β Fig. 13 (2)", systems.BETA, Params(ki=4.5e6))]


def _augmented(system, p, tn, horizon_tn, opts, control_tangent, transient_tn=0.0, seed=0):
    """The Lyapunov integrator on one parameter set, with its state sampled at ``tn``."""
    k = simulation.run_inputs(system, p, horizon_tn, opts)
    out = np.empty((len(tn), system.n))
    cps = np.linspace(transient_tn / k.wn[0], k.t_end[0], 5)[1:]
    t_tr = transient_tn / k.wn[0]
    st, acc, rej, t, log_sum, _ = integrator.integrate_tangent(
        k.system_id, k.P[0], k.y0[0], lyapunov.initial_tangent(system, seed) * k.scales[0], k.scales[0], t_tr,
        k.t_end[0], tn / k.wn[0], out, k.atol[0], k.rtol, k.h0[0], k.hmax[0], k.max_steps, k.i_eps, k.i_deps,
        k.eps_bound[0], k.deps_bound[0], cps, *k.tableau, control_tangent)
    return out, st, acc, rej, t, log_sum / (k.t_end[0] - t_tr)


@pytest.mark.parametrize("method", ["rodas4", "rodas5"])
@pytest.mark.parametrize("name, system, p", SHARED, ids=[c[0] for c in SHARED])
def test_the_lyapunov_integrator_advances_the_state_bit_for_bit_as_the_plain_one(name, system, p, method):
    """One step, one controller, one loop: run on (x, δ) with δ outside the error norm, the state
    part is simulate's trajectory to the last bit — same samples, statuses, step counts, end time."""
    opts = SolverOptions(method=method)
    tn = np.linspace(0.0, 120.0, 1201)
    plain = simulation.simulate(system, p, tn, 120.0, opts)
    x, st, acc, rej, t, lam = _augmented(system, p, tn, 120.0, opts, control_tangent=False)
    assert x.tobytes() == plain["x"].tobytes()
    assert (st, acc, rej, t) == (int(plain["status"]), *plain["steps"].tolist(), float(plain["t_reached"]))
    assert np.isfinite(lam) and lam != 0.0                 # … while δ really was advanced alongside
    # With δ in the error norm (how largest_exponent runs), the same call is largest_exponent's run:
    # its steps differ from the plain run's, and its λ is largest_exponent's to the last bit.
    x2, st2, acc2, rej2, _, lam2 = _augmented(system, p, tn, 120.0, opts, control_tangent=True, transient_tn=20.0)
    ref = lyapunov.largest_exponent(system, p, 120.0, 20.0, opts, n_checkpoints=4)
    assert st2 == int(ref["status"]) and lam2 == float(ref["lyapunov"])
    assert (acc2, rej2) != (acc, rej)
