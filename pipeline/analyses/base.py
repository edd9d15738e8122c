"""The shape every analysis kind has; see :mod:`pipeline.analyses`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..dataset import Variable
from ..grid import grid_params


class OptionError(ValueError):
    """An analysis option is wrong; ``key`` names it in the config."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key
        self.message = message


@dataclass(frozen=True)
class PanelContext:
    """The panel an analysis's options are built for (a whole analysis needs its system and fixed values)."""

    name: str
    key: str                     # where it is configured: figure, or figure.panels.NAME
    systems: tuple[str, ...]
    fixed: dict
    #: the continuation settings, figure-wide merged with the panel's, and the key each one came from
    continuation: dict
    continuation_keys: dict


@dataclass(frozen=True)
class Context:
    """What an analysis may take its options from: typed values resolved from the config."""

    isolated: bool
    boundary_rtol: float
    solver: Any                  # fistage.simulation.SolverOptions
    identification: Any          # pipeline.config.IdentificationConfig as a plain object
    root: Any                    # the project directory (relative measurement paths resolve against it)
    outputs: Any = None          # paths.outputs: where every written file must stay (a Path)
    panel: PanelContext | None = None
    uncertainty: Any = None      # the ``uncertainty`` group as plain data (checked by the kinds that use it)
    params: Any = None           # the resolved params config (the nominal point of an uncertainty set)


@dataclass(frozen=True)
class Analysis:
    """One kind of analysis.

    ``kernel(system, params, options)`` runs on a worker over one block and returns arrays by
    variable name. ``plane``: the panel needs two axes to span a plane (and may have families).
    ``whole_first_axis``: one block spans the first axis (a root locus is tracked along it).
    ``derive(run, grid, plane, options, read)``: results that need a panel's whole grid (e.g.
    refined boundaries), given ``run(fn, args_list, desc)`` that maps tasks over the cluster.
    ``whole(params, options)``: an analysis computed at once in the client (no grid); its result's
    ``groups`` are stored by name, each with the role in its ``role`` attribute (default: its name).
    """

    name: str
    options: Callable[[Context], Any]
    variables: Callable[[Any], list[Variable]] = lambda options: []
    kernel: Callable | None = None
    #: extra dimensions: options → {dim: (values, attrs)}
    coords: Callable[[Any], dict] = lambda options: {}
    #: what of the options determines the numbers: options → plain dict
    identity: Callable[[Any], dict] = lambda options: dataclasses.asdict(options)
    plane: bool = False
    whole_first_axis: bool = False
    derive: Callable | None = None
    whole: Callable | None = None
    #: after a whole analysis is stored: (result, params, options) → a line to print, or None
    after: Callable | None = None
    #: roles of the stored groups a whole analysis writes (e.g. steady_state, frf); a grid analysis: its name
    roles: tuple[str, ...] = ()
    #: the non-dimensional time at which tail metrics start (options → t_n), stored for the plots
    tail_start: Callable[[Any], float | None] = lambda options: None
    #: config groups besides params and figure whose values it depends on (recorded with a store)
    config_groups: tuple[str, ...] = ()

    @property
    def groups(self) -> tuple[str, ...]:
        return self.roles or (self.name,)


def solver_identity(*names: str) -> Callable[[Any], dict]:
    """The solver settings an analysis's numbers depend on (the others stay out of its identity)."""
    def identity(opts) -> dict:
        return {n: getattr(opts, n) for n in names}
    return identity


#: Settings every simulation depends on: the method, its tolerances and bounds, the horizon.
INTEGRATION = ("method", "rtol", "atol", "max_steps", "divergence", "h0", "horizon_tn")


def broadcast(out: dict, shape) -> dict[str, np.ndarray]:
    return {k: np.broadcast_to(v, shape) for k, v in out.items()}


def run_block(kernel: Callable, options, system: str, base: dict, axes: dict, derived: dict,
              cases: list | None = None) -> dict:
    """One dask task: an analysis's kernel over one block of the grid."""
    return kernel(system, grid_params(base, axes, derived, cases), options)


def numeric_options(cls, raw: dict, key_of: Callable[[str], str], what: str):
    """``cls(**raw)`` for a dataclass of numeric settings, checked: an unknown key, a value that is not a number
    (or not an integer where the default is one) and what ``cls.check()`` refuses (``"<field>: …"``) end in an
    ``OptionError`` naming ``key_of(field)``."""
    known = {f.name: type(f.default) for f in dataclasses.fields(cls)}
    values = {}
    for key, value in raw.items():
        if key not in known:
            raise OptionError(key_of(key), f"unknown {what} setting {key!r}; known: "
                                           f"{', '.join(sorted(known))}")
        kind = known[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind is int and value != int(value)):
            raise OptionError(key_of(key), f"must be {'an integer' if kind is int else 'a number'} "
                                           f"(got {value!r})")
        values[key] = kind(value)
    options = cls(**values)
    try:
        options.check()
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise OptionError(key_of(name), msg) from None
    return options
