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
from scipy.integrate import solve_ivp

from . import integrator, kernels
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
    scales = np.ascontiguousarray(np.broadcast_to(state_scales(system, q), (m, system.n)))
    ie, ide = system.index("eps"), system.index("deps")
    tableau = integrator.METHODS[opts.method]
    return RunInputs(
        shape=b.shape, system_id=kernels.SYSTEM_ID[system.name],
        P=np.ascontiguousarray(np.broadcast_to(kernels.pack(q), (m, kernels.N_PARAMS))), wn=wn, t_end=t_end,
        y0=np.ascontiguousarray(np.broadcast_to(system.initial_state(q), (m, system.n))), scales=scales,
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
