"""Linear stability of the slipping equilibrium (Section 4).

Two independent routes to the same verdict:

* :func:`margin` — the stability margin max Re(λ) (1/s) from the batched
  eigenvalues of the analytic Jacobian (Eq. 22–29); stable iff margin < 0.
* :func:`is_stable` — the fast path: the Routh–Hurwitz criterion on the
  coefficients of the characteristic polynomial (Eq. 33–34 for α under PD),
  vectorised over the grid. No eigenvalues, no matrices.

The controller is chosen per point: k_i = 0 is PD control (ε_i dropped, Eq. 20,
22, 26), k_i > 0 is PID (Eq. 21, 28, 29). With ``isolated=True`` the friction
dynamics are decoupled exactly (ρ_f → 0, Eq. 36): eigenvalues are those of
the multibody block A_M plus −a_z.
"""

from __future__ import annotations

import numpy as np

from .params import Params
from .systems import System


def _per_controller(fn, p: Params, dtype):
    """Evaluate ``fn(p, pid)`` with PD where k_i = 0 and PID elsewhere."""
    ki = np.asarray(p.ki)
    if np.all(ki != 0):
        return np.broadcast_to(fn(p, True), p.shape)
    if np.all(ki == 0):
        return np.broadcast_to(fn(p, False), p.shape)
    b = p.broadcast()
    pd_mask = b.ki == 0
    out = np.empty(b.shape, dtype=dtype)
    out[pd_mask] = fn(b.take(pd_mask), False)
    out[~pd_mask] = fn(b.take(~pd_mask), True)
    return out


def eigenvalues(system: System, p: Params, *, pid: bool = True, isolated: bool = False,
                nondimensional: bool = False):
    """Eigenvalues of the Jacobian (1/s), or of its non-dimensional form (Eq. 31) — shape S + (n,)."""
    jac = system.nondim_jacobian if nondimensional else system.jacobian
    return np.linalg.eigvals(jac(p, pid=pid, isolated=isolated))


def margin(system: System, p: Params, *, isolated: bool = False):
    """max Re(λ) of the Jacobian at the slipping equilibrium (1/s); negative means stable."""
    def fn(q, pid):
        return eigenvalues(system, q, pid=pid, isolated=isolated).real.max(axis=-1)
    return _per_controller(fn, p, float)


def routh_stable(coeffs):
    """Routh–Hurwitz test: True where every root of the polynomial has Re < 0.

    ``coeffs`` holds a polynomial per point, highest power first, along the last
    axis (leading coefficient > 0). The first column of the Routh array must be
    strictly positive; a zero pivot (a root on or symmetric about the imaginary
    axis) counts as not stable.
    """
    c = np.moveaxis(np.asarray(coeffs, float), -1, 0)
    c = np.ascontiguousarray(c / c[0])   # one contiguous array per coefficient
    n = c.shape[0] - 1
    zero = np.zeros(c.shape[1:])
    upper = list(c[0::2])                # row s^n:     a0 a2 a4 …
    lower = list(c[1::2])                # row s^(n−1): a1 a3 a5 …
    ok = np.all(c[1:] > 0, axis=0)       # necessary condition: all coefficients positive
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(n):
            pivot = lower[0]
            ok &= pivot > 0
            # next row: r_j = u_{j+1} − u_0·l_{j+1}/l_0
            ratio = upper[0] / pivot
            nxt = [upper[j + 1] - ratio * (lower[j + 1] if j + 1 < len(lower) else zero)
                   for j in range(len(upper) - 1)]
            upper, lower = lower, nxt or [zero]
    return ok


#: Points per block on the fast path: small enough for the temporaries to stay in cache.
BLOCK = 16384


def is_stable(system: System, p: Params, *, isolated: bool = False):
    """Fast stability flag from the characteristic polynomial (Routh–Hurwitz)."""
    def fn(q, pid):
        return routh_stable(system.charpoly(q, pid=pid, isolated=isolated))

    shape = p.shape
    size = int(np.prod(shape))
    if size <= BLOCK:
        return _per_controller(fn, p, bool)
    fields = p.as_dict()
    grids = {k: np.broadcast_to(v, shape) for k, v in fields.items() if np.ndim(v)}
    out = np.empty(size, dtype=bool)
    for start in range(0, size, BLOCK):
        index = np.unravel_index(np.arange(start, min(start + BLOCK, size)), shape)
        block = Params(**{**fields, **{k: v[index] for k, v in grids.items()}})
        out[start:start + BLOCK] = _per_controller(fn, block, bool)
    return out.reshape(shape)
