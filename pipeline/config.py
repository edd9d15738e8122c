"""Config schemas (Hydra structured configs), validation, hashing and store naming.

One config group per axis of choice: ``params`` (the physics, schema
:class:`fistage.params.Params`), ``figure`` (the sweep), ``cluster`` (where it
runs). A wrong key or type fails at start-up naming the key; :func:`validate`
then checks values (signs, sizes, names) before any work starts.

A figure is one or more *panels*, each a grid of parameter axes. A panel's
axes are its own ``axes`` followed by the figure-wide ``figure.axes``; the last
two are the plane of a map, any before them are a family (one boundary line
per value). A figure without ``panels`` has one panel, ``main``, on
``figure.axes`` alone.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from fistage import (boundary, friction, integrator, kernels, lyapunov, params as params_module, simulation,
                     stability, systems)
from fistage.params import Params

#: Bumped when the layout of a stored dataset changes; part of every store's hash.
DATASET_VERSION = 3
ANALYSES = ("linear", "locus", "map", "trajectories", "lyapunov", "poincare", "identification")
SOLVER_ANALYSES = ("map", "trajectories", "lyapunov", "poincare")
SYSTEMS = tuple(systems.SYSTEMS)
PARAM_NAMES = params_module.names()
MAIN = "main"


@dataclass
class AxisConfig:
    """One grid dimension: ``num`` points from ``start`` to ``stop`` (``lin`` or ``log``),
    or an explicit list of ``points``."""

    scale: str = "log"
    start: Optional[float] = None
    stop: Optional[float] = None
    num: Optional[int] = None
    points: Optional[list[float]] = None


@dataclass
class PanelConfig:
    title: str = ""
    #: name → AxisConfig, before the figure-wide axes.
    axes: dict[str, Any] = field(default_factory=dict)
    #: Parameters fixed in this panel (over the figure's ``fixed``).
    fixed: dict[str, float] = field(default_factory=dict)
    #: Parameters tied to others, e.g. {vr: vs} or {fS: "fC * 6.5 / 5.1"} (Fig. 7).
    derived: dict[str, str] = field(default_factory=dict)
    #: Systems of this panel; null: the figure's.
    systems: Optional[list[str]] = None
    #: Family values to highlight, colour → value (e.g. {black: 0.0118}); the default value is red.
    marks: dict[str, float] = field(default_factory=dict)
    #: This panel's analysis; null: the figure's.
    analysis: Optional[str] = None
    #: Named parameter sets, one per index of a ``case`` dimension, e.g. [{label: "(2)", ki: 4.5e6}].
    cases: list[Any] = field(default_factory=list)
    #: States a trajectory plot shows (e.g. [eps_b, deps_b] for a phase portrait of the bearing).
    show: list[str] = field(default_factory=list)
    #: Grid points per dask task in this panel; null: the figure's.
    chunk_points: Optional[int] = None


@dataclass
class FigureConfig:
    name: str = MISSING
    title: str = ""
    caption: str = ""
    analysis: str = "linear"
    plot: str = "region"
    systems: list[str] = field(default_factory=lambda: ["alpha", "beta"])
    #: name → AxisConfig, shared by every panel. Untyped so that ``+figure.axes.vr={…}`` can add
    #: an axis from the command line; each entry is checked against AxisConfig by :func:`validate`.
    axes: dict[str, Any] = field(default_factory=dict)
    #: Parameters fixed away from their defaults for the whole figure, e.g. {ki: 0} (PD).
    fixed: dict[str, float] = field(default_factory=dict)
    #: name → PanelConfig; empty: one panel ``main`` on ``axes``.
    panels: dict[str, Any] = field(default_factory=dict)
    #: Also evaluate the friction-isolated limit ρ_f → 0 (Eq. 36).
    isolated: bool = False
    #: Locate boundaries (margin = 0) between grid points to this relative tolerance.
    boundary_rtol: float = 1.0e-6
    #: Grid points per dask task (a task is a block of rows of the first axis).
    chunk_points: int = 20000
    #: If set, the number of points of every start/stop axis (a quick look: figure.resolution=40).
    resolution: Optional[int] = None
    #: Solver settings this figure needs on top of the ``solver`` group (e.g. a longer horizon).
    solver: dict[str, Any] = field(default_factory=dict)


@dataclass
class ClusterConfig:
    #: ``tcp://HOST:PORT`` of a running dask scheduler to join; null starts a LocalCluster.
    address: Optional[str] = None
    n_workers: int = 2
    threads_per_worker: int = 1
    #: Worker processes (true) or threads inside this process (false).
    processes: bool = True
    progress: bool = True
    #: A batch-system cluster through dask-jobqueue, e.g. {kind: slurm, jobs: 4, cores: 8, memory: 16GB, …};
    #: every key but kind and jobs goes to the dask-jobqueue cluster class.
    jobqueue: Optional[dict[str, Any]] = None


@dataclass
class SolverConfig:
    """The nonlinear simulations: RODAS4 tolerances, horizon and tail metrics (Section 5)."""

    #: the Rosenbrock method: rodas4 (default) or rodas5 (fistage.integrator.METHODS)
    method: str = "rodas4"
    rtol: float = 1.0e-6
    #: absolute tolerance relative to each state's natural size (f_f,0/k_p, v_r, g(v_r), …)
    atol: float = 1.0e-6
    max_steps: int = 400000
    #: |ε| or |ε̇| beyond this many natural sizes ends a run as diverged
    divergence: float = 1.0e4
    #: first step (s)
    h0: float = 1.0e-7
    #: horizon in non-dimensional time t_n = ω_n·t (Eq. 30)
    horizon_tn: float = 300.0
    #: fraction of the horizon, at its end, over which tail metrics are taken
    tail: float = 0.5
    tail_samples: int = 3000
    #: samples of a kept trajectory over the whole horizon
    samples: int = 3001
    #: |v| below this counts as stuck (m/s)
    stick_velocity: float = 1.0e-4
    #: Lyapunov exponents: the transient left out (t_n), and the checkpoints of the running estimate
    lyapunov_transient_tn: float = 200.0
    lyapunov_checkpoints: int = 20
    #: Poincaré sections: at most this many crossings kept per trajectory
    poincare_points: int = 4000


@dataclass
class PathsConfig:
    outputs: str = "outputs"


@dataclass
class Config:
    params: Params = field(default_factory=Params)
    figure: FigureConfig = field(default_factory=FigureConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    identification: Any = None
    paths: PathsConfig = field(default_factory=PathsConfig)


def _div(a, b):
    return float(a) / float(b)


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=Config)
    cs.store(group="params", name="params_schema", node=Params)
    cs.store(group="figure", name="figure_schema", node=FigureConfig)
    cs.store(group="cluster", name="cluster_schema", node=ClusterConfig)
    cs.store(group="solver", name="solver_schema", node=SolverConfig)
    from .identify import IdentificationConfig   # noqa: PLC0415 (identify builds on this module)

    cs.store(group="identification", name="identification_schema", node=IdentificationConfig)
    for name, fn in {"div": _div, "mul": lambda a, b: float(a) * float(b), "sqrt": lambda a: math.sqrt(float(a))}.items():
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, fn)


class ConfigError(ValueError):
    """A config value is wrong; ``str()`` is one line that names the key."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key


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


def axis_config(raw, key: str = "figure.axes") -> AxisConfig:
    return raw if isinstance(raw, AxisConfig) else _typed(AxisConfig, raw, key)


def axis_values(ax) -> np.ndarray:
    ax = axis_config(ax)
    if ax.points is not None:
        return np.asarray(list(ax.points), dtype=float)
    if ax.scale == "log":
        return np.logspace(math.log10(ax.start), math.log10(ax.stop), ax.num)
    return np.linspace(ax.start, ax.stop, ax.num)


# -- panels ------------------------------------------------------------------------------

@dataclass
class Panel:
    """A panel resolved from the config: what :class:`pipeline.grid.Grid` is built from."""

    name: str
    title: str
    systems: list[str]
    axes: dict[str, AxisConfig]          # in grid order: panel axes, then figure axes
    fixed: dict[str, float]
    derived: dict[str, str]
    marks: dict[str, float]
    analysis: str
    cases: list[dict]
    show: list[str]
    chunk_points: int
    key: str = "figure"        # where the panel is configured: figure (implicit main) or figure.panels.NAME


def _resolved(ax: AxisConfig, resolution: Optional[int]) -> AxisConfig:
    if resolution is not None and ax.points is None:
        ax.num = int(resolution)
    return ax


def panels(fig: DictConfig) -> list[Panel]:
    res = fig.resolution
    figure_axes = {n: _resolved(axis_config(a, f"figure.axes.{n}"), res) for n, a in fig.axes.items()}
    figure_fixed = OmegaConf.to_container(fig.fixed, resolve=True)
    if not fig.panels:
        return [Panel(MAIN, str(fig.title), list(fig.systems), figure_axes, figure_fixed, {}, {}, str(fig.analysis),
                      [], [], int(fig.chunk_points))]
    out = []
    for name, raw in fig.panels.items():
        key = f"figure.panels.{name}"
        pc = _typed(PanelConfig, raw, key)
        own = {n: _resolved(axis_config(a, f"{key}.axes.{n}"), res) for n, a in pc.axes.items()}
        axes = {**own, **{n: a for n, a in figure_axes.items() if n not in own}}
        cases = [dict(c) for c in pc.cases]
        out.append(Panel(str(name), pc.title, list(pc.systems or fig.systems), axes,
                         {**figure_fixed, **pc.fixed}, dict(pc.derived), dict(pc.marks),
                         str(pc.analysis or fig.analysis), cases, list(pc.show),
                         int(pc.chunk_points or fig.chunk_points), key))
    return out


# -- tied parameters -----------------------------------------------------------------------

_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Name, ast.Load, ast.Constant, ast.Add, ast.Sub,
            ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)


def parse_expression(text: str, key: str) -> ast.Expression:
    """Arithmetic on parameter names and numbers only, e.g. ``fC * 6.5 / 5.1``."""
    try:
        tree = ast.parse(str(text), mode="eval")
    except SyntaxError:
        raise ConfigError(key, f"not an arithmetic expression: {text!r}") from None
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED):
            raise ConfigError(key, f"only + - * / ** on parameter names and numbers are allowed: {text!r}")
        if isinstance(node, ast.Name) and node.id not in PARAM_NAMES:
            raise ConfigError(key, f"unknown parameter {node.id!r} in {text!r}")
    return tree


def evaluate(text: str, values: dict):
    tree = parse_expression(text, "derived")
    return eval(compile(tree, "<derived>", "eval"), {"__builtins__": {}}, dict(values))  # noqa: S307 (checked AST)


# -- validation ----------------------------------------------------------------------------

def params_of(cfg: DictConfig, overrides: dict[str, Any]) -> Params:
    base = OmegaConf.to_container(cfg.params, resolve=True)
    base.update(overrides)
    return Params(**base)


def _check_params(cfg, changes: dict, key: str, derived: dict | None = None) -> None:
    try:
        fields = {**OmegaConf.to_container(cfg.params, resolve=True), **changes}
        for name, text in (derived or {}).items():
            fields[name] = evaluate(text, fields)
        Params(**fields).check()
    except ValueError as exc:
        raise ConfigError(key, str(exc)) from None


def validate(cfg: DictConfig) -> None:
    """Check every value before any work starts; raise :class:`ConfigError` naming the key."""
    try:
        params_of(cfg, {}).check()
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise ConfigError(f"params.{name}", msg) from None
    fig = cfg.figure
    from .plots import KINDS   # noqa: PLC0415

    _check(fig.plot in KINDS, "figure.plot", f"unknown plot {fig.plot!r}; known: {', '.join(KINDS)}")
    _check(fig.analysis in ANALYSES, "figure.analysis", f"unknown analysis {fig.analysis!r}; known: {', '.join(ANALYSES)}")
    for name in fig.fixed:
        _check(name in PARAM_NAMES, f"figure.fixed.{name}", f"unknown parameter {name!r}")
    _check(fig.chunk_points >= 1, "figure.chunk_points", f"must be ≥ 1 (got {fig.chunk_points})")
    _check(fig.resolution is None or fig.resolution >= 2, "figure.resolution",
           f"must be ≥ 2 (got {fig.resolution})")
    _check(0 < fig.boundary_rtol < 0.1, "figure.boundary_rtol", f"must be in (0, 0.1) (got {fig.boundary_rtol})")
    if fig.analysis == "identification":
        from .identify import validate as validate_identification   # noqa: PLC0415

        validate_identification(cfg)
    else:
        for panel in panels(fig):
            _validate_panel(cfg, panel)
    for key in fig.solver:
        _check(key in SolverConfig.__dataclass_fields__, f"figure.solver.{key}", f"unknown solver setting {key!r}")
    sv = effective_solver(cfg)
    _check(sv.method in integrator.METHODS, "solver.method",
           f"unknown method {sv.method!r}; known: {', '.join(integrator.METHODS)}")
    _check(0 < sv.rtol < 1, "solver.rtol", f"must be in (0, 1) (got {sv.rtol})")
    _check(sv.atol > 0, "solver.atol", f"must be > 0 (got {sv.atol})")
    _check(sv.max_steps >= 1, "solver.max_steps", f"must be ≥ 1 (got {sv.max_steps})")
    _check(sv.divergence > 1, "solver.divergence", f"must be > 1 (got {sv.divergence})")
    _check(sv.h0 > 0, "solver.h0", f"must be > 0 (got {sv.h0})")
    _check(sv.horizon_tn > 0, "solver.horizon_tn", f"must be > 0 (got {sv.horizon_tn})")
    _check(0 < sv.tail <= 1, "solver.tail", f"must be in (0, 1] (got {sv.tail})")
    _check(sv.tail_samples >= 3, "solver.tail_samples", f"must be ≥ 3 (got {sv.tail_samples})")
    _check(sv.samples >= 2, "solver.samples", f"must be ≥ 2 (got {sv.samples})")
    _check(sv.stick_velocity >= 0, "solver.stick_velocity", f"must be ≥ 0 (got {sv.stick_velocity})")
    if any(p.analysis == "lyapunov" for p in panels(fig)):
        _check(0 <= sv.lyapunov_transient_tn < sv.horizon_tn, "solver.lyapunov_transient_tn",
               f"must be in [0, horizon_tn) (got {sv.lyapunov_transient_tn})")
    _check(sv.lyapunov_checkpoints >= 2, "solver.lyapunov_checkpoints", f"must be ≥ 2 (got {sv.lyapunov_checkpoints})")
    _check(sv.poincare_points >= 1, "solver.poincare_points", f"must be ≥ 1 (got {sv.poincare_points})")
    cl = cfg.cluster
    _check(cl.n_workers >= 1, "cluster.n_workers", f"must be ≥ 1 (got {cl.n_workers})")
    _check(cl.threads_per_worker >= 1, "cluster.threads_per_worker", f"must be ≥ 1 (got {cl.threads_per_worker})")
    if cl.jobqueue:
        import importlib.util

        _check(importlib.util.find_spec("dask_jobqueue") is not None, "cluster.jobqueue",
               "needs dask-jobqueue (.venv/bin/pip install dask-jobqueue)")
    if cl.address is not None:
        _check(str(cl.address).startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")), "cluster.address",
               f"must look like tcp://HOST:PORT (got {cl.address!r})")


def effective_solver(cfg: DictConfig) -> DictConfig:
    """The ``solver`` group with the figure's own solver settings on top."""
    return OmegaConf.merge(cfg.solver, OmegaConf.to_container(cfg.figure.solver, resolve=True))


def _axis_key(panel: Panel, name: str, own: bool) -> str:
    return f"figure.panels.{panel.name}.axes.{name}" if own else f"figure.axes.{name}"


def _validate_panel(cfg, panel: Panel) -> None:
    pkey = panel.key
    own = set(cfg.figure.panels[panel.name].get("axes", {})) if pkey != "figure" else set()
    _check(len(panel.systems) > 0, f"{pkey}.systems", "needs at least one system")
    for s in panel.systems:
        _check(s in SYSTEMS, f"{pkey}.systems", f"unknown system {s!r}; known: {', '.join(SYSTEMS)}")
    _check(len(set(panel.systems)) == len(panel.systems), f"{pkey}.systems", "a system is listed twice")
    _check(panel.analysis in ANALYSES, f"{pkey}.analysis",
           f"unknown analysis {panel.analysis!r}; known: {', '.join(ANALYSES)}")
    _check(len(panel.axes) > 0 or len(panel.cases) > 0, f"{pkey}.axes", "needs at least one axis or case")
    for i, case in enumerate(panel.cases):
        ckey = f"{pkey}.cases.{i}"
        _check(isinstance(case, dict), ckey, "must be a mapping of parameter values (and a label)")
        for name, value in case.items():
            if name == "label":
                continue
            _check(name in PARAM_NAMES, f"{ckey}.{name}", f"unknown parameter {name!r}")
            _check(name not in panel.axes, f"{ckey}.{name}", "is also an axis")
            _check(name not in panel.derived, f"{ckey}.{name}", "is derived from other parameters")
            _check(isinstance(value, (int, float)) and not isinstance(value, bool), f"{ckey}.{name}",
                   f"must be a number (got {value!r})")
        _check_params(cfg, {**panel.fixed, **{k: v for k, v in case.items() if k != "label"}}, ckey, panel.derived)
    _check(panel.chunk_points >= 1, f"{pkey}.chunk_points", f"must be ≥ 1 (got {panel.chunk_points})")
    for state in panel.show:
        _check(state in ("eps_i", "eps", "eps_b", "deps", "deps_b", "z"), f"{pkey}.show", f"unknown state {state!r}")
    if panel.analysis == "locus":
        _check(len(panel.axes) == 1, f"{pkey}.axes", "a root locus runs along exactly one axis")
    for name, text in panel.derived.items():
        key = f"{pkey}.derived.{name}"
        _check(name in PARAM_NAMES, key, f"unknown parameter {name!r}")
        _check(name not in panel.axes, key, "is also an axis")
        parse_expression(text, key)
    for name, ax in panel.axes.items():
        key = _axis_key(panel, name, name in own)
        _check(name in PARAM_NAMES, key, f"unknown parameter {name!r}; axes are parameters: {', '.join(PARAM_NAMES)}")
        if ax.points is not None:
            _check(len(ax.points) > 0, f"{key}.points", "must not be empty")
            _check(all(math.isfinite(v) for v in ax.points), f"{key}.points", "must be finite")
            _check(len(set(ax.points)) == len(ax.points), f"{key}.points", "has a value twice")
        else:
            for part in ("start", "stop", "num"):
                _check(getattr(ax, part) is not None, f"{key}.{part}", "is required (or give points)")
            for part in ("start", "stop"):
                _check(math.isfinite(getattr(ax, part)), f"{key}.{part}", f"must be finite (got {getattr(ax, part)})")
            _check(ax.num >= 1, f"{key}.num", f"must be ≥ 1 (got {ax.num})")
            _check(ax.scale in ("lin", "log"), f"{key}.scale", f"must be 'lin' or 'log' (got {ax.scale!r})")
            if ax.scale == "log":
                _check(ax.start > 0 and ax.stop > 0, key, "a log axis needs start, stop > 0")
        _check_params(cfg, {**panel.fixed, name: axis_values(ax)}, key, panel.derived)
        plane = list(panel.axes)[-2:] if panel.analysis == "linear" else list(panel.axes)
        if ax.scale == "log" and name in plane:
            _check(bool(np.all(axis_values(ax) > 0)), key, "a log axis needs values > 0 (or scale: lin)")
    for name in panel.fixed:
        _check(name in PARAM_NAMES, f"{pkey}.fixed.{name}", f"unknown parameter {name!r}")
        _check(name not in panel.axes, f"{pkey}.fixed.{name}", "is also an axis")
    _check_params(cfg, panel.fixed, f"{pkey}.fixed")
    for colour, value in panel.marks.items():
        _check(math.isfinite(value), f"{pkey}.marks.{colour}", "must be finite")


# -- identity of a computation -------------------------------------------------------

#: Physics modules whose source is part of a store's hash: change the model, recompute.
_MODEL_MODULES = (friction, params_module, systems, stability, boundary)
_SOLVER_MODULES = (kernels, integrator, simulation, lyapunov)


def code_hash(with_solver: bool = False) -> str:
    """Hash of the source that decides what a store holds: the physics, and the pipeline code that
    maps a config to grid points and kernel outputs (grid.py, analyses.py)."""
    from . import analyses, grid   # noqa: PLC0415 (both build on this module)

    h = hashlib.sha256()
    for mod in _MODEL_MODULES + (grid, analyses) + (_SOLVER_MODULES if with_solver else ()):
        h.update(inspect.getsource(mod).encode())
    return h.hexdigest()[:16]


def identity(cfg: DictConfig) -> dict:
    """What determines a dataset's contents: the physics, the sweep and (for simulations) the
    solver — not where it ran."""
    with_solver = any(p.analysis in SOLVER_ANALYSES for p in panels(cfg.figure))
    out = {
        "dataset_version": DATASET_VERSION,
        "code": code_hash(with_solver),
        "params": OmegaConf.to_container(cfg.params, resolve=True),
        "figure": OmegaConf.to_container(cfg.figure, resolve=True),
    }
    if with_solver:
        out["solver"] = OmegaConf.to_container(effective_solver(cfg), resolve=True)
    if cfg.figure.analysis == "identification":
        out["identification"] = OmegaConf.to_container(cfg.identification, resolve=True)
    return out


def config_hash(cfg: DictConfig) -> str:
    text = OmegaConf.to_yaml(OmegaConf.create(identity(cfg)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: Overrides that do not change a dataset's contents and so keep its default name.
NEUTRAL_PREFIXES = ("cluster", "paths", "hydra")


def store_path(cfg: DictConfig, overrides: list[str]) -> Path:
    """``outputs/data/<fig>.zarr`` for the figure's own config, ``<fig>-<hash>.zarr`` for an overridden one."""
    relevant = [o for o in overrides
                if o.lstrip("+~").split("=")[0].split(".")[0] not in NEUTRAL_PREFIXES
                and not o.lstrip("+~").startswith("figure=")]
    name = cfg.figure.name if not relevant else f"{cfg.figure.name}-{config_hash(cfg)}"
    return Path(cfg.paths.outputs) / "data" / f"{name}.zarr"


def figure_path(cfg: DictConfig, overrides: list[str]) -> Path:
    stem = store_path(cfg, overrides).stem
    return Path(cfg.paths.outputs) / "figures" / f"{stem}.png"
