"""What is computed, per kind of analysis: the registry.

Each kind is one module declaring an :class:`Analysis`: its stored variables,
its options (a frozen dataclass resolved from the config in
:mod:`pipeline.spec`), the part of those options that determines its numbers
(its identity), the code whose source is part of that identity, and a block
kernel that maps a system and a broadcast parameter set to arrays on a dask
worker. Validation, identity, the store and the run all read this registry;
no code outside it branches on an analysis name.

* ``linear`` — stability margin and flag at every grid point (and the
  friction-isolated limit, Fig. 5), boundaries refined on the model;
* ``locus`` — non-dimensional eigenvalues along one axis, branches tracked (Fig. 8);
* ``map`` — a nonlinear simulation per grid point, reduced to tail metrics (Fig. 12);
* ``trajectories`` — nonlinear simulations kept whole on a time grid (Figs. 13–16);
* ``lyapunov`` — the largest Lyapunov exponent per grid point, with its standard error (Figs. 20, 21, 24);
* ``poincare`` — Poincaré sections of long trajectories (Figs. 20, 24);
* ``identification`` — friction parameters fitted to measurements (Figs. 18–19);
* ``hopf`` — Hopf curves continued from the linear boundary, with l1 and special points (Fig. 22).
* ``cycles`` — limit-cycle branches by shooting continuation, with Floquet multipliers (Fig. 23).
* ``coexistence`` — several initial states per grid point, their end states compared (Fig. 25).
* ``eq35`` — the critical k_d under PD as σ0 → ∞ and the worst-case v_r, Eq. 35 measured (Fig. 29).
* ``routh`` — the stable flag alone, compiled Routh–Hurwitz, one byte per point (the design atlas, Fig. 26).
* ``robust`` — the worst-case margin over an uncertainty set per grid point, robust and nominal boundaries.
* ``pareto`` — the front of bandwidth against worst-case margin over an uncertainty set (Fig. 28).

A kind with settings of its own (``figure.options.<kind>``) names their schema in :data:`SETTINGS`;
its ``options`` callable then takes ``(context, settings)``.
"""

from __future__ import annotations

from . import coexistence, eq35, lyapunov, pareto, poincare
from .base import Analysis, Context, run_block
from .coexistence import COEXISTENCE
from .cycles import CYCLES
from .eq35 import EQ35
from .hopf import HOPF
from .identification import IDENTIFICATION
from .linear import LINEAR
from .locus import LOCUS
from .lyapunov import LYAPUNOV
from .pareto import PARETO
from .poincare import POINCARE
from .robust import ROBUST
from .routh import ROUTH
from .simulate import MAP, TRAJECTORIES

REGISTRY: dict[str, Analysis] = {a.name: a for a in (LINEAR, LOCUS, MAP, TRAJECTORIES, LYAPUNOV, POINCARE,
                                                       IDENTIFICATION, HOPF, CYCLES, COEXISTENCE, EQ35, ROUTH,
                                                       ROBUST, PARETO)}
#: kind → the schema of its ``figure.options.<kind>`` (a dataclass)
SETTINGS: dict[str, type] = {POINCARE.name: poincare.Settings, COEXISTENCE.name: coexistence.Settings,
                             EQ35.name: eq35.Settings, LYAPUNOV.name: lyapunov.Settings, PARETO.name: pareto.Settings}

__all__ = ["REGISTRY", "SETTINGS", "Analysis", "Context", "get", "run_block"]


def get(name: str) -> Analysis:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown analysis {name!r}; known: {', '.join(REGISTRY)}") from None

