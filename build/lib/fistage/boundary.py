"""Stability boundaries to the precision of the model, not of the grid.

A boundary is the zero level of the stability margin max Re(λ). Marching
squares on the grid's margins (contourpy) gives its topology: polylines whose
vertices lie on grid edges, each between two grid points of opposite sign.
Every vertex is then moved to the true sign change on its edge by bisection
on the margin itself, evaluated by the physics, until the bracket is narrower
than ``rtol`` relative to the parameter (geometric midpoints on log axes).
"""

from __future__ import annotations

from typing import Callable

import contourpy
import numpy as np


def _bracket(values: np.ndarray, index: np.ndarray):
    lo = np.clip(np.floor(index).astype(int), 0, len(values) - 2)
    return lo, lo + 1


def refine(margin: np.ndarray, x: np.ndarray, y: np.ndarray, evaluate: Callable, *, log_x: bool, log_y: bool,
           rtol: float = 1e-6, max_iter: int = 200):
    """Boundary polylines of ``margin[i, j]`` (x = x[i], y = y[j]), refined on the model.

    ``evaluate(xs, ys)`` returns the margin at arrays of points. Returns two
    arrays of vertex coordinates, polylines separated by NaN.
    """
    m = np.asarray(margin, float)
    if m.shape != (len(x), len(y)) or min(m.shape) < 2 or not (np.nanmin(m) < 0 < np.nanmax(m)):
        return np.empty(0), np.empty(0)
    gen = contourpy.contour_generator(x=np.arange(len(x)), y=np.arange(len(y)), z=m.T,
                                      line_type=contourpy.LineType.Separate)
    lines = [ln for ln in gen.lines(0.0) if len(ln) >= 2]
    if not lines:
        return np.empty(0), np.empty(0)
    verts = np.concatenate(lines)
    xi, yi = verts[:, 0], verts[:, 1]
    on_x_line = np.isclose(xi, np.round(xi), atol=1e-9)   # vertex on a line x = x[i]: moves along y
    # bracket every vertex between the two grid points of its edge
    lo_x, lo_y = np.empty(len(verts)), np.empty(len(verts))
    hi_x, hi_y = np.empty(len(verts)), np.empty(len(verts))
    m_lo = np.empty(len(verts))
    ix = np.round(xi).astype(int)
    iy = np.round(yi).astype(int)
    j0, j1 = _bracket(y, yi)
    i0, i1 = _bracket(x, xi)
    a = on_x_line
    lo_x[a], hi_x[a] = x[ix[a]], x[ix[a]]
    lo_y[a], hi_y[a] = y[j0[a]], y[j1[a]]
    m_lo[a] = m[ix[a], j0[a]]
    b = ~a
    lo_x[b], hi_x[b] = x[i0[b]], x[i1[b]]
    lo_y[b], hi_y[b] = y[iy[b]], y[iy[b]]
    m_lo[b] = m[i0[b], iy[b]]
    lo_neg = m_lo < 0

    def mid(lo, hi, log):
        return np.sqrt(lo * hi) if log else 0.5 * (lo + hi)

    def width(lo, hi):
        return np.abs(hi - lo) / np.maximum(np.abs(lo), np.abs(hi))

    active = np.ones(len(verts), bool)
    for _ in range(max_iter):
        active = np.where(a, width(lo_y, hi_y), width(lo_x, hi_x)) > rtol
        if not active.any():
            break
        mx = np.where(a, lo_x, mid(lo_x, hi_x, log_x))[active]
        my = np.where(a, mid(lo_y, hi_y, log_y), lo_y)[active]
        neg = evaluate(mx, my) < 0
        same_as_lo = neg == lo_neg[active]     # the sign change lies in the upper half
        idx = np.flatnonzero(active)
        up, down = idx[same_as_lo], idx[~same_as_lo]
        lo_x[up], lo_y[up] = mx[same_as_lo], my[same_as_lo]
        hi_x[down], hi_y[down] = mx[~same_as_lo], my[~same_as_lo]
    bx = np.where(a, lo_x, mid(lo_x, hi_x, log_x))
    by = np.where(a, mid(lo_y, hi_y, log_y), lo_y)
    # put the NaN separators back between polylines
    ends = np.cumsum([len(ln) for ln in lines])[:-1]
    return np.insert(bx, ends, np.nan), np.insert(by, ends, np.nan)
