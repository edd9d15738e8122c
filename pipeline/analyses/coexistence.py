"""``coexistence``: several initial states per grid point, their end states compared (beyond the paper, Fig. 25).

Linear analysis says whether the slipping equilibrium x_eq (Eq. 21; Eq. 20 where k_i = 0) attracts
nearby states. Away from it another attractor may coexist — near a subcritical Hopf boundary a
linearly stable equilibrium beside a hunting cycle, or two cycles — and which one a run ends on
depends on where it starts. Every grid point is simulated from each initial state of
``figure.options.coexistence.initial`` (by default: from rest while the reference moves, the paper's
start, Section 5; near the equilibrium, x_eq + 10⁻³ of every state's natural size; a large kick,
x_eq with ε̇ and ε̇_b raised by 5 v_r), with the project's integrator, and each run reduced to tail
metrics (:func:`fistage.simulation.tail_metrics`) along an ``initial`` dimension.

End states, per point: a finished run whose tail amplitude of ε̇ is below ``settle``·|v_r| has
settled on the equilibrium; a run whose amplitude of ε̇ still changes by more than ``drift``
(relative) between the first and the second half of the tail has not reached its end state by the
horizon (``transient``: a slow decay next to the boundary, or a slow growth on its unstable side) and
is left out; the others oscillate, and two oscillations are the same end state when their amplitudes
of ε̇ agree within ``rtol``; a run that diverged is an end state of its own (running away); a run
that failed otherwise (step size, budget) is left out. ``n_end_states`` counts the distinct ones and
``coexist`` flags points with more than one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from fistage import integrator, simulation, stability, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import Variable
from .base import INTEGRATION, Analysis, Context, OptionError, solver_identity
from .simulate import metric_variables, tail_grid

#: Where an initial state starts from before its offsets.
STARTS = ("rest", "equilibrium")


@dataclass
class InitialState:
    """One initial state: ``start`` (rest, as the paper; or the slipping equilibrium), every state moved by
    ``perturb`` times its natural size (systems.state_scales), and the velocities ε̇ (and ε̇_b) by ``kick``·v_r."""

    label: str = ""
    start: str = "equilibrium"
    perturb: float = 0.0
    kick: float = 0.0


def _default_initial() -> list[InitialState]:
    return [InitialState("rest", "rest"), InitialState("near", "equilibrium", perturb=1e-3),
            InitialState("kick", "equilibrium", kick=5.0)]


@dataclass
class Settings:
    """``figure.options.coexistence``."""

    #: the initial states every grid point is run from
    initial: list[InitialState] = field(default_factory=_default_initial)
    #: a tail amplitude of ε̇ below settle·|v_r| has settled on the equilibrium
    settle: float = 1e-2
    #: two oscillations whose tail amplitudes of ε̇ differ by more than this (relative) are distinct end states
    rtol: float = 0.25
    #: a run whose tail amplitude of ε̇ changes by more than this (relative) between the halves of the
    #: tail has not reached its end state (transient)
    drift: float = 0.05


@dataclass(frozen=True)
class Start:
    label: str
    start: str
    perturb: float
    kick: float


@dataclass(frozen=True)
class Options:
    solver: SolverOptions
    initial: tuple[Start, ...]
    settle: float
    rtol: float
    drift: float

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(s.label for s in self.initial)


#: Tail metrics kept per initial state (along ``initial``).
PER_INITIAL = ("amp_eps", "mean_eps", "amp_deps", "mean_deps", "amp_eps_b", "mean_eps_b", "amp_deps_b",
               "mean_deps_b", "stuck", "period", "status", "steps")


def variables(o: Options) -> list[Variable]:
    per = {v.name: v for v in metric_variables()}
    out = [dataclasses.replace(per[name], extra=("initial",)) for name in PER_INITIAL]
    return out + [
        Variable("transient", "bool", "1", "no end state by the horizon",
                 f"the tail amplitude of ε̇ changed by more than {o.drift:g} (relative) between the halves of "
                 "the tail; left out of the end states", extra=("initial",)),
        Variable("n_end_states", "int64", "1", "distinct end states",
                 f"settled (amp_deps < {o.settle:g}·|v_r|), oscillating (amplitudes of ε̇ within {o.rtol:g} "
                 "relative are one), or diverged; runs that failed otherwise are left out"),
        Variable("coexist", "bool", "1", "coexisting attractors", "more than one end state among the initial states"),
        per["linear_stable"],
    ]


def initial_states(sys_, p: Params, starts) -> np.ndarray:
    """Initial states (len(starts),) + p.shape + (n,): each start's base state plus its offsets."""
    b = p.broadcast()
    scales = np.broadcast_to(simulation.state_scales(sys_, b), b.shape + (sys_.n,))
    pid = sys_.equilibrium(b, pid=True)
    pd = sys_.equilibrium(b, pid=False)
    eq = np.where((np.asarray(b.ki) == 0)[..., None], pd, pid)
    rest = np.broadcast_to(sys_.initial_state(b), eq.shape)
    vel = [sys_.index(s) for s in ("deps", "deps_b") if s in sys_.states]
    vr = np.asarray(b.vr, float)
    out = []
    for s in starts:
        y = np.array(rest if s.start == "rest" else eq, float) + s.perturb * scales
        for i in vel:
            y[..., i] += s.kick * vr
        out.append(y)
    return np.stack(out)


def end_states(amp: np.ndarray, status: np.ndarray, settle, rtol: float, transient=None) -> np.ndarray:
    """Distinct end states along the first axis (initial states) of ``amp`` (tail amplitude of ε̇) and
    ``status``; ``settle`` is the settled amplitude (broadcast over the rest); runs flagged ``transient``
    and settled ones are told apart first (a settled run counts as settled even while still shrinking)."""
    finished = status == integrator.FINISHED
    settled = finished & (amp < settle)
    moving = finished & ~settled & (True if transient is None else ~np.asarray(transient, bool))
    n = settled.any(axis=0).astype(np.int64) + (status == integrator.DIVERGED).any(axis=0)
    a = np.sort(np.where(moving, amp, np.nan), axis=0)              # NaN last
    fresh = a[1:] > a[:-1] * (1.0 + rtol)                            # a new cluster of amplitudes starts
    return n + np.isfinite(a[:1]).sum(axis=0) + (fresh & np.isfinite(a[1:])).sum(axis=0)


def run_from(sys_, p: Params, y0: np.ndarray, tn: np.ndarray, o: SolverOptions) -> dict:
    """:func:`fistage.simulation.simulate` from ``y0`` (p.shape + (n,)) instead of rest."""
    k = simulation.run_inputs(sys_, p, float(o.horizon_tn), o)
    k = dataclasses.replace(k, y0=np.ascontiguousarray(np.reshape(y0, k.y0.shape)))
    ts = np.ascontiguousarray(np.asarray(tn, float)[None, :] / k.wn[:, None])
    x, status, steps, _ = integrator.integrate_many(
        k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps, k.i_deps,
        k.eps_bound, k.deps_bound, *k.tableau)
    return {"x": x.reshape(k.shape + x.shape[1:]), "status": status.reshape(k.shape),
            "steps": steps.reshape(k.shape + (2,))[..., 0]}


def kernel(system: str, p: Params, o: Options) -> dict[str, np.ndarray]:
    """Every initial state of every grid point to the horizon; tail metrics per initial state, end states."""
    sys_ = systems.get(system)
    s = o.solver
    tn = tail_grid(s)
    b = p.broadcast()
    runs = []
    for y0 in initial_states(sys_, b, o.initial):
        r = run_from(sys_, b, y0, tn, s)
        m = simulation.tail_metrics(sys_, r["x"], tn, b, stick_velocity=float(s.stick_velocity), status=r["status"])
        m["status"], m["steps"] = r["status"].astype("int8"), r["steps"]
        de = r["x"][..., sys_.index("deps")]
        half = de.shape[-1] // 2
        early, late = (0.5 * np.ptp(part, axis=-1) for part in (de[..., :half], de[..., half:]))
        with np.errstate(invalid="ignore", divide="ignore"):
            m["transient"] = np.abs(np.log(late / early)) > np.log1p(o.drift)
        runs.append(m)
    nan = np.full(b.shape, np.nan)
    out = {name: np.stack([m.get(name, nan) for m in runs], axis=-1) for name in PER_INITIAL + ("transient",)}
    amp, status = np.moveaxis(out["amp_deps"], -1, 0), np.moveaxis(out["status"], -1, 0)
    out["transient"] &= out["status"] == integrator.FINISHED
    out["n_end_states"] = end_states(amp, status, o.settle * np.abs(np.asarray(b.vr, float)), o.rtol,
                                     np.moveaxis(out["transient"], -1, 0))
    out["coexist"] = out["n_end_states"] > 1
    out["linear_stable"] = stability.is_stable(sys_, p)
    return out


def _options(ctx: Context, settings: Settings) -> Options:
    key = "figure.options.coexistence"
    starts = []
    if not settings.initial:
        raise OptionError(f"{key}.initial", "needs at least one initial state")
    for i, raw in enumerate(settings.initial):
        label = str(raw.label or i)
        if raw.start not in STARTS:
            raise OptionError(f"{key}.initial.{i}.start", f"must be one of {', '.join(STARTS)} (got {raw.start!r})")
        for name in ("perturb", "kick"):
            if not math.isfinite(getattr(raw, name)):
                raise OptionError(f"{key}.initial.{i}.{name}", f"must be finite (got {getattr(raw, name)})")
        if len(label) > 16:
            raise OptionError(f"{key}.initial.{i}.label", f"at most 16 characters (got {label!r})")
        starts.append(Start(label, raw.start, float(raw.perturb), float(raw.kick)))
    labels = [s.label for s in starts]
    if len(set(labels)) != len(labels):
        raise OptionError(f"{key}.initial", f"labels must differ (got {labels})")
    if not (math.isfinite(settings.settle) and settings.settle > 0):
        raise OptionError(f"{key}.settle", f"must be > 0 (got {settings.settle})")
    for name in ("rtol", "drift"):
        value = getattr(settings, name)
        if not (math.isfinite(value) and value > 0):
            raise OptionError(f"{key}.{name}", f"must be > 0 (got {value})")
    return Options(ctx.solver, tuple(starts), float(settings.settle), float(settings.rtol), float(settings.drift))


COEXISTENCE = Analysis(
    "coexistence", _options, variables, kernel, plane=True,
    coords=lambda o: {"initial": (np.array(o.labels, dtype="U16"), {"long_name": "initial state of the run"})},
    identity=lambda o: {**solver_identity(*INTEGRATION, "tail", "tail_samples", "stick_velocity")(o.solver),
                        "initial": [dataclasses.asdict(s) for s in o.initial], "settle": o.settle, "rtol": o.rtol,
                        "drift": o.drift},
    config_groups=("solver",),
)
