"""``locus``: the non-dimensional eigenvalues along one axis, each branch followed continuously (Fig. 8)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from fistage import stability, systems
from fistage.params import Params

from ..dataset import Variable
from .base import Analysis, Context

#: Eigenvalue branches stored per system (β has six states; α's extra two are NaN).
N_BRANCH = 6


@dataclass(frozen=True)
class LocusOptions:
    """A root locus has no options: the eigenvalues along the axis are all there is."""


def variables(o: LocusOptions) -> list[Variable]:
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


def kernel(system: str, p: Params, o: LocusOptions) -> dict[str, np.ndarray]:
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


def _options(ctx: Context) -> LocusOptions:
    return LocusOptions()


LOCUS = Analysis(
    "locus", _options, variables, kernel, whole_first_axis=True,
    coords=lambda o: {"branch": (np.arange(N_BRANCH), {"long_name": "eigenvalue branch"})},
)
