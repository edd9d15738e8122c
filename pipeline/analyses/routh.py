"""``routh``: the stable flag alone at every grid point, by the compiled Routh–Hurwitz path (Fig. 26).

The design atlas sweeps five dimensions at 1e8 points and more, so it stores one
byte per point and nothing that needs eigenvalues: the flag of
:func:`fistage.stability.is_stable` (the ``stable`` variable of a ``linear`` panel,
bit for bit), no margin and no refined boundary. A panel spans a plane (its
slices are drawn in it); every other axis is a family dimension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fistage import stability, systems
from fistage.params import Params

from ..dataset import Variable
from .base import Analysis, Context, broadcast


@dataclass(frozen=True)
class RouthOptions:
    #: the exact friction-isolated limit ρ_f → 0 (Eq. 36) instead of the coupled model
    isolated: bool = False


def variables(o: RouthOptions) -> list[Variable]:
    where = "in the exact limit ρ_f → 0 (Eq. 36)" if o.isolated else "at the slipping equilibrium"
    return [Variable("stable", "bool", "1", "linearly stable",
                     f"Routh–Hurwitz criterion on the characteristic polynomial's coefficients {where} "
                     "(compiled path, the same flag as a linear panel's)")]


def kernel(system: str, p: Params, o: RouthOptions) -> dict[str, np.ndarray]:
    return broadcast({"stable": stability.is_stable(systems.get(system), p, isolated=o.isolated)}, p.shape)


def _options(ctx: Context) -> RouthOptions:
    return RouthOptions(isolated=ctx.isolated)


ROUTH = Analysis("routh", _options, variables, kernel, plane=True)
