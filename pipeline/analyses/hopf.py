"""``hopf``: Hopf curves by continuation over the linear stability map (beyond the paper, Fig. 22).

The grid is the linear one (margin and Routh–Hurwitz flag at every point, :mod:`.linear`);
it only seeds the curves. Once a panel's grid is whole, per system and family member, the
boundary (margin = 0) is refined by bisection (:func:`fistage.boundary.refine`, stored as
``boundary_x``/``boundary_y`` like a linear panel's) and the Hopf curves through its vertices
are continued in the plane by pseudo-arclength (:func:`fistage.hopf.continue_hopf`), with ω
and the first Lyapunov coefficient l1 at every point and the special points located along
them. A vertex already on a traced curve seeds nothing, so every component is traced once.
"""

from __future__ import annotations

import ast
import dataclasses
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from fistage import boundary, hopf, stability, systems
from fistage.params import LONG_NAMES, UNITS, Params

from ..dataset import SYSTEM
from ..grid import Grid, parse_expression, point_params
from . import linear
from .base import Analysis, Context, OptionError, numeric_options

POINT = "hopf_point"
SPECIAL = "special"
CURVE = "hopf_curve"
END = "end"
#: codes of hopf_criticality
SUPERCRITICAL, SUBCRITICAL, UNDETERMINED = -1, 1, 0


@dataclass(frozen=True)
class HopfOptions:
    #: boundaries (the seeds) are located between grid points to this relative tolerance
    boundary_rtol: float = 1e-6
    continuation: hopf.ContinuationOptions = field(default_factory=hopf.ContinuationOptions)


def _linear_options(o: HopfOptions) -> linear.LinearOptions:
    return linear.LinearOptions(isolated=False, boundary_rtol=o.boundary_rtol)


def variables(o: HopfOptions):
    return linear.variables(_linear_options(o))


def kernel(system: str, p: Params, o: HopfOptions) -> dict[str, np.ndarray]:
    return linear.kernel(system, p, _linear_options(o))


def _names(text: str) -> set[str]:
    return {n.id for n in ast.walk(parse_expression(text)) if isinstance(n, ast.Name)}


def hopf_block(system: str, base: dict, derived: dict, family: dict, plane: dict, margin: np.ndarray,
               log: tuple[bool, bool], o: HopfOptions) -> dict:
    """Refined boundary and the Hopf curves through it, in one plane of a family member; runs on a worker."""
    (xn, xv), (yn, yv) = plane.items()
    sys_ = systems.get(system)
    params = point_params({**base, **family}, derived)

    def evaluate(xs, ys):
        return stability.margin(sys_, point_params({**base, **family, xn: xs, yn: ys}, derived))

    bx, by = boundary.refine(margin, xv, yv, evaluate, log_x=log[0], log_y=log[1], rtol=o.boundary_rtol)
    out = {"boundary_x": bx, "boundary_y": by}
    ok = np.isfinite(bx)
    if not ok.any():
        return {**out, "curves": [], "special": []}
    pl = hopf.plane(sys_, params, xn, yn, (xv[0], xv[-1], yv[0], yv[-1]), log,
                    pid=bool(np.any(np.asarray(params.ki) != 0)) or "ki" in (xn, yn))
    result = hopf.continue_hopf(pl, list(zip(bx[ok], by[ok])), o.continuation)
    out["boundary_hopf_distance"] = vertex_distance(result, bx, by, xv)
    curves = [dict(x=c.x, y=c.y, omega=c.omega, l1=c.l1, boundary=c.boundary, ends=c.ends) for c in result.curves]
    special = [dataclasses.asdict(s) for s in result.special]
    return {**out, "curves": curves, "special": special}


def vertex_distance(result: hopf.HopfResult, bx: np.ndarray, by: np.ndarray, xv: np.ndarray) -> np.ndarray:
    """Relative distance of each refined boundary vertex from the continued curve, along the grid line
    the vertex was bisected on (x fixed when it sits on a grid value of x, else y): the curve's
    crossing of that line is found by its own corrector. NaN between polylines."""
    out = np.full(len(bx), np.nan)
    pl = result.plane
    for i in np.flatnonzero(np.isfinite(bx)):
        k = 0 if np.any(xv == bx[i]) else 1
        X, Y = pl.to_internal(bx[i], by[i])
        best = np.inf
        for ci, c in enumerate(result.curves):
            near = np.flatnonzero(np.hypot(c.u[:, 0] - X, c.u[:, 1] - Y) <= 0.05)
            # one start per run of nearby points: near a double Hopf point two branches pass
            for run in np.split(near, np.flatnonzero(np.diff(near) > 1) + 1) if len(near) else []:
                j = run[np.argmin(np.hypot(c.u[run, 0] - X, c.u[run, 1] - Y))]
                hit = hopf.crossing(result, ci, k, bx[i] if k == 0 else by[i], start=int(j))
                if hit is not None:
                    moving, found = (by[i], hit[1]) if k == 0 else (bx[i], hit[0])
                    best = min(best, abs(found - moving) / abs(moving))
        out[i] = best
    return out


def derive(run, grid: Grid, plane: tuple[str, str], o: HopfOptions, read) -> xr.Dataset:
    """Refined boundary, Hopf curves (points NaN-separated along ``hopf_point``, how each curve ends
    along ``hopf_curve``) and special points (along ``special``), per system and family member."""
    xn, yn = plane
    for name, text in grid.derived.items():
        if _names(text) & {xn, yn}:
            raise OptionError(f"figure.derived.{name}", f"a hopf panel cannot tie {name} to its plane's axes "
                                                        f"({xn}, {yn}): the continuation moves them freely")
    keys, tasks, family_names, family_shape = linear.member_tasks(grid, plane, read("margin"), o)
    results = dict(zip(keys, run(hopf_block, tasks, "Hopf curves")))
    lead = (len(grid.systems), *family_shape)

    def size(r, what):
        if what == "vertex":
            return len(r["boundary_x"])
        if what == POINT:
            return sum(len(c["x"]) for c in r["curves"]) + max(0, len(r["curves"]) - 1)
        return len(r[what])

    n_vertex, n_point, n_curve, n_special = (max([1] + [size(r, w) for r in results.values()])
                                             for w in ("vertex", POINT, "curves", "special"))
    bx, by = np.full(lead + (n_vertex,), np.nan), np.full(lead + (n_vertex,), np.nan)
    bd = np.full(lead + (n_vertex,), np.nan)
    hx, hy, hw, hl = (np.full(lead + (n_point,), np.nan) for _ in range(4))
    crit = np.zeros(lead + (n_point,), np.int8)
    onb = np.zeros(lead + (n_point,), bool)
    cidx = np.full(lead + (n_point,), -1, np.int16)
    ends = np.full(lead + (n_curve, 2), -1, np.int8)
    sk = np.full(lead + (n_special,), -1, np.int8)
    sx, sy, sw = (np.full(lead + (n_special,), np.nan) for _ in range(3))
    for key, r in results.items():
        bx[key][: len(r["boundary_x"])], by[key][: len(r["boundary_y"])] = r["boundary_x"], r["boundary_y"]
        if "boundary_hopf_distance" in r:
            bd[key][: len(r["boundary_x"])] = r["boundary_hopf_distance"]
        at = 0
        for ci, c in enumerate(r["curves"]):
            n = len(c["x"])
            sl = slice(at, at + n)
            hx[key][sl], hy[key][sl], hw[key][sl], hl[key][sl] = c["x"], c["y"], c["omega"], c["l1"]
            crit[key][sl] = np.where(c["l1"] < 0, SUPERCRITICAL, np.where(c["l1"] > 0, SUBCRITICAL, UNDETERMINED))
            onb[key][sl] = c["boundary"]
            cidx[key][sl] = ci
            ends[key][ci] = [hopf.ENDS.index(e) for e in c["ends"]]
            at += n + 1                        # one NaN between curves
        for si, sp in enumerate(r["special"]):
            sk[key][si] = hopf.KINDS.index(sp["kind"])
            sx[key][si], sy[key][si], sw[key][si] = sp["x"], sp["y"], sp["omega"]
    fam = tuple(family_names)
    pdims, cdims, sdims = (SYSTEM, *fam, POINT), (SYSTEM, *fam, CURVE, END), (SYSTEM, *fam, SPECIAL)
    c = o.continuation
    how = (f"pseudo-arclength continuation of Re p(iω) = Im p(iω)/ω = 0 (p: characteristic polynomial at the "
           f"slipping equilibrium), corrector tolerance {c.tol:g}, steps {c.h_min:g}–{c.h_max:g} of the box")
    l1_meaning = ("first Lyapunov coefficient (Kuznetsov Eq. 3.20) with ⟨q, q⟩ = 1 in the state's SI units; "
                  "< 0 supercritical, > 0 subcritical")
    kinds = " ".join(hopf.KINDS)
    return xr.Dataset({
        "boundary_x": ((SYSTEM, *fam, "vertex"), bx, {
            "parameter": xn, "units": UNITS[xn], "long_name": f"boundary: {LONG_NAMES[xn]}",
            "description": "vertices of the margin = 0 polylines, NaN between polylines, located to relative "
                           f"tolerance {o.boundary_rtol:g} (the seeds of the continuation)"}),
        "boundary_y": ((SYSTEM, *fam, "vertex"), by, {"parameter": yn, "units": UNITS[yn],
                                                      "long_name": f"boundary: {LONG_NAMES[yn]}",
                                                      "description": "as boundary_x"}),
        "boundary_hopf_distance": ((SYSTEM, *fam, "vertex"), bd, {
            "units": "1", "long_name": "distance of a boundary vertex from the Hopf curve",
            "description": "relative difference between each refined vertex and the continued curve's crossing "
                           "of the grid line it was bisected on (the curve's own corrector); inf: no curve "
                           "near it, NaN between polylines"}),
        "hopf_x": (pdims, hx, {"parameter": xn, "units": UNITS[xn], "long_name": f"Hopf curve: {LONG_NAMES[xn]}",
                               "description": f"points of the Hopf curves, NaN between curves; {how}"}),
        "hopf_y": (pdims, hy, {"parameter": yn, "units": UNITS[yn], "long_name": f"Hopf curve: {LONG_NAMES[yn]}",
                               "description": "as hopf_x"}),
        "hopf_omega": (pdims, hw, {"units": "rad/s", "long_name": "Hopf frequency ω",
                                   "description": "the eigenvalues ±iω on the imaginary axis at each curve point"}),
        "hopf_l1": (pdims, hl, {"units": "1/(s·state²)", "long_name": "first Lyapunov coefficient l1",
                                "description": l1_meaning}),
        "hopf_criticality": (pdims, crit, {
            "units": "1", "long_name": "criticality of the Hopf bifurcation",
            "description": "sign of l1: −1 supercritical (small stable cycle), 1 subcritical (unstable cycle "
                           "around a stable equilibrium), 0 neither or between curves",
            "flag_values": [SUPERCRITICAL, UNDETERMINED, SUBCRITICAL],
            "flag_meanings": "supercritical undetermined subcritical"}),
        "hopf_on_boundary": (pdims, onb, {
            "units": "1", "long_name": "Hopf point on the stability boundary",
            "description": "every other eigenvalue has Re < 0 (Routh–Hurwitz on p(s)/(s² + ω²)): the curve "
                           "bounds the stable region here; elsewhere it lies inside the unstable region"}),
        "hopf_curve_index": (pdims, cidx, {"units": "1", "long_name": "curve of each point",
                                           "description": "index along hopf_curve, −1 between curves"}),
        "hopf_curve_end": (cdims, ends, {
            "units": "1", "long_name": "how each curve ends (start, end)",
            "description": "code into flag_meanings; −1: no such curve",
            "flag_values": list(range(len(hopf.ENDS))), "flag_meanings": " ".join(hopf.ENDS)}),
        "special_kind": (sdims, sk, {"units": "1", "long_name": "kind of special point",
                                     "description": "code into flag_meanings; −1: none",
                                     "flag_values": list(range(len(hopf.KINDS))), "flag_meanings": kinds}),
        "special_x": (sdims, sx, {"parameter": xn, "units": UNITS[xn], "long_name": f"special point: {LONG_NAMES[xn]}",
                                  "description": "located by regula falsi on its test function along the curve"}),
        "special_y": (sdims, sy, {"parameter": yn, "units": UNITS[yn], "long_name": f"special point: {LONG_NAMES[yn]}",
                                  "description": "as special_x"}),
        "special_omega": (sdims, sw, {"units": "rad/s", "long_name": "frequency at the special point",
                                      "description": "ω of the traced curve there (at a double Hopf point, the "
                                                     "pair of the curve it was found on)"}),
    })


def _options(ctx: Context) -> HopfOptions:
    if ctx.isolated:
        raise OptionError("figure.isolated", "a hopf panel continues the Hopf curves of the coupled friction "
                                             "model only, not the friction-isolated limit; set figure.isolated=false")
    raw = dict(ctx.panel.continuation) if ctx.panel is not None else {}
    where = ctx.panel.continuation_keys if ctx.panel is not None else {}

    def key_of(name: str) -> str:
        return where.get(name, f"figure.continuation.{name}")

    cont = numeric_options(hopf.ContinuationOptions, raw, key_of, "continuation")
    return HopfOptions(boundary_rtol=ctx.boundary_rtol, continuation=cont)


HOPF = Analysis("hopf", _options, variables, kernel, plane=True, derive=derive)
