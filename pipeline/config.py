"""Hydra structured configs: one schema per config group, and nothing else.

One config group per axis of choice: ``params`` (the physics, schema
:class:`fistage.params.Params`), ``figure`` (the sweep and how it is drawn),
``cluster`` (where it runs), ``solver`` (the nonlinear simulations),
``identification`` (which measurements, which loss). A wrong key or type fails
at composition naming the key. What the values mean, and whether they are
valid, is decided once in :mod:`pipeline.spec`, which turns a composed config
into frozen typed objects; nothing below that line sees a ``DictConfig``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from fistage.params import Params
from fistage.simulation import SolverOptions


@dataclass
class AxisConfig:
    """One grid dimension: ``num`` points from ``start`` to ``stop`` (``lin`` or ``log``),
    or an explicit list of ``points`` (points win)."""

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
    #: The two axes of this panel's plane (x, y); null: the figure's ``plane``.
    plane: Optional[list[str]] = None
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
    #: A continuation's settings (analysis ``cycles``: parameter, start, stop, …), over the figure's.
    continuation: dict[str, Any] = field(default_factory=dict)
    #: Windows of the continued parameter drawn enlarged in insets of a branches plot, each
    #: {window: [lo, hi], at: [x0, y0, width, height]} (``at`` in fractions of the panel's upper axes).
    zoom: list[Any] = field(default_factory=list)


@dataclass
class FigureConfig:
    name: str = MISSING
    title: str = ""
    caption: str = ""
    analysis: str = "linear"
    plot: str = "region"
    systems: list[str] = field(default_factory=lambda: ["alpha", "beta"])
    #: name → AxisConfig, shared by every panel. Untyped so that ``+figure.axes.vr={…}`` can add
    #: an axis from the command line; each entry is checked against AxisConfig in pipeline.spec.
    axes: dict[str, Any] = field(default_factory=dict)
    #: The two axes of every panel's plane (x, y); an axis not in it is a family dimension.
    #: null: the last two axes of each panel.
    plane: Optional[list[str]] = None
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
    #: Refuse a sweep of more grid points than this, before any work (every shipped figure has ≥ 10× to spare).
    max_points: int = 10_000_000
    #: Solver settings this figure needs on top of the ``solver`` group (e.g. a longer horizon).
    solver: dict[str, Any] = field(default_factory=dict)
    #: Continuation settings shared by every panel (analysis ``hopf``: fistage.hopf.ContinuationOptions;
    #: analysis ``cycles``: fistage.cycles.CycleOptions); a panel's own ``continuation`` goes over them.
    continuation: dict[str, Any] = field(default_factory=dict)
    #: An analysis kind's own settings, by kind (pipeline.analyses.SETTINGS holds their schemas), e.g.
    #: {poincare: {section: eps}}; each is checked against its schema in pipeline.spec.
    options: dict[str, Any] = field(default_factory=dict)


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
    #: every key but kind and jobs goes to the dask-jobqueue cluster class (its interface, scheduler_options
    #: say where the scheduler listens: workers on other nodes must reach it).
    jobqueue: Optional[dict[str, Any]] = None
    #: Where a local cluster's scheduler, workers and dashboard listen: this machine only, unless told otherwise.
    host: str = "127.0.0.1"
    #: The dask dashboard's address (":0" would listen on every interface).
    dashboard_address: str = "127.0.0.1:0"
    #: Joining ``address``: connect, or stop with one line, within this many seconds.
    connect_timeout: float = 30.0
    #: Workers write the blocks they compute into the store themselves (they must see ``paths.outputs``
    #: at the same path); null: yes on a local cluster, no when joining ``address`` or on a batch system
    #: (then the blocks travel back and this process writes them).
    workers_write: Optional[bool] = None


def solver_schema():
    """The ``solver`` group's schema: :class:`fistage.simulation.SolverOptions` (its fields, types and
    defaults: the one place they are declared), as a writable structured config."""
    node = OmegaConf.structured(SolverOptions)
    OmegaConf.set_readonly(node, False)
    return node


@dataclass
class IdentificationConfig:
    """Friction identification (Figs. 18–19): measurement files, loss, where the result goes."""

    steady_state_csv: str = "data/measurements/steady_state_friction.csv"
    frf_csv: str = "data/measurements/frf.csv"
    loss: str = "soft_l1"
    f_scale_force: float = 0.1
    f_scale_frf: float = 0.1
    confidence: float = 0.95
    write_params: str = "conf/params/identified.yaml"


@dataclass
class UncertaintyConfig:
    """A box of uncertain parameters (robust analysis, design): ``ranges`` maps any of fC, fS, vs, sigma0,
    sigma1, sigma2, mt, mb, kfi, cfi and vr to ``[min, max]`` or ``{rel: r}`` (nominal·(1 ± r));
    ``search`` overrides :class:`fistage.robust.SearchOptions`. Checked in :mod:`pipeline.uncertainty`."""

    name: str = ""
    description: str = ""
    ranges: dict[str, Any] = field(default_factory=dict)
    search: dict[str, Any] = field(default_factory=dict)


@dataclass
class PathsConfig:
    outputs: str = "outputs"


@dataclass
class Config:
    params: Params = field(default_factory=Params)
    figure: FigureConfig = field(default_factory=FigureConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
    solver: Any = None                    # schema: solver_schema() (SolverOptions)
    identification: IdentificationConfig = field(default_factory=IdentificationConfig)
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig)
    design: Any = None                    # schema: pipeline.design.DesignConfig (read by make design only)
    paths: PathsConfig = field(default_factory=PathsConfig)


def _div(a, b):
    return float(a) / float(b)


def register() -> None:
    """Register the schemas and the arithmetic resolvers (``${div:…}``, ``${mul:…}``, ``${sqrt:…}``)."""
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=Config)
    cs.store(group="params", name="params_schema", node=Params)
    cs.store(group="figure", name="figure_schema", node=FigureConfig)
    cs.store(group="cluster", name="cluster_schema", node=ClusterConfig)
    cs.store(group="solver", name="solver_schema", node=solver_schema())
    cs.store(group="identification", name="identification_schema", node=IdentificationConfig)
    cs.store(group="uncertainty", name="uncertainty_schema", node=UncertaintyConfig)
    resolvers = {"div": _div, "mul": lambda a, b: float(a) * float(b), "sqrt": lambda a: math.sqrt(float(a))}
    for name, fn in resolvers.items():
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, fn)
