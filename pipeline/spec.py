"""The boundary: a composed Hydra config becomes one frozen, typed, validated sweep spec.

:func:`resolve` runs once, where a config enters (the compute and plot
stages, the Python API). It checks every value — signs, sizes, names, that a
plot kind fits the analysis — and raises :class:`ConfigError` with one line
naming the key. It returns a :class:`Resolved`: the :class:`Sweep` (what is
computed: parameters, panels with their axes and plane, analysis options),
the :class:`View` (how it is drawn: titles, caption, plot kind, marks, which
states — read by the plot stage only), where it runs and where outputs go.
Below this module no code receives a ``DictConfig``.

A figure is one or more *panels*, each a grid of parameter axes: its own
``axes`` followed by the figure-wide ``figure.axes``. A panel's *plane* is two
of them (``figure.plane``, or the panel's ``plane``; by default its last two
axes); every other axis is a family dimension — one boundary line, or one
subplot, per value. A figure without ``panels`` has one panel, ``main``.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from fistage import systems
from fistage.params import Params, names
from fistage.simulation import SolverOptions

from . import analyses
from .analyses.base import Context, OptionError, PanelContext
from .analyses.simulate import TRAJECTORY_STATES
from .config import AxisConfig, ClusterConfig, IdentificationConfig, PanelConfig, solver_schema
from .dataset import MAIN
from .grid import ExpressionError, evaluate, parse_expression

ROOT = Path(__file__).resolve().parent.parent
#: Figure and panel names: they become file and group names, so nothing that leaves a folder.
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
PARAM_NAMES = names()
SYSTEMS = tuple(systems.SYSTEMS)


@dataclass(frozen=True)
class PlotKind:
    """What a kind of figure can draw: the panel roles it reads (a panel's role is its analysis, or an
    identification stage), how many family dimensions each such panel may have (None: any, one
    subplot per member), and whether it needs the friction-isolated limit."""

    roles: frozenset
    families: int | None = 0
    isolated: bool = False
    #: it draws every panel along one axis (no plane): an analysis that spans a plane runs along a line
    line: bool = False


PLOTS: dict[str, PlotKind] = {
    "region": PlotKind(frozenset({"linear"}), None), "families": PlotKind(frozenset({"linear"}), 1),
    "classes": PlotKind(frozenset({"linear"}), None, isolated=True), "locus": PlotKind(frozenset({"locus"})),
    "simmap": PlotKind(frozenset({"linear", "map"})), "timeseries": PlotKind(frozenset({"trajectories"})),
    "phase": PlotKind(frozenset({"trajectories"})), "cycles": PlotKind(frozenset({"trajectories"})),
    "section": PlotKind(frozenset({"poincare"})), "lyapmap": PlotKind(frozenset({"linear", "lyapunov"})),
    "stribeck": PlotKind(frozenset({"steady_state"})), "frf": PlotKind(frozenset({"frf"})),
    "hopf": PlotKind(frozenset({"hopf"}), None),
    "branches": PlotKind(frozenset({"cycles"})),
    "orbit": PlotKind(frozenset({"poincare", "lyapunov"}), line=True),
    "coexistence": PlotKind(frozenset({"hopf", "coexistence"})),
    "eq35": PlotKind(frozenset({"eq35"})),
    "atlas": PlotKind(frozenset({"routh"}), None),
    "robust": PlotKind(frozenset({"robust"}), None),
    "pareto": PlotKind(frozenset({"pareto"})),
}


class ConfigError(ValueError):
    """A config value is wrong; ``str()`` is one line that names the key."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key


# -- the spec -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[float, ...]
    scale: str                      # 'lin' or 'log': how it is spaced, refined and drawn


@dataclass(frozen=True)
class Case:
    label: str
    values: dict                    # parameter → value this case sets


@dataclass(frozen=True)
class PanelSpec:
    """What one panel computes."""

    name: str
    analysis: str
    systems: tuple[str, ...]
    axes: tuple[Axis, ...]          # grid order: family axes, then the plane (x, y)
    plane: tuple[str, ...]          # (x, y), or () for a panel without a plane
    fixed: dict                     # parameters set away from the params config
    derived: dict                   # parameter → expression in the others
    cases: tuple[Case, ...]
    chunk_points: int
    options: Any                    # the analysis's own options (a frozen dataclass)
    key: str                        # where it is configured: figure, or figure.panels.NAME

    @property
    def kind(self) -> analyses.Analysis:
        return analyses.get(self.analysis)


@dataclass(frozen=True)
class Sweep:
    """What a figure's store holds: everything that determines its numbers, nothing else."""

    figure: str
    params: Params
    panels: tuple[PanelSpec, ...]


@dataclass(frozen=True)
class PanelView:
    title: str
    marks: dict                     # colour → family value to highlight
    show: tuple[str, ...]           # states a trajectory plot shows
    case_labels: tuple[str, ...]
    zoom: tuple = ()                # ((lo, hi), (x0, y0, width, height)): insets of a branches plot


@dataclass(frozen=True)
class View:
    """How a figure is drawn; read by the plot stage only, never part of a store's identity."""

    figure: str
    title: str
    caption: str
    plot: str
    panels: dict                    # panel name → PanelView


@dataclass(frozen=True)
class Resolved:
    sweep: Sweep
    view: View
    cluster: ClusterConfig
    outputs: Path
    #: the science part of the config as plain data (params, figure without presentation, solver,
    #: identification): what the catalog compares to name the overrides that distinguish a store
    science: dict


# -- helpers ---------------------------------------------------------------------------------------

def _check(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ConfigError(key, message)


def _typed(schema, raw, key: str):
    """An untyped config entry checked against a dataclass schema (keys and types)."""
    if not isinstance(raw, (dict, DictConfig)):
        raise ConfigError(key, f"must be a mapping (got {raw!r})")
    try:
        if isinstance(raw, DictConfig):   # interpolations (e.g. ${params.vs}) resolve against the whole config
            raw = OmegaConf.to_container(raw, resolve=True)
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), raw))
    except OmegaConfBaseException as exc:
        sub = f"{key}.{exc.key}" if getattr(exc, "key", None) else key
        raise ConfigError(sub, str(exc.msg).splitlines()[0]) from None


def _axis(name: str, raw, key: str, resolution: int | None, max_points: int) -> Axis:
    """An axis's values: explicit points (sorted), or ``num`` points from start to stop."""
    ax = _typed(AxisConfig, raw, key)
    _check(name in PARAM_NAMES, key, f"unknown parameter {name!r}; axes are parameters: {', '.join(PARAM_NAMES)}")
    if ax.points is not None:
        _check(len(ax.points) > 0, f"{key}.points", "must not be empty")
        _check(len(ax.points) <= max_points, f"{key}.points", f"more than figure.max_points = {max_points}")
        _check(all(math.isfinite(v) for v in ax.points), f"{key}.points", "must be finite")
        _check(len(set(ax.points)) == len(ax.points), f"{key}.points", "has a value twice")
        values = np.sort(np.asarray(list(ax.points), dtype=float))     # a grid axis runs one way
    else:
        for part in ("start", "stop", "num"):
            _check(getattr(ax, part) is not None, f"{key}.{part}", "is required (or give points)")
        for part in ("start", "stop"):
            _check(math.isfinite(getattr(ax, part)), f"{key}.{part}", f"must be finite (got {getattr(ax, part)})")
        num = int(resolution) if resolution is not None else ax.num
        _check(ax.num >= 1, f"{key}.num", f"must be ≥ 1 (got {ax.num})")
        _check(num <= max_points, f"{key}.num", f"{num} points: more than figure.max_points = {max_points}")
        _check(num == 1 or ax.start != ax.stop, key, f"start and stop are equal ({ax.start}) for {num} points")
        _check(ax.scale in ("lin", "log"), f"{key}.scale", f"must be 'lin' or 'log' (got {ax.scale!r})")
        if ax.scale == "log":
            _check(ax.start > 0 and ax.stop > 0, key, "a log axis needs start, stop > 0")
            values = np.logspace(math.log10(ax.start), math.log10(ax.stop), num)
        else:
            values = np.linspace(ax.start, ax.stop, num)
    return Axis(name, tuple(float(v) for v in values), str(ax.scale))


def _check_params(params: Params, changes: dict, key: str, derived: dict | None = None) -> None:
    try:
        fields = {**params.as_dict(), **changes}
        for name, text in (derived or {}).items():
            fields[name] = evaluate(text, fields)
        Params(**fields).check()
    except (ValueError, OverflowError, ZeroDivisionError) as exc:
        raise ConfigError(key, str(exc)) from None


def _solver(cfg: DictConfig) -> SolverOptions:
    """The ``solver`` group with the figure's own settings (``figure.solver``) on top, checked."""
    raw = OmegaConf.to_container(cfg.figure.solver, resolve=True)
    for key in raw:
        _check(key in SolverOptions.__dataclass_fields__, f"figure.solver.{key}", f"unknown solver setting {key!r}")
    try:
        merged = OmegaConf.merge(solver_schema(), OmegaConf.to_container(cfg.solver, resolve=True), raw)
        opts = SolverOptions(**OmegaConf.to_container(merged))
        opts.check()
    except OmegaConfBaseException as exc:
        raise ConfigError(f"solver.{exc.key}" if getattr(exc, "key", None) else "solver",
                          str(exc.msg).splitlines()[0]) from None
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise ConfigError(f"solver.{name}", msg) from None
    return opts


def _cluster(cfg: DictConfig) -> ClusterConfig:
    cl = _typed(ClusterConfig, cfg.cluster, "cluster")
    _check(cl.n_workers >= 1, "cluster.n_workers", f"must be ≥ 1 (got {cl.n_workers})")
    _check(cl.threads_per_worker >= 1, "cluster.threads_per_worker", f"must be ≥ 1 (got {cl.threads_per_worker})")
    if cl.jobqueue:
        _check(importlib.util.find_spec("dask_jobqueue") is not None, "cluster.jobqueue",
               "needs dask-jobqueue (.venv/bin/pip install dask-jobqueue)")
    if cl.address is not None:
        _check(str(cl.address).startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")), "cluster.address",
               f"must look like tcp://HOST:PORT (got {cl.address!r})")
    _check(math.isfinite(cl.connect_timeout) and cl.connect_timeout > 0, "cluster.connect_timeout",
           f"must be a positive number of seconds (got {cl.connect_timeout})")
    return cl


# -- panels ------------------------------------------------------------------------------------------

def _panel_configs(fig: DictConfig) -> list[tuple[str, str, PanelConfig]]:
    if not fig.panels:
        return [(MAIN, "figure", PanelConfig())]
    return [(str(name), f"figure.panels.{name}", _typed(PanelConfig, raw, f"figure.panels.{name}"))
            for name, raw in fig.panels.items()]


def _panel(cfg: DictConfig, params: Params, name: str, key: str, pc: PanelConfig, ctx: Context
           ) -> tuple[PanelSpec, PanelView]:
    fig = cfg.figure
    implicit = key == "figure"
    analysis = str(pc.analysis or fig.analysis)
    _check(analysis in analyses.REGISTRY, f"{key}.analysis" if pc.analysis else "figure.analysis",
           f"unknown analysis {analysis!r}; known: {', '.join(analyses.REGISTRY)}")
    kind = analyses.get(analysis)
    sys_names = tuple(pc.systems or fig.systems)
    _check(len(sys_names) > 0, f"{key}.systems", "needs at least one system")
    for s in sys_names:
        _check(s in SYSTEMS, f"{key}.systems" if pc.systems else "figure.systems",
               f"unknown system {s!r}; known: {', '.join(SYSTEMS)}")
    _check(len(set(sys_names)) == len(sys_names), f"{key}.systems", "a system is listed twice")
    fixed = {**OmegaConf.to_container(fig.fixed, resolve=True), **pc.fixed}
    for n in fixed:
        where = f"{key}.fixed.{n}" if n in pc.fixed else f"figure.fixed.{n}"
        _check(n in PARAM_NAMES, where, f"unknown parameter {n!r}")
        _check_params(params, {n: fixed[n]}, where)
    shared_cont = OmegaConf.to_container(fig.continuation, resolve=True)
    continuation = {**shared_cont, **pc.continuation}
    cont_keys = {k: f"{key}.continuation.{k}" if k in pc.continuation else f"figure.continuation.{k}"
                 for k in continuation}
    panel_ctx = dataclasses.replace(ctx, panel=PanelContext(name, key, sys_names, dict(fixed), continuation, cont_keys))
    schema = analyses.SETTINGS.get(analysis)
    try:
        if schema is None:
            options = kind.options(panel_ctx)
        else:           # the kind's own settings, figure.options.<kind>, checked against its schema
            raw = (fig.options or {}).get(analysis)
            options = kind.options(panel_ctx, _typed(schema, {} if raw is None else raw, f"figure.options.{analysis}"))
    except OptionError as exc:
        raise ConfigError(exc.key, exc.message) from None
    chunk = int(pc.chunk_points or fig.chunk_points)
    _check(chunk >= 1, f"{key}.chunk_points" if pc.chunk_points else "figure.chunk_points",
           f"must be ≥ 1 (got {chunk})")
    res, cap = fig.resolution, int(fig.max_points)
    own = {n: _axis(n, a, f"{key}.axes.{n}", res, cap) for n, a in pc.axes.items()}
    shared = {n: _axis(n, a, f"figure.axes.{n}", res, cap) for n, a in fig.axes.items() if n not in own}
    lengths = [len(a.values) for a in {**own, **shared}.values()] + [len(sys_names)]
    _check(math.prod(lengths) <= cap, "figure.max_points",
           f"panel {name!r} has {math.prod(lengths)} grid points ({' × '.join(map(str, lengths))}, the last "
           f"its systems), more than figure.max_points = {cap}")
    axes = {**own, **shared}
    derived = dict(pc.derived)
    for n, text in derived.items():
        dkey = f"{key}.derived.{n}"
        _check(n in PARAM_NAMES, dkey, f"unknown parameter {n!r}")
        _check(n not in axes, dkey, "is also an axis")
        try:
            parse_expression(text)
        except ExpressionError as exc:
            raise ConfigError(dkey, str(exc)) from None
    cases = []
    for i, raw in enumerate(pc.cases):
        ckey = f"{key}.cases.{i}"
        _check(isinstance(raw, dict), ckey, "must be a mapping of parameter values (and a label)")
        values = {}
        for n, value in raw.items():
            if n == "label":
                continue
            _check(n in PARAM_NAMES, f"{ckey}.{n}", f"unknown parameter {n!r}")
            _check(n not in axes, f"{ckey}.{n}", "is also an axis")
            _check(n not in derived, f"{ckey}.{n}", "is derived from other parameters")
            _check(isinstance(value, (int, float)) and not isinstance(value, bool), f"{ckey}.{n}",
                   f"must be a number (got {value!r})")
            values[n] = float(value)
        _check_params(params, {**fixed, **values}, ckey, derived)
        cases.append(Case(str(raw.get("label", i)), values))
    _check(len(axes) > 0 or len(cases) > 0 or kind.whole is not None, f"{key}.axes",
           "needs at least one axis or case")
    if kind.whole_first_axis:
        _check(len(axes) == 1, f"{key}.axes", f"a {analysis} runs along exactly one axis")
    # the plane: declared, or the last two axes; every other axis is a family
    declared = pc.plane if pc.plane is not None else fig.plane
    plane_key = f"{key}.plane" if pc.plane is not None else "figure.plane"
    plane: tuple[str, ...] = ()
    if fig.plot in PLOTS and PLOTS[fig.plot].line:
        _check(len(axes) == 1 and not cases, f"{key}.axes",
               f"plot {fig.plot!r} draws every panel along one axis (panel {name!r} has "
               f"{len(axes)}{' and cases' if cases else ''})")
        _check(declared is None, plane_key, f"plot {fig.plot!r} draws along one axis, without a plane")
    elif kind.plane and not (cases and not axes):      # a plane kind given cases alone runs at those points
        _check(len(axes) >= 2, f"{key}.axes", f"a {analysis} panel needs two axes to span its plane")
        _check(declared is not None or len(axes) == 2, "figure.plane",
               f"panel {name!r} has {len(axes)} axes ({', '.join(axes)}): name the two of its plane, "
               "e.g. figure.plane=[kp,kd]; the others are families")
        plane = tuple(declared) if declared is not None else tuple(axes)
        _check(len(plane) == 2 and plane[0] != plane[1], plane_key, f"must name two different axes (got {list(plane)})")
        for n in plane:
            _check(n in axes, plane_key, f"{n!r} is not an axis of panel {name!r}; axes: {', '.join(axes)}")
            _check(len(axes[n].values) >= 2, _axis_key(key, n, own), "an axis of the plane needs ≥ 2 values")
    for n, ax in axes.items():
        akey = _axis_key(key, n, own)
        _check_params(params, {**fixed, n: np.asarray(ax.values)}, akey, derived)
        if ax.scale == "log" and n in (plane or tuple(axes)):
            _check(bool(np.all(np.asarray(ax.values) > 0)), akey, "a log axis needs values > 0 (or scale: lin)")
    for n in fixed:
        _check(n not in axes, f"{key}.fixed.{n}" if n in pc.fixed else f"figure.fixed.{n}", "is also an axis")
    _check_params(params, fixed, f"{key}.fixed")
    for colour, value in pc.marks.items():
        _check(math.isfinite(value), f"{key}.marks.{colour}", "must be finite")
    for state in pc.show:
        _check(state in TRAJECTORY_STATES, f"{key}.show", f"unknown state {state!r}")
    zoom = tuple(_zoom(z, f"{key}.zoom.{i}") for i, z in enumerate(pc.zoom))
    ordered = [axes[n] for n in axes if n not in plane] + [axes[n] for n in plane]
    spec = PanelSpec(name, analysis, sys_names, tuple(ordered), plane, fixed, derived, tuple(cases), chunk,
                     options, key)
    view = PanelView(str(pc.title if not implicit else fig.title), dict(pc.marks), tuple(pc.show),
                     tuple(c.label for c in cases), zoom)
    return spec, view


def _zoom(z, key: str) -> tuple:
    """One inset of a branches plot: ((lo, hi), (x0, y0, width, height)), checked."""
    _check(hasattr(z, "keys") and set(z.keys()) == {"window", "at"}, key, "must be {window: [lo, hi], at: [x0, y0, "
           "width, height]}")
    window, at = ([*v] if hasattr(v, "__len__") and not isinstance(v, str) else [v] for v in (z["window"], z["at"]))
    nums = all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in window + at)
    _check(nums and len(window) == 2 and window[0] < window[1], f"{key}.window", f"must be [lo, hi], lo < hi (got "
           f"{window})")
    _check(nums and len(at) == 4 and all(0 <= v <= 1 for v in at) and at[2] > 0 and at[3] > 0, f"{key}.at",
           f"must be [x0, y0, width, height] in [0, 1] (got {at})")
    return (float(window[0]), float(window[1])), tuple(float(v) for v in at)


def _axis_key(key: str, name: str, own: dict) -> str:
    return f"{key}.axes.{name}" if name in own else f"figure.axes.{name}"


#: Figure keys that say how a figure is drawn, cut into tasks or limited, not what is computed: never
#: part of its identity, nor of the overrides that tell stores apart.
PRESENTATION = ("title", "caption", "plot", "chunk_points", "max_points")
PANEL_PRESENTATION = ("title", "marks", "show", "chunk_points", "zoom")


def science(cfg: DictConfig, sweep: Sweep) -> dict:
    """The part of the config that decides the numbers, as plain data (presentation removed)."""
    fig = OmegaConf.to_container(cfg.figure, resolve=True)
    for k in PRESENTATION:
        fig.pop(k, None)
    for panel in (fig.get("panels") or {}).values():
        for k in PANEL_PRESENTATION:
            panel.pop(k, None)
        for case in panel.get("cases") or []:
            case.pop("label", None)
    out = {"params": OmegaConf.to_container(cfg.params, resolve=True), "figure": fig}
    for group in sorted({g for p in sweep.panels for g in p.kind.config_groups}):
        out[group] = OmegaConf.to_container(cfg[group], resolve=True)
    out.get("identification", {}).pop("write_params", None)     # where a result goes is not what it is
    return out


def stored_bytes(spec: PanelSpec) -> int:
    """Uncompressed bytes of a panel's stored variables (an upper bound of its size on disk)."""
    kind = spec.kind
    if kind.whole is not None:
        return 0
    grid = math.prod(len(a.values) for a in spec.axes) * max(1, len(spec.cases))
    extra = {d: len(values) for d, (values, _) in kind.coords(spec.options).items()}
    total = 0
    for v in kind.variables(spec.options):
        n = len(spec.systems) * (grid if v.grid_dims else 1) * math.prod(extra.get(d, 1) for d in v.extra)
        total += n * np.dtype(v.dtype).itemsize
    return total


def _check_bytes(specs: list[PanelSpec], outputs: Path) -> None:
    """Refuse a sweep whose store would not fit on the disk that holds ``outputs``."""
    need = sum(stored_bytes(s) for s in specs)
    where = outputs.resolve()
    while not where.exists() and where != where.parent:
        where = where.parent
    free = shutil.disk_usage(where).free
    _check(need < 0.9 * free, "figure.max_points",
           f"the store needs up to {need / 1e9:.3g} GB, and {where} has {free / 1e9:.3g} GB free")


#: Bytes a block's result takes at once, per byte it stores, on its way from a worker's kernel to the
#: store: the result, its serialised copy, and the copy the client receives and compresses (measured for
#: the design atlas, README "Design atlas").
BLOCK_COPIES = 4


def block_points(spec: PanelSpec) -> int:
    """Grid points of a panel's largest block (a dask task): whole rows of its first axis, at least one."""
    lengths = [len(a.values) for a in spec.axes]
    if spec.cases:                              # the grid's first axis is the case axis (pipeline.grid)
        lengths = [len(spec.cases), *lengths]
    if not lengths:
        return 1
    first, inner = lengths[0], math.prod(lengths[1:])
    if spec.kind.whole_first_axis:
        return first * inner
    return min(first, max(1, spec.chunk_points // max(inner, 1))) * inner


def _check_memory(specs: list[PanelSpec]) -> None:
    """Refuse a sweep whose blocks would not fit in this machine's memory (a block's result passes
    through the client here, wherever the workers run)."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    for s in specs:
        if s.kind.whole is not None:
            continue
        per_point = sum(np.dtype(v.dtype).itemsize * (1 if v.grid_dims else 0) for v in s.kind.variables(s.options))
        need = BLOCK_COPIES * block_points(s) * per_point
        key = f"{s.key}.chunk_points" if s.key != "figure" else "figure.chunk_points"
        if need >= 0.5 * total:
            first = "case" if s.cases else s.axes[0].name
            raise ConfigError(key, f"panel {s.name!r} has blocks of {block_points(s)} points ({need / 1e9:.3g} GB "
                              f"in flight each, at least one whole row of its first axis {first!r}), more than half "
                              f"of this machine's {total / 1e9:.3g} GB: lower chunk_points, or put a longer axis first")


def _check_plot(plot: str, specs: list[PanelSpec], isolated: bool) -> None:
    """The plot kind can draw these panels: their roles, their number of family dimensions."""
    kind = PLOTS[plot]
    roles = {r for s in specs for r in s.kind.groups}
    _check(kind.roles <= roles, "figure.plot",
           f"plot {plot!r} draws {', '.join(sorted(kind.roles))}; this figure computes {', '.join(sorted(roles))}")
    _check(not kind.isolated or isolated, "figure.plot", f"plot {plot!r} needs figure.isolated=true")
    for s in specs:
        # a root locus, or a panel a line plot draws, runs along its one axis; any other axis, or any beside a
        # plane, is a family
        along = s.kind.whole_first_axis or kind.line
        families = [a.name for a in s.axes if a.name not in s.plane][1 if along else 0:]
        if kind.families is not None and s.kind.name in kind.roles:
            hint = "; figure.plot=region draws one subplot per member" if s.kind.plane else ""
            _check(len(families) == kind.families, "figure.plot",
                   f"plot {plot!r} draws {kind.families} family dimension(s) beside the plane; panel {s.name!r} "
                   f"has {len(families)} ({', '.join(families) or 'none'}){hint}")


def resolve(cfg: DictConfig, check_plot: bool = True) -> Resolved:
    """Check every value of a composed config and turn it into the typed spec; :class:`ConfigError` if wrong.

    ``check_plot=False`` skips the check that the plot kind fits the panels (the catalog recomposes
    a store's science, which leaves the plot kind out)."""
    try:
        return _resolve(cfg, check_plot)
    except OmegaConfBaseException as exc:      # e.g. an interpolation that does not resolve
        key = getattr(exc, "full_key", None) or "config"
        raise ConfigError(str(key), str(getattr(exc, "msg", exc)).splitlines()[0]) from None


def _resolve(cfg: DictConfig, check_plot: bool) -> Resolved:
    try:
        params = Params(**OmegaConf.to_container(cfg.params, resolve=True))
        params.check()
    except OmegaConfBaseException:
        raise                                   # named by its key in resolve()
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise ConfigError(f"params.{name}", msg) from None
    fig = cfg.figure
    _check(fig.plot in PLOTS, "figure.plot", f"unknown plot {fig.plot!r}; known: {', '.join(PLOTS)}")
    _check(fig.analysis in analyses.REGISTRY, "figure.analysis",
           f"unknown analysis {fig.analysis!r}; known: {', '.join(analyses.REGISTRY)}")
    _check(fig.chunk_points >= 1, "figure.chunk_points", f"must be ≥ 1 (got {fig.chunk_points})")
    _check(fig.max_points >= 1, "figure.max_points", f"must be ≥ 1 (got {fig.max_points})")
    _check(bool(NAME.fullmatch(str(fig.name))), "figure.name",
           f"must be a plain name of letters, digits, - and _ (got {fig.name!r})")
    for pname in fig.panels or {}:
        _check(bool(NAME.fullmatch(str(pname))), f"figure.panels.{pname}",
               "a panel name must be letters, digits, - and _, starting with a letter or digit")
    _check(str(cfg.paths.outputs).strip() != "", "paths.outputs", "must not be empty")
    _check(fig.resolution is None or fig.resolution >= 2, "figure.resolution", f"must be ≥ 2 (got {fig.resolution})")
    _check(0 < fig.boundary_rtol < 0.1, "figure.boundary_rtol", f"must be in (0, 0.1) (got {fig.boundary_rtol})")
    solver = _solver(cfg)
    used = {str(pc.analysis or fig.analysis) for _, _, pc in _panel_configs(fig)}
    for kind_name in fig.options or {}:
        _check(kind_name in analyses.SETTINGS, f"figure.options.{kind_name}",
               f"no analysis takes options by that name; known: {', '.join(analyses.SETTINGS) or 'none'}")
        _check(kind_name in used, f"figure.options.{kind_name}", f"no panel of this figure runs {kind_name!r}")
    ident = _typed(IdentificationConfig, cfg.identification, "identification")
    ctx = Context(bool(fig.isolated), float(fig.boundary_rtol), solver, ident, ROOT, Path(str(cfg.paths.outputs)),
                  uncertainty=OmegaConf.to_container(cfg.uncertainty, resolve=True), params=params)
    specs, views = [], {}
    for name, key, pc in _panel_configs(fig):
        spec, view = _panel(cfg, params, name, key, pc, ctx)
        specs.append(spec)
        views[name] = view
    whole = [s.name for s in specs if s.kind.whole is not None]
    _check(not whole or len(whole) == len(specs), "figure.panels",
           f"panels {', '.join(whole)} are computed whole (no grid) and cannot share a figure with grid panels")
    if check_plot:
        _check_plot(str(fig.plot), specs, bool(fig.isolated))
    outputs = Path(str(cfg.paths.outputs))
    _check_bytes(specs, outputs)
    _check_memory(specs)
    sweep = Sweep(str(fig.name), params, tuple(specs))
    view = View(str(fig.name), str(fig.title), str(fig.caption), str(fig.plot), views)
    return Resolved(sweep, view, _cluster(cfg), outputs, science(cfg, sweep))
