"""Limit-cycle branches by shooting continuation, with Floquet multipliers (beyond the paper).

A periodic orbit of System α or β (PID, or PD with k_i = 0) at a parameter μ is a zero of the
single-shooting system in the unknowns (x0, T, μ)::

    r(x0, T, μ) = x(T; x0, μ) − x0 = 0                      (n equations: the orbit closes)
    x0[ε̇] − ε̇⋆ = 0                                          (phase: a Poincaré section through the
                                                              equilibrium's value of ε̇, i.e. ε̇ = 0)
    ⟨u − u_pred, t⟩ = 0                                      (pseudo-arclength, u = (x0, T, μ) scaled)

with x(t; x0, μ) the project's stiff integrator (RODAS4 by default, :func:`fistage.integrator.flow`)
and μ the log of the continued parameter (log scale) or the parameter over its size (lin scale).
The unknowns are scaled by the states' natural sizes (:func:`fistage.systems.state_scales`: f_f,0/k_p
for ε, |v_r| for velocities, …), T by the Hopf period. Under PD (k_i = 0) the integral state ε_i is
constant (ε̇_i = k_i·ε = 0) and is held at its equilibrium value 0; its structural multiplier 1 is
left out, so n − 1 multipliers are reported.

Newton's method on this system needs its Jacobian [[M − I, f(x(T)), ∂x(T)/∂μ], [e_ε̇ᵀ, 0, 0], [tᵀ]]:
the monodromy matrix M = Φ(T) = ∂x(T)/∂x0 comes from n propagations of the variational equations
δ̇ = J(x)·δ by the same Rosenbrock steps as the state (internal differentiation of the discrete
flow); ∂x(T)/∂μ from a forward difference. The tangent t of the branch is the null vector of the
first n + 1 rows (oriented along the previous one); the step Δs of the predictor u + Δs·t is grown
after an easy correction and halved after a failed one.

A branch starts at a Hopf point μ_H of the equilibrium along μ (the first sign change of
:func:`fistage.stability.margin` in the range, by bisection with :func:`scipy.optimize.brentq`) with
period 2π/ω and the critical eigenvector v (J v = iω v) as the first tangent: x0 = x⋆ + a·Re(v·e^{iθ}),
θ putting x0 on the section with ε̇ increasing.

The Floquet multipliers are the eigenvalues of M; the trivial one (eigenvector along f(x0), exactly 1
for an exact orbit) is stored first, the others by decreasing modulus. A cycle is stable when every
nontrivial |m| < 1. Along the branch, test functions are watched between consecutive points, and a
sign change is located by the secant method (Illinois) on the arclength from the previous point,
each trial point corrected onto the branch:

* fold of cycles — the μ-component of the tangent;
* period doubling — Π (1 + m) over the nontrivial multipliers (a real one through −1);
* torus (Neimark–Sacker) — Π_{i<j} (m_i·m_j − 1) over the nontrivial multipliers, kept when a complex
  pair sits on |m| = 1 there (otherwise a neutral saddle, not a bifurcation);
* onset of sticking — min_t v(t) over the orbit, v = ε̇ + v_r (α) or ε̇_b + v_r (β), the relative
  sliding velocity: the cycle first reaches v = 0, where the friction law (|v| in a_z) is non-smooth.

Past the onset of sticking the continuation goes on with the same (non-smooth) vector field, and its
points are flagged (``sticking``). The vector field stays continuous at v = 0 (only its Jacobian
jumps), so where the orbit crosses v = 0 transversally the saltation matrix is the identity and the
variational equations still give the monodromy matrix; at the onset itself the orbit grazes v = 0
(a grazing bifurcation of a piecewise-smooth flow) and there the multipliers lose their meaning as
stability predictors. Past it the integrator's error control works across the kinks (order
reduction, rejected steps): the trivial multiplier's distance from 1 (stored, ``trivial_error``)
measures how far the computed orbit and M can still be trusted. ``past_sticking="stop"`` ends the
branch at the onset instead.

After a period doubling the cascade can be followed (``doublings``: how many levels). A doubled branch is
sought at the period doublings where a branch's cycle loses stability (:func:`losses`), in branch order
(:func:`switch`): unknowns (x0, 2T, μ) at the located point, the predictor along the eigenvector w of the
multiplier −1 (moved onto the section along f(x0), which keeps it in the null space of M² − I). At a period
doubling two branches of the 2T system cross: the doubled cycle, which leaves along w, and the old cycle
traversed twice, which leaves along the old branch's tangent t_p. The first corrector therefore works in the
hyperplane normal to w orthogonalised against t_p, which does not cut the old cycle traversed twice (to first
order); and a first orbit that closes after half its period (‖x(T/2) − x0‖ ≤ :data:`DOUBLE_COVER`, scaled) is
refused as the old cycle traversed twice.

The cascade is the chain of branches that keeps doubling (:func:`cascade`): from the last level (at first the
Hopf branch) the losses are tried in order, and the first whose doubled branch loses stability at a period
doubling of its own is the next level, from which the search goes on. A switch that fails (Newton does not
converge, or only the old cycle twice is found) is passed over; a doubled branch without a loss of its own (a
period-2 "bubble" that closes back onto its parent, or a branch that ends before it doubles again) is kept as a
side branch (``cascade`` False, named ``<name>-pd<level>-side<j>``) and the parent's next loss is tried.
At the deepest level asked for no further doubling is sought, so there the first doubled branch found is the
level. When no loss of a level gives a next one, the cascade ends there. Every attempt and its outcome is kept
(:attr:`Branch.switches`). Along k_i (Fig. 23 (a)) the period doublings in the grazing region just past the
onset of sticking either fail to switch or give a bubble (a period-2 window, also in Fig. 24's orbit
diagram), and the cascade goes on from the period-1 cycle's last loss of stability.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from . import integrator, kernels, stability
from .params import Params, names
from .simulation import SolverOptions, check_numbers
from .systems import System, state_scales

#: Kinds of special points along a branch.
HOPF, FOLD, PERIOD_DOUBLING, TORUS, STICKING = "hopf", "fold", "period_doubling", "torus", "sticking"
KINDS = (HOPF, FOLD, PERIOD_DOUBLING, TORUS, STICKING)
#: How a branch ended.
ENDS = ("left the range", "max_points", "step underflow", "onset of sticking (past_sticking=stop)")
#: The step in μ of the central difference ∂x(T)/∂μ (μ is O(1): ln of the parameter, or it over its size).
DMU = 1e-4
#: A doubled branch's point that closes after half its period to within this (scaled) is its parent twice.
DOUBLE_COVER = 1e-5


@dataclass(frozen=True)
class CycleOptions:
    """The settings of one continuation; :meth:`check` raises ``ValueError("<field>: …")``."""

    #: the continued parameter (a Params field, e.g. ki or kd)
    parameter: str = "ki"
    #: the range followed, in the parameter's units; the Hopf point is the first sign change of the
    #: margin scanning from ``start`` toward ``stop``
    start: float = 1.0e6
    stop: float = 1.0e7
    #: μ = ln(value) (log) or value / max(|start|, |stop|) (lin)
    scale: str = "log"
    #: first, smallest and largest arclength step (scaled unknowns)
    ds: float = 0.02
    ds_min: float = 1e-5
    ds_max: float = 0.1
    #: Newton: converged when the scaled correction and residual are below this
    tol: float = 1e-8
    #: Newton iterations before a step counts as failed (and is halved)
    max_newton: int = 7
    #: points per branch (the Hopf point or the doubling point included)
    max_points: int = 200
    #: integrator tolerances (relative; absolute relative to the states' natural sizes)
    rtol: float = 1e-10
    atol: float = 1e-10
    #: orbit samples per period for amplitudes and the minimum sliding speed
    samples: int = 2000
    #: a located special point: arclength to this relative precision of the step
    locate_tol: float = 1e-4
    #: period doublings to follow onto the doubled branch (0: none)
    doublings: int = 0
    #: past the onset of sticking: continue (flagged) or stop
    past_sticking: str = "continue"
    #: the first predictor step off a Hopf or period-doubling point, in scaled amplitude
    start_amplitude: float = 0.01

    def check(self) -> None:
        if self.parameter not in names() or self.parameter in ("uk", "uc", "ut", "ub"):
            raise ValueError(f"parameter: must be a parameter of the model other than a design scaling "
                             f"(got {self.parameter!r})")
        check_numbers(self, skip=("parameter", "scale", "past_sticking"))
        if self.scale not in ("lin", "log"):
            raise ValueError(f"scale: must be 'lin' or 'log' (got {self.scale!r})")
        if self.past_sticking not in ("continue", "stop"):
            raise ValueError(f"past_sticking: must be 'continue' or 'stop' (got {self.past_sticking!r})")
        if self.start == self.stop:
            raise ValueError(f"stop: must differ from start (both {self.start})")
        if self.scale == "log" and not (self.start > 0 and self.stop > 0):
            raise ValueError(f"start: a log scale needs start, stop > 0 (got {self.start}, {self.stop})")
        for name, ok, rule in _RULES:
            if not ok(getattr(self, name)):
                raise ValueError(f"{name}: must be {rule} (got {getattr(self, name)})")
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ValueError(f"ds: must be in [ds_min, ds_max] = [{self.ds_min}, {self.ds_max}] (got {self.ds})")
        for name in ("max_newton", "max_points", "samples", "doublings"):
            if getattr(self, name) != int(getattr(self, name)):
                raise ValueError(f"{name}: must be a whole number (got {getattr(self, name)})")


_RULES = (
    ("ds", lambda v: v > 0, "> 0"), ("ds_min", lambda v: v > 0, "> 0"), ("ds_max", lambda v: v > 0, "> 0"),
    ("tol", lambda v: 0 < v < 1e-2, "in (0, 1e-2)"), ("max_newton", lambda v: v >= 2, "≥ 2"),
    ("max_points", lambda v: v >= 2, "≥ 2"), ("rtol", lambda v: 0 < v < 1e-3, "in (0, 1e-3)"),
    ("atol", lambda v: v > 0, "> 0"), ("samples", lambda v: v >= 16, "≥ 16"),
    ("locate_tol", lambda v: 0 < v < 0.5, "in (0, 0.5)"), ("doublings", lambda v: 0 <= v <= 8, "in [0, 8]"),
    ("start_amplitude", lambda v: 0 < v < 1, "in (0, 1)"),
)


@dataclass
class Orbit:
    """A corrected point of a branch: unknowns, the monodromy matrix, and what is stored of it."""

    u: np.ndarray                 # scaled unknowns (x0 free, T/T_ref, μ)
    value: float                  # the parameter (its units)
    period: float                 # s
    x0: np.ndarray                # full state on the section
    samples: np.ndarray           # (samples, n) over one period
    monodromy: np.ndarray         # M (free × free), physical units
    multipliers: np.ndarray       # complex, the trivial one first, then by decreasing modulus
    eigvecs: np.ndarray           # matching eigenvectors of the scaled M
    amplitudes: dict              # state → (max − min)/2 over the orbit
    min_v: float                  # min_t v(t), signed (m/s)
    min_speed: float              # min_t |v(t)| (m/s)
    iterations: int
    tangent: np.ndarray | None = None

    @property
    def nontrivial(self) -> np.ndarray:
        return self.multipliers[1:]

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.nontrivial) < 1.0))

    @property
    def trivial_error(self) -> float:
        return float(abs(self.multipliers[0] - 1.0))


@dataclass
class Special:
    kind: str
    value: float
    period: float
    amplitude: float              # of ε̇ (m/s)
    multiplier: complex           # the critical multiplier (NaN for a Hopf point or sticking)
    index: int                    # where it sits: between branch points index − 1 and index
    orbit: Orbit | None = None


@dataclass
class Branch:
    name: str
    system: str
    parameter: str
    points: list = field(default_factory=list)       # Orbit
    special: list = field(default_factory=list)      # Special
    end: str = ""
    origin: str = ""                                  # "hopf" or "period_doubling of <branch>"
    level: int = 0                                    # period doublings from the Hopf branch (period ≈ 2^level T)
    half_closure: float = math.nan                    # of a doubled branch's first orbit: ‖x(T/2) − x0‖ (scaled)
    switches: list = field(default_factory=list)     # (value, outcome) of each attempt to switch to a doubled branch
    cascade: bool = True                              # a level of the cascade (False: a side branch, see cascade())


class ContinuationError(ValueError):
    """The continuation cannot start (no Hopf point in the range, or the first orbit does not converge)."""


class _Problem:
    """The shooting system of one branch: fixed parameters, scales, the integrator's inputs."""

    def __init__(self, system: System, p: Params, o: CycleOptions, solver: SolverOptions, t_ref: float):
        self.system, self.p, self.o = system, p, o
        self.sid = kernels.SYSTEM_ID[system.name]
        self.pid = float(np.asarray(p.ki)) != 0.0
        n = system.n
        self.free = np.arange(n) if self.pid else np.arange(1, n)    # PD: ε_i stays at 0
        self.scale_all = np.asarray(state_scales(system, p), float)
        self.scale = self.scale_all[self.free]
        self.i_sec = system.index("deps")
        self.k_sec = int(np.flatnonzero(self.free == self.i_sec)[0])
        self.i_v = system.index(system.velocity_state())
        self.t_ref = t_ref
        self.ref = max(abs(o.start), abs(o.stop))
        tab = integrator.METHODS[solver.method]
        self.tableau = tab.arrays() + (tab.gamma,)
        self.solver = solver
        self.atol = np.ascontiguousarray(o.atol * self.scale_all)
        ie, ide = system.index("eps"), system.index("deps")
        self.i_eps, self.i_deps = ie, ide
        self.bounds = (solver.divergence * self.scale_all[ie], solver.divergence * self.scale_all[ide])

    # -- the parameter ---------------------------------------------------------------------------------
    def mu(self, value: float) -> float:
        return math.log(value) if self.o.scale == "log" else value / self.ref

    def value(self, mu: float) -> float:
        return math.exp(mu) if self.o.scale == "log" else mu * self.ref

    def params(self, mu: float) -> Params:
        return self.p.replace(**{self.o.parameter: self.value(mu)})

    def packed(self, mu: float) -> np.ndarray:
        return np.ascontiguousarray(kernels.pack(self.params(mu)), dtype=float)

    # -- unknowns ----------------------------------------------------------------------------------------
    def unpack(self, u):
        """(x0 full, T, μ) from the scaled unknowns."""
        q = self.params(u[-1])
        x0 = np.asarray(self.system.equilibrium(q, pid=self.pid), float).copy()
        x0[self.free] = u[:-2] * self.scale
        return x0, u[-2] * self.t_ref, u[-1]

    def pack_u(self, x0, T, mu):
        return np.concatenate([x0[self.free] / self.scale, [T / self.t_ref, mu]])

    # -- the flow -------------------------------------------------------------------------------------------
    def flow(self, x0, T, mu, tangent: bool, samples: int = 0):
        """x(T), M = ∂x(T)/∂x0 on the free states (physical units) or None, and orbit samples."""
        P = self.packed(mu)
        ts = np.linspace(0.0, T, samples) if samples else np.empty(0)
        out = np.empty((samples, self.system.n))
        D0 = np.zeros((self.system.n, len(self.free) if tangent else 0))
        for j, i in enumerate(self.free if tangent else ()):
            D0[i, j] = self.scale_all[i]
        s = self.solver
        st, _, _, y_end, phi = integrator.flow(
            self.sid, P, np.ascontiguousarray(x0, float), float(T), ts, out, self.atol, float(self.o.rtol),
            min(s.h0, T), T / 50.0, int(s.max_steps), self.i_eps, self.i_deps, self.bounds[0], self.bounds[1],
            D0, np.ascontiguousarray(self.scale_all), *self.tableau)
        if st != integrator.FINISHED:
            return None, None, None
        M = None
        if tangent:
            M = phi[np.ix_(self.free, range(len(self.free)))] / self.scale_all[self.free][None, :]
        return y_end, M, out

    def rhs(self, x, mu):
        out = np.empty(self.system.n)
        kernels.rhs(self.sid, np.ascontiguousarray(x, float), self.packed(mu), out)
        return out

    # -- Newton ----------------------------------------------------------------------------------------------
    def residual_jacobian(self, u, samples: int = 0):
        """The first n_free + 1 rows (closure, phase), their Jacobian in u and M (with ``samples``, also the
        orbit sampled over the period), or None if a run failed."""
        x0, T, mu = self.unpack(u)
        y_end, M, xs = self.flow(x0, T, mu, True, samples)
        if y_end is None:
            return None
        nf = len(self.free)
        S = self.scale
        F = np.empty(nf + 1)
        F[:nf] = (y_end[self.free] - x0[self.free]) / S
        F[nf] = x0[self.i_sec] / S[self.k_sec]
        G = np.zeros((nf + 1, nf + 2))
        G[:nf, :nf] = (M * S[None, :]) / S[:, None] - np.eye(nf)
        G[:nf, nf] = self.rhs(y_end, mu)[self.free] * self.t_ref / S
        # ∂x(T)/∂μ by a central difference, wide enough (DMU) that the integration error (≈ rtol, larger past
        # the onset of sticking, where the kinks of |v| cost accuracy) stays small against it
        ends = []
        for sign in (1.0, -1.0):
            x0b, _, _ = self.unpack(np.concatenate([u[:-1], [mu + sign * DMU]]))
            yb, _, _ = self.flow(x0b, T, mu + sign * DMU, False)
            if yb is None:
                return None
            ends.append(yb[self.free])
        G[:nf, nf + 1] = (ends[0] - ends[1]) / S / (2 * DMU)
        G[nf, self.k_sec] = 1.0
        return (F, G, M, xs) if samples else (F, G, M)

    def correct(self, u_pred, t, radius: float):
        """Newton on the closure, the phase and ⟨u − u_pred, t⟩ = 0, then the point's :class:`Orbit` (with its
        tangent oriented along ``t``), or None if Newton or an integration fails or the iterate strays farther
        than ``radius`` (the step) from the predictor — it would have jumped to another part of the branch."""
        u = u_pred.copy()
        for it in range(1, self.o.max_newton + 1):
            rj = self.residual_jacobian(u)
            if rj is None:
                return None
            F, G, M = rj
            A = np.vstack([G, t[None, :]])
            b = np.concatenate([F, [float(t @ (u - u_pred))]])
            try:
                du = np.linalg.solve(A, -b)
            except np.linalg.LinAlgError:
                return None
            u = u + du
            if not np.all(np.isfinite(du)) or np.linalg.norm(u - u_pred) > radius:
                return None
            if np.linalg.norm(du) < self.o.tol and np.linalg.norm(F) < 10 * self.o.tol:
                return self.orbit(u, it, t)
        return None

    def orbit(self, u, iterations: int, prev_t) -> Orbit | None:
        """Everything stored of a converged point: one more Jacobian at u, with the orbit's samples, gives M
        and the tangent (the null vector of the closure and phase rows, oriented along ``prev_t``)."""
        rj = self.residual_jacobian(u, self.o.samples)
        if rj is None:
            return None
        _, G, M, xs = rj
        tangent = np.linalg.svd(G)[2][-1]
        tangent = tangent if tangent @ prev_t >= 0 else -tangent
        x0, T, mu = self.unpack(u)
        S = self.scale
        Ms = (M * S[None, :]) / S[:, None]
        lam, vec = np.linalg.eig(Ms)
        f0 = self.rhs(x0, mu)[self.free] / S
        f0 /= np.linalg.norm(f0)
        align = np.abs(vec.conj().T @ f0) / np.linalg.norm(vec, axis=0)
        k = int(np.argmax(align - 1e-3 * np.abs(lam - 1.0)))
        rest = [i for i in np.argsort(-np.abs(lam), kind="stable") if i != k]
        order = [k, *rest]
        names_ = ["eps", "deps"] + (["eps_b", "deps_b"] if self.system.name == "beta" else [])
        amps = {s: 0.5 * float(np.ptp(xs[:, self.system.index(s)])) for s in names_}
        q = self.params(mu)
        v = xs[:, self.i_v] + float(q.vr)
        min_v = float(v.min()) if float(q.vr) > 0 else float(-v.max())       # the sliding direction's minimum
        return Orbit(u.copy(), self.value(mu), T, x0, xs, M, lam[order], vec[:, order], amps, min_v,
                     float(np.abs(v).min()), iterations, tangent)


def hopf_point(system: System, p: Params, parameter: str, start: float, stop: float, scale: str = "log",
               pid: bool | None = None, scan: int = 200) -> tuple[float, float, np.ndarray]:
    """The first Hopf point of the equilibrium from ``start`` toward ``stop``: (value, ω, critical
    eigenvector of J for the eigenvalue +iω). ContinuationError if the margin does not change sign."""
    grid = (np.geomspace(start, stop, scan) if scale == "log" else np.linspace(start, stop, scan))

    def margin(v):
        return float(stability.margin(system, p.replace(**{parameter: float(v)})))

    m = np.array([margin(v) for v in grid])
    change = np.flatnonzero(np.sign(m[:-1]) != np.sign(m[1:]))
    if change.size == 0:
        raise ContinuationError(f"{parameter}: the equilibrium's stability margin does not change sign in "
                                f"[{start:g}, {stop:g}] (no Hopf point to start a branch from)")
    i = int(change[0])
    value = brentq(margin, grid[i], grid[i + 1], xtol=1e-14 * abs(grid[i]), rtol=1e-14, maxiter=200)
    q = p.replace(**{parameter: value})
    pid = float(np.asarray(q.ki)) != 0.0 if pid is None else pid
    lam, vec = np.linalg.eig(system.jacobian(q, pid=pid))
    k = int(np.argmax(np.where(lam.imag > 0, lam.real, -np.inf)))
    omega = float(lam[k].imag)
    v = vec[:, k]
    if not pid:                                  # PD Jacobian (Eq. 22, 26) has no ε_i: pad it
        v = np.concatenate([[0.0], v])
    return float(value), omega, v


def _start_tangent(prob: _Problem, direction: np.ndarray) -> np.ndarray:
    """A unit tangent along a direction of the free states (scaled), with no T or μ component, projected
    onto the phase section ε̇ = 0."""
    t = np.zeros(len(prob.free) + 2)
    t[:-2] = np.real(direction[prob.free]) / prob.scale
    t[prob.k_sec] = 0.0
    return t / np.linalg.norm(t)


def _tests(prob: _Problem, orb: Orbit) -> dict:
    """Test functions at a point: a sign change between points marks a special point."""
    m = orb.nontrivial
    pd = float(np.real(np.prod(1.0 + m)))
    pairs = [m[i] * m[j] - 1.0 for i in range(len(m)) for j in range(i + 1, len(m))]
    ns = float(np.real(np.prod(pairs))) if pairs else 1.0
    return {FOLD: float(orb.tangent[-1]) if orb.tangent is not None else np.nan, PERIOD_DOUBLING: pd, TORUS: ns,
            STICKING: orb.min_v}


def _critical(kind: str, orb: Orbit) -> complex:
    m = orb.nontrivial
    if kind == PERIOD_DOUBLING:
        return complex(m[np.argmin(np.abs(m + 1.0))])
    if kind == TORUS:
        cplx = m[np.abs(m.imag) > 1e-8]
        return complex(cplx[np.argmin(np.abs(np.abs(cplx) - 1.0))]) if cplx.size else complex(np.nan)
    if kind == FOLD:
        return complex(m[np.argmin(np.abs(m - 1.0))])
    return complex(np.nan)


def _confirmed(kind: str, orb: Orbit) -> bool:
    """A located zero of a test function is that bifurcation (a torus needs a complex pair on |m| = 1)."""
    c = _critical(kind, orb)
    if kind == PERIOD_DOUBLING:
        return abs(c + 1.0) < 0.05
    if kind == TORUS:
        return bool(np.isfinite(c)) and abs(abs(c) - 1.0) < 0.02 and abs(c.imag) > 1e-4
    return True


def _locate(prob: _Problem, kind: str, prev: Orbit, ds: float, f_prev: float, f_next: float) -> Orbit | None:
    """The zero of test function ``kind`` on the branch between ``prev`` and arclength ``ds`` further, by the
    secant method (Illinois), each trial point corrected onto the branch."""
    a, b, fa, fb = 0.0, ds, f_prev, f_next
    best = None
    side = 0
    for _ in range(40):
        s = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < s < max(a, b)):
            s = 0.5 * (a + b)
        orb = prob.correct(prev.u + s * prev.tangent, prev.tangent, max(s, ds - s))
        if orb is None and s != 0.5 * (a + b):                 # a secant trial that fails: bisect instead
            s = 0.5 * (a + b)
            orb = prob.correct(prev.u + s * prev.tangent, prev.tangent, max(s, ds - s))
        if orb is None:
            return best
        fs = _tests(prob, orb)[kind]
        best = orb
        if abs(b - a) < prob.o.locate_tol * ds or fs == 0.0:
            return orb
        if np.sign(fs) == np.sign(fb):
            b, fb = s, fs
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = s, fs
            if side == 1:
                fb *= 0.5
            side = 1
    return best


def first_orbit(prob: _Problem, name: str, u0: np.ndarray, t0: np.ndarray, first: Special,
                normal: np.ndarray | None = None) -> Orbit:
    """The first orbit of a branch off the point u0 (a Hopf or doubling point): the predictor u0 + ds·t0 corrected
    in the hyperplane normal to ``normal`` (default t0) through it, ds from ``start_amplitude`` halved down to
    ``ds_min`` until Newton converges. With a ``normal`` other than t0 the corrected point lies up to 2·ds from the
    predictor (the branch leaves u0 along t0 only to first order, and the hyperplane is tilted). ContinuationError
    if no step converges."""
    o = prob.o
    ds = o.start_amplitude
    while ds >= o.ds_min:
        orb = prob.correct(u0 + ds * t0, t0 if normal is None else normal, ds if normal is None else 2 * ds)
        if orb is not None:
            return orb
        ds *= 0.5
    raise ContinuationError(f"{name}: the first orbit off the {first.kind.replace('_', ' ')} at {o.parameter} = "
                            f"{first.value:.6g} does not converge")


def continue_branch(prob: _Problem, name: str, orb: Orbit, first: Special, origin: str,
                    range_mu: tuple[float, float], log=None) -> Branch:
    """Follow one branch from its first orbit ``orb`` (off the special point ``first``, a Hopf or doubling point);
    see the module docstring. ``log(line)``, if given, hears of every step."""
    log = log or (lambda line: None)
    o = prob.o
    br = Branch(name, prob.system.name, o.parameter, origin=origin)
    br.special.append(first)
    lo, hi = min(range_mu), max(range_mu)
    br.points.append(orb)
    ds = o.ds
    stick_seen = orb.min_v <= 0
    while True:
        cur = br.points[-1]
        if len(br.points) >= o.max_points:
            br.end = "max_points"
            break
        if not lo <= cur.u[-1] <= hi:
            br.end = "left the range"
            break
        nxt = prob.correct(cur.u + ds * cur.tangent, cur.tangent, ds)
        turned = nxt is not None and nxt.tangent @ cur.tangent < 0.8    # turned too sharply: a smaller step
        log(f"{name}: {len(br.points)} points, {o.parameter} = {cur.value:.6g}, ds = {ds:.3g}: "
            + ("failed" if nxt is None else f"{nxt.iterations} iterations, turn {nxt.tangent @ cur.tangent:.3f}"))
        if nxt is None or turned:
            ds *= 0.5
            if ds < o.ds_min:
                br.end = "step underflow"
                break
            continue
        f0, f1 = _tests(prob, cur), _tests(prob, nxt)
        found = []
        for kind in (FOLD, PERIOD_DOUBLING, TORUS, STICKING):
            if kind == STICKING and stick_seen:
                continue
            if np.sign(f0[kind]) != np.sign(f1[kind]) and np.isfinite(f0[kind]) and np.isfinite(f1[kind]):
                at = _locate(prob, kind, cur, ds, f0[kind], f1[kind])
                if at is not None and _confirmed(kind, at):
                    found.append(Special(kind, at.value, at.period, at.amplitudes["deps"], _critical(kind, at),
                                         len(br.points), at))
                if kind == STICKING:
                    stick_seen = True
        br.special += sorted(found, key=lambda sp: float(np.linalg.norm(sp.orbit.u - cur.u)))   # in branch order
        br.points.append(nxt)
        if stick_seen and o.past_sticking == "stop":
            br.end = "onset of sticking (past_sticking=stop)"
            break
        ds = min(o.ds_max, ds * 1.5) if nxt.iterations <= 3 else (ds if nxt.iterations <= 5 else ds * 0.5)
        ds = max(ds, o.ds_min)
    return br


def half_closure(prob: _Problem, u: np.ndarray) -> float:
    """‖x(T/2; x0) − x0‖ over the free states (scaled) for the unknowns u = (x0, T, μ): about the corrector's
    tolerance for a cycle of period T/2 traversed twice, of the order of the doubled cycle's distance from its
    parent for a genuine one."""
    x0, T, mu = prob.unpack(u)
    y, _, _ = prob.flow(x0, 0.5 * T, mu, False)
    if y is None:
        return math.nan
    return float(np.linalg.norm((y[prob.free] - x0[prob.free]) / prob.scale))


def switch(prob: _Problem, parent: Branch, at: Special, name: str, range_mu: tuple[float, float],
           log=None) -> Branch:
    """The period-doubled branch born at the period doubling ``at`` of ``parent``: unknowns (x0, 2T, μ) at the
    located point, first tangent along the eigenvector w of the multiplier −1 — moved onto the section along
    f(x0) (M f(x0) = f(x0), so w + c·f stays in the null space of M² − I) and orthogonalised against the parent's
    own tangent, so the corrector's hyperplane does not cut the parent traversed twice (the other branch
    through the point). ContinuationError if the first orbit does not converge or is the parent traversed
    twice."""
    orb = at.orbit
    S = prob.scale
    w = np.real(orb.eigvecs[:, 1 + int(np.argmin(np.abs(orb.nontrivial + 1.0)))])
    f = prob.rhs(orb.x0, orb.u[-1])[prob.free] / S
    w = w - w[prob.k_sec] / f[prob.k_sec] * f
    u0 = prob.pack_u(orb.x0, 2 * orb.period, orb.u[-1])
    t0 = np.concatenate([w / np.linalg.norm(w), [0.0, 0.0]])
    tp = orb.tangent.copy()
    tp[-2] *= 2.0                                  # the parent's tangent in the unknowns of period 2T
    tp /= np.linalg.norm(tp)
    normal = t0 - (t0 @ tp) * tp
    normal /= np.linalg.norm(normal)
    first = Special(PERIOD_DOUBLING, at.value, 2 * orb.period, at.amplitude, at.multiplier, 0, orb)
    start = first_orbit(prob, name, u0, t0, first, normal)
    closure = half_closure(prob, start.u)
    if not closure > DOUBLE_COVER:
        raise ContinuationError(f"{name}: the orbit off the period doubling of {parent.name} at {prob.o.parameter} = "
                                f"{at.value:.6g} closes after half its period (‖x(T/2) − x0‖ = {closure:.2g}): it is "
                                f"{parent.name} traversed twice, not a doubled cycle")
    br = continue_branch(prob, name, start, first, f"period doubling of {parent.name} at {prob.o.parameter} = "
                         f"{at.value:.6g}", range_mu, log)
    br.half_closure, br.level = closure, parent.level + 1
    return br


def unstable_count(orb: Orbit) -> int:
    """How many nontrivial multipliers lie outside the unit circle."""
    return int(np.sum(np.abs(orb.nontrivial) > 1.0))


def losses(br: Branch) -> list[Special]:
    """The period doublings at which the branch's cycle loses stability (more multipliers outside the unit circle
    after them than before), in branch order (a doubled branch's own start left out)."""
    return [s for s in br.special if s.kind == PERIOD_DOUBLING and s.orbit is not None and 0 < s.index
            and unstable_count(br.points[s.index]) > unstable_count(br.points[s.index - 1])]


def stable_intervals(br: Branch) -> list[tuple[float, float]]:
    """The parameter intervals (from, to), in branch order, over which the branch's cycle is stable: bounded by
    its first special point (Hopf or the parent's period doubling) where the first orbit is stable, by the located
    period doubling, fold or torus in a gap where the stability flag changes (the midpoint of the two points'
    values if none was located there), and by the last point where the branch ends stable."""
    pts = br.points
    if not pts:
        return []
    out, start = [], (br.special[0].value if pts[0].stable else None)
    for i in range(1, len(pts)):
        if pts[i].stable == pts[i - 1].stable:
            continue
        here = [s.value for s in br.special if s.index == i and s.kind in (PERIOD_DOUBLING, FOLD, TORUS)]
        if pts[i].stable:
            start = here[-1] if here else 0.5 * (pts[i - 1].value + pts[i].value)
        else:
            out.append((start, here[0] if here else 0.5 * (pts[i - 1].value + pts[i].value)))
            start = None
    if start is not None:
        out.append((start, pts[-1].value))
    return out


def branches(system: System, p: Params, o: CycleOptions, solver: SolverOptions = SolverOptions(),
             name: str = "branch", log=None) -> list[Branch]:
    """The limit-cycle branch born at the first Hopf point in [start, stop] and, with ``o.doublings``, the
    period-doubled branches of the cascade after it and the side branches met on the way (:func:`cascade`, the
    module docstring), in the order found."""
    o.check()
    solver.check()
    pid = float(np.asarray(p.ki)) != 0.0
    if o.parameter == "ki" and not pid:
        raise ValueError("parameter: ki cannot be continued from PD control (ki = 0)")
    value, omega, v = hopf_point(system, p, o.parameter, o.start, o.stop, o.scale, pid)
    t_ref = 2 * math.pi / omega
    prob = _Problem(system, p, o, solver, t_ref)
    mu_h = prob.mu(value)
    q = prob.params(mu_h)
    x_eq = np.asarray(system.equilibrium(q, pid=pid), float)
    vi = v[prob.i_sec]
    theta = -np.angle(vi) - math.pi / 2           # ε̇ component of v·e^{iθ} is −i|v_ε̇|: on the section, rising
    direction = np.real(v * np.exp(1j * theta))
    u0 = prob.pack_u(x_eq, t_ref, mu_h)
    t0 = _start_tangent(prob, direction)
    hopf = Special(HOPF, value, t_ref, 0.0, complex(0.0, omega), 0)
    range_mu = (prob.mu(o.start), prob.mu(o.stop))
    first = continue_branch(prob, name, first_orbit(prob, name, u0, t0, hopf), hopf, "hopf", range_mu, log)
    return cascade(first, int(o.doublings), lambda parent, at, child: switch(prob, parent, at, child, range_mu, log))


def cascade(first: Branch, doublings: int, switch_to) -> list[Branch]:
    """The cascade of period doublings from the branch ``first`` and the side branches met on the way, in the order
    found: ``doublings`` levels at most, each the first doubled branch of the level before (in the order of its
    losses) that has a loss of its own, or at the deepest level the first doubled branch found; a doubled branch
    without a loss of its own is a side branch (``cascade`` False, renamed ``<first>-pd<level>-side<j>``) and the
    next loss is tried (see the module docstring). ``switch_to(parent, at, child_name)`` returns the doubled branch
    born at the period doubling ``at`` of ``parent`` or raises ContinuationError; every attempt is recorded in the
    parent's ``switches``."""
    name, out, parent = first.name, [first], first
    for k in range(doublings):
        level, deepest, child, sides = f"{name}-pd{k + 1}", k + 1 == doublings, None, 0
        for at in losses(parent):
            try:
                found = switch_to(parent, at, level)
            except ContinuationError as exc:
                parent.switches.append((at.value, str(exc).partition(": ")[2]))
                continue
            if deepest or losses(found):
                parent.switches.append((at.value, f"followed: {found.name}"))
                child = found
                break
            sides += 1
            found.name, found.cascade = f"{level}-side{sides}", False
            parent.switches.append((at.value, f"followed: {found.name}, a side branch (no period doubling where it "
                                              f"loses stability, ended: {found.end}); the next loss is tried"))
            out.append(found)
        if child is None:
            break
        out.append(child)
        parent = child
    return out
