"""The largest Lyapunov exponent of a trajectory (beyond the paper).

Benettin's method on the variational equations: alongside the state x, a
tangent vector δ obeys δ̇ = J(x)·δ with the analytic Jacobian J of
:mod:`fistage.kernels`. Both are advanced by the same Rosenbrock steps (RODAS4 by default): the
one step, controller and loop of :mod:`fistage.integrator` run on the pair (x, δ), whose
Jacobian [[J, 0], [H, J]] is block triangular, so one factorisation of W serves both and
the δ stages see H·k, a directional second derivative of f. After every accepted step δ is renormalised in
the states' natural units and, past the transient, log‖δ‖ is accumulated:

    λ_max = lim (1/T)·Σ_k log‖δ_k‖        (1/s)

negative for a stable equilibrium (where it tends to max Re λ of the Jacobian
there), zero for a limit cycle, positive for chaos. The running estimate at
``n_checkpoints`` times is returned with it, so its convergence can be judged.
"""

from __future__ import annotations

import numpy as np

from . import integrator
from .params import Params
from .simulation import SolverOptions, run_inputs
from .systems import System


def largest_exponent(system: System, p: Params, horizon_tn: float, transient_tn: float,
                     opts: SolverOptions = SolverOptions(), n_checkpoints: int = 20, seed: int = 0):
    """λ_max (1/s) for every parameter set of ``p``, from rest (Section 5) to ``horizon_tn``.

    Returns a dict with ``lyapunov`` (1/s), ``lyapunov_n`` (λ_max/ω_n), ``running`` (S + (n_checkpoints,),
    the estimate at evenly spaced times after the transient), ``spread`` (1/s: the range of the
    running estimate over the last half of the checkpoints, a measure of convergence), ``status``.
    """
    k = run_inputs(system, p, horizon_tn, opts)
    m = k.P.shape[0]
    d0 = initial_tangent(system, seed) * k.scales
    no_samples, no_out = np.empty(0), np.empty((0, system.n))
    lam = np.full(m, np.nan)
    running = np.full((m, n_checkpoints), np.nan)
    status = np.zeros(m, np.int64)
    for r in range(m):
        t_end, t_tr = k.t_end[r], transient_tn / k.wn[r]
        cps = np.linspace(t_tr, t_end, n_checkpoints + 1)[1:]
        st, _, _, _, log_sum, running[r] = integrator.integrate_tangent(
            k.system_id, k.P[r], k.y0[r], d0[r], k.scales[r], t_tr, t_end, no_samples, no_out, k.atol[r], k.rtol,
            k.h0[r], k.hmax[r], k.max_steps, k.i_eps, k.i_deps, k.eps_bound[r], k.deps_bound[r], cps, *k.tableau)
        status[r] = st
        if st == integrator.FINISHED:
            lam[r] = log_sum / (t_end - t_tr)      # λ_max = (1/T)·Σ log‖δ_k‖ over T = t_end − t_transient
    half = running[:, n_checkpoints // 2:]
    with np.errstate(invalid="ignore"):
        spread = np.where(np.isfinite(half).all(axis=1), np.ptp(half, axis=1), np.nan)
    shape = k.shape
    return {"lyapunov": lam.reshape(shape), "lyapunov_n": (lam / k.wn).reshape(shape),
            "running": running.reshape(shape + (n_checkpoints,)), "spread": spread.reshape(shape),
            "status": status.reshape(shape)}


def initial_tangent(system: System, seed: int = 0) -> np.ndarray:
    """A random unit vector (in natural units) to start δ from; the exponent does not depend on it."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(system.n)
    u /= np.linalg.norm(u)
    return u
