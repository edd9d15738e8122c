"""Linear stability of the slipping equilibrium (Section 4).

Two independent routes to the same verdict:

* :func:`margin` — the stability margin max Re(λ) (1/s) from the batched
  eigenvalues of the analytic Jacobian (Eq. 22–29); stable iff margin < 0.
* :func:`is_stable` — the fast path: the Routh–Hurwitz criterion on the
  coefficients of the characteristic polynomial (Eq. 33–34 for α under PD),
  compiled (numba, SIMD over the grid). No eigenvalues, no matrices.
  :func:`is_stable_numpy` is the same criterion in NumPy, the reference the
  compiled path equals flag for flag.

The controller is chosen per point: k_i = 0 is PD control (ε_i dropped, Eq. 20,
22, 26), k_i > 0 is PID (Eq. 21, 28, 29). With ``isolated=True`` the friction
dynamics are decoupled exactly (ρ_f → 0, Eq. 36): eigenvalues are those of
the multibody block A_M plus −a_z.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .params import Params
from .systems import System, _sliding_coefficients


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


#: Points per block on the NumPy path: small enough for the temporaries to stay in cache.
BLOCK = 16384


def is_stable(system: System, p: Params, *, isolated: bool = False):
    """Fast stability flag from the characteristic polynomial (Routh–Hurwitz), compiled.

    The same flags as :func:`is_stable_numpy`, bit for bit: the coefficients are those of
    :meth:`System.charpoly` in the same order of operations, and the Routh array that of
    :func:`routh_stable`, every test ANDed. Parameters enter in their own (broadcast) shapes:
    a grid of 1e8 points needs no per-point copy of any field.
    """
    shape = p.shape
    size = int(np.prod(shape, dtype=np.int64))
    out = np.empty(size, dtype=bool)
    if size == 0:
        return out.reshape(shape)
    grid = shape if shape else (1,)
    buf, offsets, strides = _pack_inputs(_inputs(system, p, isolated), grid)
    _stable_grid(SYSTEM_KIND[system.name], np.asarray(grid, np.int64), buf, offsets, strides, out, CHUNK)
    return out.reshape(shape)


def _inputs(system: System, p: Params, isolated: bool) -> list:
    """The compiled kernel's inputs, each in the broadcast shape of the fields it depends on:
    masses (α: m_α; β: m_t, m_b), k_fi, c_fi, the gains, a_z, ∂f_f/∂v and σ0·a_{z,v} + σ2·a_z
    (as :meth:`System.charpoly` computes them)."""
    az, azv, _, dff_dv = _sliding_coefficients(p, isolated)
    nf1 = p.sigma0 * azv + p.sigma2 * az
    if system.name == "alpha":
        masses = [p.m_alpha, 1.0, 1.0, 1.0]           # m_b, k_fi, c_fi unused by α
    else:
        masses = [p.m_t, p.m_b, p.k_fi, p.c_fi]
    return [*masses, p.kp, p.kd, p.ki, az, dff_dv, nf1]


def _pack_inputs(inputs: list, grid: tuple):
    """One flat buffer of every input, the offset of each, and its element strides over ``grid``
    (0 along a dimension it is broadcast over)."""
    ndim = len(grid)
    parts, offsets, strides, at = [], [], [], 0
    for x in inputs:
        x = np.asarray(x, dtype=float)
        x = np.ascontiguousarray(x.reshape((1,) * (ndim - x.ndim) + x.shape))
        np.broadcast_shapes(x.shape, grid)                 # raises if it does not fit the grid
        elem = [0 if n == 1 else s // x.itemsize for n, s in zip(x.shape, x.strides)]
        parts.append(x.ravel())
        offsets.append(at)
        strides.append(elem)
        at += x.size
    return (np.concatenate(parts), np.asarray(offsets, np.int64),
            np.asarray(strides, np.int64).reshape(len(inputs), ndim))


SYSTEM_KIND = {"alpha": 0, "beta": 1}
#: Points the compiled path gathers into contiguous rows before evaluating them (SIMD lanes, in cache).
CHUNK = 2048


@njit(cache=True, error_model="numpy", nogil=True)
def _stable_grid(kind, shape, buf, offsets, strides, out, chunk):
    """Routh–Hurwitz at every point of a grid, C order into ``out``.

    Input i at grid index (j_0, …, j_d) is ``buf[offsets[i] + Σ j_k·strides[i, k]]``. Whole rows
    along the last dimension are gathered into a contiguous chunk of about ``chunk`` points
    (an odometer walks the other dimensions), then evaluated by a branch-free loop the compiler
    turns into SIMD code. It releases the GIL: threads of one worker run it side by side.
    """
    ndim = shape.size
    last = shape[ndim - 1]
    n_rows = out.size // last
    n_in = offsets.size
    cap = max(1, chunk // last) * last
    rows = np.empty((n_in, cap))
    index = np.zeros(ndim, np.int64)
    at = offsets.copy()
    o = 0
    fill = 0
    for row in range(n_rows):
        for i in range(n_in):
            a, st = at[i], strides[i, ndim - 1]
            for j in range(last):
                rows[i, fill + j] = buf[a + j * st]
        fill += last
        d = ndim - 2                  # the odometer: next index over the outer dimensions
        while d >= 0:
            index[d] += 1
            at += strides[:, d]
            if index[d] < shape[d]:
                break
            at -= strides[:, d] * shape[d]
            index[d] = 0
            d -= 1
        if fill == cap or row == n_rows - 1:
            _stable_chunk(kind, rows, fill, out[o:o + fill])
            o += fill
            fill = 0


@njit(cache=True, error_model="numpy")
def _stable_chunk(kind, rows, n, out):
    """One gathered chunk: PD where k_i = 0, PID elsewhere (one loop when the chunk is all one)."""
    ki = rows[6]
    nonzero = 0
    for j in range(n):
        nonzero += ki[j] != 0.0
    if nonzero == n or nonzero == 0:
        pid = nonzero == n
        if kind == 0 and pid:
            _alpha_pid(rows[0], rows[4], rows[5], rows[6], rows[7], rows[8], rows[9], n, out)
        elif kind == 0:
            _alpha_pd(rows[0], rows[4], rows[5], rows[6], rows[7], rows[8], rows[9], n, out)
        elif pid:
            _beta_pid(rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6], rows[7], rows[8], rows[9], n,
                      out)
        else:
            _beta_pd(rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6], rows[7], rows[8], rows[9], n, out)
        return
    for j in range(n):                # PD and PID points in one chunk
        if kind == 0 and ki[j] != 0.0:
            _alpha_pid(rows[0, j:], rows[4, j:], rows[5, j:], rows[6, j:], rows[7, j:], rows[8, j:], rows[9, j:], 1,
                       out[j:])
        elif kind == 0:
            _alpha_pd(rows[0, j:], rows[4, j:], rows[5, j:], rows[6, j:], rows[7, j:], rows[8, j:], rows[9, j:], 1,
                      out[j:])
        elif ki[j] != 0.0:
            _beta_pid(rows[0, j:], rows[1, j:], rows[2, j:], rows[3, j:], rows[4, j:], rows[5, j:], rows[6, j:],
                      rows[7, j:], rows[8, j:], rows[9, j:], 1, out[j:])
        else:
            _beta_pd(rows[0, j:], rows[1, j:], rows[2, j:], rows[3, j:], rows[4, j:], rows[5, j:], rows[6, j:],
                     rows[7, j:], rows[8, j:], rows[9, j:], 1, out[j:])


@njit(cache=True, error_model="numpy")
def _alpha_pd(m, kp, kd, ki, az, dffdv, nf1, n, out):
    for j in range(n):
        out[j] = _routh3(_charpoly_alpha_pd(m[j], kp[j], kd[j], ki[j], az[j], dffdv[j], nf1[j]))


@njit(cache=True, error_model="numpy")
def _alpha_pid(m, kp, kd, ki, az, dffdv, nf1, n, out):
    for j in range(n):
        out[j] = _routh4(_charpoly_alpha_pid(m[j], kp[j], kd[j], ki[j], az[j], dffdv[j], nf1[j]))


@njit(cache=True, error_model="numpy")
def _beta_pd(mt, mb, k, c, kp, kd, ki, az, dffdv, nf1, n, out):
    for j in range(n):
        out[j] = _routh5(_charpoly_beta_pd(mt[j], mb[j], k[j], c[j], kp[j], kd[j], ki[j], az[j], dffdv[j], nf1[j]))


@njit(cache=True, error_model="numpy")
def _beta_pid(mt, mb, k, c, kp, kd, ki, az, dffdv, nf1, n, out):
    for j in range(n):
        out[j] = _routh6(_charpoly_beta_pid(mt[j], mb[j], k[j], c[j], kp[j], kd[j], ki[j], az[j], dffdv[j], nf1[j]))


# -- the compiled Routh–Hurwitz path: straight-line code, one function per system, controller and degree.
# Each _charpoly_* is System.charpoly written out term by term in the order _polymul/_polyadd sum them
# (products by the literal 0 kept: they make an overflow NaN as NumPy does); each _routhN is routh_stable
# unrolled, every test ANDed as there (no early exit: the loops vectorise). tests/test_stability.py holds
# both to the NumPy route bit for bit.

@njit(cache=True, error_model="numpy", inline="always")
def _charpoly_alpha_pd(m, kp, kd, ki, az, dffdv, nf1):
    """Coefficients of :meth:`fistage.systems.System.charpoly` (alpha, PD), before the division by q0."""
    a1 = m
    a2 = (kd + az * m)
    a3 = (kp + az * kd)
    a4 = az * kp
    b5 = dffdv
    b6 = (nf1 + 0.0 * dffdv)
    b7 = 0.0 * nf1
    q8 = a1
    q9 = (a2 + b5)
    q10 = (a3 + b6)
    q11 = (a4 + b7)
    return q8, q9, q10, q11


@njit(cache=True, error_model="numpy", inline="always")
def _charpoly_alpha_pid(m, kp, kd, ki, az, dffdv, nf1):
    """Coefficients of :meth:`fistage.systems.System.charpoly` (alpha, PID), before the division by q0."""
    a1 = m
    a2 = (kd + az * m)
    a3 = (kp + az * kd)
    a4 = (ki + az * kp)
    a5 = az * ki
    b6 = dffdv
    b7 = (nf1 + 0.0 * dffdv)
    b8 = (0.0 * nf1 + 0.0 * dffdv)
    b9 = 0.0 * nf1
    q10 = a1
    q11 = (a2 + b6)
    q12 = (a3 + b7)
    q13 = (a4 + b8)
    q14 = (a5 + b9)
    return q10, q11, q12, q13, q14


@njit(cache=True, error_model="numpy", inline="always")
def _charpoly_beta_pd(mt, mb, k, c, kp, kd, ki, az, dffdv, nf1):
    """Coefficients of :meth:`fistage.systems.System.charpoly` (beta, PD), before the division by q0."""
    kdc = kd + c
    kpk = kp + k
    p1 = mb
    p2 = (mb * az + c)
    p3 = (c * az + k)
    p4 = k * az
    p5 = dffdv
    p6 = (nf1 + 0.0 * dffdv)
    p7 = 0.0 * nf1
    b8 = p1
    b9 = (p2 + p5)
    b10 = (p3 + p6)
    b11 = (p4 + p7)
    k12 = c * c
    k13 = (c * k + k * c)
    k14 = k * k
    t15 = mt * b8
    t16 = (mt * b9 + kdc * b8)
    t17 = ((mt * b10 + kdc * b9) + kpk * b8)
    t18 = ((mt * b11 + kdc * b10) + kpk * b9)
    t19 = (kdc * b11 + kpk * b10)
    t20 = kpk * b11
    s21 = k12
    s22 = (k13 + az * k12)
    s23 = (k14 + az * k13)
    s24 = az * k14
    q25 = t15
    q26 = t16
    q27 = (t17 + -s21)
    q28 = (t18 + -s22)
    q29 = (t19 + -s23)
    q30 = (t20 + -s24)
    return q25, q26, q27, q28, q29, q30


@njit(cache=True, error_model="numpy", inline="always")
def _charpoly_beta_pid(mt, mb, k, c, kp, kd, ki, az, dffdv, nf1):
    """Coefficients of :meth:`fistage.systems.System.charpoly` (beta, PID), before the division by q0."""
    kdc = kd + c
    kpk = kp + k
    p1 = mb
    p2 = (mb * az + c)
    p3 = (c * az + k)
    p4 = k * az
    p5 = dffdv
    p6 = (nf1 + 0.0 * dffdv)
    p7 = 0.0 * nf1
    b8 = p1
    b9 = (p2 + p5)
    b10 = (p3 + p6)
    b11 = (p4 + p7)
    k12 = c * c
    k13 = (c * k + k * c)
    k14 = k * k
    t15 = mt * b8
    t16 = (mt * b9 + kdc * b8)
    t17 = ((mt * b10 + kdc * b9) + kpk * b8)
    t18 = (((mt * b11 + kdc * b10) + kpk * b9) + ki * b8)
    t19 = ((kdc * b11 + kpk * b10) + ki * b9)
    t20 = (kpk * b11 + ki * b10)
    t21 = ki * b11
    s22 = 1.0
    s23 = (az + 0.0)
    s24 = 0.0 * az
    s25 = s22 * k12
    s26 = (s22 * k13 + s23 * k12)
    s27 = ((s22 * k14 + s23 * k13) + s24 * k12)
    s28 = (s23 * k14 + s24 * k13)
    s29 = s24 * k14
    q30 = t15
    q31 = t16
    q32 = (t17 + -s25)
    q33 = (t18 + -s26)
    q34 = (t19 + -s27)
    q35 = (t20 + -s28)
    q36 = (t21 + -s29)
    return q30, q31, q32, q33, q34, q35, q36


@njit(cache=True, error_model="numpy", inline="always")
def _routh3(q):
    """:func:`routh_stable` on one polynomial of degree 3, unrolled: the AND of every test, no early exit."""
    (q0, q1, q2, q3) = q
    c1 = q1 / q0
    c2 = q2 / q0
    c3 = q3 / q0
    ok = (c1 > 0.0) & (c2 > 0.0) & (c3 > 0.0)
    r = 1.0 / c1
    x1 = c2 - r * c3
    ok &= x1 > 0.0
    r = c1 / x1
    x2 = c3 - r * 0.0
    ok &= x2 > 0.0
    return ok


@njit(cache=True, error_model="numpy", inline="always")
def _routh4(q):
    """:func:`routh_stable` on one polynomial of degree 4, unrolled: the AND of every test, no early exit."""
    (q0, q1, q2, q3, q4) = q
    c1 = q1 / q0
    c2 = q2 / q0
    c3 = q3 / q0
    c4 = q4 / q0
    ok = (c1 > 0.0) & (c2 > 0.0) & (c3 > 0.0) & (c4 > 0.0)
    r = 1.0 / c1
    x1 = c2 - r * c3
    x2 = c4 - r * 0.0
    ok &= x1 > 0.0
    r = c1 / x1
    x3 = c3 - r * x2
    ok &= x3 > 0.0
    r = x1 / x3
    x4 = x2 - r * 0.0
    ok &= x4 > 0.0
    return ok


@njit(cache=True, error_model="numpy", inline="always")
def _routh5(q):
    """:func:`routh_stable` on one polynomial of degree 5, unrolled: the AND of every test, no early exit."""
    (q0, q1, q2, q3, q4, q5) = q
    c1 = q1 / q0
    c2 = q2 / q0
    c3 = q3 / q0
    c4 = q4 / q0
    c5 = q5 / q0
    ok = (c1 > 0.0) & (c2 > 0.0) & (c3 > 0.0) & (c4 > 0.0) & (c5 > 0.0)
    r = 1.0 / c1
    x1 = c2 - r * c3
    x2 = c4 - r * c5
    ok &= x1 > 0.0
    r = c1 / x1
    x3 = c3 - r * x2
    x4 = c5 - r * 0.0
    ok &= x3 > 0.0
    r = x1 / x3
    x5 = x2 - r * x4
    ok &= x5 > 0.0
    r = x3 / x5
    x6 = x4 - r * 0.0
    ok &= x6 > 0.0
    return ok


@njit(cache=True, error_model="numpy", inline="always")
def _routh6(q):
    """:func:`routh_stable` on one polynomial of degree 6, unrolled: the AND of every test, no early exit."""
    (q0, q1, q2, q3, q4, q5, q6) = q
    c1 = q1 / q0
    c2 = q2 / q0
    c3 = q3 / q0
    c4 = q4 / q0
    c5 = q5 / q0
    c6 = q6 / q0
    ok = (c1 > 0.0) & (c2 > 0.0) & (c3 > 0.0) & (c4 > 0.0) & (c5 > 0.0) & (c6 > 0.0)
    r = 1.0 / c1
    x1 = c2 - r * c3
    x2 = c4 - r * c5
    x3 = c6 - r * 0.0
    ok &= x1 > 0.0
    r = c1 / x1
    x4 = c3 - r * x2
    x5 = c5 - r * x3
    ok &= x4 > 0.0
    r = x1 / x4
    x6 = x2 - r * x5
    x7 = x3 - r * 0.0
    ok &= x6 > 0.0
    r = x4 / x6
    x8 = x5 - r * x7
    ok &= x8 > 0.0
    r = x6 / x8
    x9 = x7 - r * 0.0
    ok &= x9 > 0.0
    return ok


def is_stable_numpy(system: System, p: Params, *, isolated: bool = False):
    """The NumPy fast path: :func:`routh_stable` on :meth:`System.charpoly`, in blocks of :data:`BLOCK` points.

    The reference the compiled :func:`is_stable` is held to (same flags, bit for bit).
    """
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
