"""What is computed at each grid point, per analysis kind.

An analysis declares its output variables (names, units, long names) and a
block function that maps a system and a broadcast parameter set to arrays of
the block's shape. Block functions run on dask workers; they only call the
physics in :mod:`fistage`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fistage import stability, systems
from fistage.params import Params

from .grid import grid_params


@dataclass(frozen=True)
class Variable:
    name: str
    dtype: str
    units: str
    long_name: str
    description: str = ""

    @property
    def fill(self):
        return {"f": np.nan, "b": False, "i": -1}[np.dtype(self.dtype).kind]


def linear_variables(isolated: bool) -> list[Variable]:
    out = [
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)",
                 "largest real part of the eigenvalues of the Jacobian at the slipping equilibrium "
                 "(Eq. 22–29); negative is stable"),
        Variable("stable", "bool", "1", "linearly stable",
                 "Routh–Hurwitz criterion on the characteristic polynomial's coefficients"),
    ]
    if isolated:
        out += [
            Variable("margin_isolated", "float64", "1/s", "stability margin, friction isolated",
                     "max Re(λ) in the exact limit ρ_f → 0 (Eq. 36)"),
            Variable("stable_isolated", "bool", "1", "linearly stable, friction isolated",
                     "Routh–Hurwitz in the exact limit ρ_f → 0 (Eq. 36)"),
        ]
    return out


def linear_block(system: str, p: Params, *, isolated: bool = False) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    out = {"margin": stability.margin(sys_, p), "stable": stability.is_stable(sys_, p)}
    if isolated:
        out["margin_isolated"] = stability.margin(sys_, p, isolated=True)
        out["stable_isolated"] = stability.is_stable(sys_, p, isolated=True)
    shape = p.shape
    return {k: np.broadcast_to(v, shape) for k, v in out.items()}


def options(figure) -> dict:
    """The keyword arguments of the figure's block kernel."""
    if figure.analysis == "linear":
        return {"isolated": bool(figure.isolated)}
    raise ValueError(f"unknown analysis {figure.analysis!r}")


def variables(figure) -> list[Variable]:
    if figure.analysis == "linear":
        return linear_variables(bool(figure.isolated))
    raise ValueError(f"unknown analysis {figure.analysis!r}")


KERNELS = {"linear": linear_block}


def run_block(analysis: str, opts: dict, system: str, base: dict, axes: dict) -> dict[str, np.ndarray]:
    """One dask task: the analysis over one block of the grid."""
    return KERNELS[analysis](system, grid_params(base, axes), **opts)
