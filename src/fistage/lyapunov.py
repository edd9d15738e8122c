"""The largest Lyapunov exponent of a trajectory (beyond the paper).

Benettin's method on the variational equations: alongside the state x, a
tangent vector δ obeys δ̇ = J(x)·δ with the analytic Jacobian J of
:mod:`fistage.kernels`. Both are advanced by the same Rosenbrock steps (RODAS4 by default): the
one step, controller and loop of :mod:`fistage.integrator` run on the pair (x, δ), whose
Jacobian [[J, 0], [H, J]] is block triangular, so one factorisation of W serves both and
the δ stages see H·k, a directional second derivative of f. Every parameter set's run is one lane of
:func:`fistage.integrator.integrate_tangent_many` (8 advanced together, each bit for bit the one-trajectory loop
:func:`fistage.integrator.integrate_tangent`). After every accepted step δ is renormalised in
the states' natural units and, past the transient, log‖δ‖ is accumulated:

    λ_max = lim (1/T)·Σ_k log‖δ_k‖        (1/s)

negative for a stable equilibrium (where it tends to max Re λ of the Jacobian
there), zero for a limit cycle, positive for chaos. The running estimate at
``n_checkpoints`` times is returned with it, so its convergence can be judged.

:func:`exponent_with_error` adds an uncertainty: the checkpoints cut the time
after the transient into equal blocks, each with its own exponent (the block
means of Σ log‖δ‖, :func:`block_means`); runs from several initial states
(rest, and rest perturbed in the states' natural units) pool their blocks,
and the standard error of λ_max is the blocks' standard deviation over √(their
number) — the batch-means estimate, valid when a block is long against the
correlation time of the stretching rates — or, with several starts, the
scatter of the starts' exponents over √(their number) where that is larger.
"""

from __future__ import annotations

import numpy as np

from . import integrator
from .params import Params
from .simulation import RunInputs, SolverOptions, run_inputs
from .systems import System


def largest_exponent(system: System, p: Params, horizon_tn: float, transient_tn: float,
                     opts: SolverOptions = SolverOptions(), n_checkpoints: int = 20, seed: int = 0,
                     perturbation: float = 0.0):
    """λ_max (1/s) for every parameter set of ``p``, from rest (Section 5) to ``horizon_tn``; with
    ``perturbation`` > 0 from rest perturbed by that many natural units (:func:`initial_states`, seeded by ``seed``).

    Returns a dict with ``lyapunov`` (1/s), ``lyapunov_n`` (λ_max/ω_n), ``running`` (S + (n_checkpoints,),
    the estimate at evenly spaced times after the transient), ``spread`` (1/s: the range of the
    running estimate over the last half of the checkpoints, a measure of convergence), ``blocks``
    (S + (n_checkpoints,), 1/s: the exponent over each block between checkpoints, :func:`block_means`), ``status``.
    """
    k = run_inputs(system, p, horizon_tn, opts)
    status, _, _, log_sum, running = integrator.integrate_tangent_many(*tangent_inputs(k, system, transient_tn,
                                                                                      n_checkpoints, seed,
                                                                                      perturbation))
    t_tr = transient_tn / k.wn
    lam = np.full(k.P.shape[0], np.nan)
    blocks = np.full(running.shape, np.nan)
    for r in np.flatnonzero(status == integrator.FINISHED):
        lam[r] = log_sum[r] / (k.t_end[r] - t_tr[r])      # λ_max = (1/T)·Σ log‖δ_k‖ over T = t_end − t_transient
        blocks[r] = block_means(running[r], t_tr[r], k.t_end[r])
    half = running[:, n_checkpoints // 2:]
    with np.errstate(invalid="ignore"):
        spread = np.where(np.isfinite(half).all(axis=1), np.ptp(half, axis=1), np.nan)
    shape = k.shape
    return {"lyapunov": lam.reshape(shape), "lyapunov_n": (lam / k.wn).reshape(shape),
            "running": running.reshape(shape + (n_checkpoints,)), "spread": spread.reshape(shape),
            "blocks": blocks.reshape(shape + (n_checkpoints,)), "status": status.reshape(shape)}


def tangent_inputs(k: RunInputs, system: System, transient_tn: float, n_checkpoints: int, seed: int,
                   perturbation: float) -> tuple:
    """The arguments of :func:`fistage.integrator.integrate_tangent_many` for every parameter set of ``k``
    (:func:`fistage.simulation.run_inputs`): from rest (perturbed by ``perturbation`` natural units), δ from
    :func:`initial_tangent` in natural units, the transient ``transient_tn`` and ``n_checkpoints`` evenly spaced
    checkpoints after it, per parameter set."""
    d0 = initial_tangent(system, seed) * k.scales
    y0 = initial_states(k.y0, k.scales, perturbation, seed)
    t_tr = transient_tn / k.wn
    cps = np.array([np.linspace(t_tr[r], k.t_end[r], n_checkpoints + 1)[1:] for r in range(k.P.shape[0])])
    return (k.system_id, k.P, y0, d0, k.scales, t_tr, k.t_end, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps,
            k.i_deps, k.eps_bound, k.deps_bound, cps.reshape(k.P.shape[0], n_checkpoints), *k.tableau)


def block_means(running, t_transient: float, t_end: float) -> np.ndarray:
    """The exponent over each block between consecutive checkpoints (1/s), from the running estimates
    ``running[..., k]`` = Σ log‖δ‖ / (t_k − t_transient) at the evenly spaced checkpoints t_k of
    :func:`largest_exponent`: block k is (S_k − S_{k−1})/(t_k − t_{k−1}) with S_k the cumulative sum.
    Their mean is λ_max over the whole run."""
    running = np.asarray(running, float)
    t = np.linspace(t_transient, t_end, running.shape[-1] + 1)
    total = running * (t[1:] - t_transient)
    cumulative = np.concatenate([np.zeros(running.shape[:-1] + (1,)), total], axis=-1)
    return np.diff(cumulative, axis=-1) / np.diff(t)


def initial_states(y0: np.ndarray, scales: np.ndarray, perturbation: float, seed: int) -> np.ndarray:
    """``y0`` (rest) perturbed by ``perturbation`` natural units: y0 + perturbation·scales·u, u standard
    normal per state (seeded; the same u for every parameter set). ``perturbation`` = 0 returns ``y0``."""
    if perturbation == 0:
        return y0
    u = np.random.default_rng([seed, 1]).standard_normal(y0.shape[-1])
    return np.ascontiguousarray(y0 + perturbation * scales * u)


def exponent_with_error(system: System, p: Params, horizon_tn: float, transient_tn: float,
                        opts: SolverOptions = SolverOptions(), n_checkpoints: int = 20, starts: int = 1,
                        perturbation: float = 0.1, seed: int = 0):
    """λ_max with its standard error, from ``starts`` initial states: rest, then rest perturbed by
    ``perturbation`` natural units (start j seeded by ``seed + j``, its tangent vector too), each cut into
    ``n_checkpoints`` blocks after the transient.

    Returns a dict with ``lyapunov`` (1/s: the mean over the starts, each λ_max of :func:`largest_exponent`;
    with one start exactly its value), ``stderr`` (1/s: the standard deviation of the pooled block exponents
    over √(their number), or that of the starts' exponents over √starts where larger), ``lyapunov_n`` and
    ``stderr_n`` (over ω_n), ``per_start`` (S + (starts,), 1/s),
    ``spread`` (1/s, the largest of the starts'), ``status`` (the first start's that did not finish, else 0).
    A parameter set where any start did not finish has λ_max and its error NaN.
    """
    if starts < 1:
        raise ValueError(f"starts: must be ≥ 1 (got {starts})")
    if not (np.isfinite(perturbation) and perturbation >= 0):
        raise ValueError(f"perturbation: must be ≥ 0 (got {perturbation})")
    runs = [largest_exponent(system, p, horizon_tn, transient_tn, opts, n_checkpoints, seed=seed + j,
                             perturbation=0.0 if j == 0 else perturbation) for j in range(starts)]
    per_start = np.stack([r["lyapunov"] for r in runs], axis=-1)
    blocks = np.concatenate([r["blocks"] for r in runs], axis=-1)
    status = np.zeros(np.shape(runs[0]["status"]), np.int64)
    for r in reversed(runs):
        status = np.where(r["status"] != 0, r["status"], status)
    lam = runs[0]["lyapunov"] if starts == 1 else per_start.mean(axis=-1)
    stderr = blocks.std(axis=-1, ddof=1) / np.sqrt(blocks.shape[-1])
    if starts > 1:
        stderr = np.maximum(stderr, per_start.std(axis=-1, ddof=1) / np.sqrt(starts))
    ok = status == 0
    lam, stderr = np.where(ok, lam, np.nan), np.where(ok, stderr, np.nan)
    wn = np.asarray(system.omega_n(p.broadcast()), float)
    lam_n = np.where(ok, runs[0]["lyapunov_n"], np.nan) if starts == 1 else lam / wn
    spread = np.max(np.stack([r["spread"] for r in runs], axis=-1), axis=-1)
    return {"lyapunov": lam, "stderr": stderr, "lyapunov_n": lam_n, "stderr_n": stderr / wn,
            "per_start": per_start, "spread": spread, "status": status}


def initial_tangent(system: System, seed: int = 0) -> np.ndarray:
    """A random unit vector (in natural units) to start δ from; the exponent does not depend on it."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(system.n)
    u /= np.linalg.norm(u)
    return u
