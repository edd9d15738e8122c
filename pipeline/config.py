"""Config schemas (Hydra structured configs), validation, hashing and store naming.

One config group per axis of choice: ``params`` (the physics, schema
:class:`fistage.params.Params`), ``figure`` (the sweep), ``cluster`` (where it
runs) and ``solver`` (the simulation integrator). A wrong key or type fails at
start-up naming the key; :func:`validate` then checks values (signs, sizes,
names) before any work starts.
"""

from __future__ import annotations

import hashlib
import inspect
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from fistage import friction, params as params_module, stability, systems
from fistage.params import Params

#: Bumped when the layout of a stored dataset changes; part of every store's hash.
DATASET_VERSION = 1
ANALYSES = ("linear",)
SYSTEMS = tuple(systems.SYSTEMS)
AXIS_NAMES = params_module.names()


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
class FigureConfig:
    name: str = MISSING
    title: str = ""
    caption: str = ""
    analysis: str = "linear"
    plot: str = "region"
    systems: list[str] = field(default_factory=lambda: ["alpha", "beta"])
    #: name → AxisConfig. Untyped here so that ``+figure.axes.vr={…}`` can add an axis from the
    #: command line; each entry is checked against AxisConfig by :func:`validate`.
    axes: dict[str, Any] = field(default_factory=dict)
    #: Parameters fixed away from their defaults for this figure, e.g. {ki: 0} (PD).
    fixed: dict[str, float] = field(default_factory=dict)
    #: Also evaluate the friction-isolated limit ρ_f → 0 (Eq. 36).
    isolated: bool = False
    #: Grid points per dask task (a task is a block of rows of the first axis).
    chunk_points: int = 20000


@dataclass
class ClusterConfig:
    #: ``tcp://HOST:PORT`` of a running dask scheduler to join; null starts a LocalCluster.
    address: Optional[str] = None
    n_workers: int = 2
    threads_per_worker: int = 1
    #: Worker processes (true) or threads inside this process (false).
    processes: bool = True
    progress: bool = True


@dataclass
class PathsConfig:
    outputs: str = "outputs"


@dataclass
class Config:
    params: Params = field(default_factory=Params)
    figure: FigureConfig = field(default_factory=FigureConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
    paths: PathsConfig = field(default_factory=PathsConfig)


def register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=Config)
    cs.store(group="params", name="params_schema", node=Params)
    cs.store(group="figure", name="figure_schema", node=FigureConfig)
    cs.store(group="cluster", name="cluster_schema", node=ClusterConfig)


class ConfigError(ValueError):
    """A config value is wrong; ``str()`` is one line that names the key."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key


def _check(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ConfigError(key, message)


def validate(cfg: DictConfig) -> None:
    """Check every value before any work starts; raise :class:`ConfigError` naming the key."""
    try:
        params_of(cfg, {}).check()
    except ValueError as exc:
        key, _, msg = str(exc).partition(": ")
        raise ConfigError(f"params.{key}", msg) from None
    fig = cfg.figure
    _check(fig.analysis in ANALYSES, "figure.analysis", f"unknown analysis {fig.analysis!r}; known: {', '.join(ANALYSES)}")
    _check(len(fig.systems) > 0, "figure.systems", "needs at least one system")
    for s in fig.systems:
        _check(s in SYSTEMS, "figure.systems", f"unknown system {s!r}; known: {', '.join(SYSTEMS)}")
    _check(len(set(fig.systems)) == len(fig.systems), "figure.systems", "a system is listed twice")
    _check(len(fig.axes) > 0, "figure.axes", "needs at least one axis")
    for name, raw in fig.axes.items():
        key = f"figure.axes.{name}"
        _check(name in AXIS_NAMES, key, f"unknown parameter {name!r}; axes are parameters: {', '.join(AXIS_NAMES)}")
        ax = axis_config(raw, key)
        if ax.points is not None:
            _check(len(ax.points) > 0, f"{key}.points", "must not be empty")
            _check(all(math.isfinite(v) for v in ax.points), f"{key}.points", "must be finite")
        else:
            for part in ("start", "stop", "num"):
                _check(getattr(ax, part) is not None, f"{key}.{part}", "is required (or give points)")
            _check(ax.num >= 1, f"{key}.num", f"must be ≥ 1 (got {ax.num})")
            _check(ax.scale in ("lin", "log"), f"{key}.scale", f"must be 'lin' or 'log' (got {ax.scale!r})")
            if ax.scale == "log":
                _check(ax.start > 0 and ax.stop > 0, key, "a log axis needs start, stop > 0")
        vals = axis_values(ax)
        try:
            params_of(cfg, {name: vals}).check()
        except ValueError as exc:
            raise ConfigError(key, str(exc)) from None
    for name in fig.fixed:
        _check(name in AXIS_NAMES, f"figure.fixed.{name}", f"unknown parameter {name!r}")
        _check(name not in fig.axes, f"figure.fixed.{name}", "is also an axis")
    _check(fig.chunk_points >= 1, "figure.chunk_points", f"must be ≥ 1 (got {fig.chunk_points})")
    cl = cfg.cluster
    _check(cl.n_workers >= 1, "cluster.n_workers", f"must be ≥ 1 (got {cl.n_workers})")
    _check(cl.threads_per_worker >= 1, "cluster.threads_per_worker", f"must be ≥ 1 (got {cl.threads_per_worker})")
    if cl.address is not None:
        _check(str(cl.address).startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")), "cluster.address",
               f"must look like tcp://HOST:PORT (got {cl.address!r})")


def axis_config(raw, key: str = "figure.axes") -> AxisConfig:
    """An axis entry checked against the :class:`AxisConfig` schema (keys and types)."""
    from omegaconf.errors import OmegaConfBaseException

    if not isinstance(raw, (dict, DictConfig)):
        raise ConfigError(key, f"must be a mapping with scale/start/stop/num or points (got {raw!r})")
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(AxisConfig), raw))
    except OmegaConfBaseException as exc:
        sub = f"{key}.{exc.key}" if getattr(exc, "key", None) else key
        raise ConfigError(sub, str(exc.msg).splitlines()[0]) from None


def axis_values(ax: AxisConfig):
    import numpy as np

    if not isinstance(ax, AxisConfig):
        ax = axis_config(ax)
    if ax.points is not None:
        return np.asarray(list(ax.points), dtype=float)
    if ax.scale == "log":
        return np.logspace(math.log10(ax.start), math.log10(ax.stop), ax.num)
    return np.linspace(ax.start, ax.stop, ax.num)


def params_of(cfg: DictConfig, overrides: dict[str, Any]) -> Params:
    """The figure's parameter set: ``params`` group, then ``figure.fixed``, then ``overrides``."""
    base = OmegaConf.to_container(cfg.params, resolve=True)
    base.update(OmegaConf.to_container(cfg.figure.fixed, resolve=True))
    base.update(overrides)
    return Params(**base)


# -- identity of a computation -------------------------------------------------------

#: Physics modules whose source is part of every store's hash: change the model, recompute.
_MODEL_MODULES = (friction, params_module, systems, stability)


def code_hash() -> str:
    h = hashlib.sha256()
    for mod in _MODEL_MODULES:
        h.update(inspect.getsource(mod).encode())
    return h.hexdigest()[:16]


def identity(cfg: DictConfig) -> dict:
    """What determines a dataset's contents: the physics and the sweep, not where it ran."""
    return {
        "dataset_version": DATASET_VERSION,
        "code": code_hash(),
        "params": OmegaConf.to_container(cfg.params, resolve=True),
        "figure": OmegaConf.to_container(cfg.figure, resolve=True),
    }


def config_hash(cfg: DictConfig) -> str:
    text = OmegaConf.to_yaml(OmegaConf.create(identity(cfg)), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: Overrides that do not change a dataset's contents and so keep its default name.
NEUTRAL_PREFIXES = ("cluster", "paths", "hydra")


def store_path(cfg: DictConfig, overrides: list[str]) -> Path:
    """``outputs/data/<fig>.zarr`` for the figure's own config, ``<fig>-<hash>.zarr`` for an overridden one."""
    relevant = [o for o in overrides
                if not o.lstrip("+~").split("=")[0].split(".")[0] in NEUTRAL_PREFIXES
                and not o.lstrip("+~").startswith("figure=")]
    name = cfg.figure.name if not relevant else f"{cfg.figure.name}-{config_hash(cfg)}"
    return Path(cfg.paths.outputs) / "data" / f"{name}.zarr"


def figure_path(cfg: DictConfig, overrides: list[str]) -> Path:
    stem = store_path(cfg, overrides).stem
    return Path(cfg.paths.outputs) / "figures" / f"{stem}.png"


__all__ = ["Config", "FigureConfig", "AxisConfig", "ClusterConfig", "ConfigError", "validate",
           "config_hash", "store_path", "figure_path", "params_of", "axis_values", "register"]
