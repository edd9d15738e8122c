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
                 "each branch followed continuously along the axis (eigenvalue distance and eigenvector "
                 "continuity)", extra=("branch",)),
        Variable("eig_im", "float64", "1", "Im λ/ω_n", "imaginary part, as eig_re", extra=("branch",)),
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)", "dimensional", ),
        Variable("stable", "bool", "1", "linearly stable", "Routh–Hurwitz criterion"),
        Variable("participation_z", "float64", "1", "participation of z in the branch's mode",
                 "participation factor |l_k,z·r_z,k| of the bristle state z (the factors of a mode sum to 1)",
                 extra=("branch",)),
        Variable("lambda_z", "bool", "1", "branch of the bristle eigenvalue λ_z",
                 "the mode that lives in z (largest participation of z at every step; ≈ −a_z/ω_n), left out "
                 "of the root-locus plot", extra=("branch",), grid_dims=False),
    ]


def participation(vectors: np.ndarray) -> np.ndarray:
    """Participation factors |l_ki·r_ik| of every state i in every mode k (rows of the result sum to 1),
    from right eigenvectors ``vectors`` (columns, shape (..., n, n)); the left ones are the rows of
    their inverse. A mode's participation says which states it lives in, independent of the states' units."""
    left = np.linalg.inv(vectors)
    p = np.abs(np.swapaxes(vectors, -1, -2) * left)            # p[..., k, i] = |r_ik · l_ki|
    return p / p.sum(axis=-1, keepdims=True)


def track(eigs: np.ndarray, character: np.ndarray | None = None, weight: float = 1.0) -> np.ndarray:
    """A column order per step so that each column is one continuous branch: returns ``order`` (steps, n),
    with ``eigs[k, order[k]]`` the branches at step k.

    ``eigs`` has shape (steps, n). Neighbouring steps are matched by the minimum-cost assignment of
    |λ_k − λ_{k+1}| relative to the size of the eigenvalues (after a linear prediction), plus, with
    ``character`` (steps, n, m: e.g. participation factors), ``weight`` times the distance between the
    modes' characters — eigenvector continuity, which keeps apart two eigenvalues that approach each
    other on the real axis and would otherwise be swapped by distance alone.
    """
    eigs = np.asarray(eigs, complex)
    steps, n = eigs.shape
    order = np.empty((steps, n), np.int64)
    order[0] = np.arange(n)
    for k in range(1, steps):
        prev = eigs[k - 1, order[k - 1]]
        guess = 2 * prev - eigs[k - 2, order[k - 2]] if k >= 2 else prev    # linear prediction helps at crossings
        cost = np.abs(guess[:, None] - eigs[k][None, :]) / (1.0 + np.abs(prev)[:, None])
        if character is not None:
            c_prev = character[k - 1, order[k - 1]]
            cost = cost + weight * 0.5 * np.abs(c_prev[:, None, :] - character[k][None, :, :]).sum(axis=-1)
        _, col = linear_sum_assignment(cost)
        order[k] = col
    return order


def kernel(system: str, p: Params, o: LocusOptions) -> dict[str, np.ndarray]:
    """Eigenvalues along the axis, branches tracked; λ_z is the mode that lives in z (its participation
    factor of z is the largest), pinned to one column at every step, so an avoided crossing with it
    (α along k_d near 5e3, where −k_d/m_α meets −a_z/ω_n) hands the z character to the right branch."""
    sys_ = systems.get(system)
    steps = p.shape[0]
    n = sys_.n
    jac = sys_.nondim_jacobian(p).reshape(steps, n, n)
    lam, vec = np.linalg.eig(jac)
    part = participation(vec)
    iz = sys_.index("z")
    z_mode = np.argmax(part[:, :, iz], axis=1)                          # λ_z at each step, by its eigenvector
    rest = np.array([[j for j in range(n) if j != z_mode[k]] for k in range(steps)])
    take = np.take_along_axis
    order = track(take(lam, rest, 1), take(part, rest[:, :, None], 1))
    others = take(rest, order, 1)
    cols = np.concatenate([z_mode[:, None], others], axis=1)            # column 0: λ_z
    tracked = take(lam, cols, 1)
    re = np.full((steps, N_BRANCH), np.nan)
    im = np.full((steps, N_BRANCH), np.nan)
    pz = np.full((steps, N_BRANCH), np.nan)
    re[:, :n], im[:, :n] = tracked.real, tracked.imag
    pz[:, :n] = take(part[:, :, iz], cols, 1)
    lz = np.zeros(N_BRANCH, bool)
    lz[0] = True
    return {"eig_re": re, "eig_im": im, "participation_z": pz,
            "margin": stability.margin(sys_, p).reshape(steps),
            "stable": stability.is_stable(sys_, p).reshape(steps), "lambda_z": lz}


def _options(ctx: Context) -> LocusOptions:
    return LocusOptions()


LOCUS = Analysis(
    "locus", _options, variables, kernel, whole_first_axis=True,
    coords=lambda o: {"branch": (np.arange(N_BRANCH), {"long_name": "eigenvalue branch"})},
)
