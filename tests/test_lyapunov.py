"""Largest Lyapunov exponents: negative at a stable equilibrium (= max Re λ there), zero on a
limit cycle, positive for the paper's chaotic case (Fig. 15 (3))."""

import numpy as np
import pytest

from fistage import lyapunov, stability, systems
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
