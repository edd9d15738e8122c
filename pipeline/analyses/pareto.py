"""``pareto``: the front of bandwidth against worst-case margin over an uncertainty set (computed whole).

For every system of the panel, the least worst-case margin over the other design variables (kd, ki)
at each of ``points`` values of kp (:func:`fistage.robust.pareto`: continued from the design optimum,
which is one of the points, then dominance passes); for System β a second front that also frees the FI
scalings υk, υc. The bandwidth is ω_b = √(kp/mα) at the nominal masses. Stored, per front and point:
kp, the bandwidth, the least worst-case margin, that margin re-certified by the certifying search
(:data:`fistage.robust.CERTIFY`), the variables attaining it, and whether the point is non-dominated
(no other point of the front has at least its bandwidth and at most its margin); per front, the design
optimum it was continued from (``make design``'s optimisation at the same bounds).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from fistage import robust, systems
from fistage.params import Params

from .base import Analysis, Context, OptionError
from .parts import Parts
from .robust import resolve_set, set_identity

DESIGNED = ("kd", "ki", "uk", "uc")


@dataclass
class Settings:
    """``figure.options.pareto``: the front's resolution and the design variables' bounds."""

    points: int = 10
    samples: int = 48
    iterations: int = 8
    rounds: int = 2
    seed: int = 3
    #: the design optimum the front is continued from: differential evolution as `make design` runs it
    design_seed: int = 1
    maxiter: int = 25
    popsize: int = 10
    kp: list = field(default_factory=lambda: [3.0e3, 3.0e5])
    kd: list = field(default_factory=lambda: [10.0, 3.0e3])
    ki: list = field(default_factory=lambda: [1.0e4, 1.0e7])
    uk: list = field(default_factory=lambda: [0.25, 4.0])
    uc: list = field(default_factory=lambda: [0.25, 100.0])


@dataclass(frozen=True)
class ParetoOptions:
    uset: robust.UncertaintySet
    search: robust.SearchOptions
    systems: tuple[str, ...]
    bounds: tuple[tuple[str, float, float], ...]
    points: int
    samples: int
    iterations: int
    seed: int
    rounds: int = 2
    design_seed: int = 1
    maxiter: int = 25
    popsize: int = 10


def _options(ctx: Context, s: Settings) -> ParetoOptions:
    uset, search = resolve_set(ctx.uncertainty, ctx.params)
    key = "figure.options.pareto"
    least = {"points": 2, "samples": 1, "iterations": 1, "rounds": 1, "design_seed": 0, "maxiter": 1, "popsize": 4}
    for name, lo in least.items():
        v = getattr(s, name)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise OptionError(f"{key}.{name}", f"must be an integer ≥ {lo} (got {v!r})")
    bounds = []
    for name in ("kp", *DESIGNED):
        b = list(getattr(s, name))
        if len(b) != 2 or not all(isinstance(v, (int, float)) for v in b) or not 0 < b[0] < b[1]:
            raise OptionError(f"{key}.{name}", f"must be [min, max] with 0 < min < max (got {b})")
        bounds.append((name, float(b[0]), float(b[1])))
    return ParetoOptions(uset, search, tuple(ctx.panel.systems), tuple(bounds), int(s.points), int(s.samples),
                         int(s.iterations), int(s.seed), int(s.rounds), int(s.design_seed), int(s.maxiter),
                         int(s.popsize))


def _identity(o: ParetoOptions) -> dict:
    return {**set_identity(o.uset, o.search), "systems": list(o.systems), "bounds": [list(b) for b in o.bounds],
            "points": o.points, "samples": o.samples, "iterations": o.iterations, "seed": o.seed, "rounds": o.rounds,
            "design_seed": o.design_seed, "maxiter": o.maxiter, "popsize": o.popsize}


def fronts(o: ParetoOptions) -> list[tuple[str, str, tuple[str, ...]]]:
    """(front name, system, design variables) of every front."""
    out = [(s, s, ("kp", "kd", "ki")) for s in o.systems]
    if "beta" in o.systems:
        out.append(("beta_fi", "beta", ("kp", "kd", "ki", "uk", "uc")))
    return out


def nondominated(bandwidth: np.ndarray, margin: np.ndarray) -> np.ndarray:
    """True where no other point has at least this bandwidth and at most this margin (one of them strictly)."""
    b, m = np.asarray(bandwidth, float), np.asarray(margin, float)
    ge, le = b[None, :] >= b[:, None], m[None, :] <= m[:, None]
    strict = (b[None, :] > b[:, None]) | (m[None, :] < m[:, None])
    return ~np.any(ge & le & strict, axis=1)


@dataclass(frozen=True)
class Fronts:
    groups: dict


def front(params: Params, o: ParetoOptions, key: tuple[str, str, tuple[str, ...]]) -> tuple[dict, dict]:
    """One front (a part of the analysis, :func:`fronts`' ``key``): its row per point and its design optimum."""
    bounds = {n: (lo, hi) for n, lo, hi in o.bounds}
    _, system, variables = key
    problem = robust.DesignProblem(systems.get(system), params, o.uset,
                                   tuple((v, *bounds[v]) for v in variables), search=o.search)
    f = robust.pareto(problem, o.points, samples=o.samples, iterations=o.iterations, seed=o.seed,
                      rounds=o.rounds, design_seed=o.design_seed, maxiter=o.maxiter, popsize=o.popsize)
    at = problem.at(f.x)
    # every point re-certified by the far larger search that certifies a design (all points at once)
    certified = robust.worst_case(problem.system, at, o.uset, robust.CERTIFY)[0]
    row = {"kp": f.kp, "bandwidth": f.bandwidth, "margin_worst": f.margin, "margin_certified": certified,
           "nondominated": nondominated(f.bandwidth, f.margin)}
    for v in DESIGNED:
        row[v] = np.broadcast_to(np.asarray(getattr(at, v), float), f.kp.shape).copy()
    d = problem.at(f.design)
    design = {"design_kp": float(d.kp), "design_bandwidth": float(robust.bandwidth(problem.system, d)),
              "design_margin": f.design_margin, "dominance_passes": f.passes}
    return row, design


def cost(o: ParetoOptions, key: tuple[str, str, tuple[str, ...]]) -> float:
    """A front's rough relative cost: its free variables times its states (β with υk, υc free is the dearest)."""
    _, system, variables = key
    return float(len(variables) * len(systems.get(system).states))


def join(params: Params, o: ParetoOptions, parts: list[tuple[dict, dict]]) -> Fronts:
    """The fronts (in :func:`fronts`' order) as one dataset."""
    rows = [row for row, _ in parts]
    design = [d for _, d in parts]
    names = [f[0] for f in fronts(o)]
    meta = {"kp": ("N/m", "proportional gain k_p"), "bandwidth": ("rad/s", "bandwidth √(k_p/m_α)"),
            "margin_worst": ("1/s", "least worst-case margin over the other design variables"),
            "margin_certified": ("1/s", "worst-case margin of the point attaining it, by the certifying search"),
            "nondominated": ("1", "on the Pareto front (not dominated by another point of its front)"),
            "kd": ("N·s/m", "derivative gain attaining it"), "ki": ("N/(m·s)", "integral gain attaining it"),
            "uk": ("1", "FI stiffness scaling υ_k attaining it"), "uc": ("1", "FI damping scaling υ_c attaining it")}
    data = {k: (("front", "point"), np.stack([r[k] for r in rows]), {"units": u, "long_name": ln})
            for k, (u, ln) in meta.items()}
    dmeta = {"design_kp": ("N/m", "k_p of the design optimum the front is continued from (make design's search)"),
             "design_bandwidth": ("rad/s", "bandwidth of the design optimum"),
             "design_margin": ("1/s", "worst-case margin of the design optimum"),
             "dominance_passes": ("1", "dominance passes that re-solved a point")}
    data.update({k: (("front",), np.array([r[k] for r in design]), {"units": u, "long_name": ln})
                 for k, (u, ln) in dmeta.items()})
    ds = xr.Dataset(data, coords={"front": np.array(names, dtype="U8"),
                                  "front_system": ("front", np.array([f[1] for f in fronts(o)], dtype="U8")),
                                  "front_variables": ("front", np.array([" ".join(f[2]) for f in fronts(o)],
                                                                        dtype="U24"))},
                    attrs={"role": "pareto", "uncertainty": " ".join(f"{n}=[{lo:g},{hi:g}]"
                                                                     for n, lo, hi in o.uset.ranges)})
    return Fronts({"pareto": ds})


#: the serial path (``whole(params, options)``) and, run by the compute stage, one task per front
whole = Parts(fronts, front, join, cost)

PARETO = Analysis("pareto", _options, identity=_identity, whole=whole, roles=("pareto",),
                  config_groups=("uncertainty",))
