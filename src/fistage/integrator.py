"""A stiff ensemble integrator: the Rosenbrock method RODAS4, compiled with numba.

Hairer & Wanner, *Solving Ordinary Differential Equations II* (2nd ed., 1996),
Section IV.7, and their code ``rodas.f`` (coefficient set RODAS4): six stages,
order 4 with an embedded order-3 solution, L-stable and stiffly accurate. A
Rosenbrock step needs no Newton iteration — one Jacobian and one
factorisation of W = I/(γh) − J per step — which suits these small, stiff
systems (bristle stiffness σ0; a_z(v) growing with |v|):

    W·k_i = f(y + Σ_{j<i} a_ij·k_j) + Σ_{j<i} (c_ij/h)·k_j,      i = 1…6
    y_{n+1} = y_n + Σ_j b_j·k_j,   error estimate  Σ_j e_j·k_j = k_6

Every trajectory of an ensemble has its own adaptive step (error per state
against atol_i + rtol·|y_i|, RMS norm, step factor 0.9·err^{−1/4} within
[0.2, 6]), its own step budget, and ends with a status. Output is sampled at
requested times by cubic Hermite interpolation on the accepted steps.

There is one step (:func:`rosenbrock_step`), one step-size controller
(:func:`control`) and one loop (:func:`integrate`). A plain trajectory and a
Lyapunov exponent (:mod:`fistage.lyapunov`) are both that loop: the latter
with the variational equations δ̇ = J(x)·δ as a second term of the same
system, advanced by the same stages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from . import kernels, vec4

FINISHED, DIVERGED, STEP_UNDERFLOW, NOT_FINITE, BUDGET = 0, 1, 2, 3, 4
STATUS_NAMES = {FINISHED: "finished", DIVERGED: "diverged", STEP_UNDERFLOW: "step size underflow",
                NOT_FINITE: "non-finite state", BUDGET: "step budget exhausted"}


@dataclass(frozen=True)
class RosenbrockTableau:
    """Coefficients of a Rosenbrock method in the W-transformed form of Hairer & Wanner."""

    name: str
    gamma: float
    a: tuple[tuple[float, ...], ...]   # a[i] = (a_i1, …, a_i,i−1): stage points
    c: tuple[tuple[float, ...], ...]   # c[i] = (c_i1, …, c_i,i−1): stage couplings (divided by h)
    b: tuple[float, ...]               # solution weights
    e: tuple[float, ...]               # error-estimate weights
    order: int

    def arrays(self):
        s = len(self.b)
        A, C = np.zeros((s, s)), np.zeros((s, s))
        for i in range(s):
            A[i, :i] = self.a[i]
            C[i, :i] = self.c[i]
        return A, C, np.array(self.b), np.array(self.e)


#: RODAS4 (rodas.f, subroutine RODAS4, Hairer & Wanner 1996). Stages 5 and 6 are the
#: stiffly accurate solution and its correction: y5 + k5 is stage 6, y6 + k6 the new solution.
_A5 = (1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950)
RODAS4 = RosenbrockTableau(
    name="RODAS4",
    gamma=0.25,
    a=((),
       (1.544000000000000,),
       (0.9466785280815826, 0.2557011698983284),
       (3.314825187068521, 2.896124015972201, 0.9986419139977817),
       _A5,
       _A5 + (1.0,)),
    c=((),
       (-5.668800000000000,),
       (-2.430093356833875, -0.2063599157091915),
       (-0.1073529058151375, -9.594562251023355, -20.47028614809616),
       (7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160),
       (8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054)),
    b=_A5 + (1.0, 1.0),
    e=(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
    order=4,
)


#: RODAS5 (Di Marzo 1993; the coefficient set of Hairer & Wanner's rodas.f successor as tabulated by
#: OrdinaryDiffEq.jl): eight stages, order 5(4), γ = 0.19, stiffly accurate like RODAS4 — stage 7 is
#: stage 6 + k6, stage 8 is stage 7 + k7, the new solution stage 8 + k8, the error estimate k8.
_A6 = (-14.09640773051259, 6.925207756232704, -41.47510893210728, 2.343771018586405, 24.13215229196062)
RODAS5 = RosenbrockTableau(
    name="RODAS5",
    gamma=0.19,
    a=((),
       (2.0,),
       (3.040894194418781, 1.041747909077569),
       (2.576417536461461, 1.622083060776640, -0.9089668560264532),
       (2.760842080225597, 1.446624659844071, -0.3036980084553738, 0.2877498600325443),
       _A6,
       _A6 + (1.0,),
       _A6 + (1.0, 1.0)),
    c=((),
       (-10.31323885133993,),
       (-21.04823117650003, -7.234992135176716),
       (32.22751541853323, -4.943732386540191, 19.44922031041879),
       (-20.69865579590063, -8.816374604402768, 1.260436877740897, -0.7495647613787146),
       (-46.22004352711257, -17.49534862857472, -289.6389582892057, 93.60855400400906, 318.3822534212147),
       (34.20013733472935, -14.15535402717690, 57.82335640988400, 25.83362985412365, 1.408950972071624,
        -6.551835421242162),
       (42.57076742291101, -13.80770672017997, 93.98938432427124, 18.77919633714503, -31.58359187223370,
        -6.685968952921985, -5.810979938412932)),
    b=_A6 + (1.0, 1.0, 1.0),
    e=(0.0,) * 7 + (1.0,),
    order=5,
)
METHODS = {"rodas4": RODAS4, "rodas5": RODAS5}


@njit(cache=True)
def factor_w(system, y, P, h, gamma, J, W, fresh=True):
    """Prepare solves with W = I/(γh) − J, J = ∂f/∂x at y (kept from the last call if not ``fresh``:
    a rejected step retries from the same y). False if W is singular.

    W has the sparsity of these systems' Jacobians (kernels.jacobian): the position rows and the
    bristle row are eliminated exactly, leaving one equation (α) or a 2 × 2 system (β) in the
    velocities; ``W`` stores the few numbers :func:`solve_w` needs.
    """
    if fresh:
        kernels.jacobian(system, y, P, J)
    c = 1.0 / (gamma * h)
    ic = 1.0 / c
    if system == kernels.ALPHA:       # states ε_i, ε, ε̇, z
        d = 1.0 / (c - J[3, 3])
        a = -J[2, 0] * J[0, 1] * J[1, 2] * ic * ic - J[2, 1] * J[1, 2] * ic + c - J[2, 2] - J[2, 3] * J[3, 2] * d
        if a == 0.0 or not np.isfinite(a) or not np.isfinite(d):
            return False
        W[0, 0], W[0, 1], W[0, 2], W[0, 3] = c, ic, d, 1.0 / a
        return True
    d = 1.0 / (c - J[5, 5])           # states ε_i, ε, ε_b, ε̇, ε̇_b, z
    a33 = -J[3, 0] * J[0, 1] * J[1, 3] * ic * ic - J[3, 1] * J[1, 3] * ic + c - J[3, 3]
    a34 = -J[3, 2] * J[2, 4] * ic - J[3, 4]
    a43 = -J[4, 1] * J[1, 3] * ic - J[4, 3]
    a44 = -J[4, 2] * J[2, 4] * ic + c - J[4, 4] - J[4, 5] * J[5, 4] * d
    det = a33 * a44 - a34 * a43
    if det == 0.0 or not np.isfinite(det) or not np.isfinite(d):
        return False
    W[0, 0], W[0, 1], W[0, 2] = c, ic, d
    W[1, 0], W[1, 1], W[1, 2], W[1, 3] = a44 / det, -a34 / det, -a43 / det, a33 / det   # inverse of the 2 × 2
    return True


@njit(cache=True)
def solve_w(system, J, W, r):
    """Solve W·k = r in place, with W prepared by :func:`factor_w` (back-substitution of the eliminated rows)."""
    ic, d = W[0, 1], W[0, 2]
    if system == kernels.ALPHA:
        rhs2 = (r[2] + J[2, 0] * r[0] * ic + J[2, 0] * J[0, 1] * r[1] * ic * ic + J[2, 1] * r[1] * ic
                + J[2, 3] * r[3] * d)
        k2 = rhs2 * W[0, 3]
        k1 = (r[1] + J[1, 2] * k2) * ic
        r[0] = (r[0] + J[0, 1] * k1) * ic
        r[1] = k1
        r[3] = (r[3] + J[3, 2] * k2) * d
        r[2] = k2
        return
    rhs3 = r[3] + J[3, 0] * (r[0] * ic + J[0, 1] * r[1] * ic * ic) + J[3, 1] * r[1] * ic + J[3, 2] * r[2] * ic
    rhs4 = r[4] + J[4, 1] * r[1] * ic + J[4, 2] * r[2] * ic + J[4, 5] * r[5] * d
    k3 = W[1, 0] * rhs3 + W[1, 1] * rhs4
    k4 = W[1, 2] * rhs3 + W[1, 3] * rhs4
    k1 = (r[1] + J[1, 3] * k3) * ic
    r[0] = (r[0] + J[0, 1] * k1) * ic
    r[1] = k1
    r[2] = (r[2] + J[2, 4] * k4) * ic
    r[5] = (r[5] + J[5, 4] * k4) * d
    r[3] = k3
    r[4] = k4


#: the step-size factor's power of the error norm: err^{−1/4}
STEP_POWER = -0.25


@njit(cache=True, inline="always")
def step_power(err):
    """err^{−1/4} (:data:`STEP_POWER`, libm's pow) where err > 0, else 0 (not read)."""
    return err ** STEP_POWER if err > 0 else 0.0


@njit(cache=True)
def step_factor(err, accepted, last_rejected, power):
    """New step over old: 0.9·err^{−1/4} within [0.2, 6]; no growth after a rejection. ``power`` is
    :func:`step_power` of err."""
    fac = 0.9 * power if err > 0 else 6.0
    fac = min(6.0, max(0.2, fac))
    if not accepted or last_rejected:
        fac = min(fac, 1.0)
    return fac


#: Verdicts of :func:`control` besides a failure status: take the step, or retry it shorter.
ACCEPT, RETRY = -1, -2


@njit(cache=True, inline="always")
def control(err, finite, h, hmin, hmax, last_rejected):
    """The step-size controller: the verdict on a step of size ``h`` with error norm ``err``, and the next h
    (:func:`control_power` with the power computed here)."""
    return control_power(err, step_power(err), finite, h, hmin, hmax, last_rejected)


@njit(cache=True, inline="always")
def control_power(err, power, finite, h, hmin, hmax, last_rejected):
    """The step-size controller: the verdict on a step of size ``h`` with error norm ``err`` (``power``: its
    :func:`step_power`, computed by the caller), and the next h.

    Returns (verdict, h_next), verdict :data:`ACCEPT`, :data:`RETRY` (the step is rejected and
    retried from the same state) or a failure status:

    * a non-finite solution or error (a step too long for the dynamics can overflow): retry with
      h·0.1, :data:`NOT_FINITE` once that falls below ``hmin``;
    * err ≤ 1: accept, next h = min(h·fac, hmax) with fac = :func:`step_factor`;
    * err > 1: reject, retry with h·fac (fac ≤ 1), :data:`STEP_UNDERFLOW` once that falls below ``hmin``.
    """
    if not finite or not np.isfinite(err):
        h *= 0.1
        if h < hmin:
            return NOT_FINITE, h
        return RETRY, h
    if err <= 1.0:
        return ACCEPT, min(h * step_factor(err, True, last_rejected, power), hmax)
    h *= step_factor(err, False, True, power)
    if h < hmin:
        return STEP_UNDERFLOW, h
    return RETRY, h


@njit(cache=True, inline="always")
def rosenbrock_step(system, P, y, f0, h, J, W, A, C, B, E, atol, rtol, k, ynew, r,
                    tangent, control_tangent, d, kd, dnew, rd, scale, Js, J2):
    """One Rosenbrock step of size h from y (f0 = f(y)), W = I/(γh) − J prepared by :func:`factor_w` at y.

    The stages (Hairer & Wanner 1996, Section IV.7, in the form of their rodas.f), i = 1…s:

        W·k_i = f(y + Σ_{j<i} a_ij·k_j) + Σ_{j<i} (c_ij/h)·k_j,
        y_new = y + Σ_j b_j·k_j,   error estimate  Σ_j e_j·k_j,

    with the RMS error norm err = √(mean_i (est_i / (atol_i + rtol·max(|y_i|, |y_new,i|)))²).
    ``ynew`` receives y_new (holding the stage points on the way); ``k`` (s × n) the stages; ``r`` is
    work space. Returns (err, finite).

    With ``tangent`` the same stages also advance a tangent vector δ of the variational equations
    δ̇ = J(x)·δ — the pair (x, δ) is one system whose Jacobian [[J, 0], [H, J]] is block lower
    triangular (H·k = ∂(J(x)·δ)/∂x·k, a directional second derivative of f), so the block
    elimination of W_aug·(k_i, kd_i) = (r_i, rd_i) reuses the state's W:

        W·k_i  = r_i,     W·kd_i = rd_i + H·k_i,
        rd_i   = J(y + Σ a_ij·k_j)·(δ + Σ a_ij·kd_j) + Σ (c_ij/h)·kd_j,

    H·k_i by a central difference of J along k_i at (y, δ). ``dnew`` receives δ_new (holding δ's
    stage points on the way); ``kd`` the δ stages; ``rd``, ``Js``, ``J2`` are work space; ``scale``
    (natural state sizes) sets the difference increment. ``control_tangent`` puts δ's error into
    the norm too (mean over the 2n components); without it the state's steps are exactly those
    of the state alone.
    """
    n = y.shape[0]
    s = B.shape[0]
    for st in range(s):
        if st == 0:
            for i in range(n):                       # stage point y: f(y) is known
                r[i] = f0[i]
        else:
            for i in range(n):                       # stage point y + Σ_j a_ij·k_j
                acc = y[i]
                for j in range(st):
                    acc += A[st, j] * k[j, i]
                ynew[i] = acc
            kernels.rhs(system, ynew, P, r)
            for i in range(n):                       # + Σ_j (c_ij/h)·k_j
                acc = 0.0
                for j in range(st):
                    acc += C[st, j] * k[j, i]
                r[i] += acc / h
        if tangent:
            if st == 0:
                Jst = J                              # J at the stage point y: the one W is made of
            else:
                kernels.jacobian(system, ynew, P, Js)
                Jst = Js
            for i in range(n):                       # stage point of δ: δ + Σ_j a_ij·kd_j
                acc = d[i]
                for j in range(st):
                    acc += A[st, j] * kd[j, i]
                dnew[i] = acc
            for i in range(n):                       # Σ_j (c_ij/h)·kd_j + J(stage point)·(stage point of δ)
                acc = 0.0
                for j in range(st):
                    acc += C[st, j] * kd[j, i]
                acc2 = 0.0
                for j in range(n):
                    acc2 += Jst[i, j] * dnew[j]
                rd[i] = acc / h + acc2
        solve_w(system, J, W, r)
        for i in range(n):
            k[st, i] = r[i]
        if tangent:
            # + H·k_i = (J(y + η·k_i) − J(y − η·k_i))·δ / (2η), η = 1e-6 over k_i's largest component
            # in natural units
            big = 0.0
            for i in range(n):
                big = max(big, abs(k[st, i]) / scale[i])
            if big > 0.0:
                eps = 1e-6 / big
                for i in range(n):
                    ynew[i] = y[i] + eps * k[st, i]
                kernels.jacobian(system, ynew, P, Js)
                for i in range(n):
                    ynew[i] = y[i] - eps * k[st, i]
                kernels.jacobian(system, ynew, P, J2)
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += (Js[i, j] - J2[i, j]) * d[j]
                    rd[i] += acc / (2.0 * eps)
            solve_w(system, J, W, rd)
            for i in range(n):
                kd[st, i] = rd[i]
    err = 0.0
    finite = True
    for i in range(n):
        acc = y[i]
        est = 0.0
        for j in range(s):
            acc += B[j] * k[j, i]                    # y + Σ_j b_j·k_j
            est += E[j] * k[j, i]                    # Σ_j e_j·k_j
        ynew[i] = acc
        if not np.isfinite(acc):
            finite = False
        sc = atol[i] + rtol * max(abs(y[i]), abs(acc))
        err += (est / sc) ** 2
        if tangent:
            acc = d[i]
            est = 0.0
            for j in range(s):
                acc += B[j] * kd[j, i]               # δ + Σ_j b_j·kd_j
                est += E[j] * kd[j, i]               # Σ_j e_j·kd_j
            dnew[i] = acc
            if not np.isfinite(acc):
                finite = False
            if control_tangent:
                err += (est / (atol[i] + rtol * max(abs(d[i]), abs(acc)))) ** 2
    err = np.sqrt(err / (2 * n if tangent and control_tangent else n))
    return err, finite


@njit(cache=True, inline="always")
def _begin(system, P, y0, y, f0, ts, out):
    """The start of a run: y = y0, f0 = f(y0), every sample NaN but those at t ≤ 0 (y0). Returns the next
    sample's index."""
    n = y0.shape[0]
    for i in range(n):
        y[i] = y0[i]
    for q in range(ts.shape[0]):
        for i in range(n):
            out[q, i] = np.nan
    kernels.rhs(system, y, P, f0)
    isample = 0
    while isample < ts.shape[0] and ts[isample] <= 0.0:
        for i in range(n):
            out[isample, i] = y[i]
        isample += 1
    return isample


@njit(cache=True, inline="always")
def _sample(ts, out, isample, t, h, y, f0, ynew, f1):
    """The samples at ``ts`` on the accepted step [t, t + h] from ``isample`` on, by cubic Hermite
    interpolation of y, f0 = f(y) and ynew, f1 = f(ynew). Returns the next sample's index."""
    t1 = t + h
    while isample < ts.shape[0] and ts[isample] <= t1:
        th = (ts[isample] - t) / h
        h00 = (1 + 2 * th) * (1 - th) ** 2
        h10 = th * (1 - th) ** 2
        h01 = th * th * (3 - 2 * th)
        h11 = th * th * (th - 1)
        for i in range(y.shape[0]):
            out[isample, i] = h00 * y[i] + h10 * h * f0[i] + h01 * ynew[i] + h11 * h * f1[i]
        isample += 1
    return isample

@njit(cache=True, inline="always")
def _accepted(system, P, ts, out, isample, t, h, y, f0, ynew, f1):
    """An accepted step [t, t + h] from y to ``ynew``: f1 = f(ynew), the samples on it (:func:`_sample`), then
    y = ynew and f0 = f1. Returns (the next sample's index, t + h)."""
    kernels.rhs(system, ynew, P, f1)
    isample = _sample(ts, out, isample, t, h, y, f0, ynew, f1)
    for i in range(y.shape[0]):
        y[i] = ynew[i]
        f0[i] = f1[i]
    return isample, t + h


@njit(cache=True)
def workspace(n, s, tangent):
    """The arrays :func:`integrate` works in, for n states and s stages: y, y_new, f(y), f(y_new), a
    stage right-hand side, the stages k (s × n), J and W; with ``tangent`` also δ_new, a δ stage
    right-hand side, the δ stages (s × n) and two Jacobians (for H·k) — empty without."""
    nd = n if tangent else 0
    return (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.zeros((s, n)), np.empty((n, n)),
            np.empty((n, n)), np.empty(nd), np.empty(nd), np.zeros((s, nd)), np.empty((nd, nd)), np.empty((nd, nd)))


# Compiled without reference counting (it allocates nothing; :func:`workspace` does): the step is
# inlined into this loop, and counting references to its two dozen arrays at every step made the
# plain integrator ~20 % slower.
@njit(cache=True, _nrt=False)
def integrate(system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
              A, C, B, E, gamma, tangent, control_tangent, d, scale, t_transient, checkpoints, running, ws):
    """Integrate one trajectory from t = 0 to ``t_end``: the loop of every run, plain or with a tangent vector.

    Each step: W = I/(γh) − J at y (:func:`factor_w`; J kept after a rejected step, which retries
    from the same y), one :func:`rosenbrock_step`, the verdict of :func:`control`. After an accepted
    step: samples at the increasing times ``ts`` into ``out`` (cubic Hermite on [t, t + h]), then,
    with ``tangent``, Benettin's renormalisation of the tangent vector ``d`` (in place, in the
    natural units ``scale``), log‖δ‖ summed past ``t_transient`` and the running exponent at
    ``checkpoints`` into ``running``; then the divergence test |y[i_eps]| > eps_bound or
    |y[i_deps]| > deps_bound, on the indices of ε and ε̇ the system declares. ``ws`` is a
    :func:`workspace`.

    Returns (status, accepted steps, rejected steps, time reached, Σ log‖δ‖ past the transient).
    """
    y, ynew, f0, f1, r, k, J, W, dnew, rd, kd, Js, J2 = ws
    n = y0.shape[0]
    isample = _begin(system, P, y0, y, f0, ts, out)
    t = 0.0
    h = min(h0, t_end)
    log_sum = 0.0
    icp = 0
    accepted = 0
    rejected = 0
    last_rejected = False
    hmin = 1e-14 * max(t_end, 1e-300)
    while t < t_end:
        if accepted + rejected >= max_steps:
            return BUDGET, accepted, rejected, t, log_sum
        if t + h > t_end:
            h = t_end - t
        if not factor_w(system, y, P, h, gamma, J, W, not last_rejected):   # W = I/(γh) − J, shared by x and δ
            return NOT_FINITE, accepted, rejected, t, log_sum
        err, finite = rosenbrock_step(system, P, y, f0, h, J, W, A, C, B, E, atol, rtol, k, ynew, r,
                                      tangent, control_tangent, d, kd, dnew, rd, scale, Js, J2)
        verdict, h_next = control(err, finite, h, hmin, hmax, last_rejected)
        if verdict != ACCEPT:
            rejected += 1
            last_rejected = True
            h = h_next
            if verdict != RETRY:
                return verdict, accepted, rejected, t, log_sum
            continue
        isample, t = _accepted(system, P, ts, out, isample, t, h, y, f0, ynew, f1)
        accepted += 1
        if tangent:
            norm = 0.0
            for i in range(n):
                norm += (dnew[i] / scale[i]) ** 2    # ‖δ‖ in the states' natural units
            norm = np.sqrt(norm)
            if norm == 0.0 or not np.isfinite(norm):
                return NOT_FINITE, accepted, rejected, t, log_sum
            for i in range(n):
                d[i] = dnew[i] / norm                # renormalise (Benettin)
            if t > t_transient:
                log_sum += np.log(norm)
            while icp < checkpoints.shape[0] and checkpoints[icp] <= t:
                running[icp] = log_sum / max(t - t_transient, 1e-300)
                icp += 1
        if abs(y[i_eps]) > eps_bound or abs(y[i_deps]) > deps_bound:     # ε and ε̇ past their bounds
            return DIVERGED, accepted, rejected, t, log_sum
        h = h_next
        last_rejected = False
    return FINISHED, accepted, rejected, t, log_sum


@njit(cache=True)
def integrate_one(system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound,
                  deps_bound, A, C, B, E, gamma):
    """A plain trajectory (no tangent vector): :func:`integrate` sampled at ``ts`` into ``out``.

    Returns (status, accepted steps, rejected steps, time reached).
    """
    none = np.empty(0)
    st, acc, rej, tr, _ = integrate(system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps,
                                    eps_bound, deps_bound, A, C, B, E, gamma, False, False, none, none, 0.0,
                                    none, none, workspace(y0.shape[0], B.shape[0], False))
    return st, acc, rej, tr


@njit(cache=True)
def integrate_tangent(system, P, y0, d0, scale, t_transient, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps,
                      i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma, control_tangent=True):
    """A trajectory with a tangent vector δ (from ``d0``): :func:`integrate` on the pair (x, δ), x sampled
    at ``ts`` into ``out`` (none: empty ``ts``), for :mod:`fistage.lyapunov`.

    With ``control_tangent`` δ's error is in the step-size control (as for λ_max); without, the
    steps are those of x alone and x is exactly :func:`integrate_one`'s. Returns (status, accepted
    steps, rejected steps, time reached, Σ log‖δ‖ past ``t_transient``, running estimates of λ_max
    at ``checkpoints``). (Here, next to the loop it compiles in: numba's cache is refreshed per
    source file, not per callee.)
    """
    n = y0.shape[0]
    running = np.full(checkpoints.shape[0], np.nan)
    st, accepted, rejected, t, log_sum = integrate(
        system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
        A, C, B, E, gamma, True, control_tangent, d0.copy(), scale, t_transient, checkpoints, running,
        workspace(n, B.shape[0], True))
    return st, accepted, rejected, t, log_sum, running


@njit(cache=True, inline="always")
def _columns_step(system, P, y, f0, h, J, W, A, C, B, E, atol, rtol, k, ynew, r, D, KD, DN, RD, scale, Js, J2):
    """:func:`rosenbrock_step` with ``tangent`` and without ``control_tangent`` on several tangent vectors at
    once, the rows of ``D`` (δ stages ``KD`` (m × s × n), δ_new into ``DN``, ``RD`` work space): the state's
    stages and the Jacobians they need (at each stage point and at y ± η·k_i for H·k_i) once for all of them,
    then every vector's operations exactly as :func:`rosenbrock_step` does them for one. Returns (err,
    finite), err the state's alone, finite False if any number of y_new or of any δ_new is not."""
    n = y.shape[0]
    s = B.shape[0]
    m = D.shape[0]
    for st in range(s):
        if st == 0:
            for i in range(n):
                r[i] = f0[i]
        else:
            for i in range(n):
                acc = y[i]
                for j in range(st):
                    acc += A[st, j] * k[j, i]
                ynew[i] = acc
            kernels.rhs(system, ynew, P, r)
            for i in range(n):
                acc = 0.0
                for j in range(st):
                    acc += C[st, j] * k[j, i]
                r[i] += acc / h
        if st == 0:
            Jst = J
        else:
            kernels.jacobian(system, ynew, P, Js)
            Jst = Js
        for c in range(m):
            for i in range(n):
                acc = D[c, i]
                for j in range(st):
                    acc += A[st, j] * KD[c, j, i]
                DN[c, i] = acc
            for i in range(n):
                acc = 0.0
                for j in range(st):
                    acc += C[st, j] * KD[c, j, i]
                acc2 = 0.0
                for j in range(n):
                    acc2 += Jst[i, j] * DN[c, j]
                RD[c, i] = acc / h + acc2
        solve_w(system, J, W, r)
        for i in range(n):
            k[st, i] = r[i]
        big = 0.0
        for i in range(n):
            big = max(big, abs(k[st, i]) / scale[i])
        if big > 0.0:
            eps = 1e-6 / big
            for i in range(n):
                ynew[i] = y[i] + eps * k[st, i]
            kernels.jacobian(system, ynew, P, Js)
            for i in range(n):
                ynew[i] = y[i] - eps * k[st, i]
            kernels.jacobian(system, ynew, P, J2)
        for c in range(m):
            if big > 0.0:
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += (Js[i, j] - J2[i, j]) * D[c, j]
                    RD[c, i] += acc / (2.0 * eps)
            solve_w(system, J, W, RD[c])
            for i in range(n):
                KD[c, st, i] = RD[c, i]
    err = 0.0
    finite = True
    for i in range(n):
        acc = y[i]
        est = 0.0
        for j in range(s):
            acc += B[j] * k[j, i]
            est += E[j] * k[j, i]
        ynew[i] = acc
        if not np.isfinite(acc):
            finite = False
        sc = atol[i] + rtol * max(abs(y[i]), abs(acc))
        err += (est / sc) ** 2
        for c in range(m):
            acc = D[c, i]
            for j in range(s):
                acc += B[j] * KD[c, j, i]
            DN[c, i] = acc
            if not np.isfinite(acc):
                finite = False
    return np.sqrt(err / n), finite


@njit(cache=True)
def flow(system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
         D0, scale, A, C, B, E, gamma):
    """The flow map x(t_end; y0) and its derivative applied to the columns of ``D0``, Φ(t_end)·D0, for
    periodic orbits (:mod:`fistage.cycles`: Φ(T) is the monodromy matrix).

    Column j is the tangent vector of :func:`integrate` on the pair (x, δ) from (y0, D0[:, j]) without δ in
    the step control, so every column takes exactly the state's steps (those of a plain run) and the
    columns are the internal derivative of one and the same discrete flow. The state is advanced once for
    all columns (:func:`_columns_step`), each column by the very operations of its own run of
    :func:`integrate`, so whenever every run finishes the numbers are those of the runs one column at a
    time (tests/test_cycles.py). δ is renormalised after every step, log‖δ‖ summed over all of them
    (in the natural units ``scale``): the propagated vector is exp(Σ log‖δ‖)·δ_final. x is sampled at
    ``ts`` into ``out``. With no columns, one plain run. Returns (status, accepted steps, rejected steps,
    x(t_end), Φ·D0); NaN unless finished (a step with any non-finite δ number is rejected, a zero or
    non-finite ‖δ‖ ends the run as not finite).
    """
    n = y0.shape[0]
    m = D0.shape[1]
    s = B.shape[0]
    y_end = np.full(n, np.nan)
    phi = np.full((n, m), np.nan)
    if m == 0:
        ws = workspace(n, s, False)
        none = np.empty(0)
        st, acc, rej, _, _ = integrate(system, P, y0, t_end, ts, out, atol, rtol, h0, hmax, max_steps, i_eps, i_deps,
                                       eps_bound, deps_bound, A, C, B, E, gamma, False, False, none, none, 0.0, none,
                                       none, ws)
        if st == FINISHED:
            for i in range(n):
                y_end[i] = ws[0][i]
        return st, acc, rej, y_end, phi
    y, ynew, f0, f1, r, k, J, W, _, _, _, Js, J2 = workspace(n, s, True)
    D = np.ascontiguousarray(D0.T)
    KD = np.zeros((m, s, n))
    DN = np.empty((m, n))
    RD = np.empty((m, n))
    log_sum = np.zeros(m)
    isample = _begin(system, P, y0, y, f0, ts, out)
    t = 0.0
    h = min(h0, t_end)
    accepted = 0
    rejected = 0
    last_rejected = False
    hmin = 1e-14 * max(t_end, 1e-300)
    while t < t_end:       # integrate()'s loop, its steps those of the state alone
        if accepted + rejected >= max_steps:
            return BUDGET, accepted, rejected, y_end, phi
        if t + h > t_end:
            h = t_end - t
        if not factor_w(system, y, P, h, gamma, J, W, not last_rejected):
            return NOT_FINITE, accepted, rejected, y_end, phi
        err, finite = _columns_step(system, P, y, f0, h, J, W, A, C, B, E, atol, rtol, k, ynew, r, D, KD, DN, RD,
                                    scale, Js, J2)
        verdict, h_next = control(err, finite, h, hmin, hmax, last_rejected)
        if verdict != ACCEPT:
            rejected += 1
            last_rejected = True
            h = h_next
            if verdict != RETRY:
                return verdict, accepted, rejected, y_end, phi
            continue
        isample, t = _accepted(system, P, ts, out, isample, t, h, y, f0, ynew, f1)
        accepted += 1
        for c in range(m):
            norm = 0.0
            for i in range(n):
                norm += (DN[c, i] / scale[i]) ** 2
            norm = np.sqrt(norm)
            if norm == 0.0 or not np.isfinite(norm):
                return NOT_FINITE, accepted, rejected, y_end, phi
            for i in range(n):
                D[c, i] = DN[c, i] / norm
            log_sum[c] += np.log(norm)
        if abs(y[i_eps]) > eps_bound or abs(y[i_deps]) > deps_bound:
            return DIVERGED, accepted, rejected, y_end, phi
        h = h_next
        last_rejected = False
    for i in range(n):
        y_end[i] = y[i]
    for c in range(m):
        grow = np.exp(log_sum[c])
        for i in range(n):
            phi[i, c] = grow * D[c, i]
    return FINISHED, accepted, rejected, y_end, phi


@njit(cache=True)
def integrate_each(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
                   A, C, B, E, gamma):
    """An ensemble, one trajectory after the other (:func:`integrate_one`): row m of P, y0, t_end, ts, atol,
    h0, hmax, eps_bound, deps_bound is trajectory m; ``i_eps``, ``i_deps`` are the indices of ε and ε̇ in the
    state (``System.index``). :func:`integrate_many` gives the same numbers faster."""
    m, n = y0.shape
    out = np.empty((m, ts.shape[1], n))
    status = np.empty(m, np.int64)
    steps = np.empty((m, 2), np.int64)
    t_reached = np.empty(m)
    for r in range(m):
        st, acc, rej, tr = integrate_one(system, P[r], y0[r], t_end[r], ts[r], out[r], atol[r], rtol, h0[r],
                                         hmax[r], max_steps, i_eps, i_deps, eps_bound[r], deps_bound[r],
                                         A, C, B, E, gamma)
        status[r] = st
        steps[r, 0] = acc
        steps[r, 1] = rej
        t_reached[r] = tr
    return out, status, steps, t_reached


# --- An ensemble in lanes ------------------------------------------------------------------------------------
#
# integrate_many advances LANES trajectories together, one step of each per pass. Every number a lane needs
# lives in one flat work array V, row after row of LANES values (V[row·LANES + lane]), rows at fixed
# offsets, so the step's arithmetic runs on four lanes at once, one AVX2 vector (:mod:`fistage.vec4`; compiled
# with error_model="numpy", so a division is a division, not a test for zero and a branch). Each lane keeps
# its own t, h, step counts and samples, and when its trajectory ends the next one of the ensemble takes the
# lane, so a long trajectory never holds the others. Every lane performs
# exactly the operations, in the same order, of the one-trajectory loop (:func:`integrate`), so the results
# are bit for bit those of :func:`integrate_each`. What it leaves out: the Jacobian's structural zeros
# (never stored, never zeroed), its entries that depend on the parameters only (once per trajectory), the
# friction law's exponential at y (kept from f(y), computed at the end of the previous step), and where
# the tableau allows (RODAS4/5 are stiffly accurate) the sums that repeat one another: a stage point that
# is the previous one plus k_{i−1}, the new solution that is the last stage point plus k_s, the error
# estimate that is k_s.

#: trajectories advanced together (8: two AVX2 vectors per operation). The step runs over all 8 lanes or,
#: once no more than 4 are in use, the first 4 (one vector, which also serves a single lane: a vector
#: operation costs what the scalar one does). That second case is the tail of an ensemble, when its longest
#: trajectories run alone (on the bench's 16 points, about half of α's time). For six stages (RODAS4, the
#: figures' method) both are compiled apart (:func:`_vstep_rodas4_full`, :func:`_vstep_rodas4_tail`) with the
#: sizes (lanes, states, stages) as constants, so that their loops unroll and more of their rows stay in
#: registers: 12–17 % faster on the bench's points, for about a minute more of compilation on a cold cache.
#: The controller's err^{−1/4} is computed in the step, four lanes at a time (:func:`fistage.vec4.vpow_fma`,
#: where it is libm's pow to the bit), unless a single lane is left.
LANES = 8
_NMAX, _SMAX = 6, 8                    # the most states and stages a lane has room for
# rows of V: parameters, y, y_new (stage points on the way), f(y), f(y_new), a stage right-hand side, atol,
# the stages k (_SMAX × _NMAX), the Jacobian's entries, W's numbers, and one row each of: a_z and ∂a_z/∂v at y
# and at y_new, exp(−(v/v_s)²), h, the error norm, a running sum, g, ż and the friction force of a right-hand
# side, and the error norm's step_power
_OP = 0
_OY = _OP + kernels.N_PARAMS
_OYN = _OY + _NMAX
_OF0 = _OYN + _NMAX
_OF1 = _OF0 + _NMAX
_OR = _OF1 + _NMAX
_OATOL = _OR + _NMAX
_OK = _OATOL + _NMAX
_OJ = _OK + _SMAX * _NMAX
_OW = _OJ + 12
_OAZ0, _ODAZ0, _OAZ1, _ODAZ1, _OEX, _OH, _OERR, _OSUM, _OG, _OZDOT, _OFF, _OPOW = range(_OW + 8, _OW + 20)
_ROWS = _OW + 20
# the Jacobian's entries, rows _OJ + …: α (states ε_i, ε, ε̇, z) and β (ε_i, ε, ε_b, ε̇, ε̇_b, z); J01 = k_i
# and the unit entries of the position rows are read from the parameters or left out (x·1 = x)
A20, A21, A22, A23, A32, A33 = range(6)
B30, B31, B32, B33, B34, B41, B42, B43, B44, B45, B54, B55 = range(12)
# W's numbers, rows _OW + …: c = 1/(γh), 1/c, d = 1/(c − J_zz), then α 1/a, or β the 2 × 2 inverse (4), and a
# or det
_WC, _WIC, _WD, _W0, _W1, _W2, _W3, _WDET = range(8)


@njit(cache=True)
def shortcuts(A, B, E):
    """Where the tableau lets a sum be replaced by one that is already done, exactly (same operations in the
    same order): ``chain[i]`` if stage point i is stage point i−1 plus k_{i−1} (a_i,j = a_{i−1},j for
    j < i − 1 and a_i,i−1 = 1), then ``last`` if y_new is the last stage point plus k_s, ``unit_error`` if
    the error estimate is k_s alone (e = (0, …, 0, 1))."""
    s = B.shape[0]
    chain = np.zeros(s, np.bool_)
    for i in range(2, s):
        ok = A[i, i - 1] == 1.0
        for j in range(i - 1):
            ok = ok and A[i, j] == A[i - 1, j]
        chain[i] = ok
    last = s >= 2 and B[s - 1] == 1.0
    for j in range(s - 1):
        last = last and B[j] == A[s - 1, j]
    unit = E[s - 1] == 1.0
    for j in range(s - 1):
        unit = unit and E[j] == 0.0
    return chain, last, unit


@njit(cache=True, inline="always")
def _ix(row, r):
    return row * LANES + r


@njit(cache=True, inline="always", error_model="numpy")
def _p(V, i, r):
    return V[_ix(_OP + i, r)]


@njit(cache=True, inline="always", error_model="numpy")
def _lanes_rhs(system, V, ox, oout, keep, lo, hi):
    """:func:`fistage.kernels.rhs` (with kernels._friction) of lanes lo…hi−1, state rows ``ox`` into rows
    ``oout``: the same operations. With ``keep``, a_z and its slope go to rows _OAZ1, _ODAZ1 (for the
    Jacobian at that state). Scalar, for a lane that starts a trajectory; the step's is :func:`_vrhs`."""
    iv = 2 if system == kernels.ALPHA else 4
    for r in range(lo, hi):
        V[_ix(_OEX, r)] = -((V[_ix(ox + iv, r)] + _p(V, kernels.VR, r)) / _p(V, kernels.VS, r)) ** 2
    for r in range(lo, hi):
        V[_ix(_OEX, r)] = np.exp(V[_ix(_OEX, r)])
    for r in range(lo, hi):
        z = V[_ix(ox + iv + 1, r)]
        v = V[_ix(ox + iv, r)] + _p(V, kernels.VR, r)
        fc, s0 = _p(V, kernels.FC, r), _p(V, kernels.S0, r)
        fk = fc + (_p(V, kernels.FS, r) - fc) * V[_ix(_OEX, r)]
        g = fk / s0
        az = abs(v) / g
        zdot = v - az * z
        V[_ix(_OG, r)], V[_ix(_OAZ1, r)], V[_ix(_OZDOT, r)] = g, az, zdot
        V[_ix(_OFF, r)] = s0 * z + _p(V, kernels.S1, r) * zdot + _p(V, kernels.S2, r) * v
    if keep:
        for r in range(lo, hi):
            v = V[_ix(ox + iv, r)] + _p(V, kernels.VR, r)
            fc, s0, vs, g = _p(V, kernels.FC, r), _p(V, kernels.S0, r), _p(V, kernels.VS, r), V[_ix(_OG, r)]
            sgn = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
            V[_ix(_ODAZ1, r)] = sgn * (g * vs ** 2 + 2.0 * v * v * (g - fc / s0)) / (g * g * vs ** 2)
    if system == kernels.ALPHA:
        for r in range(lo, hi):
            ei, e, de = V[_ix(ox, r)], V[_ix(ox + 1, r)], V[_ix(ox + 2, r)]
            u = -ei - _p(V, kernels.KP, r) * e - _p(V, kernels.KD, r) * de
            V[_ix(oout, r)] = _p(V, kernels.KI, r) * e
            V[_ix(oout + 1, r)] = de
            V[_ix(oout + 2, r)] = (-V[_ix(_OFF, r)] + u) / (_p(V, kernels.MT, r) + _p(V, kernels.MB, r))
            V[_ix(oout + 3, r)] = V[_ix(_OZDOT, r)]
    else:
        for r in range(lo, hi):
            ei, e, eb = V[_ix(ox, r)], V[_ix(ox + 1, r)], V[_ix(ox + 2, r)]
            de, deb = V[_ix(ox + 3, r)], V[_ix(ox + 4, r)]
            ffi = _p(V, kernels.KFI, r) * (eb - e) + _p(V, kernels.CFI, r) * (deb - de)
            u = -ei - _p(V, kernels.KP, r) * e - _p(V, kernels.KD, r) * de
            V[_ix(oout, r)] = _p(V, kernels.KI, r) * e
            V[_ix(oout + 1, r)] = de
            V[_ix(oout + 2, r)] = deb
            V[_ix(oout + 3, r)] = (ffi + u) / _p(V, kernels.MT, r)
            V[_ix(oout + 4, r)] = (-ffi - V[_ix(_OFF, r)]) / _p(V, kernels.MB, r)
            V[_ix(oout + 5, r)] = V[_ix(_OZDOT, r)]


@njit(cache=True, inline="always", error_model="numpy")
def _lane_jacobian_constants(system, V, r):
    """The entries of :func:`fistage.kernels.jacobian` that depend on the parameters only, lane ``r``."""
    if system == kernels.ALPHA:
        m = _p(V, kernels.MT, r) + _p(V, kernels.MB, r)
        V[_ix(_OJ + A20, r)] = -1.0 / m
        V[_ix(_OJ + A21, r)] = -_p(V, kernels.KP, r) / m
    else:
        mt, mb, k, c = _p(V, kernels.MT, r), _p(V, kernels.MB, r), _p(V, kernels.KFI, r), _p(V, kernels.CFI, r)
        V[_ix(_OJ + B30, r)] = -1.0 / mt
        V[_ix(_OJ + B31, r)] = -(k + _p(V, kernels.KP, r)) / mt
        V[_ix(_OJ + B32, r)] = k / mt
        V[_ix(_OJ + B33, r)] = -(c + _p(V, kernels.KD, r)) / mt
        V[_ix(_OJ + B34, r)] = c / mt
        V[_ix(_OJ + B41, r)] = k / mb
        V[_ix(_OJ + B42, r)] = -k / mb
        V[_ix(_OJ + B43, r)] = c / mb


@njit(cache=True, error_model="numpy")
def _lane_start(system, q, lane, V, P, y0, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ):
    """Trajectory ``q`` takes lane ``lane``: what :func:`integrate` does before its loop."""
    n = y0.shape[1]
    for i in range(P.shape[1]):
        V[_ix(_OP + i, lane)] = P[q, i]
    for i in range(n):
        V[_ix(_OY + i, lane)] = y0[q, i]
        V[_ix(_OATOL + i, lane)] = atol[q, i]
    for s_ in range(ts.shape[1]):
        for i in range(n):
            out[q, s_, i] = np.nan
    _lane_jacobian_constants(system, V, lane)
    _lanes_rhs(system, V, _OY, _OF0, True, lane, lane + 1)
    V[_ix(_OAZ0, lane)], V[_ix(_ODAZ0, lane)] = V[_ix(_OAZ1, lane)], V[_ix(_ODAZ1, lane)]
    T[lane] = 0.0
    V[_ix(_OH, lane)] = min(h0[q], t_end[q])
    isample = 0
    while isample < ts.shape[1] and ts[q, isample] <= 0.0:
        for i in range(n):
            out[q, isample, i] = V[_ix(_OY + i, lane)]
        isample += 1
    ISAMP[lane] = isample
    ACC[lane] = 0
    REJ[lane] = 0
    LASTREJ[lane] = False
    HMIN[lane] = 1e-14 * max(t_end[q], 1e-300)
    TRAJ[lane] = q


@njit(cache=True, error_model="numpy")
def _lane_end(system, verdict, lane, nxt, w, V, P, y0, atol, t_end, ts, out, h0, status, steps, t_reached, T, HMIN,
              ISAMP, ACC, REJ, LASTREJ, TRAJ):
    """Lane ``lane``'s trajectory ends with ``verdict``. The next one (``nxt``) takes the lane if there is one;
    if not, the last of the ``w`` lanes in use moves into it, so the lanes in use stay 0…w−1 (callers go through
    the lanes downwards). Returns (the next trajectory still to start, the lanes in use)."""
    q = TRAJ[lane]
    status[q], steps[q, 0], steps[q, 1], t_reached[q] = verdict, ACC[lane], REJ[lane], T[lane]
    if nxt < y0.shape[0]:
        _lane_start(system, nxt, lane, V, P, y0, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
        return nxt + 1, w
    w -= 1
    _lane_move(V, _ROWS, lane, w, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
    return nxt, w


@njit(cache=True, inline="always")
def _lane_move(V, rows, lane, w, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ):
    """The last lane in use, ``w``, moves into lane ``lane`` (its first ``rows`` rows of V and its per-lane
    state), and lane ``w`` is left empty."""
    if lane != w:
        for row in range(rows):
            V[_ix(row, lane)] = V[_ix(row, w)]
        T[lane], HMIN[lane], ISAMP[lane], ACC[lane] = T[w], HMIN[w], ISAMP[w], ACC[w]
        REJ[lane], LASTREJ[lane], TRAJ[lane] = REJ[w], LASTREJ[w], TRAJ[w]
    TRAJ[w] = -1


# --- The lanes' step on AVX2 vectors ---------------------------------------------------------------------------
#
# The step of the one-trajectory loop (:func:`factor_w`, :func:`rosenbrock_step` with :func:`solve_w`, and
# :func:`fistage.kernels.rhs`) written on :data:`fistage.vec4.F4` (four lanes in one AVX2 register), in groups of
# four lanes at offsets o = 0, 4: the same expressions, operation for operation (vec4's operations are the
# element-wise IEEE ones, no reassociation, no fused multiply–add; its exp is libm's to the bit), so every
# lane's numbers are bit for bit those of :func:`integrate`. Lanes from w on compute on whatever they hold, and
# what they compute is never read; their exponentials are skipped.

@njit(cache=True, inline="always")
def _ld(V, row, o):
    return vec4.load(V, row * LANES + o)


@njit(cache=True, inline="always")
def _st(V, row, o, x):
    vec4.store(V, row * LANES + o, x)


@njit(cache=True, inline="always", error_model="numpy")
def _vrhs(system, V, ox, oout, keep, nl, w, fast_exp):
    """:func:`_lanes_rhs` of lanes 0…nl−1 (nl a multiple of 4; exponentials of lanes below w only, four at a
    time with ``fast_exp``)."""
    iv = 2 if system == kernels.ALPHA else 4
    for o in range(0, nl, 4):
        vr, vs = _ld(V, _OP + kernels.VR, o), _ld(V, _OP + kernels.VS, o)
        arg = -(((_ld(V, ox + iv, o) + vr) / vs) * ((_ld(V, ox + iv, o) + vr) / vs))
        ex = vec4.vexp_fma(arg, min(4, w - o)) if fast_exp else vec4.vexp(arg, min(4, w - o))
        z = _ld(V, ox + iv + 1, o)
        v = _ld(V, ox + iv, o) + vr
        fc, s0 = _ld(V, _OP + kernels.FC, o), _ld(V, _OP + kernels.S0, o)
        fk = fc + (_ld(V, _OP + kernels.FS, o) - fc) * ex
        g = fk / s0
        az = abs(v) / g
        zdot = v - az * z
        ff = s0 * z + _ld(V, _OP + kernels.S1, o) * zdot + _ld(V, _OP + kernels.S2, o) * v
        if keep:
            _st(V, _OAZ1, o, az)
            _st(V, _ODAZ1, o, vec4.sign(v) * (g * (vs * vs) + 2.0 * v * v * (g - fc / s0)) / (g * g * (vs * vs)))
        ei, e = _ld(V, ox, o), _ld(V, ox + 1, o)
        if system == kernels.ALPHA:
            de = _ld(V, ox + 2, o)
            u = -ei - _ld(V, _OP + kernels.KP, o) * e - _ld(V, _OP + kernels.KD, o) * de
            _st(V, oout, o, _ld(V, _OP + kernels.KI, o) * e)
            _st(V, oout + 1, o, de)
            _st(V, oout + 2, o, (-ff + u) / (_ld(V, _OP + kernels.MT, o) + _ld(V, _OP + kernels.MB, o)))
            _st(V, oout + 3, o, zdot)
        else:
            eb, de, deb = _ld(V, ox + 2, o), _ld(V, ox + 3, o), _ld(V, ox + 4, o)
            ffi = _ld(V, _OP + kernels.KFI, o) * (eb - e) + _ld(V, _OP + kernels.CFI, o) * (deb - de)
            u = -ei - _ld(V, _OP + kernels.KP, o) * e - _ld(V, _OP + kernels.KD, o) * de
            _st(V, oout, o, _ld(V, _OP + kernels.KI, o) * e)
            _st(V, oout + 1, o, de)
            _st(V, oout + 2, o, deb)
            _st(V, oout + 3, o, (ffi + u) / _ld(V, _OP + kernels.MT, o))
            _st(V, oout + 4, o, (-ffi - ff) / _ld(V, _OP + kernels.MB, o))
            _st(V, oout + 5, o, zdot)


@njit(cache=True, inline="always", error_model="numpy")
def _vfriction_rows(V, o, az, daz, s1, s2, iv, mass, damping, r_vv, r_vz, r_zv, r_zz):
    """The Jacobian's four entries that change with the state, in α and in β alike: the rows of the velocity
    (state ``iv``) of the mass the friction acts on and of the bristle state z, from a_z, ∂a_z/∂v; stored
    into rows _OJ + r_·· and returned (∂ż/∂v, ∂v̇/∂v, ∂v̇/∂z, ∂ż/∂z)."""
    azv = 1.0 - _ld(V, _OY + iv, o) * daz
    jvv = -(damping + s2 + s1 * azv) / mass
    jvz = -(_ld(V, _OP + kernels.S0, o) - s1 * az) / mass
    jzz = -az
    _st(V, _OJ + r_vv, o, jvv)
    _st(V, _OJ + r_vz, o, jvz)
    _st(V, _OJ + r_zv, o, azv)
    _st(V, _OJ + r_zz, o, jzz)
    return azv, jvv, jvz, jzz


@njit(cache=True, inline="always", error_model="numpy")
def _vfactor(system, V, gamma, nl):
    """:func:`factor_w` of lanes 0…nl−1 with a fresh Jacobian from a_z, ∂a_z/∂v kept at y (rows _OAZ0, _ODAZ0):
    the same operations; W's numbers into rows _OW + …, with a (α) or det (β) for the singularity test."""
    for o in range(0, nl, 4):
        c = 1.0 / (gamma * _ld(V, _OH, o))
        ic = 1.0 / c
        az, daz = _ld(V, _OAZ0, o), _ld(V, _ODAZ0, o)
        s1, s2 = _ld(V, _OP + kernels.S1, o), _ld(V, _OP + kernels.S2, o)
        if system == kernels.ALPHA:
            m = _ld(V, _OP + kernels.MT, o) + _ld(V, _OP + kernels.MB, o)
            azv, j22, j23, j33 = _vfriction_rows(V, o, az, daz, s1, s2, 3, m, _ld(V, _OP + kernels.KD, o),
                                                 A22, A23, A32, A33)
            d = 1.0 / (c - j33)
            a = (-_ld(V, _OJ + A20, o) * _ld(V, _OP + kernels.KI, o) * ic * ic - _ld(V, _OJ + A21, o) * ic + c - j22
                 - j23 * azv * d)
            _st(V, _OW + _WC, o, c)
            _st(V, _OW + _WIC, o, ic)
            _st(V, _OW + _WD, o, d)
            _st(V, _OW + _W0, o, 1.0 / a)
            _st(V, _OW + _WDET, o, a)
        else:
            azv, j44, j45, j55 = _vfriction_rows(V, o, az, daz, s1, s2, 5, _ld(V, _OP + kernels.MB, o),
                                                 _ld(V, _OP + kernels.CFI, o), B44, B45, B54, B55)
            d = 1.0 / (c - j55)
            a33 = -_ld(V, _OJ + B30, o) * _ld(V, _OP + kernels.KI, o) * ic * ic - _ld(V, _OJ + B31, o) * ic + c - _ld(
                V, _OJ + B33, o)
            a34 = -_ld(V, _OJ + B32, o) * ic - _ld(V, _OJ + B34, o)
            a43 = -_ld(V, _OJ + B41, o) * ic - _ld(V, _OJ + B43, o)
            a44 = -_ld(V, _OJ + B42, o) * ic + c - j44 - j45 * azv * d
            det = a33 * a44 - a34 * a43
            _st(V, _OW + _WC, o, c)
            _st(V, _OW + _WIC, o, ic)
            _st(V, _OW + _WD, o, d)
            _st(V, _OW + _W0, o, a44 / det)
            _st(V, _OW + _W1, o, -a34 / det)
            _st(V, _OW + _W2, o, -a43 / det)
            _st(V, _OW + _W3, o, a33 / det)
            _st(V, _OW + _WDET, o, det)


@njit(cache=True, inline="always", error_model="numpy")
def _vsolve(system, V, nl):
    """:func:`solve_w` of lanes 0…nl−1 in place on rows _OR + …: the same operations."""
    for o in range(0, nl, 4):
        ic, d = _ld(V, _OW + _WIC, o), _ld(V, _OW + _WD, o)
        ki = _ld(V, _OP + kernels.KI, o)
        if system == kernels.ALPHA:
            r0, r1, r2, r3 = _ld(V, _OR, o), _ld(V, _OR + 1, o), _ld(V, _OR + 2, o), _ld(V, _OR + 3, o)
            j20 = _ld(V, _OJ + A20, o)
            rhs2 = (r2 + j20 * r0 * ic + j20 * ki * r1 * ic * ic + _ld(V, _OJ + A21, o) * r1 * ic
                    + _ld(V, _OJ + A23, o) * r3 * d)
            k2 = rhs2 * _ld(V, _OW + _W0, o)
            k1 = (r1 + k2) * ic
            _st(V, _OR, o, (r0 + ki * k1) * ic)
            _st(V, _OR + 1, o, k1)
            _st(V, _OR + 3, o, (r3 + _ld(V, _OJ + A32, o) * k2) * d)
            _st(V, _OR + 2, o, k2)
        else:
            r0, r1, r2 = _ld(V, _OR, o), _ld(V, _OR + 1, o), _ld(V, _OR + 2, o)
            r3, r4, r5 = _ld(V, _OR + 3, o), _ld(V, _OR + 4, o), _ld(V, _OR + 5, o)
            rhs3 = (r3 + _ld(V, _OJ + B30, o) * (r0 * ic + ki * r1 * ic * ic) + _ld(V, _OJ + B31, o) * r1 * ic
                    + _ld(V, _OJ + B32, o) * r2 * ic)
            rhs4 = (r4 + _ld(V, _OJ + B41, o) * r1 * ic + _ld(V, _OJ + B42, o) * r2 * ic
                    + _ld(V, _OJ + B45, o) * r5 * d)
            k3 = _ld(V, _OW + _W0, o) * rhs3 + _ld(V, _OW + _W1, o) * rhs4
            k4 = _ld(V, _OW + _W2, o) * rhs3 + _ld(V, _OW + _W3, o) * rhs4
            k1 = (r1 + k3) * ic
            _st(V, _OR, o, (r0 + ki * k1) * ic)
            _st(V, _OR + 1, o, k1)
            _st(V, _OR + 2, o, (r2 + k4) * ic)
            _st(V, _OR + 5, o, (r5 + _ld(V, _OJ + B54, o) * k4) * d)
            _st(V, _OR + 3, o, k3)
            _st(V, _OR + 4, o, k4)


@njit(cache=True, inline="always", error_model="numpy")
def _vstep(system, V, A, C, B, E, gamma, rtol, n, s, chain, last, unit_error, nl, w, fast_exp, fast_pow):
    """One step of lanes 0…nl−1 (nl a multiple of 4) from rows _OY, _OF0, _OH: W, the stages, y_new (rows _OYN),
    the error norm (rows _OERR; with ``fast_pow`` also its :func:`step_power`, rows _OPOW, four lanes at a time)
    and f(y_new) (rows _OF1); exponentials of lanes below w only."""
    _vfactor(system, V, gamma, nl)
    for st in range(s):
        if st == 0:
            for i in range(n):
                for o in range(0, nl, 4):
                    _st(V, _OR + i, o, _ld(V, _OF0 + i, o))
        else:
            for i in range(n):
                for o in range(0, nl, 4):
                    if chain[st]:              # the previous stage point + k_{i−1}
                        acc = _ld(V, _OYN + i, o) + _ld(V, _OK + (st - 1) * _NMAX + i, o)
                    else:                      # y + Σ_j a_ij·k_j
                        acc = _ld(V, _OY + i, o)
                        for j in range(st):
                            acc = acc + A[st, j] * _ld(V, _OK + j * _NMAX + i, o)
                    _st(V, _OYN + i, o, acc)
            _vrhs(system, V, _OYN, _OR, False, nl, w, fast_exp)
            for i in range(n):                 # + Σ_j (c_ij/h)·k_j
                for o in range(0, nl, 4):
                    acc = vec4.splat(0.0)
                    for j in range(st):
                        acc = acc + C[st, j] * _ld(V, _OK + j * _NMAX + i, o)
                    _st(V, _OR + i, o, _ld(V, _OR + i, o) + acc / _ld(V, _OH, o))
        _vsolve(system, V, nl)
        for i in range(n):
            for o in range(0, nl, 4):
                _st(V, _OK + st * _NMAX + i, o, _ld(V, _OR + i, o))
    for o in range(0, nl, 4):
        err = vec4.splat(0.0)
        for i in range(n):
            ks = _OK + (s - 1) * _NMAX + i
            if last:                           # y_new: the last stage point + k_s
                yn = _ld(V, _OYN + i, o) + _ld(V, ks, o)
            else:
                yn = _ld(V, _OY + i, o)
                for j in range(s):
                    yn = yn + B[j] * _ld(V, _OK + j * _NMAX + i, o)
            _st(V, _OYN + i, o, yn)
            if unit_error:                     # the error estimate: k_s
                est = _ld(V, ks, o)
            else:
                est = vec4.splat(0.0)
                for j in range(s):
                    est = est + E[j] * _ld(V, _OK + j * _NMAX + i, o)
            sc = _ld(V, _OATOL + i, o) + rtol * vec4.vmax(abs(_ld(V, _OY + i, o)), abs(yn))
            q = est / sc
            err = err + q * q
        err = vec4.vsqrt(err / n)
        _st(V, _OERR, o, err)
        if fast_pow:                           # err^{−1/4} (read only where err > 0)
            _st(V, _OPOW, o, vec4.vpow_fma(err, STEP_POWER, min(4, w - o)))
    _vrhs(system, V, _OYN, _OF1, True, nl, w, fast_exp)   # f(y_new), a_z at y_new: used if accepted


@njit(cache=True, _nrt=False, error_model="numpy")
def _vstep_rodas4_tail(system, V, A, C, B, E, gamma, rtol, chain, last, unit_error, w, fast_exp, fast_pow):
    """:func:`_vstep` of the first 4 lanes with six stages (RODAS4) and the system's size as constants."""
    if system == kernels.ALPHA:
        _vstep(kernels.ALPHA, V, A, C, B, E, gamma, rtol, 4, 6, chain, last, unit_error, 4, w, fast_exp, fast_pow)
    else:
        _vstep(kernels.BETA, V, A, C, B, E, gamma, rtol, 6, 6, chain, last, unit_error, 4, w, fast_exp, fast_pow)


@njit(cache=True, _nrt=False, error_model="numpy")
def _vstep_rodas4_full(system, V, A, C, B, E, gamma, rtol, chain, last, unit_error, w, fast_exp, fast_pow):
    """:func:`_vstep` of all :data:`LANES` lanes with six stages (RODAS4) and the system's size as constants."""
    if system == kernels.ALPHA:
        _vstep(kernels.ALPHA, V, A, C, B, E, gamma, rtol, 4, 6, chain, last, unit_error, LANES, w, fast_exp, fast_pow)
    else:
        _vstep(kernels.BETA, V, A, C, B, E, gamma, rtol, 6, 6, chain, last, unit_error, LANES, w, fast_exp, fast_pow)


@njit(cache=True, inline="always", error_model="numpy")
def _lane_samples(V, lane, ts, flat, q, isample, t, h, t1, n):
    """The samples of lane ``lane``'s trajectory ``q`` at ``ts[q]`` on its accepted step [t, t1 = t + h] from
    ``isample`` on, into ``flat`` (the samples (m, len ts, n) as one row), by the cubic Hermite interpolation of
    :func:`_sample`: each sample's four weights as there, then the states four at a time (F4: states 0…3 and,
    for n > 4, n−4…n−1, the states in both computed twice alike; 4 ≤ n ≤ _NMAX, which :func:`integrate_lanes` checks),
    the same operations per state. Returns the next sample's index."""
    g = n - 4                                      # the second group's first state (0: one group)
    y, f0 = vec4.gather(V, _ix(_OY, lane), LANES), vec4.gather(V, _ix(_OF0, lane), LANES)
    yn, f1 = vec4.gather(V, _ix(_OYN, lane), LANES), vec4.gather(V, _ix(_OF1, lane), LANES)
    yg, f0g = vec4.gather(V, _ix(_OY + g, lane), LANES), vec4.gather(V, _ix(_OF0 + g, lane), LANES)
    yng, f1g = vec4.gather(V, _ix(_OYN + g, lane), LANES), vec4.gather(V, _ix(_OF1 + g, lane), LANES)
    while isample < ts.shape[1] and ts[q, isample] <= t1:
        th = (ts[q, isample] - t) / h                # cubic Hermite on [t, t + h]
        h00 = (1 + 2 * th) * (1 - th) ** 2
        h10 = th * (1 - th) ** 2
        h01 = th * th * (3 - 2 * th)
        h11 = th * th * (th - 1)
        at = (q * ts.shape[1] + isample) * n
        vec4.store(flat, at, h00 * y + h10 * h * f0 + h01 * yn + h11 * h * f1)
        if g > 0:
            vec4.store(flat, at + g, h00 * yg + h10 * h * f0g + h01 * yng + h11 * h * f1g)
        isample += 1
    return isample


@njit(cache=True, _nrt=False, error_model="numpy")
def _integrate_lanes(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound,
                     deps_bound, A, C, B, E, gamma, out, flat, status, steps, t_reached, chain, last, unit_error,
                     fast_exp, fast_pow, V, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ):
    """The ensemble loop in lanes (see the comment above :data:`LANES`); ``flat`` is ``out`` as one row (the
    same memory); V and the per-lane arrays are work space."""
    m, n = y0.shape
    s = B.shape[0]
    nxt = 0
    w = min(LANES, m)                              # lanes in use: 0…w−1
    for lane in range(w):
        _lane_start(system, nxt, lane, V, P, y0, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
        nxt += 1
    sized = s == 6 and n == (4 if system == kernels.ALPHA else 6)     # RODAS4: its steps compiled with the sizes
    while w > 0:
        # before the step, per lane: the loop's condition, the step budget, the last step to t_end
        for lane in range(w - 1, -1, -1):
            while lane < w:
                q = TRAJ[lane]
                if not T[lane] < t_end[q]:
                    verdict = FINISHED
                elif ACC[lane] + REJ[lane] >= max_steps:
                    verdict = BUDGET
                else:
                    if T[lane] + V[_ix(_OH, lane)] > t_end[q]:
                        V[_ix(_OH, lane)] = t_end[q] - T[lane]
                    break
                nxt, w = _lane_end(system, verdict, lane, nxt, w, V, P, y0, atol, t_end, ts, out, h0, status, steps,
                                   t_reached, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
        if w == 0:
            break
        # the step, every lane: W = I/(γh) − J at y, the stages, y_new and the error norm. Over LANES lanes or
        # the first 4 (whole AVX2 vectors); the lanes from w on hold a copy of a trajectory or nothing, and what
        # they compute is never read
        vpow = fast_pow and w > 1                  # for one lane the scalar pow is faster
        if sized and w <= LANES // 2:
            _vstep_rodas4_tail(system, V, A, C, B, E, gamma, rtol, chain, last, unit_error, w, fast_exp, vpow)
        elif sized:
            _vstep_rodas4_full(system, V, A, C, B, E, gamma, rtol, chain, last, unit_error, w, fast_exp, vpow)
        else:
            _vstep(system, V, A, C, B, E, gamma, rtol, n, s, chain, last, unit_error, LANES if w > LANES // 2 else 4,
                   w, fast_exp, vpow)
        # after the step, per lane: the verdict, samples, the divergence test
        for lane in range(w - 1, -1, -1):
            q = TRAJ[lane]
            h = V[_ix(_OH, lane)]
            det, d = V[_ix(_OW + _WDET, lane)], V[_ix(_OW + _WD, lane)]
            if det == 0.0 or not np.isfinite(det) or not np.isfinite(d):
                nxt, w = _lane_end(system, NOT_FINITE, lane, nxt, w, V, P, y0, atol, t_end, ts, out, h0, status, steps,
                                t_reached, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
                continue
            finite = True
            for i in range(n):
                if not np.isfinite(V[_ix(_OYN + i, lane)]):
                    finite = False
            err = V[_ix(_OERR, lane)]
            verdict, h_next = control_power(err, V[_ix(_OPOW, lane)] if vpow else step_power(err), finite, h,
                                            HMIN[lane], hmax[q], LASTREJ[lane])
            if verdict != ACCEPT:
                REJ[lane] += 1
                LASTREJ[lane] = True
                V[_ix(_OH, lane)] = h_next
                if verdict != RETRY:
                    nxt, w = _lane_end(system, verdict, lane, nxt, w, V, P, y0, atol, t_end, ts, out, h0, status, steps,
                                    t_reached, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
                continue
            t = T[lane]
            t1 = t + h
            isample = ISAMP[lane]
            if isample < ts.shape[1] and ts[q, isample] <= t1:
                ISAMP[lane] = _lane_samples(V, lane, ts, flat, q, isample, t, h, t1, n)
            T[lane] = t1
            for i in range(n):
                V[_ix(_OY + i, lane)] = V[_ix(_OYN + i, lane)]
                V[_ix(_OF0 + i, lane)] = V[_ix(_OF1 + i, lane)]
            V[_ix(_OAZ0, lane)], V[_ix(_ODAZ0, lane)] = V[_ix(_OAZ1, lane)], V[_ix(_ODAZ1, lane)]
            ACC[lane] += 1
            V[_ix(_OH, lane)] = h_next
            LASTREJ[lane] = False
            if abs(V[_ix(_OY + i_eps, lane)]) > eps_bound[q] or abs(V[_ix(_OY + i_deps, lane)]) > deps_bound[q]:
                nxt, w = _lane_end(system, DIVERGED, lane, nxt, w, V, P, y0, atol, t_end, ts, out, h0, status, steps,
                                t_reached, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)


@njit(cache=True)
def integrate_lanes(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
                    A, C, B, E, gamma, fast_exp, fast_pow):
    """:func:`integrate_each` (same arguments, same results bit for bit) with :data:`LANES` trajectories
    advanced together; with ``fast_exp`` the friction law's exponential four lanes at a time
    (:func:`fistage.vec4.vexp_fma`: only where :func:`fistage.vec4.exp_is_libm`, which keeps every bit), with
    ``fast_pow`` the controller's err^{−1/4} likewise (:func:`fistage.vec4.vpow_fma`: only where
    :func:`fistage.vec4.pow_is_libm`). Both flags are required: an omitted one is another argument type to numba,
    and the whole kernel would be compiled again for it."""
    m, n = y0.shape
    s = B.shape[0]
    out = np.empty((m, ts.shape[1], n))
    status = np.empty(m, np.int64)
    steps = np.empty((m, 2), np.int64)
    t_reached = np.empty(m)
    if n > _NMAX or s > _SMAX or P.shape[1] != kernels.N_PARAMS:
        raise ValueError("integrate_lanes: too many states or stages for a lane")
    if n < 4:
        raise ValueError("integrate_lanes: fewer than 4 states (a lane's samples are stored four states at a time)")
    chain, last, unit_error = shortcuts(A, B, E)
    L = LANES
    _integrate_lanes(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
                     A, C, B, E, gamma, out, out.reshape(out.size), status, steps, t_reached, chain, last, unit_error,
                     fast_exp, fast_pow,
                     np.zeros(_ROWS * L), np.zeros(L), np.zeros(L), np.zeros(L, np.int64), np.zeros(L, np.int64),
                     np.zeros(L, np.int64), np.zeros(L, np.bool_), np.full(L, -1, np.int64))
    return out, status, steps, t_reached


def kernel_args(*args) -> tuple:
    """``args`` for a compiled kernel called from Python, every array writable and C-contiguous (copied only if
    it is not). numba compiles a kernel once per type of each argument, and a read-only array (a broadcast
    parameter, a row of one) is another type than a writable one, half a minute of CPU for each mix a caller
    happens to pass to the big kernels. :func:`fistage.simulation.run_inputs` makes its arrays writable; this
    holds :func:`integrate_many` to it for any other caller. The numbers are the same either way."""
    def ready(a):
        return not isinstance(a, np.ndarray) or (a.flags.writeable and a.flags.c_contiguous)
    return tuple(a if ready(a) else np.array(a, order="C") for a in args)


def integrate_many(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps, eps_bound, deps_bound,
                   A, C, B, E, gamma):
    """An ensemble: row m of P, y0, t_end, ts, atol, h0, hmax, eps_bound, deps_bound is trajectory m;
    ``i_eps``, ``i_deps`` are the indices of ε and ε̇ in the state (``System.index``). Returns (samples
    (m, len ts, n), status, steps (m, 2): accepted and rejected, time reached). Advanced in lanes
    (:func:`integrate_lanes`, with the vectorised exp and pow where they are libm's to the bit); bit for bit
    :func:`integrate_each`."""
    return integrate_lanes(*kernel_args(system, P, y0, t_end, ts, atol, rtol, h0, hmax, max_steps, i_eps, i_deps,
                                        eps_bound, deps_bound, A, C, B, E, gamma), vec4.exp_is_libm(),
                           vec4.pow_is_libm((STEP_POWER,)))


# --- Tangent vectors in lanes (Lyapunov exponents) ----------------------------------------------------------
#
# integrate_tangent_many is integrate_tangent (with δ in the step control, as fistage.lyapunov runs it) for
# every row of an ensemble, LANES pairs (x, δ) advanced together as the plain lanes advance x: the same work
# array V with more rows (δ, its stage points, its stages, the states' natural sizes), the same refill and
# compaction, and the step on fistage.vec4.F4. Every lane performs the operations of the one-trajectory loop
# (integrate with tangent=True, control_tangent=True) in the same order, so every number is bit for bit that
# of integrate_tangent. What it leaves out, beyond what the plain lanes leave out: the terms of J(stage
# point)·δ and of H·k = (J(y + η·k) − J(y − η·k))·δ/(2η) that multiply a structural zero of J or an entry
# that depends on the parameters only (whose difference is exactly 0). A running sum started at +0.0 is never
# −0.0, so adding such a ±0 term leaves it as it is; a δ that is not finite makes the step's δ_new not finite
# in either form, and the step is retried. The Jacobian at a stage point reuses a_z and ∂a_z/∂v of f there
# (one exponential, where the one-trajectory step takes two), and the renormalised δ_new is computed in the
# step, four lanes at a time, and kept if the step is accepted.

# rows of V after the plain lanes' _ROWS: δ at y, δ's stage points (then δ_new), δ_new/‖δ_new‖, the states'
# natural sizes, the δ stages kd (_SMAX × _NMAX), ‖δ_new‖
_OD = _ROWS
_ODS = _OD + _NMAX
_ODN = _ODS + _NMAX
_OSC = _ODN + _NMAX
_OKD = _OSC + _NMAX
_ONRM = _OKD + _SMAX * _NMAX
_TROWS = _ONRM + 1


@njit(cache=True, error_model="numpy")
def _tlane_start(system, q, lane, V, P, y0, d0, scale, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ, LASTREJ,
                 TRAJ, LOGS, ICP):
    """Pair ``q`` takes lane ``lane``: :func:`_lane_start` (``ts`` with no samples), then δ from ``d0``."""
    _lane_start(system, q, lane, V, P, y0, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
    for i in range(y0.shape[1]):
        V[_ix(_OD + i, lane)] = d0[q, i]
        V[_ix(_OSC + i, lane)] = scale[q, i]
    LOGS[lane] = 0.0
    ICP[lane] = 0


@njit(cache=True, error_model="numpy")
def _tlane_end(system, verdict, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0, status, steps, t_reached,
               log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ, LOGS, ICP):
    """:func:`_lane_end` for the pairs (x, δ): also Σ log‖δ‖ into ``log_sum``. Returns (next pair to start, lanes
    in use)."""
    q = TRAJ[lane]
    status[q], steps[q, 0], steps[q, 1], t_reached[q], log_sum[q] = verdict, ACC[lane], REJ[lane], T[lane], LOGS[lane]
    if nxt < y0.shape[0]:
        _tlane_start(system, nxt, lane, V, P, y0, d0, scale, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ,
                     LASTREJ, TRAJ, LOGS, ICP)
        return nxt + 1, w
    w -= 1
    LOGS[lane], ICP[lane] = LOGS[w], ICP[w]
    _lane_move(V, _TROWS, lane, w, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ)
    return nxt, w


@njit(cache=True, inline="always", error_model="numpy")
def _vfriction_entries(az, daz, z, s0, s1, s2, mass, damping):
    """The Jacobian's four entries that change with the state (:func:`fistage.kernels.jacobian`'s expressions, as
    :func:`_vfriction_rows` writes them at y), from a_z, ∂a_z/∂v and the bristle state z: (∂ż/∂v, ∂v̇/∂v, ∂v̇/∂z,
    ∂ż/∂z) of the mass the friction acts on, for the tangent lanes at any point."""
    azv = 1.0 - z * daz
    jvv = -(damping + s2 + s1 * azv) / mass
    jvz = -(s0 - s1 * az) / mass
    jzz = -az
    return azv, jvv, jvz, jzz


@njit(cache=True, inline="always", error_model="numpy")
def _vslope(V, o, x, k_exp, fast_exp):
    """a_z and ∂a_z/∂v at the velocity state ``x`` (:func:`fistage.kernels._friction`'s operations, four lanes at
    offset ``o``; exponentials of the first ``k_exp`` lanes)."""
    vr, vs = _ld(V, _OP + kernels.VR, o), _ld(V, _OP + kernels.VS, o)
    arg = -(((x + vr) / vs) * ((x + vr) / vs))
    ex = vec4.vexp_fma(arg, k_exp) if fast_exp else vec4.vexp(arg, k_exp)
    v = x + vr
    fc, s0 = _ld(V, _OP + kernels.FC, o), _ld(V, _OP + kernels.S0, o)
    fk = fc + (_ld(V, _OP + kernels.FS, o) - fc) * ex
    g = fk / s0
    az = abs(v) / g
    daz = vec4.sign(v) * (g * (vs * vs) + 2.0 * v * v * (g - fc / s0)) / (g * g * (vs * vs))
    return az, daz


@njit(cache=True, inline="always", error_model="numpy")
def _vcsum(V, C, st, i, o):
    """Σ_j c_ij·kd_j of component i (from +0.0), four lanes at offset o."""
    acc = vec4.splat(0.0)
    for j in range(st):
        acc = acc + C[st, j] * _ld(V, _OKD + j * _NMAX + i, o)
    return acc


@njit(cache=True, inline="always", error_model="numpy")
def _vtangent_stage(system, V, C, n, st, nl, w, fast_exp):
    """δ's part of stage ``st`` of lanes 0…nl−1 (:func:`rosenbrock_step` with ``tangent``), its state stage
    k_st already in rows _OK + st·_NMAX and, for st > 0, a_z and ∂a_z/∂v at the state's stage point in rows
    _OAZ1, _ODAZ1: rd = Σ_j (c_ij/h)·kd_j + J(stage point)·(δ's stage point) + H·k_st into rows _OR, then
    solved with the state's W into rows _OKD + st·_NMAX."""
    ods = _OD if st == 0 else _ODS               # δ's stage point: δ itself at stage 0
    iv = 2 if system == kernels.ALPHA else 4     # the velocity the friction sees, and z after it
    iz = iv + 1
    for o in range(0, nl, 4):
        s0, s1, s2 = _ld(V, _OP + kernels.S0, o), _ld(V, _OP + kernels.S1, o), _ld(V, _OP + kernels.S2, o)
        if system == kernels.ALPHA:
            mass, damping = _ld(V, _OP + kernels.MT, o) + _ld(V, _OP + kernels.MB, o), _ld(V, _OP + kernels.KD, o)
            rv, rz = A22, A32
        else:
            mass, damping = _ld(V, _OP + kernels.MB, o), _ld(V, _OP + kernels.CFI, o)
            rv, rz = B44, B54
        # the friction entries of J at the stage point: J's own at stage 0 (the one W is made of)
        if st == 0:
            azv, jvv = _ld(V, _OJ + rz, o), _ld(V, _OJ + rv, o)
            jvz, jzz = _ld(V, _OJ + rv + 1, o), _ld(V, _OJ + rz + 1, o)
        else:
            azv, jvv, jvz, jzz = _vfriction_entries(_ld(V, _OAZ1, o), _ld(V, _ODAZ1, o), _ld(V, _OYN + iz, o), s0, s1,
                                                    s2, mass, damping)
        # J(stage point)·(δ's stage point), row by row over J's entries that are not structural zeros, each
        # sum from +0.0 as the one-trajectory loop's
        ki = _ld(V, _OP + kernels.KI, o)
        d0_, d1_, d2_, d3_ = _ld(V, ods, o), _ld(V, ods + 1, o), _ld(V, ods + 2, o), _ld(V, ods + 3, o)
        zero = vec4.splat(0.0)
        if system == kernels.ALPHA:
            jd0 = zero + ki * d1_
            jd1 = zero + d2_
            jd2 = (zero + _ld(V, _OJ + A20, o) * d0_ + _ld(V, _OJ + A21, o) * d1_ + jvv * d2_) + jvz * d3_
            jd3 = zero + azv * d2_ + jzz * d3_
            jd4, jd5 = jd3, jd3                  # (no such rows)
        else:
            d4_, d5_ = _ld(V, ods + 4, o), _ld(V, ods + 5, o)
            jd0 = zero + ki * d1_
            jd1 = zero + d3_
            jd2 = zero + d4_
            jd3 = (zero + _ld(V, _OJ + B30, o) * d0_ + _ld(V, _OJ + B31, o) * d1_ + _ld(V, _OJ + B32, o) * d2_
                   + _ld(V, _OJ + B33, o) * d3_ + _ld(V, _OJ + B34, o) * d4_)
            jd4 = (zero + _ld(V, _OJ + B41, o) * d1_ + _ld(V, _OJ + B42, o) * d2_ + _ld(V, _OJ + B43, o) * d3_
                   + jvv * d4_ + jvz * d5_)
            jd5 = zero + azv * d4_ + jzz * d5_
        h = _ld(V, _OH, o)                       # + Σ_j (c_ij/h)·kd_j
        _st(V, _OR, o, _vcsum(V, C, st, 0, o) / h + jd0)
        _st(V, _OR + 1, o, _vcsum(V, C, st, 1, o) / h + jd1)
        _st(V, _OR + 2, o, _vcsum(V, C, st, 2, o) / h + jd2)
        _st(V, _OR + 3, o, _vcsum(V, C, st, 3, o) / h + jd3)
        if system != kernels.ALPHA:
            _st(V, _OR + 4, o, _vcsum(V, C, st, 4, o) / h + jd4)
            _st(V, _OR + 5, o, _vcsum(V, C, st, 5, o) / h + jd5)
        # + H·k_st, η = 1e-6 over k_st's largest component in natural units (where it is > 0): only the two
        # friction rows of J change along k_st
        big = vec4.splat(0.0)
        for i in range(n):
            big = vec4.vmax(big, abs(_ld(V, _OK + st * _NMAX + i, o)) / _ld(V, _OSC + i, o))
        eps = 1e-6 / big
        kv, kz = _ld(V, _OK + st * _NMAX + iv, o), _ld(V, _OK + st * _NMAX + iz, o)
        yv, yz = _ld(V, _OY + iv, o), _ld(V, _OY + iz, o)
        k_exp = min(4, w - o)
        xp, zp = yv + eps * kv, yz + eps * kz
        az, daz = _vslope(V, o, xp, k_exp, fast_exp)
        azv_p, jvv_p, jvz_p, jzz_p = _vfriction_entries(az, daz, zp, s0, s1, s2, mass, damping)
        xm, zm = yv - eps * kv, yz - eps * kz
        az, daz = _vslope(V, o, xm, k_exp, fast_exp)
        azv_m, jvv_m, jvz_m, jzz_m = _vfriction_entries(az, daz, zm, s0, s1, s2, mass, damping)
        dv, dz = _ld(V, _OD + iv, o), _ld(V, _OD + iz, o)
        hv = zero + (jvv_p - jvv_m) * dv + (jvz_p - jvz_m) * dz
        hz = zero + (azv_p - azv_m) * dv + (jzz_p - jzz_m) * dz
        rv_, rz_ = _ld(V, _OR + iv, o), _ld(V, _OR + iz, o)
        _st(V, _OR + iv, o, vec4.where_gt(big, zero, rv_ + hv / (2.0 * eps), rv_))
        _st(V, _OR + iz, o, vec4.where_gt(big, zero, rz_ + hz / (2.0 * eps), rz_))
    _vsolve(system, V, nl)
    for i in range(n):
        for o in range(0, nl, 4):
            _st(V, _OKD + st * _NMAX + i, o, _ld(V, _OR + i, o))


@njit(cache=True, inline="always", error_model="numpy")
def _vtstep(system, V, A, C, B, E, gamma, rtol, n, s, chain, last, unit_error, nl, w, fast_exp, fast_pow):
    """:func:`_vstep` of the pairs (x, δ), δ in the error norm: W, the stages of x and δ, y_new (rows _OYN),
    δ_new (rows _ODS), δ_new/‖δ_new‖ (rows _ODN) and ‖δ_new‖ (row _ONRM), the error norm over the 2n components
    (rows _OERR, and its step_power in rows _OPOW with ``fast_pow``) and f(y_new) (rows _OF1)."""
    _vfactor(system, V, gamma, nl)
    for st in range(s):
        if st == 0:
            for i in range(n):
                for o in range(0, nl, 4):
                    _st(V, _OR + i, o, _ld(V, _OF0 + i, o))
        else:
            for i in range(n):
                for o in range(0, nl, 4):
                    if chain[st]:              # the previous stage points + k_{i−1}, kd_{i−1}
                        acc = _ld(V, _OYN + i, o) + _ld(V, _OK + (st - 1) * _NMAX + i, o)
                        accd = _ld(V, _ODS + i, o) + _ld(V, _OKD + (st - 1) * _NMAX + i, o)
                    else:                      # y + Σ_j a_ij·k_j, δ + Σ_j a_ij·kd_j
                        acc = _ld(V, _OY + i, o)
                        accd = _ld(V, _OD + i, o)
                        for j in range(st):
                            acc = acc + A[st, j] * _ld(V, _OK + j * _NMAX + i, o)
                            accd = accd + A[st, j] * _ld(V, _OKD + j * _NMAX + i, o)
                    _st(V, _OYN + i, o, acc)
                    _st(V, _ODS + i, o, accd)
            _vrhs(system, V, _OYN, _OR, True, nl, w, fast_exp)    # f and a_z, ∂a_z/∂v at the stage point
            for i in range(n):                 # + Σ_j (c_ij/h)·k_j
                for o in range(0, nl, 4):
                    acc = vec4.splat(0.0)
                    for j in range(st):
                        acc = acc + C[st, j] * _ld(V, _OK + j * _NMAX + i, o)
                    _st(V, _OR + i, o, _ld(V, _OR + i, o) + acc / _ld(V, _OH, o))
        _vsolve(system, V, nl)
        for i in range(n):
            for o in range(0, nl, 4):
                _st(V, _OK + st * _NMAX + i, o, _ld(V, _OR + i, o))
        _vtangent_stage(system, V, C, n, st, nl, w, fast_exp)
    for o in range(0, nl, 4):
        err = vec4.splat(0.0)
        for i in range(n):
            ks = _OK + (s - 1) * _NMAX + i
            kds = _OKD + (s - 1) * _NMAX + i
            if last:                           # y_new, δ_new: the last stage points + k_s, kd_s
                yn = _ld(V, _OYN + i, o) + _ld(V, ks, o)
                dn = _ld(V, _ODS + i, o) + _ld(V, kds, o)
            else:
                yn = _ld(V, _OY + i, o)
                dn = _ld(V, _OD + i, o)
                for j in range(s):
                    yn = yn + B[j] * _ld(V, _OK + j * _NMAX + i, o)
                    dn = dn + B[j] * _ld(V, _OKD + j * _NMAX + i, o)
            _st(V, _OYN + i, o, yn)
            _st(V, _ODS + i, o, dn)
            if unit_error:                     # the error estimates: k_s, kd_s
                est, estd = _ld(V, ks, o), _ld(V, kds, o)
            else:
                est, estd = vec4.splat(0.0), vec4.splat(0.0)
                for j in range(s):
                    est = est + E[j] * _ld(V, _OK + j * _NMAX + i, o)
                    estd = estd + E[j] * _ld(V, _OKD + j * _NMAX + i, o)
            atol = _ld(V, _OATOL + i, o)
            q = est / (atol + rtol * vec4.vmax(abs(_ld(V, _OY + i, o)), abs(yn)))
            err = err + q * q
            q = estd / (atol + rtol * vec4.vmax(abs(_ld(V, _OD + i, o)), abs(dn)))
            err = err + q * q
        err = vec4.vsqrt(err / (2 * n))
        _st(V, _OERR, o, err)
        if fast_pow:                           # err^{−1/4} (read only where err > 0)
            _st(V, _OPOW, o, vec4.vpow_fma(err, STEP_POWER, min(4, w - o)))
        norm = vec4.splat(0.0)                 # ‖δ_new‖ in the states' natural units, and δ_new renormalised
        for i in range(n):
            q = _ld(V, _ODS + i, o) / _ld(V, _OSC + i, o)
            norm = norm + q * q
        norm = vec4.vsqrt(norm)
        _st(V, _ONRM, o, norm)
        for i in range(n):
            _st(V, _ODN + i, o, _ld(V, _ODS + i, o) / norm)
    _vrhs(system, V, _OYN, _OF1, True, nl, w, fast_exp)   # f(y_new), a_z at y_new: used if accepted


@njit(cache=True, _nrt=False, error_model="numpy")
def _integrate_tangent_lanes(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps,
                             i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma, status, steps, t_reached,
                             log_sum, running, chain, last, unit_error, fast_exp, fast_pow, ts, out, V, T, HMIN, ISAMP,
                             ACC, REJ, LASTREJ, TRAJ, LOGS, ICP):
    """The loop of :func:`integrate` with a tangent vector (δ in the step control), in lanes: the plain lanes'
    loop (:func:`_integrate_lanes`) with, after an accepted step, Benettin's renormalisation, Σ log‖δ‖ past the
    transient and the running estimates at the checkpoints. ``ts``, ``out`` hold no samples."""
    m, n = y0.shape
    s = B.shape[0]
    ncp = checkpoints.shape[1]
    nxt = 0
    w = min(LANES, m)
    for lane in range(w):
        _tlane_start(system, nxt, lane, V, P, y0, d0, scale, atol, t_end, ts, out, h0, T, HMIN, ISAMP, ACC, REJ,
                     LASTREJ, TRAJ, LOGS, ICP)
        nxt += 1
    while w > 0:
        for lane in range(w - 1, -1, -1):
            while lane < w:
                q = TRAJ[lane]
                if not T[lane] < t_end[q]:
                    verdict = FINISHED
                elif ACC[lane] + REJ[lane] >= max_steps:
                    verdict = BUDGET
                else:
                    if T[lane] + V[_ix(_OH, lane)] > t_end[q]:
                        V[_ix(_OH, lane)] = t_end[q] - T[lane]
                    break
                nxt, w = _tlane_end(system, verdict, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0,
                                    status, steps, t_reached, log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ, LOGS,
                                    ICP)
        if w == 0:
            break
        vpow = fast_pow and w > 1
        _vtstep(system, V, A, C, B, E, gamma, rtol, n, s, chain, last, unit_error, LANES if w > LANES // 2 else 4, w,
                fast_exp, vpow)
        for lane in range(w - 1, -1, -1):
            q = TRAJ[lane]
            h = V[_ix(_OH, lane)]
            det, d = V[_ix(_OW + _WDET, lane)], V[_ix(_OW + _WD, lane)]
            if det == 0.0 or not np.isfinite(det) or not np.isfinite(d):
                nxt, w = _tlane_end(system, NOT_FINITE, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0,
                                    status, steps, t_reached, log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ, LOGS,
                                    ICP)
                continue
            finite = True
            for i in range(n):
                if not np.isfinite(V[_ix(_OYN + i, lane)]) or not np.isfinite(V[_ix(_ODS + i, lane)]):
                    finite = False
            err = V[_ix(_OERR, lane)]
            verdict, h_next = control_power(err, V[_ix(_OPOW, lane)] if vpow else step_power(err), finite, h,
                                            HMIN[lane], hmax[q], LASTREJ[lane])
            if verdict != ACCEPT:
                REJ[lane] += 1
                LASTREJ[lane] = True
                V[_ix(_OH, lane)] = h_next
                if verdict != RETRY:
                    nxt, w = _tlane_end(system, verdict, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0,
                                        status, steps, t_reached, log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ,
                                        LOGS, ICP)
                continue
            t = T[lane] + h
            T[lane] = t
            for i in range(n):
                V[_ix(_OY + i, lane)] = V[_ix(_OYN + i, lane)]
                V[_ix(_OF0 + i, lane)] = V[_ix(_OF1 + i, lane)]
            V[_ix(_OAZ0, lane)], V[_ix(_ODAZ0, lane)] = V[_ix(_OAZ1, lane)], V[_ix(_ODAZ1, lane)]
            ACC[lane] += 1
            V[_ix(_OH, lane)] = h_next
            LASTREJ[lane] = False
            norm = V[_ix(_ONRM, lane)]
            if norm == 0.0 or not np.isfinite(norm):
                nxt, w = _tlane_end(system, NOT_FINITE, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0,
                                    status, steps, t_reached, log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ, LOGS,
                                    ICP)
                continue
            for i in range(n):
                V[_ix(_OD + i, lane)] = V[_ix(_ODN + i, lane)]      # renormalise (Benettin)
            if t > t_transient[q]:
                LOGS[lane] += np.log(norm)
            icp = ICP[lane]
            while icp < ncp and checkpoints[q, icp] <= t:
                running[q, icp] = LOGS[lane] / max(t - t_transient[q], 1e-300)
                icp += 1
            ICP[lane] = icp
            if abs(V[_ix(_OY + i_eps, lane)]) > eps_bound[q] or abs(V[_ix(_OY + i_deps, lane)]) > deps_bound[q]:
                nxt, w = _tlane_end(system, DIVERGED, lane, nxt, w, V, P, y0, d0, scale, atol, t_end, ts, out, h0,
                                    status, steps, t_reached, log_sum, T, HMIN, ISAMP, ACC, REJ, LASTREJ, TRAJ, LOGS,
                                    ICP)


@njit(cache=True)
def integrate_tangent_lanes(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps,
                            i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma, fast_exp=False,
                            fast_pow=False):
    """:func:`integrate_tangent` with δ in the step control for every row (row m of P, y0, d0, scale,
    t_transient, t_end, atol, h0, hmax, eps_bound, deps_bound, checkpoints is pair m), :data:`LANES` pairs
    advanced together, without samples of x; ``fast_exp``, ``fast_pow`` as for :func:`integrate_lanes`.
    Returns (status, steps (m, 2): accepted and rejected, time reached, Σ log‖δ‖ past the transient, running
    estimates (m, checkpoints)), bit for bit those of :func:`integrate_tangent` row by row."""
    m, n = y0.shape
    s = B.shape[0]
    status = np.empty(m, np.int64)
    steps = np.empty((m, 2), np.int64)
    t_reached = np.empty(m)
    log_sum = np.empty(m)
    running = np.full(checkpoints.shape, np.nan)
    if n > _NMAX or s > _SMAX or P.shape[1] != kernels.N_PARAMS:
        raise ValueError("integrate_tangent_lanes: too many states or stages for a lane")
    chain, last, unit_error = shortcuts(A, B, E)
    L = LANES
    _integrate_tangent_lanes(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps,
                             i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma, status, steps, t_reached,
                             log_sum, running, chain, last, unit_error, fast_exp, fast_pow, np.empty((m, 0)),
                             np.empty((m, 0, n)), np.zeros(_TROWS * L), np.zeros(L), np.zeros(L),
                             np.zeros(L, np.int64), np.zeros(L, np.int64), np.zeros(L, np.int64),
                             np.zeros(L, np.bool_), np.full(L, -1, np.int64), np.zeros(L), np.zeros(L, np.int64))
    return status, steps, t_reached, log_sum, running


def integrate_tangent_many(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps,
                           i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma):
    """:func:`integrate_tangent` (δ in the step control) for every row, in lanes (:func:`integrate_tangent_lanes`,
    with the vectorised exp and pow where they are libm's to the bit): (status, steps, time reached, Σ log‖δ‖,
    running estimates), bit for bit :func:`integrate_tangent_each`."""
    return integrate_tangent_lanes(*kernel_args(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax,
                                                max_steps, i_eps, i_deps, eps_bound, deps_bound, checkpoints, A, C,
                                                B, E, gamma), vec4.exp_is_libm(), vec4.pow_is_libm((STEP_POWER,)))


def integrate_tangent_each(system, P, y0, d0, scale, t_transient, t_end, atol, rtol, h0, hmax, max_steps, i_eps,
                           i_deps, eps_bound, deps_bound, checkpoints, A, C, B, E, gamma):
    """:func:`integrate_tangent_many`'s results one row after the other: :func:`integrate_tangent` per row (the
    loop :func:`fistage.lyapunov.largest_exponent` ran before the lanes), the reference the lanes are tested
    against."""
    m = y0.shape[0]
    status = np.empty(m, np.int64)
    steps = np.empty((m, 2), np.int64)
    t_reached, log_sum = np.empty(m), np.empty(m)
    running = np.full(np.shape(checkpoints), np.nan)
    no_samples, no_out = np.empty(0), np.empty((0, y0.shape[1]))
    for r in range(m):
        status[r], steps[r, 0], steps[r, 1], t_reached[r], log_sum[r], running[r] = integrate_tangent(
            system, P[r], y0[r], d0[r], scale[r], t_transient[r], t_end[r], no_samples, no_out, atol[r], rtol, h0[r],
            hmax[r], max_steps, i_eps, i_deps, eps_bound[r], deps_bound[r], checkpoints[r], A, C, B, E, gamma, True)
    return status, steps, t_reached, log_sum, running
