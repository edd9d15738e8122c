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


# -- the exponent with its standard error (block means, several initial states) ------------------------------

def test_the_block_means_average_to_the_exponent_and_one_start_is_largest_exponent_bit_for_bit():
    p = Params(ki=8e6)
    one = lyapunov.largest_exponent(systems.BETA, p, 600.0, 100.0, OPTS, 10)
    assert float(np.mean(one["blocks"])) == pytest.approx(float(one["lyapunov"]), rel=1e-9)
    r = lyapunov.exponent_with_error(systems.BETA, p, 600.0, 100.0, OPTS, 10, starts=1)
    assert float(r["lyapunov"]) == float(one["lyapunov"]) and float(r["lyapunov_n"]) == float(one["lyapunov_n"])
    assert float(r["stderr"]) == pytest.approx(float(np.std(one["blocks"], ddof=1) / np.sqrt(10)), rel=1e-12)


def test_block_means_of_a_known_running_estimate():
    # Σ log‖δ‖ growing as 2t on [0, 1] then 4t: running = S(t)/t at t = 0.5, 1, 1.5, 2
    t = np.array([0.5, 1.0, 1.5, 2.0])
    s = np.where(t <= 1, 2 * t, 2 + 4 * (t - 1))
    np.testing.assert_allclose(lyapunov.block_means(s / t, 0.0, 2.0), [2, 2, 4, 4], rtol=1e-14)


def test_at_a_stable_equilibrium_every_start_gives_the_jacobians_rate_with_a_small_error():
    p = Params()
    r = lyapunov.exponent_with_error(systems.ALPHA, p, 1500.0, 300.0, OPTS, 10, starts=3)
    rate = float(stability.margin(systems.ALPHA, p))
    np.testing.assert_allclose(r["per_start"], rate, rtol=0.01)
    assert float(r["stderr"]) < 0.01 * abs(rate)


def test_the_chaotic_estimate_from_several_starts_is_positive_beyond_three_standard_errors():
    r = lyapunov.exponent_with_error(systems.BETA, Params(ki=8e6), 1500.0, 300.0, OPTS, 12, starts=3)
    lam, se = float(r["lyapunov"]), float(r["stderr"])
    assert lam > 3 * se and se > 0
    # the starts scatter as their error says: each within 4 standard errors of one start (√starts × se)
    assert np.all(np.abs(r["per_start"] - lam) < 4 * se * np.sqrt(3)), (r["per_start"], se)
    cycle = lyapunov.exponent_with_error(systems.BETA, Params(ki=1e7), 1500.0, 300.0, OPTS, 12, starts=2)
    assert abs(float(cycle["lyapunov"])) < 3 * float(cycle["stderr"]) + 0.004 * 141.4


def test_bad_starts_or_perturbation_are_refused():
    with pytest.raises(ValueError, match="starts"):
        lyapunov.exponent_with_error(systems.BETA, Params(), 100.0, 10.0, OPTS, starts=0)
    with pytest.raises(ValueError, match="perturbation"):
        lyapunov.exponent_with_error(systems.BETA, Params(), 100.0, 10.0, OPTS, starts=2, perturbation=-1.0)


def test_chaotic_means_a_positive_exponent_beyond_three_errors_and_a_growing_section():
    from pipeline import claims

    assert claims.chaotic(8.0, 0.3, 1970, 996)
    assert not claims.chaotic(8.0, 3.0, 1970, 996)         # within 3 standard errors of zero
    assert not claims.chaotic(-1.0, 0.1, 1970, 996)        # contracting
    assert not claims.chaotic(8.0, 0.3, 1, 1)              # a fixed point of the section: a limit cycle
    assert not claims.chaotic(8.0, 0.3, 64, 64)            # a period-64 orbit: as many points in both halves
    assert not claims.chaotic(8.0, 0.3, 60, 30)            # too few points to tell


def test_the_fig20_chaos_claim_holds_on_the_stored_dataset_and_fails_on_a_flipped_value(figure):
    from pipeline import claims

    panels = figure("fig20")
    assert claims.fig15_chaotic_by_exponent({"fig20": panels}).holds
    lyap = panels["lyapunov"].copy(deep=True).load()
    lyap["lyapunov_stderr"][...] = lyap["lyapunov"].values / 2           # λ only 2 standard errors above zero
    assert not claims.fig15_chaotic_by_exponent({"fig20": {**panels, "lyapunov": lyap}}).holds
    cycle = panels["cycle"].copy(deep=True).load()
    chaos = panels["chaos"].copy(deep=True).load()
    chaos["section_eps"][...] = cycle["section_eps"].values[..., : chaos.sizes["crossing"]]
    chaos["n_crossings"][...] = cycle["n_crossings"].values              # case (3) with the cycle's section
    assert not claims.fig15_chaotic_by_exponent({"fig20": {**panels, "chaos": chaos}}).holds


def test_the_fig24_error_claim_holds_on_the_stored_dataset_and_fails_on_a_flipped_value(figure):
    from pipeline import claims

    panels = figure("fig24")
    assert claims.fig24_exponents_beyond_error({"fig24": panels}).holds
    lyap = panels["lyapunov"].copy(deep=True).load()
    ki = lyap.ki.values
    i3 = int(np.argmin(np.abs(np.log(ki / 3e6))))
    lyap["lyapunov"][..., i3] = lyap["lyapunov"].values[..., i3] + 4 * lyap["lyapunov_stderr"].values[..., i3]
    assert not claims.fig24_exponents_beyond_error({"fig24": {**panels, "lyapunov": lyap}}).holds
