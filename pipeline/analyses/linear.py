"""``linear``: the stability margin and flag at every grid point, and the refined boundary.

The margin is max Re λ of the Jacobian at the slipping equilibrium (Eq. 22–29);
the flag is Routh–Hurwitz on the characteristic polynomial — an independent
route, cross-checked in the tests. With ``figure.isolated`` also the exact
friction-isolated limit ρ_f → 0 (Eq. 36) and the three classes of Fig. 5. Once
a panel's grid is whole, the boundary (margin = 0) in its plane is located by
bisection on the model, per system and family member.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from fistage import boundary, stability, systems
from fistage.params import LONG_NAMES, UNITS, Params

from ..dataset import SYSTEM, Variable
from ..grid import Grid, point_params
from .base import Analysis, Context, broadcast

CLASS_MEANINGS = ("stable_both", "unstable_coupled_stable_isolated", "unstable_both",
                  "stable_coupled_unstable_isolated")


@dataclass(frozen=True)
class LinearOptions:
    isolated: bool = False
    #: boundaries are located between grid points to this relative tolerance
    boundary_rtol: float = 1e-6


def variables(o: LinearOptions) -> list[Variable]:
    out = [
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)",
                 "largest real part of the eigenvalues of the Jacobian at the slipping equilibrium "
                 "(Eq. 22–29); negative is stable"),
        Variable("stable", "bool", "1", "linearly stable",
                 "Routh–Hurwitz criterion on the characteristic polynomial's coefficients"),
    ]
    if o.isolated:
        out += [
            Variable("margin_isolated", "float64", "1/s", "stability margin, friction isolated",
                     "max Re(λ) in the exact limit ρ_f → 0 (Eq. 36)"),
            Variable("stable_isolated", "bool", "1", "linearly stable, friction isolated",
                     "Routh–Hurwitz in the exact limit ρ_f → 0 (Eq. 36)"),
            Variable("stability_class", "int8", "1", "stability class (Fig. 5)",
                     "0: stable at v_r and isolated; 1: unstable at v_r, stable isolated; 2: unstable in both; "
                     "3: stable at v_r, unstable isolated",
                     attrs={"flag_values": [0, 1, 2, 3], "flag_meanings": " ".join(CLASS_MEANINGS)}),
        ]
    return out


def kernel(system: str, p: Params, o: LinearOptions) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    out = {"margin": stability.margin(sys_, p), "stable": stability.is_stable(sys_, p)}
    if o.isolated:
        out["margin_isolated"] = stability.margin(sys_, p, isolated=True)
        out["stable_isolated"] = stability.is_stable(sys_, p, isolated=True)
        s, si = out["stable"], out["stable_isolated"]
        out["stability_class"] = np.select([s & si, ~s & si, ~s & ~si], [0, 1, 2], 3).astype("int8")
    return broadcast(out, p.shape)


def boundary_block(system: str, base: dict, derived: dict, family: dict, plane: dict, margin: np.ndarray,
                   log: tuple[bool, bool], rtol: float):
    """Refined boundary (margin = 0) in one plane of a family member; runs on a worker."""
    (xn, xv), (yn, yv) = plane.items()
    sys_ = systems.get(system)

    def evaluate(xs, ys):
        return stability.margin(sys_, point_params({**base, **family, xn: xs, yn: ys}, derived))

    return boundary.refine(margin, xv, yv, evaluate, log_x=log[0], log_y=log[1], rtol=rtol)


def member_tasks(grid: Grid, plane: tuple[str, str], margin: np.ndarray, extra) -> tuple[list, list, list, tuple]:
    """One plane task per system and family member of a panel: keys (system index, *member index) and the
    arguments ``(system, base, derived, family, plane axes, margin there, log scales, extra)`` of a block
    function such as :func:`boundary_block`; with the family's names and shape."""
    xn, yn = plane
    family_names = [n for n in grid.axes if n not in plane]
    family_shape = tuple(len(grid.axes[n]) for n in family_names)
    xy = {xn: grid.axes[xn], yn: grid.axes[yn]}
    log = tuple(grid.scales[n] == "log" for n in (xn, yn))
    keys, tasks = [], []
    for s, system in enumerate(grid.systems):
        for idx in np.ndindex(*family_shape):
            family = {n: float(grid.axes[n][i]) for n, i in zip(family_names, idx)}
            keys.append((s, *idx))
            tasks.append((system, grid.base, grid.derived, family, xy, margin[(s, *idx)], log, extra))
    return keys, tasks, family_names, family_shape


def vertex_arrays(results: dict, n_systems: int, family_shape: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The refined polylines of every (system, family member) key, NaN-padded to a common ``vertex`` length."""
    n = max([1] + [len(bx) for bx, _ in results.values()])
    bx = np.full((n_systems, *family_shape, n), np.nan)
    by = np.full_like(bx, np.nan)
    for key, (x, y) in results.items():
        bx[key][: len(x)], by[key][: len(y)] = x, y
    return bx, by


def derive(run, grid: Grid, plane: tuple[str, str], o: LinearOptions, read) -> xr.Dataset:
    """The refined boundary of every system and family member, as ``boundary_x``/``boundary_y``."""
    xn, yn = plane
    keys, tasks, family_names, family_shape = member_tasks(grid, plane, read("margin"), float(o.boundary_rtol))
    results = dict(zip(keys, run(boundary_block, tasks, "boundaries")))
    bx, by = vertex_arrays(results, len(grid.systems), family_shape)
    dims = (SYSTEM, *family_names, "vertex")
    return xr.Dataset({
        "boundary_x": (dims, bx, {"parameter": xn, "units": UNITS[xn], "long_name": f"boundary: {LONG_NAMES[xn]}",
                                  "description": "vertices of the margin = 0 polylines, NaN between polylines, "
                                                 f"located to relative tolerance {o.boundary_rtol:g}"}),
        "boundary_y": (dims, by, {"parameter": yn, "units": UNITS[yn], "long_name": f"boundary: {LONG_NAMES[yn]}",
                                  "description": "as boundary_x"}),
    })


def _options(ctx: Context) -> LinearOptions:
    return LinearOptions(isolated=ctx.isolated, boundary_rtol=ctx.boundary_rtol)


LINEAR = Analysis("linear", _options, variables, kernel, plane=True, derive=derive)
