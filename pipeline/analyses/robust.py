"""``robust``: the worst-case stability margin over an uncertainty set at every grid point.

At every point of a gain plane (any plane: the uncertain parameters are taken from the set, the others
from the grid) the margin is maximised over the box of the ``uncertainty`` config group by
:func:`fistage.robust.worst_case`; stored beside it are the nominal margin and flag (the ``linear``
analysis at the grid's own parameters), ``stable_robust`` (margin_worst < 0: stable for every member
of the set) and the member that attains the worst case (``worst_<name>`` per uncertain parameter).
Once the grid is whole, both boundaries — robust (margin_worst = 0) and nominal (margin = 0) — are
refined by bisection on the model, as the linear ones.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import xarray as xr

from fistage import boundary, robust, stability, systems
from fistage.params import LONG_NAMES, UNITS, Params

from ..dataset import SYSTEM, Variable
from ..grid import Grid, point_params
from . import linear
from .base import Analysis, Context, OptionError, broadcast, numeric_options


@dataclass(frozen=True)
class RobustOptions:
    uset: robust.UncertaintySet
    search: robust.SearchOptions
    name: str = ""
    boundary_rtol: float = 1e-6


def variables(o: RobustOptions) -> list[Variable]:
    out = [
        Variable("margin_worst", "float64", "1/s", "worst-case stability margin",
                 f"max over the uncertainty set {o.name!r} of max Re(λ) at the slipping equilibrium "
                 "(global-then-local search, fistage.robust.worst_case); negative: stable for every member"),
        Variable("stable_robust", "bool", "1", "robustly stable", "margin_worst < 0"),
        Variable("margin", "float64", "1/s", "nominal stability margin max Re(λ)",
                 "max Re(λ) at the grid's own parameters (the linear analysis)"),
        Variable("stable", "bool", "1", "nominally stable", "Routh–Hurwitz at the grid's own parameters"),
    ]
    for n in o.uset.names:
        out.append(Variable(f"worst_{n}", "float64", UNITS[n], f"worst case: {LONG_NAMES[n]}",
                            "the member of the set that attains margin_worst"))
    return out


def kernel(system: str, p: Params, o: RobustOptions) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    shape = p.shape
    flat = Params(**{k: np.broadcast_to(v, shape).ravel() for k, v in p.broadcast().as_dict().items()})
    worst, vals = robust.worst_case(sys_, flat, o.uset, o.search)
    out = {"margin_worst": worst.reshape(shape), "stable_robust": (worst < 0).reshape(shape),
           "margin": stability.margin(sys_, p), "stable": stability.is_stable(sys_, p)}
    for i, n in enumerate(o.uset.names):
        out[f"worst_{n}"] = vals[:, i].reshape(shape)
    return broadcast(out, shape)


def boundary_block(system: str, base: dict, derived: dict, family: dict, plane: dict, margin: np.ndarray,
                   log: tuple[bool, bool], extra):
    """Refined robust boundary (margin_worst = 0) in one plane of a family member; runs on a worker."""
    rtol, uset, search = extra
    (xn, xv), (yn, yv) = plane.items()
    sys_ = systems.get(system)

    def evaluate(xs, ys):
        return robust.worst_case(sys_, point_params({**base, **family, xn: xs, yn: ys}, derived), uset, search)[0]

    return boundary.refine(margin, xv, yv, evaluate, log_x=log[0], log_y=log[1], rtol=rtol)


def derive(run, grid: Grid, plane: tuple[str, str], o: RobustOptions, read) -> xr.Dataset:
    """Robust and nominal boundaries: ``boundary_x/y`` (margin_worst = 0), ``nominal_boundary_x/y``."""
    xn, yn = plane
    nominal = linear.derive(run, grid, plane, linear.LinearOptions(boundary_rtol=o.boundary_rtol), read)
    keys, tasks, family_names, family_shape = linear.member_tasks(
        grid, plane, read("margin_worst"), (float(o.boundary_rtol), o.uset, o.search))
    results = dict(zip(keys, run(boundary_block, tasks, "robust boundaries")))
    bx, by = linear.vertex_arrays(results, len(grid.systems), family_shape)
    dims = (SYSTEM, *family_names, "vertex")
    desc = ("vertices of the margin_worst = 0 polylines, NaN between polylines, located to relative "
            f"tolerance {o.boundary_rtol:g}")
    out = xr.Dataset({
        "boundary_x": (dims, bx, {"parameter": xn, "units": UNITS[xn],
                                  "long_name": f"robust boundary: {LONG_NAMES[xn]}", "description": desc}),
        "boundary_y": (dims, by, {"parameter": yn, "units": UNITS[yn],
                                  "long_name": f"robust boundary: {LONG_NAMES[yn]}", "description": "as boundary_x"}),
    })
    nominal = nominal.rename({"boundary_x": "nominal_boundary_x", "boundary_y": "nominal_boundary_y",
                              "vertex": "nominal_vertex"})
    for v in nominal.data_vars.values():
        v.attrs["long_name"] = v.attrs["long_name"].replace("boundary:", "nominal boundary:")
    return xr.merge([out, nominal])


def resolve_set(raw: dict | None, nominal: Params, key: str = "uncertainty"
                ) -> tuple[robust.UncertaintySet, robust.SearchOptions]:
    """The set and search options of an ``uncertainty`` config as plain data; :class:`OptionError` naming
    the key (``uncertainty.ranges.fS: …``) on an unknown parameter, an empty or reversed interval or a
    non-physical range."""
    raw = dict(raw or {})
    ranges = dict(raw.get("ranges") or {})
    if not ranges:
        raise OptionError(f"{key}.ranges", "the uncertainty set is empty (give at least vr: [vr_min, vr_max])")
    try:
        uset = robust.UncertaintySet.from_mapping(ranges, nominal)
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise OptionError(f"{key}.ranges.{name}", msg) from None
    search = dict(raw.get("search") or {})
    opts = numeric_options(robust.SearchOptions, search, lambda k: f"{key}.search.{k}", "search")
    return uset, opts


def set_identity(uset: robust.UncertaintySet, search: robust.SearchOptions) -> dict:
    """What of a set determines the numbers: the resolved intervals and the search."""
    return {"ranges": [list(r) for r in uset.ranges], "search": dataclasses.asdict(search)}


def _options(ctx: Context) -> RobustOptions:
    uset, search = resolve_set(ctx.uncertainty, ctx.params)
    return RobustOptions(uset, search, str((ctx.uncertainty or {}).get("name", "")), ctx.boundary_rtol)


def _identity(o: RobustOptions) -> dict:
    return {**set_identity(o.uset, o.search), "boundary_rtol": o.boundary_rtol}


ROBUST = Analysis("robust", _options, variables, kernel, identity=_identity, plane=True, derive=derive,
                  config_groups=("uncertainty",))
