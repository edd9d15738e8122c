"""Nonlinear closed-loop simulation of System α and β (Section 5).

Trajectories start from rest while the reference moves (x⋆α(0) = [0, −v_r, 0, 0],
x⋆β(0) = [0, 0, −v_r, −v_r, 0, 0] in the paper's order) and run to a horizon
given in non-dimensional time t_n = ω_n·t (Eq. 30). Each ends with a status
(:data:`fistage.integrator.STATUS_NAMES`); a diverged or failed trajectory is
marked, never raised.

Two uses: :func:`simulate` returns samples on a time grid (trajectories,
Figs. 13–16); :func:`tail_metrics` reduces samples over the last part of the
horizon to amplitudes, means, the fraction of time stuck and the dominant
period (maps, Fig. 12), so a sweep never keeps whole trajectories.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from . import integrator, kernels, stability
from .params import Params
from .systems import System, state_scales


@dataclass(frozen=True)
class SolverOptions:
    """Every setting of the nonlinear solver (Section 5), and the one place their defaults live: the
    integrator, the horizon and the tail metrics of a simulation, Lyapunov exponents, Poincaré sections.

    :meth:`check` refuses a bad value, naming the field.
    """

    #: the Rosenbrock method: rodas4 (default) or rodas5 (fistage.integrator.METHODS)
    method: str = "rodas4"
    #: relative tolerance of the error control (1)
    rtol: float = 1e-6
    #: absolute tolerance relative to each state's natural size (f_f,0/k_p, v_r, g(v_r), …; systems.state_scales)
    atol: float = 1e-6
    #: step budget of one trajectory, accepted and rejected steps together
    max_steps: int = 400_000
    #: |ε| or |ε̇| beyond this many natural sizes (f_f,0/k_p and v_r) ends a run as diverged
    divergence: float = 1e4
    #: first step (s)
    h0: float = 1e-7
    #: horizon in non-dimensional time t_n = ω_n·t (Eq. 30)
    horizon_tn: float = 300.0
    #: fraction of the horizon, at its end, over which tail metrics are taken
    tail: float = 0.5
    #: samples over the tail, for the tail metrics
    tail_samples: int = 3000
    #: samples of a kept trajectory over the whole horizon
    samples: int = 3001
    #: |v| below this counts as stuck (m/s)
    stick_velocity: float = 1e-4
    #: Lyapunov exponents: the transient left out (t_n)
    lyapunov_transient_tn: float = 200.0
    #: Lyapunov exponents: checkpoints of the running estimate
    lyapunov_checkpoints: int = 20
    #: Poincaré sections: at most this many crossings kept per trajectory
    poincare_points: int = 4000
    #: run to the end state (maps): every state within this many natural sizes of the equilibrium over a
    #: whole window counts as settled
    settle: float = 1e-3
    #: run to the end state: the two halves of a window whose amplitudes and means of every state agree
    #: within this fraction of the amplitude are a steady (periodic or irregular) state — the tail test
    steady_rtol: float = 0.02
    #: run to the end state: at most this many e-folding times 1/|Re λ| of the slowest linear mode
    decay_folds: float = 10.0
    #: run to the end state: and never beyond this horizon (t_n), nor short of horizon_tn
    max_horizon_tn: float = 20000.0

    def check(self, *, lyapunov: bool = False) -> None:
        """Raise ``ValueError("<field>: …")`` on a non-finite, non-numeric or out-of-range value or an
        unknown method. With ``lyapunov`` (a run that computes exponents) also 0 ≤ lyapunov_transient_tn
        < horizon_tn; without, the transient may exceed a short horizon that computes none."""
        if not isinstance(self.method, str) or self.method not in integrator.METHODS:
            raise ValueError(f"method: unknown method {self.method!r}; known: {', '.join(integrator.METHODS)}")
        check_numbers(self, skip=("method",), whole=_WHOLE)
        for name, ok, rule in _RULES:
            value = getattr(self, name)
            if not ok(value):
                raise ValueError(f"{name}: must be {rule} (got {value})")
        if lyapunov and not 0 <= self.lyapunov_transient_tn < self.horizon_tn:
            raise ValueError(f"lyapunov_transient_tn: must be in [0, horizon_tn) (got {self.lyapunov_transient_tn})")


def check_numbers(options, *, skip: tuple[str, ...] = (), whole: tuple[str, ...] = ()) -> None:
    """Every field of the dataclass ``options`` but ``skip`` is a finite number (a bool is not), and those in
    ``whole`` are whole numbers; else ``ValueError("<field>: …")``."""
    for f in fields(options):
        if f.name in skip:
            continue
        value = getattr(options, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"{f.name}: must be a number (got {value!r})")
        if not math.isfinite(value):
            raise ValueError(f"{f.name}: must be finite (got {value})")
        if f.name in whole and value != int(value):
            raise ValueError(f"{f.name}: must be a whole number (got {value})")


#: Fields that count something.
_WHOLE = ("max_steps", "tail_samples", "samples", "lyapunov_checkpoints", "poincare_points")
#: (field, test, the rule in words) for :meth:`SolverOptions.check`.
_RULES = (
    ("rtol", lambda v: 0 < v < 1, "in (0, 1)"),
    ("atol", lambda v: v > 0, "> 0"),
    ("max_steps", lambda v: v >= 1, "≥ 1"),
    ("divergence", lambda v: v > 1, "> 1"),
    ("h0", lambda v: v > 0, "> 0"),
    ("horizon_tn", lambda v: v > 0, "> 0"),
    ("tail", lambda v: 0 < v <= 1, "in (0, 1]"),
    ("tail_samples", lambda v: v >= 3, "≥ 3"),
    ("samples", lambda v: v >= 2, "≥ 2"),
    ("stick_velocity", lambda v: v >= 0, "≥ 0"),
    ("lyapunov_checkpoints", lambda v: v >= 2, "≥ 2"),
    ("poincare_points", lambda v: v >= 1, "≥ 1"),
    ("settle", lambda v: v > 0, "> 0"),
    ("steady_rtol", lambda v: 0 < v < 1, "in (0, 1)"),
    ("decay_folds", lambda v: v > 0, "> 0"),
    ("max_horizon_tn", lambda v: v > 0, "> 0"),
)


@dataclass(frozen=True)
class RunInputs:
    """What the compiled integrator needs for every parameter set of ``p`` (flattened, M = prod(S)), built
    once by :func:`run_inputs` for both :func:`simulate` and :func:`fistage.lyapunov.largest_exponent`."""

    shape: tuple[int, ...]      # S, the shape of the parameter set
    system_id: int              # kernels.SYSTEM_ID
    P: np.ndarray               # (M, kernels.N_PARAMS) packed parameters
    wn: np.ndarray              # (M,) ω_n (rad/s): t = t_n/ω_n
    t_end: np.ndarray           # (M,) horizon (s)
    y0: np.ndarray              # (M, n) initial state: rest while the reference moves
    scales: np.ndarray          # (M, n) natural size of each state (systems.state_scales)
    atol: np.ndarray            # (M, n) absolute tolerances: opts.atol × scales
    rtol: float
    h0: np.ndarray              # (M,) first step (s), at most the horizon
    hmax: np.ndarray            # (M,) largest step (s): a twentieth of the horizon
    max_steps: int
    i_eps: int                  # index of ε in the state (System.index)
    i_deps: int                 # index of ε̇ in the state
    eps_bound: np.ndarray       # (M,) |ε| past this: diverged (m)
    deps_bound: np.ndarray      # (M,) |ε̇| past this: diverged (m/s)
    tableau: tuple              # (A, C, B, E, γ) of the Rosenbrock method (RosenbrockTableau.arrays, gamma)


def run_inputs(system: System, p: Params, horizon_tn: float, opts: SolverOptions) -> RunInputs:
    """The integrator's inputs for every parameter set of ``p``, run from rest to ``horizon_tn`` (t_n);
    ``opts`` checked first (:meth:`SolverOptions.check`)."""
    opts.check()
    b = p.broadcast()
    q = Params(**{k: np.ravel(v) for k, v in b.as_dict().items()})
    m = int(np.prod(b.shape, dtype=np.int64))
    wn = np.ravel(np.broadcast_to(system.omega_n(q), (m,)))
    t_end = horizon_tn / wn
    def rows(x, width):
        # a writable copy, whatever the shapes: np.broadcast_to gives a read-only view, which
        # np.ascontiguousarray passes through when it is already (m, width), and numba compiles a kernel again
        # for a read-only array (fistage.integrator.kernel_args)
        return np.array(np.broadcast_to(x, (m, width)), order="C")

    scales = rows(state_scales(system, q), system.n)
    ie, ide = system.index("eps"), system.index("deps")
    tableau = integrator.METHODS[opts.method]
    return RunInputs(
        shape=b.shape, system_id=kernels.SYSTEM_ID[system.name],
        P=rows(kernels.pack(q), kernels.N_PARAMS), wn=wn, t_end=t_end,
        y0=rows(system.initial_state(q), system.n), scales=scales,
        atol=np.ascontiguousarray(opts.atol * scales), rtol=float(opts.rtol), h0=np.minimum(opts.h0, t_end),
        hmax=t_end / 20.0, max_steps=int(opts.max_steps), i_eps=ie, i_deps=ide,
        eps_bound=np.ascontiguousarray(opts.divergence * scales[:, ie]),
        deps_bound=np.ascontiguousarray(opts.divergence * scales[:, ide]),
        tableau=tableau.arrays() + (tableau.gamma,))


def simulate(system: System, p: Params, tn: np.ndarray, horizon_tn: float, opts: SolverOptions = SolverOptions()):
    """Integrate every parameter set of ``p`` to ``horizon_tn`` and sample at non-dimensional times ``tn``.

    Returns a dict: ``x`` (S + (len(tn), n)) in the state order of ``system``, ``status`` (S),
    ``steps`` (S + (2,): accepted, rejected) and ``t_reached`` (s), where S = p.shape.
    """
    k = run_inputs(system, p, horizon_tn, opts)
    ts = np.ascontiguousarray(np.asarray(tn, float)[None, :] / k.wn[:, None])
    x, status, steps, t_reached = integrator.integrate_many(
        k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps, k.i_deps,
        k.eps_bound, k.deps_bound, *k.tableau)
    shape = k.shape
    return {"x": x.reshape(shape + x.shape[1:]), "status": status.reshape(shape),
            "steps": steps.reshape(shape + (2,)), "t_reached": t_reached.reshape(shape)}


#: Metrics over the tail of a trajectory: name → (state, units, long name).
def metric_names(system: System) -> list[str]:
    names = ["eps", "deps"] + (["eps_b", "deps_b"] if system.name == "beta" else [])
    return [f"{kind}_{s}" for s in names for kind in ("amp", "mean")] + ["stuck", "period"]


def tail_metrics(system: System, x: np.ndarray, tn: np.ndarray, p: Params, *, stick_velocity: float,
                 status: np.ndarray | None = None, still: float = 1e-3) -> dict[str, np.ndarray]:
    """Amplitude (max − min)/2 and mean of ε, ε̇ (and ε_b, ε̇_b), the fraction of samples stuck
    (|v| < ``stick_velocity``, m/s) and the dominant period (s) of ε̇, over samples ``x`` at ``tn``.

    NaN where the trajectory did not finish (``status`` ≠ finished). The period is the mean
    spacing of upward crossings of ε̇ through its mean; NaN with fewer than three crossings or
    where ε̇ is still (amplitude below ``still``·|v_r|).
    """
    out = {}
    states = ["eps", "deps"] + (["eps_b", "deps_b"] if system.name == "beta" else [])
    for s in states:
        xs = x[..., system.index(s)]
        out[f"amp_{s}"] = 0.5 * (xs.max(axis=-1) - xs.min(axis=-1))
        out[f"mean_{s}"] = xs.mean(axis=-1)
    v = x[..., system.index(system.velocity_state())] + np.asarray(p.vr, float)[..., None]
    out["stuck"] = np.mean(np.abs(v) < stick_velocity, axis=-1)
    wn = np.asarray(system.omega_n(p), float)
    de = x[..., system.index("deps")]
    centred = de - de.mean(axis=-1, keepdims=True)
    up = (centred[..., :-1] < 0) & (centred[..., 1:] >= 0)
    # crossing times by linear interpolation between samples
    frac = np.where(up, -centred[..., :-1] / np.where(up, centred[..., 1:] - centred[..., :-1], 1.0), 0.0)
    t_cross = np.where(up, tn[:-1] + frac * np.diff(tn), np.nan)
    n = up.sum(axis=-1)
    first = np.nanmin(np.where(up, t_cross, np.inf), axis=-1)
    last = np.nanmax(np.where(up, t_cross, -np.inf), axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        period_tn = np.where(n >= 3, (last - first) / (n - 1), np.nan)
        out["period"] = np.where(out["amp_deps"] >= still * np.abs(np.asarray(p.vr, float)), period_tn / wn, np.nan)
    if status is not None:
        bad = np.asarray(status) != integrator.FINISHED
        out = {k: np.where(bad, np.nan, v) for k, v in out.items()}
    return out


#: How a run to the end state ended (:func:`run_to_end_state`, :func:`end_state`): its outcome.
SETTLED, STEADY, DECAYING, CHANGING, RAN_AWAY, FAILED = 0, 1, 2, 3, 4, 5
OUTCOME_NAMES = {SETTLED: "settled", STEADY: "steady oscillation", DECAYING: "still decaying at the horizon",
                 CHANGING: "still changing at the horizon", RAN_AWAY: "ran away", FAILED: "integration failed"}


def equilibrium_states(system: System, p: Params) -> np.ndarray:
    """The slipping equilibrium of every parameter set (p.shape + (n,)): Eq. 21 where k_i > 0, Eq. 20 (PD)
    where k_i = 0 (its ε_i, absent from the PD model, is that of the PID one and is never compared)."""
    b = p.broadcast()
    pid = np.asarray(system.equilibrium(b, pid=True), float)
    if np.all(np.asarray(b.ki) != 0):
        return np.broadcast_to(pid, b.shape + (system.n,))
    pd = np.asarray(system.equilibrium(b, pid=False), float)
    return np.where((np.asarray(b.ki) == 0)[..., None], pd, pid)


def slowest_rate(system: System, p: Params) -> np.ndarray:
    """|Re λ| of the slowest linear mode at the slipping equilibrium (1/s), p.shape: the smallest |Re λ| of
    the Jacobian's eigenvalues (PD where k_i = 0). Its inverse is the longest time constant of the linearisation."""
    b = p.broadcast()
    pd = np.asarray(b.ki) == 0
    out = np.empty(b.shape)
    for mask, pid in ((~pd, True), (pd, False)):
        if mask.any():
            q = b.take(mask)
            out[mask] = np.abs(stability.eigenvalues(system, q, pid=pid).real).min(axis=-1)
    return out


def end_state(x: np.ndarray, eq: np.ndarray, scales: np.ndarray, dt: float | np.ndarray, *, settle: float,
              steady_rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """The tail test on one window of samples ``x`` (S + (T, n)) equally spaced by ``dt`` (s, S): the outcome
    (SETTLED, STEADY or DECAYING / CHANGING, i.e. undecided) and the decay rate (1/s) of the deviation
    from the equilibrium ``eq`` (S + (n,)), in natural sizes ``scales`` (S + (n,)).

    Settled: every state within ``settle`` natural sizes of the equilibrium over the whole window.
    Steady: an oscillation (some state's amplitude at least ``settle`` natural sizes) whose two halves of
    the window have, for every state, amplitudes (max − min)/2 and mid-ranges (max + min)/2 (exact over
    any whole number of periods, unlike a mean) that agree within ``steady_rtol`` of the motion's size
    (the largest amplitude of any state, in natural sizes) — a periodic or irregular steady state.
    Otherwise DECAYING where the deviation shrank from the first half to the second, else CHANGING. The
    decay rate is ln(d₁/d₂)/(half a window), with d the largest deviation of any state (in natural sizes)
    over each half: ≈ −max Re λ for a run decaying on its slowest mode.

    The compiled :func:`_tail_test` reads every sample once, with no temporaries (the NumPy form,
    :func:`end_state_reference`, spends most of a map's time in its reductions); the same numbers.
    """
    x, eq, scales = (np.asarray(a, float) for a in (x, eq, scales))
    t, n = x.shape[-2:]
    if t < 2:
        raise ValueError(f"the tail test needs at least 2 samples in the window (two halves), not {t}")
    lead = np.broadcast_shapes(x.shape[:-2], eq.shape[:-1], scales.shape[:-1])     # as NumPy broadcasts them
    rows = np.ascontiguousarray(np.broadcast_to(x, (*lead, t, n))).reshape(-1, t, n)
    eq, scales = (np.broadcast_to(a, (*lead, n)).reshape(-1, n) for a in (eq, scales))
    out, d1, d2 = _tail_test_rows(rows, np.arange(rows.shape[0]), eq, scales, settle, steady_rtol)
    return out.reshape(lead), _decay_rate(d1.reshape(lead), d2.reshape(lead), t, dt)


def _tail_test_rows(x, idx, eq, scales, settle, steady_rtol):
    """The tail test on rows ``idx`` of ``x`` (M, T, n) (no copy of them), ``eq`` and ``scales`` broadcast to
    (len idx, n): (outcome, d₁, d₂), each (len idx,)."""
    n = x.shape[2]
    eq, scales = (np.ascontiguousarray(np.broadcast_to(np.asarray(a, float), (idx.size, n))) for a in (eq, scales))
    out = np.empty(idx.size, np.int8)
    d1, d2 = np.empty(idx.size), np.empty(idx.size)
    _tail_test(x, np.ascontiguousarray(idx, np.int64), eq, scales, float(settle), float(steady_rtol), out, d1, d2)
    return out, d1, d2


def _decay_rate(d1, d2, t, dt):
    """ln(d₁/d₂)/(half a window), as :func:`end_state_reference` computes it (NumPy's log)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(d1 / d2) / ((t // 2) * np.asarray(dt, float))


@njit(cache=True, error_model="numpy")
def _tail_test(x, idx, eq, scales, settle, steady_rtol, out, d1, d2):
    """The tail test of :func:`end_state` on rows ``idx`` of ``x`` (M, T, n): for row r = idx[k], the outcome
    into out[k] and the largest deviation over each half into d1[k], d2[k]. Every max and min is NumPy's (a NaN
    propagates); each deviation is (x − eq)/scale, as there (a zero scale gives ±inf or NaN, as in NumPy), so
    every comparison sees the same numbers."""
    t, n = x.shape[1], x.shape[2]
    half = t // 2
    hi = np.empty((2, n))
    lo = np.empty((2, n))
    dmax = np.empty(2)
    for k in range(idx.size):
        r = idx[k]
        for h in range(2):
            a, b = (0, half) if h == 0 else (half, t)
            dm = np.nan
            for i in range(a, b):
                for j in range(n):
                    v = (x[r, i, j] - eq[k, j]) / scales[k, j]
                    av = abs(v)
                    if i == a:
                        hi[h, j] = v
                        lo[h, j] = v
                    else:
                        if v > hi[h, j] or v != v:
                            if hi[h, j] == hi[h, j]:
                                hi[h, j] = v
                        if v < lo[h, j] or v != v:
                            if lo[h, j] == lo[h, j]:
                                lo[h, j] = v
                    if i == a and j == 0:
                        dm = av
                    elif (av > dm or av != av) and dm == dm:
                        dm = av
            dmax[h] = dm
        size = -np.inf
        for j in range(n):
            a1, a2 = 0.5 * (hi[0, j] - lo[0, j]), 0.5 * (hi[1, j] - lo[1, j])
            g = a1 if a1 >= a2 else a2                          # np.maximum: a NaN wins
            if a1 != a1 or a2 != a2:
                g = np.nan
            if (g > size or g != g) and size == size:
                size = g
        steady = size >= settle
        for j in range(n):
            a1, a2 = 0.5 * (hi[0, j] - lo[0, j]), 0.5 * (hi[1, j] - lo[1, j])
            m1, m2 = 0.5 * (hi[0, j] + lo[0, j]), 0.5 * (hi[1, j] + lo[1, j])
            if not (abs(a2 - a1) <= steady_rtol * size and abs(m2 - m1) <= steady_rtol * size):
                steady = False
        e1, e2 = dmax[0], dmax[1]
        if e2 < settle and e1 < settle:
            out[k] = SETTLED
        elif steady:
            out[k] = STEADY
        elif e2 < e1:
            out[k] = DECAYING
        else:
            out[k] = CHANGING
        d1[k], d2[k] = e1, e2


def end_state_reference(x: np.ndarray, eq: np.ndarray, scales: np.ndarray, dt: float | np.ndarray, *,
                        settle: float, steady_rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`end_state` in NumPy: the definition it is tested against."""
    dev = (x - eq[..., None, :]) / scales[..., None, :]
    half = x.shape[-2] // 2
    first, second = dev[..., :half, :], dev[..., half:, :]
    amp1, amp2 = (0.5 * (w.max(axis=-2) - w.min(axis=-2)) for w in (first, second))
    mean1, mean2 = (0.5 * (w.max(axis=-2) + w.min(axis=-2)) for w in (first, second))   # mid-ranges
    size = np.maximum(amp1, amp2).max(axis=-1, keepdims=True)       # the motion's size: its largest amplitude
    steady = np.all((np.abs(amp2 - amp1) <= steady_rtol * size) & (np.abs(mean2 - mean1) <= steady_rtol * size),
                    axis=-1) & (size[..., 0] >= settle)
    d1, d2 = np.abs(first).max(axis=(-2, -1)), np.abs(second).max(axis=(-2, -1))
    settled = d2 < settle
    settled &= d1 < settle
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.log(d1 / d2) / (half * np.asarray(dt, float))
    out = np.where(settled, SETTLED, np.where(steady, STEADY, np.where(d2 < d1, DECAYING, CHANGING)))
    return out.astype(np.int8), rate


def reference_sizes(system: System, p: Params) -> tuple[np.ndarray, np.ndarray]:
    """The slipping equilibrium and the natural sizes a deviation from it is measured in, p.shape + (n,) each
    (:func:`end_state`); under PD (k_i = 0) ε_i feeds nothing back and is not compared (an infinite size)."""
    b = p.broadcast()
    eq = np.broadcast_to(equilibrium_states(system, b), b.shape + (system.n,))
    sizes = np.array(np.broadcast_to(state_scales(system, b), b.shape + (system.n,)), float)
    sizes[np.asarray(b.ki) == 0, system.index("eps_i")] = np.inf
    return eq, sizes


def tail_outcome(system: System, p: Params, x: np.ndarray, tn: np.ndarray, status: np.ndarray,
                 opts: SolverOptions) -> tuple[np.ndarray, np.ndarray]:
    """:func:`end_state` of samples ``x`` (S + (T, n)) at equally spaced ``tn`` (the tail of a trajectory),
    RAN_AWAY or FAILED where ``status`` is not finished: has the run reached its limit set? Returns
    (outcome, decay rate (1/s))."""
    b = p.broadcast()
    eq, sizes = reference_sizes(system, b)
    dt = (tn[1] - tn[0]) / np.asarray(system.omega_n(b), float)
    with np.errstate(invalid="ignore"):
        out, rate = end_state(x, eq, sizes, dt, settle=float(opts.settle), steady_rtol=float(opts.steady_rtol))
    ok = np.asarray(status) == integrator.FINISHED
    out = np.where(ok, out, np.where(np.asarray(status) == integrator.DIVERGED, RAN_AWAY, FAILED)).astype(np.int8)
    return out, np.where(ok, rate, np.nan)


def run_to_end_state(system: System, p: Params, opts: SolverOptions = SolverOptions()) -> dict[str, np.ndarray]:
    """Run every parameter set of ``p`` from rest until it has reached its end state (maps, Fig. 12).

    First to ``horizon_tn``, as :func:`simulate`; then, from where it stopped, window after window (each
    ``tail`` × ``horizon_tn`` long, sampled at ``tail_samples`` times) until the last window passes the tail
    test (:func:`end_state`: settled, or a steady oscillation), the run diverges or fails, or it has used
    ``decay_folds`` e-folding times of its slowest linear mode (:func:`slowest_rate`; never less than
    ``horizon_tn``, never more than ``max_horizon_tn``). Returns, for the last window: ``x`` (S + (T, n)),
    ``tn`` (T,: t_n within the window) and, per parameter set, ``status`` (the integrator's), ``outcome``
    (:data:`OUTCOME_NAMES`), ``steps`` (accepted, summed over the windows), ``t_end`` (s, the time reached),
    ``horizon`` (s, the longest it was allowed) and ``decay_rate`` (1/s, over the last window).
    """
    k = run_inputs(system, p, float(opts.horizon_tn), opts)
    m = k.y0.shape[0]
    b = p.broadcast()
    flat = Params(**{name: np.ravel(v) for name, v in b.as_dict().items()})
    eq, sizes = (np.ascontiguousarray(np.broadcast_to(a, (m, system.n))) for a in reference_sizes(system, flat))
    slow = np.ravel(np.broadcast_to(slowest_rate(system, flat), (m,)))
    window_tn = float(opts.horizon_tn) * float(opts.tail)
    with np.errstate(divide="ignore"):
        need_tn = np.where(slow > 0, float(opts.decay_folds) * k.wn / slow, np.inf)
    limit_tn = np.maximum(np.minimum(need_tn, float(opts.max_horizon_tn)), float(opts.horizon_tn))
    w = np.linspace(0.0, window_tn, int(opts.tail_samples))
    # the first run: to horizon_tn, its last window sampled
    ts = np.ascontiguousarray((float(opts.horizon_tn) - window_tn + w)[None, :] / k.wn[:, None])
    x, status, steps, t_reached = integrator.integrate_many(
        k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps, k.i_deps,
        k.eps_bound, k.deps_bound, *k.tableau)
    steps = steps[:, 0].copy()
    done_tn = np.full(m, float(opts.horizon_tn))
    dt = (w[1] - w[0]) / k.wn
    outcome = np.full(m, CHANGING, np.int8)
    rate = np.full(m, np.nan)

    def judge(idx):
        o, d1, d2 = _tail_test_rows(x, idx, eq[idx], sizes[idx], opts.settle, opts.steady_rtol)
        r = _decay_rate(d1, d2, x.shape[1], dt[idx])          # end_state on x[idx], without the copy
        ok = status[idx] == integrator.FINISHED
        outcome[idx] = np.where(ok, o, np.where(status[idx] == integrator.DIVERGED, RAN_AWAY, FAILED))
        rate[idx] = np.where(ok, r, np.nan)

    judge(np.arange(m))
    t_win = window_tn / k.wn
    while True:
        go = np.flatnonzero((outcome == DECAYING) | (outcome == CHANGING))
        go = go[done_tn[go] + window_tn <= limit_tn[go] * (1 + 1e-12)]
        if go.size == 0:
            break
        tw = np.ascontiguousarray(w[None, :] / k.wn[go, None])
        y0 = np.ascontiguousarray(x[go, -1, :])                       # where the last window ended
        xs, st, sp, tr = integrator.integrate_many(
            k.system_id, k.P[go], y0, t_win[go], tw, k.atol[go], k.rtol, np.minimum(k.h0[go], t_win[go]),
            t_win[go] / 20.0, k.max_steps, k.i_eps, k.i_deps, k.eps_bound[go], k.deps_bound[go], *k.tableau)
        x[go], status[go] = xs, st
        steps[go] += sp[:, 0]
        t_reached[go] = done_tn[go] / k.wn[go] + tr
        done_tn[go] += window_tn
        judge(go)
    t_end = np.where(status == integrator.FINISHED, done_tn / k.wn, t_reached)
    shape = k.shape
    return {"x": x.reshape(shape + x.shape[1:]), "tn": w, "status": status.reshape(shape),
            "outcome": outcome.reshape(shape), "steps": steps.reshape(shape), "t_end": t_end.reshape(shape),
            "horizon": (limit_tn / k.wn).reshape(shape), "decay_rate": rate.reshape(shape)}


def simulate_reference(system: System, p: Params, tn: np.ndarray, horizon_tn: float, *, method: str = "LSODA",
                       rtol: float = 1e-10, atol: float = 1e-10, divergence: float = SolverOptions.divergence):
    """One trajectory with ``scipy.integrate.solve_ivp`` — the independent reference for tests and benchmarks.

    Same initial state, horizon, tolerances relative to the natural state sizes and divergence
    bounds as :func:`simulate`; returns the same keys for a single parameter set.
    """
    wn = float(system.omega_n(p))
    scales = np.asarray(state_scales(system, p), float)
    y0 = np.asarray(system.initial_state(p), float)
    ie, ide = system.index("eps"), system.index("deps")

    def run_away(t, y):
        return min(divergence * scales[ie] - abs(y[ie]), divergence * scales[ide] - abs(y[ide]))

    run_away.terminal = True
    kw = {} if method in ("RK45", "DOP853", "RK23") else {"jac": lambda t, y: system.jacobian_at(y, p)}
    sol = solve_ivp(lambda t, y: system.rhs(y, p), (0.0, horizon_tn / wn), y0, method=method, rtol=rtol,
                    atol=atol * scales, dense_output=True, events=run_away, **kw)
    ts = np.asarray(tn, float) / wn
    x = np.full((len(ts), system.n), np.nan)
    inside = ts <= sol.t[-1]
    if sol.sol is not None and inside.any():
        x[inside] = sol.sol(ts[inside]).T
    if sol.status == 1:
        status = integrator.DIVERGED
    elif sol.status == 0:
        status = integrator.FINISHED
    else:
        status = integrator.STEP_UNDERFLOW
    return {"x": x, "status": np.array(status), "steps": np.array([sol.t.size - 1, 0]), "t_reached": sol.t[-1]}
