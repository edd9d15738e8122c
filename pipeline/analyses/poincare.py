"""``poincare``: upward crossings of ε̇ = 0 in the tail of long trajectories (beyond the paper, Fig. 20)."""

from __future__ import annotations

import numpy as np

from fistage import simulation, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import Variable
from .base import INTEGRATION, Analysis, Context, solver_identity
from .simulate import STATE_META, STATUS, trajectory_grid

SECTION_STATES = ("eps", "eps_b", "deps_b", "z")


def variables(o: SolverOptions) -> list[Variable]:
    out = [Variable(f"section_{s}", "float64", STATE_META[s][1], f"{STATE_META[s][0]} on the Poincaré section",
                    "states where ε̇ crosses 0 upwards in the tail (linear interpolation between samples); "
                    "NaN-padded", extra=("crossing",)) for s in SECTION_STATES]
    return out + [Variable("n_crossings", "int64", "1", "points on the section", ""), STATUS]


def kernel(system: str, p: Params, o: SolverOptions) -> dict[str, np.ndarray]:
    """Upward crossings of ε̇ = 0 in the tail of a long trajectory."""
    sys_ = systems.get(system)
    tn = trajectory_grid(o)
    tn = tn[tn >= float(o.horizon_tn) * (1.0 - float(o.tail))]
    r = simulation.simulate(sys_, p, tn, float(o.horizon_tn), o)
    x = r["x"]
    de = x[..., sys_.index("deps")]
    up = (de[..., :-1] < 0) & (de[..., 1:] >= 0)
    w = np.where(up, -de[..., :-1] / np.where(up, de[..., 1:] - de[..., :-1], 1.0), 0.0)
    n_max = int(o.poincare_points)
    out = {f"section_{s}": np.full(p.shape + (n_max,), np.nan) for s in SECTION_STATES}
    counts = np.zeros(p.shape, np.int64)
    for idx in np.ndindex(*p.shape):
        hits = np.flatnonzero(up[idx])[:n_max]
        counts[idx] = len(hits)
        for s in SECTION_STATES:
            if s not in sys_.states:
                continue
            xs = x[idx][:, sys_.index(s)]
            out[f"section_{s}"][idx][: len(hits)] = xs[hits] + w[idx][hits] * (xs[hits + 1] - xs[hits])
    out["n_crossings"] = counts
    out["status"] = r["status"].astype("int8")
    return out


def _solver(ctx: Context) -> SolverOptions:
    return ctx.solver


POINCARE = Analysis(
    "poincare", _solver, variables, kernel,
    coords=lambda o: {"crossing": (np.arange(int(o.poincare_points)),
                                   {"long_name": "crossing of the section, in time order"})},
    identity=solver_identity(*INTEGRATION, "samples", "tail", "poincare_points"),
    config_groups=("solver",),
)
