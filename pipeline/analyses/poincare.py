"""``poincare``: upward crossings of a Poincaré section in the tail of long trajectories (beyond the paper,
Figs. 20, 24).

The section is the hyperplane where one state (``figure.options.poincare.section``; ε̇ by default) crosses
its value at the slipping equilibrium upwards (ε̇ = 0, ε = 0, z = h(v_r), ε_i = −f_f,0; Eq. 21, PD where
k_i = 0); the other states are recorded there, located by linear interpolation between samples
(:mod:`fistage.sections`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fistage import sections, simulation, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import Variable
from .base import INTEGRATION, Analysis, Context, OptionError, solver_identity
from .simulate import STATE_META, STATUS, trajectory_grid

#: States recorded on a section, in this order (the section's own state left out).
RECORDED = ("eps", "eps_b", "deps", "deps_b", "z")
#: States a section may be defined by: those every system has.
SECTION_BY = ("deps", "eps", "z", "eps_i")
_LEVEL = {"deps": "0", "eps": "0", "z": "h(v_r)", "eps_i": "−f_f,0"}


@dataclass(frozen=True)
class Settings:
    """``figure.options.poincare``."""

    #: the state whose upward crossing of its slipping-equilibrium value defines the section
    section: str = "deps"


@dataclass(frozen=True)
class Options:
    solver: SolverOptions
    section: str = "deps"

    @property
    def recorded(self) -> tuple[str, ...]:
        return tuple(s for s in RECORDED if s != self.section)


def variables(o: Options) -> list[Variable]:
    sym = STATE_META[o.section][0]
    out = [Variable(f"section_{s}", "float64", STATE_META[s][1], f"{STATE_META[s][0]} on the Poincaré section",
                    f"states where {sym} crosses {_LEVEL[o.section]} upwards in the tail (linear interpolation "
                    "between samples); NaN-padded", extra=("crossing",)) for s in o.recorded]
    return out + [Variable("n_crossings", "int64", "1", "points on the section", ""), STATUS]


def levels(sys_, p: Params, state: str) -> np.ndarray:
    """The section's level per parameter set: the state's value at the slipping equilibrium (PD where k_i = 0)."""
    b = p.broadcast()
    pid = sys_.equilibrium(b, pid=True)[..., sys_.index(state)]
    pd = sys_.equilibrium(b, pid=False)[..., sys_.index(state)]
    return np.broadcast_to(np.where(np.asarray(b.ki) == 0, pd, pid), b.shape)


def kernel(system: str, p: Params, o: Options) -> dict[str, np.ndarray]:
    """Upward crossings of the section in the tail of a long trajectory."""
    sys_ = systems.get(system)
    s = o.solver
    tn = trajectory_grid(s)
    tn = tn[tn >= float(s.horizon_tn) * (1.0 - float(s.tail))]
    r = simulation.simulate(sys_, p, tn, float(s.horizon_tn), s)
    x = r["x"]
    d = x[..., sys_.index(o.section)] - levels(sys_, p, o.section)[..., None]
    up, w = sections.upward_crossings(d)
    n_max = int(s.poincare_points)
    out = {f"section_{k}": np.full(p.shape + (n_max,), np.nan) for k in o.recorded}
    counts = np.zeros(p.shape, np.int64)
    for idx in np.ndindex(*p.shape):
        hits = np.flatnonzero(up[idx])[:n_max]
        counts[idx] = len(hits)
        for k in o.recorded:
            if k not in sys_.states:
                continue
            out[f"section_{k}"][idx][: len(hits)] = sections.at_crossings(x[idx][:, sys_.index(k)], hits, w[idx])
    out["n_crossings"] = counts
    out["status"] = r["status"].astype("int8")
    return out


def _options(ctx: Context, settings: Settings) -> Options:
    if settings.section not in SECTION_BY:
        raise OptionError("figure.options.poincare.section",
                          f"must be a state every system has: {', '.join(SECTION_BY)} (got {settings.section!r})")
    return Options(ctx.solver, settings.section)


POINCARE = Analysis(
    "poincare", _options, variables, kernel,
    coords=lambda o: {"crossing": (np.arange(int(o.solver.poincare_points)),
                                   {"long_name": "crossing of the section, in time order"})},
    identity=lambda o: {**solver_identity(*INTEGRATION, "samples", "tail", "poincare_points")(o.solver),
                        "section": o.section},
    config_groups=("solver",),
)
