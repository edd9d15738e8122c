"""What is computed at each grid point, per analysis kind.

An analysis declares its output variables (names, units, long names, extra
dimensions) and a block kernel that maps a system and a broadcast parameter
set to arrays. Kernels run on dask workers and only call the physics in
:mod:`fistage`.

* ``linear`` — stability margin and flag at every grid point (and in the
  friction-isolated limit, with the three classes of Fig. 5);
* ``locus`` — the non-dimensional eigenvalues along one axis, each followed
  continuously from step to step (Fig. 8).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from fistage import boundary, stability, systems
from fistage.params import Params

from .grid import Grid, grid_params, point_params

#: Eigenvalue branches stored per system (β has six states; α's extra two are NaN).
N_BRANCH = 6
CLASS_MEANINGS = ("stable_both", "unstable_coupled_stable_isolated", "unstable_both",
                  "stable_coupled_unstable_isolated")


@dataclass(frozen=True)
class Variable:
    name: str
    dtype: str
    units: str
    long_name: str
    description: str = ""
    #: dims after ``system``: None for the grid's axes; else the axes it keeps plus extra dims.
    extra: tuple[str, ...] = ()
    grid_dims: bool = True
    attrs: dict = field(default_factory=dict)

    @property
    def fill(self):
        return {"f": np.nan, "b": False, "i": -1}[np.dtype(self.dtype).kind]

    def dims(self, grid: Grid) -> tuple[str, ...]:
        return ("system", *(grid.axes if self.grid_dims else ()), *self.extra)


EXTRA_SIZES = {"branch": N_BRANCH}


# -- linear stability over a grid -----------------------------------------------------------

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
            Variable("stability_class", "int8", "1", "stability class (Fig. 5)",
                     "0: stable at v_r and isolated; 1: unstable at v_r, stable isolated; 2: unstable in both; "
                     "3: stable at v_r, unstable isolated",
                     attrs={"flag_values": [0, 1, 2, 3], "flag_meanings": " ".join(CLASS_MEANINGS)}),
        ]
    return out


def linear_block(system: str, p: Params, *, isolated: bool = False) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    out = {"margin": stability.margin(sys_, p), "stable": stability.is_stable(sys_, p)}
    if isolated:
        out["margin_isolated"] = stability.margin(sys_, p, isolated=True)
        out["stable_isolated"] = stability.is_stable(sys_, p, isolated=True)
        s, si = out["stable"], out["stable_isolated"]
        out["stability_class"] = np.select([s & si, ~s & si, ~s & ~si], [0, 1, 2], 3).astype("int8")
    return {k: np.broadcast_to(v, p.shape) for k, v in out.items()}


def boundary_block(system: str, base: dict, derived: dict, family: dict, plane: dict, margin: np.ndarray,
                   log: tuple[bool, bool], rtol: float):
    """Refined boundary (margin = 0) in one plane of a family member; runs on a worker."""
    (xn, xv), (yn, yv) = plane.items()
    sys_ = systems.get(system)

    def evaluate(xs, ys):
        return stability.margin(sys_, point_params({**base, **family, xn: xs, yn: ys}, derived))

    return boundary.refine(margin, xv, yv, evaluate, log_x=log[0], log_y=log[1], rtol=rtol)


# -- root locus along one axis -----------------------------------------------------------------

def locus_variables() -> list[Variable]:
    return [
        Variable("eig_re", "float64", "1", "Re λ/ω_n", "real part of the non-dimensional eigenvalues (Eq. 30–32), "
                 "each branch followed continuously along the axis", extra=("branch",)),
        Variable("eig_im", "float64", "1", "Im λ/ω_n", "imaginary part, as eig_re", extra=("branch",)),
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)", "dimensional", ),
        Variable("stable", "bool", "1", "linearly stable", "Routh–Hurwitz criterion"),
        Variable("lambda_z", "bool", "1", "branch of the bristle eigenvalue λ_z",
                 "the large negative real eigenvalue introduced by z, left out of the root-locus plot",
                 extra=("branch",), grid_dims=False),
    ]


def track(eigs: np.ndarray) -> np.ndarray:
    """Reorder eigenvalues step by step so that each column is one continuous branch.

    ``eigs`` has shape (steps, n). Neighbouring steps are matched by the
    minimum-cost assignment of |λ_k − λ_{k+1}|, relative to the size of the
    eigenvalues, which keeps branches apart through near-crossings.
    """
    out = np.array(eigs, dtype=complex)
    for k in range(1, len(out)):
        prev = out[k - 1]
        if len(out) > 2 and k >= 2:
            prev = 2 * out[k - 1] - out[k - 2]    # linear prediction helps at crossings
        cost = np.abs(prev[:, None] - out[k][None, :]) / (1.0 + np.abs(out[k - 1])[:, None])
        _, col = linear_sum_assignment(cost)
        out[k] = out[k][col]
    return out


def locus_block(system: str, p: Params) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    steps = p.shape[0]
    lam = stability.eigenvalues(sys_, p, nondimensional=True).reshape(steps, sys_.n)
    tracked = track(lam)
    n = sys_.n
    re = np.full((steps, N_BRANCH), np.nan)
    im = np.full((steps, N_BRANCH), np.nan)
    re[:, :n], im[:, :n] = tracked.real, tracked.imag
    lz = np.zeros(N_BRANCH, bool)
    lz[int(np.argmin(np.nanmean(tracked.real, axis=0)))] = True    # λ_z: by far the most negative
    return {"eig_re": re, "eig_im": im, "margin": stability.margin(sys_, p).reshape(steps),
            "stable": stability.is_stable(sys_, p).reshape(steps), "lambda_z": lz}


# -- registry ----------------------------------------------------------------------------------

def options(figure) -> dict:
    """The keyword arguments of the figure's block kernel."""
    return {"isolated": bool(figure.isolated)} if figure.analysis == "linear" else {}


def variables(figure) -> list[Variable]:
    if figure.analysis == "linear":
        return linear_variables(bool(figure.isolated))
    if figure.analysis == "locus":
        return locus_variables()
    raise ValueError(f"unknown analysis {figure.analysis!r}")


KERNELS = {"linear": linear_block, "locus": locus_block}


def run_block(analysis: str, opts: dict, system: str, base: dict, axes: dict, derived: dict) -> dict:
    """One dask task: the analysis over one block of the grid."""
    return KERNELS[analysis](system, grid_params(base, axes, derived), **opts)
