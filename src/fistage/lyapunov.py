"""The largest Lyapunov exponent of a trajectory (beyond the paper).

Benettin's method on the variational equations: alongside the state x, a
tangent vector δ obeys δ̇ = J(x)·δ with the analytic Jacobian J of
:mod:`fistage.kernels`. Both are advanced by the same Rosenbrock steps (RODAS4 by default) (the stage
equations of :mod:`fistage.integrator` applied to the pair (x, δ), whose
Jacobian [[J, 0], [H, J]] is block triangular, so one factorisation of W serves both and
the δ stages see H·k, a directional second derivative of f); after every accepted step δ is renormalised in
the states' natural units and, past the transient, log‖δ‖ is accumulated:

    λ_max = lim (1/T)·Σ_k log‖δ_k‖        (1/s)

negative for a stable equilibrium (where it tends to max Re λ of the Jacobian
there), zero for a limit cycle, positive for chaos. The running estimate at
``n_checkpoints`` times is returned with it, so its convergence can be judged.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import integrator, kernels
from .integrator import BUDGET, DIVERGED, FINISHED, NOT_FINITE, STEP_UNDERFLOW, factor_w, solve_w, step_factor
from .params import Params
from .simulation import SolverOptions
from .systems import System, state_scales



@njit(cache=True)
def lyapunov_one(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps, i_deps,
                 eps_bound, deps_bound, checkpoints, A, C, B, E, gamma):
    """Integrate (x, δ) to ``t_end``; returns (status, λ_max, running estimates at ``checkpoints``, steps)."""
    n = y0.shape[0]
    s = B.shape[0]
    y = y0.copy()
    d = d0.copy()
    ynew, dnew = np.empty(n), np.empty(n)
    ystage, dstage = np.empty(n), np.empty(n)
    fy, fd = np.empty(n), np.empty(n)
    k = np.zeros((s, n))
    kd = np.zeros((s, n))
    J, Js, J2, W = np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    running = np.full(checkpoints.shape[0], np.nan)
    t = 0.0
    h = min(h0, t_end)
    acc_log = 0.0
    icp = 0
    steps = 0
    last_rejected = False
    hmin = 1e-14 * t_end
    while t < t_end:
        if steps >= max_steps:
            return BUDGET, np.nan, running, steps
        if t + h > t_end:
            h = t_end - t
        if not factor_w(system, y, P, h, gamma, J, W):   # W = I/(γh) − J, shared by x and δ
            return NOT_FINITE, np.nan, running, steps
        for st in range(s):
            for i in range(n):
                ay = y[i]
                ad = d[i]
                cy = 0.0
                cd = 0.0
                for j in range(st):
                    ay += A[st, j] * k[j, i]         # stage point of x
                    ad += A[st, j] * kd[j, i]        # stage point of δ
                    cy += C[st, j] * k[j, i]
                    cd += C[st, j] * kd[j, i]
                ystage[i] = ay
                dstage[i] = ad
                fy[i] = cy / h
                fd[i] = cd / h
            kernels.rhs(system, ystage, P, ynew)
            kernels.jacobian(system, ystage, P, Js)
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += Js[i, j] * dstage[j]      # δ̇ = J(x)·δ at the stage point
                fy[i] += ynew[i]
                fd[i] += acc
            solve_w(system, J, W, fy)
            for i in range(n):
                k[st, i] = fy[i]
            # The augmented Jacobian is [[J, 0], [H, J]] with H·k = ∂(J(x)·δ)/∂x·k: the δ stage
            # sees + H·k_i (block elimination), H·k_i by a central difference along k_i.
            big = 0.0
            for i in range(n):
                big = max(big, abs(k[st, i]) / scale[i])
            if big > 0.0:
                eps = 1e-6 / big
                for i in range(n):
                    ystage[i] = y[i] + eps * k[st, i]
                kernels.jacobian(system, ystage, P, Js)
                for i in range(n):
                    ystage[i] = y[i] - eps * k[st, i]
                kernels.jacobian(system, ystage, P, J2)
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += (Js[i, j] - J2[i, j]) * d[j]
                    fd[i] += acc / (2.0 * eps)
            solve_w(system, J, W, fd)
            for i in range(n):
                kd[st, i] = fd[i]
        err = 0.0
        finite = True
        for i in range(n):
            ay = y[i]
            ad = d[i]
            ey = 0.0
            ed = 0.0
            for j in range(s):
                ay += B[j] * k[j, i]
                ad += B[j] * kd[j, i]
                ey += E[j] * k[j, i]
                ed += E[j] * kd[j, i]
            ynew[i] = ay
            dnew[i] = ad
            if not (np.isfinite(ay) and np.isfinite(ad)):
                finite = False
            err += (ey / (atol[i] + rtol * max(abs(y[i]), abs(ay)))) ** 2
            err += (ed / (atol[i] + rtol * max(abs(d[i]), abs(ad)))) ** 2
        err = np.sqrt(err / (2 * n))
        steps += 1
        if not finite or not np.isfinite(err):
            h *= 0.1
            last_rejected = True
            if h < hmin:
                return NOT_FINITE, np.nan, running, steps
            continue
        if err <= 1.0:
            t += h
            norm = 0.0
            for i in range(n):
                y[i] = ynew[i]
                norm += (dnew[i] / scale[i]) ** 2   # ‖δ‖ in the states' natural units
            norm = np.sqrt(norm)
            if norm == 0.0 or not np.isfinite(norm):
                return NOT_FINITE, np.nan, running, steps
            for i in range(n):
                d[i] = dnew[i] / norm               # renormalise (Benettin)
            if t > t_transient:
                acc_log += np.log(norm)
            while icp < checkpoints.shape[0] and checkpoints[icp] <= t:
                running[icp] = acc_log / max(t - t_transient, 1e-300)
                icp += 1
            if abs(y[i_eps]) > eps_bound or abs(y[i_deps]) > deps_bound:     # ε and ε̇ past their bounds
                return DIVERGED, np.nan, running, steps
            h = min(h * step_factor(err, True, last_rejected), hmax)
            last_rejected = False
        else:
            last_rejected = True
            h *= step_factor(err, False, True)
            if h < hmin:
                return STEP_UNDERFLOW, np.nan, running, steps
    return FINISHED, acc_log / (t_end - t_transient), running, steps


def largest_exponent(system: System, p: Params, horizon_tn: float, transient_tn: float,
                     opts: SolverOptions = SolverOptions(), n_checkpoints: int = 20, seed: int = 0):
    """λ_max (1/s) for every parameter set of ``p``, from rest (Section 5) to ``horizon_tn``.

    Returns a dict with ``lyapunov`` (1/s), ``lyapunov_n`` (λ_max/ω_n), ``running`` (S + (n_checkpoints,),
    the estimate at evenly spaced times after the transient), ``spread`` (1/s: the range of the
    running estimate over the last half of the checkpoints, a measure of convergence), ``status``.
    """
    b = p.broadcast()
    shape = b.shape
    flat = Params(**{k: np.ravel(v) for k, v in b.as_dict().items()})
    m = int(np.prod(shape, dtype=np.int64))
    wn = np.ravel(np.broadcast_to(system.omega_n(flat), (m,)))
    y0 = np.broadcast_to(system.initial_state(flat), (m, system.n))
    scales = np.broadcast_to(state_scales(system, flat), (m, system.n))
    P = np.broadcast_to(kernels.pack(flat), (m, kernels.N_PARAMS))
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(system.n)
    u /= np.linalg.norm(u)
    tableau = integrator.METHODS[opts.method]
    A, C, B, E = tableau.arrays()
    sid = kernels.SYSTEM_ID[system.name]
    ie, ide = system.index("eps"), system.index("deps")
    lam = np.full(m, np.nan)
    running = np.full((m, n_checkpoints), np.nan)
    status = np.zeros(m, np.int64)
    for r in range(m):
        t_end, t_tr = horizon_tn / wn[r], transient_tn / wn[r]
        cps = np.linspace(t_tr, t_end, n_checkpoints + 1)[1:]
        st, lr, run, _ = lyapunov_one(
            sid, np.ascontiguousarray(P[r]), np.ascontiguousarray(y0[r]), np.ascontiguousarray(u * scales[r]),
            np.ascontiguousarray(scales[r]), t_tr, t_end, np.ascontiguousarray(opts.atol * scales[r]),
            float(opts.rtol), min(opts.h0, t_end), t_end / 20.0, int(opts.max_steps), ie, ide,
            opts.divergence * scales[r, ie], opts.divergence * scales[r, ide],
            cps, A, C, B, E, tableau.gamma)
        status[r], lam[r], running[r] = st, lr, run
    half = running[:, n_checkpoints // 2:]
    with np.errstate(invalid="ignore"):
        spread = np.where(np.isfinite(half).all(axis=1), np.ptp(half, axis=1), np.nan)
    return {"lyapunov": lam.reshape(shape), "lyapunov_n": (lam / wn).reshape(shape),
            "running": running.reshape(shape + (n_checkpoints,)), "spread": spread.reshape(shape),
            "status": status.reshape(shape)}
