"""Poincaré sections of sampled trajectories, and counting the distinct points on them (beyond the paper).

A section is the hyperplane s = c of one state s at a level c (its value at the
slipping equilibrium, Eq. 21); a trajectory pierces it upwards between samples
k and k + 1 when d_k = s_k − c < 0 ≤ d_{k+1}. The crossing is located by linear
interpolation between the two samples,

    w = −d_k / (d_{k+1} − d_k) ∈ (0, 1],      x* = x_k + w·(x_{k+1} − x_k),

for every recorded state x (exact for a trajectory that is linear between
samples; the error is O(Δt²) for a smooth one).

On an attracting period-m orbit the crossings return to m distinct points
(period 1: one, after a period doubling: two, …); on a chaotic attractor
they never repeat. :func:`distinct_counts` counts the clusters of crossing
values that lie more than a tolerance apart.
"""

from __future__ import annotations

import numpy as np


def upward_crossings(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where ``d`` (… × samples, the state minus its level) crosses zero upwards, and where in between.

    Returns ``up`` (… × samples−1, True between samples k and k+1 of an upward crossing) and ``w``
    (the interpolation weight of sample k+1 at the crossing, 0 where there is none)."""
    up = (d[..., :-1] < 0) & (d[..., 1:] >= 0)
    w = np.where(up, -d[..., :-1] / np.where(up, d[..., 1:] - d[..., :-1], 1.0), 0.0)
    return up, w


def at_crossings(x: np.ndarray, hits: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Values of one sampled state ``x`` (samples,) at the crossings after samples ``hits`` with weights
    ``w[hits]`` (linear interpolation)."""
    return x[hits] + w[hits] * (x[hits + 1] - x[hits])


def distinct_counts(values: np.ndarray, tol, still=0.0) -> np.ndarray:
    """Number of distinct points among crossing values (… × crossings, NaN-padded).

    Sorted values more than ``tol`` apart (broadcast over the leading dimensions) start a new
    cluster. 0 where there are no crossings or the latest one is within ``still`` of zero (the
    motion has settled, or is decaying, onto an equilibrium: not an orbit); the count is that of a
    period-m orbit's m points, or large on a chaotic attractor."""
    v = np.sort(np.asarray(values, float), axis=-1)           # NaN sort last
    finite = np.isfinite(v)
    gaps = np.diff(v, axis=-1) > np.asarray(tol, float)[..., None]
    gaps &= finite[..., 1:]
    n = np.where(finite.any(axis=-1), 1 + gaps.sum(axis=-1), 0)
    raw = np.asarray(values, float)
    last = np.flip(np.isfinite(raw), axis=-1).argmax(axis=-1)           # the latest crossing, in time order
    final = np.take_along_axis(raw, (raw.shape[-1] - 1 - last)[..., None], axis=-1)[..., 0]
    with np.errstate(invalid="ignore"):
        settled = ~(np.abs(final) > np.asarray(still, float))
    return np.where(settled, 0, n).astype(np.int64)
