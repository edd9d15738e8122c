"""Hopf curves in a two-parameter plane by pseudo-arclength continuation, and their first
Lyapunov coefficient l1 (beyond the paper; issue 11).

Defining equations. With p(s) = Σ_j c_j s^j the monic characteristic polynomial of the
Jacobian at the slipping equilibrium (:meth:`fistage.systems.System.charpoly`, the matrix of
:func:`fistage.stability.margin`), a Hopf point is a root pair s = ±iω, ω > 0:

    R(x, y, ω) = Re p(iω)     = Σ_{j even} c_j (−1)^{j/2} ω^j           = 0
    I(x, y, ω) = Im p(iω) / ω = Σ_{j odd}  c_j (−1)^{(j−1)/2} ω^{j−1}   = 0

(dividing Im p by ω removes the trivial solution ω = 0). Each is scaled by the sum of the
absolute values of its terms, Σ|c_j|ω^j, so the residual is a relative one, well
conditioned over decades of gains. The unknowns are u = (X, Y, W): X, Y the plane's
coordinates mapped to [0, 1] on the box (log(x/x_min)/log(x_max/x_min) on a log axis,
(x − x_min)/(x_max − x_min) on a linear one), W = asinh(ω/ω_ref)/10, which behaves like
log ω for ω ≫ ω_ref and like ω near 0, so the curve can run through ω = 0.

Continuation (Allgower & Georg 1990; Kuznetsov 2004, §10.2): the tangent t is the null
vector of the 2×3 Jacobian F_u (the cross product of its rows), oriented along the previous
one; the predictor is u + h·t; the corrector is Newton's method on F(u) = 0,
t·(u − u_pred) = 0. A step is halved when Newton fails, needs too many iterations, or turns
the tangent by more than ``max_turn``; it grows by ``grow`` after an easy one, within
[h_min, h_max]. F_u comes from central differences of the coefficients (the residual itself
is exact), all compiled with numba on the packed parameter vector of :mod:`fistage.kernels`.

Along a curve: leaving the box ends it exactly on the edge (Newton with the edge's
coordinate fixed); returning to its start closes it; ω → 0 (W changes sign) is a
Bogdanov–Takens point (p has a double zero root: c_0 = c_1 = 0 there) and ends it. Test
functions located by regula falsi along the curve, each point by the corrector:
q(0) (q(s) = p(s)/(s² + ω²): a zero eigenvalue besides ±iω, zero–Hopf), the Hurwitz
determinant Δ_{m−1} of q (another pair with λ1 + λ2 = 0; a double Hopf point when that pair
is imaginary, checked on the eigenvalues) and l1 (generalized Hopf, Bautin).

First Lyapunov coefficient (Kuznetsov 2004, Eq. 3.20, 5.39), at a Hopf point with
Aq = iωq, Aᵀp = −iωp, ⟨q, q⟩ = 1, ⟨p, q⟩ = p̄ᵀq = 1:

    l1 = (1/2ω) Re[⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iωI − A)⁻¹B(q,q))⟩]

with B, C the second and third derivatives of the right-hand side at the equilibrium. The
only nonlinearity is the bristle term N = a_z(v)·z of ż = v − N (Eq. 1), which also enters
the force f_f = σ0 z + σ1 ż + σ2 v (Eq. 3) through σ1ż. With δv, ζ the deviations of the
sliding velocity and of z from (v_r, z_0 = h(v_r)) and a_z(v_r + δv) = Σ a_k δv^k (exact
Taylor coefficients by truncated power-series arithmetic on exp(−(v/v_s)²); smooth at
v_r ≠ 0):

    N₂ = a_2 z_0 δv² + a_1 δv ζ,   N₃ = a_3 z_0 δv³ + a_2 δv² ζ,
    B_N(x, y) = 2a_2 z_0 x_v y_v + a_1 (x_v y_z + x_z y_v),
    C_N(x, y, w) = 6a_3 z_0 x_v y_v w_v + 2a_2 (x_v y_v w_z + x_v y_z w_v + x_z y_v w_v),

entering the ż row as −B_N, −C_N and the sliding mass's velocity row (m_α for α, m_b for
β) as +σ1·B_N/m, +σ1·C_N/m. l1 < 0: supercritical (a small stable cycle, amplitude ∝ √μ);
l1 > 0: subcritical (an unstable cycle around the stable equilibrium, which coexists with a
large attractor). Its value depends on the normalisation ⟨q, q⟩ = 1 in the system's units;
its sign does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from . import friction, kernels, systems
from .params import Params, names

# -- packed parameters of a plane -----------------------------------------------------------------

#: The slot of the packed parameter vector (kernels.pack) each parameter acts on, and the
#: parameter whose value multiplies it there (the design scalings, Section 4.4).
SLOTS = {
    "mt": (kernels.MT, "ut"), "ut": (kernels.MT, "mt"), "mb": (kernels.MB, "ub"), "ub": (kernels.MB, "mb"),
    "kfi": (kernels.KFI, "uk"), "uk": (kernels.KFI, "kfi"), "cfi": (kernels.CFI, "uc"), "uc": (kernels.CFI, "cfi"),
    "fS": (kernels.FS, None), "fC": (kernels.FC, None), "vs": (kernels.VS, None), "sigma0": (kernels.S0, None),
    "sigma1": (kernels.S1, None), "sigma2": (kernels.S2, None), "ki": (kernels.KI, None),
    "kp": (kernels.KP, None), "kd": (kernels.KD, None), "vr": (kernels.VR, None),
}
W_SCALE = 10.0          # W = asinh(ω/ω_ref)/W_SCALE
W_REF = 1e-3            # ω_ref = W_REF·ω at the first seed


@dataclass(frozen=True)
class ContinuationOptions:
    """Step control and tolerances of the continuation (steps in box fractions of the plane)."""

    h0: float = 0.005            # first step
    h_min: float = 1e-7          # smallest step before a curve is given up
    h_max: float = 0.02          # largest step (also the spacing of the stored points)
    grow: float = 1.5            # step factor after an easy step
    easy: int = 3                # Newton iterations that count as easy
    max_newton: int = 8          # Newton iterations before a step is halved
    tol: float = 1e-12           # corrector: scaled residual and step of u
    max_turn: float = 0.3        # largest turn of the tangent in one step (rad)
    max_points: int = 20000      # per direction of a curve
    seed_distance: float = 1e-3  # a seed this close (box fraction) to a traced curve is skipped

    def check(self) -> None:
        """Raise ``ValueError("<field>: …")`` on a bad value."""
        for name in ("h0", "h_min", "h_max", "tol", "max_turn", "seed_distance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be a positive number (got {v})")
        if not self.h_min <= self.h0 <= self.h_max:
            raise ValueError(f"h0: must lie in [h_min, h_max] = [{self.h_min:g}, {self.h_max:g}] (got {self.h0:g})")
        if self.h_max > 0.5:
            raise ValueError(f"h_max: must be ≤ 0.5 of the box (got {self.h_max:g})")
        if not (math.isfinite(self.grow) and self.grow >= 1):
            raise ValueError(f"grow: must be ≥ 1 (got {self.grow})")
        for name in ("easy", "max_newton", "max_points"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name}: must be ≥ 1 (got {getattr(self, name)})")
        if self.easy > self.max_newton:
            raise ValueError(f"easy: must be ≤ max_newton = {self.max_newton} (got {self.easy})")


@dataclass(frozen=True)
class Plane:
    """A system, its parameters and a box in the plane of two parameters."""

    system: systems.System
    params: Params
    x: str
    y: str
    box: tuple[float, float, float, float]      # x_min, x_max, y_min, y_max
    log: tuple[bool, bool]
    pid: bool

    # numba-side description: floats [xmin, xmax, ymin, ymax, logx, logy, fx, fy, wref], ints [sys, pid, ix, iy]
    def geometry(self, wref: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p0 = kernels.pack(self.params).astype(float)
        (ix, ox), (iy, oy) = SLOTS[self.x], SLOTS[self.y]
        d = self.params.as_dict()
        fx = float(d[ox]) if ox is not None and ox != self.y else 1.0
        fy = float(d[oy]) if oy is not None and oy != self.x else 1.0
        gf = np.array([*self.box, float(self.log[0]), float(self.log[1]), fx, fy, wref])
        gi = np.array([kernels.SYSTEM_ID[self.system.name], int(self.pid), ix, iy], dtype=np.int64)
        return gf, gi, p0

    def to_internal(self, x, y):
        return _to_unit(np.asarray(x, float), *self.box[:2], self.log[0]), \
            _to_unit(np.asarray(y, float), *self.box[2:], self.log[1])

    def from_internal(self, X, Y):
        return _from_unit(np.asarray(X, float), *self.box[:2], self.log[0]), \
            _from_unit(np.asarray(Y, float), *self.box[2:], self.log[1])

    def at(self, x, y) -> Params:
        """The parameters at points (x, y) of the plane (arrays broadcast)."""
        return self.params.replace(**{self.x: np.asarray(x, float), self.y: np.asarray(y, float)})


def _to_unit(v, lo, hi, log):
    return np.log(v / lo) / np.log(hi / lo) if log else (v - lo) / (hi - lo)


def _from_unit(u, lo, hi, log):
    return lo * np.exp(u * np.log(hi / lo)) if log else lo + u * (hi - lo)


def plane(system: systems.System | str, params: Params, x: str, y: str, box, log=(True, True), *,
          pid: bool | None = None) -> Plane:
    """A :class:`Plane`, checked: known parameter names, a box with x_min < x_max, y_min < y_max,
    positive bounds on log axes, parameters valid over the box. ``pid`` defaults to k_i ≠ 0 (or k_i
    an axis)."""
    sys_ = systems.get(system) if isinstance(system, str) else system
    for name in (x, y):
        if name not in SLOTS:
            raise ValueError(f"unknown parameter {name!r} for a Hopf plane; known: {', '.join(names())}")
    if x == y:
        raise ValueError(f"the two axes of a plane must differ (got {x!r} twice)")
    box = tuple(float(v) for v in box)
    if len(box) != 4 or not all(math.isfinite(v) for v in box):
        raise ValueError(f"box must be four finite numbers x_min, x_max, y_min, y_max (got {box})")
    if not (box[0] < box[1] and box[2] < box[3]):
        raise ValueError(f"box must have x_min < x_max and y_min < y_max (got {box})")
    log = (bool(log[0]), bool(log[1]))
    for name, lo, lg in ((x, box[0], log[0]), (y, box[2], log[1])):
        if lg and lo <= 0:
            raise ValueError(f"{name}: a log axis needs positive bounds (got {lo:g})")
    corners = params.replace(**{x: np.array([box[0], box[1], box[0], box[1]]),
                                y: np.array([box[2], box[2], box[3], box[3]])})
    corners.check()
    if pid is None:
        pid = bool(np.asarray(params.ki) != 0) or "ki" in (x, y)
    return Plane(sys_, params, x, y, box, log, bool(pid))


# -- compiled characteristic polynomial and defining equations -------------------------------------

@njit(cache=True)
def _mul(a, na, b, nb, out):
    """out[0:na+nb-1] = a[0:na]·b[0:nb], coefficients highest power first."""
    for k in range(na + nb - 1):
        out[k] = 0.0
    for i in range(na):
        for j in range(nb):
            out[i + j] += a[i] * b[j]
    return na + nb - 1


@njit(cache=True)
def _set(w, *values):
    for k in range(len(values)):
        w[k] = values[k]
    return w[: len(values)]


@njit(cache=True)
def charpoly(system, pid, P, c):
    """Monic characteristic polynomial of the Jacobian at the slipping equilibrium into ``c``
    (highest power first); returns its degree. The transfer-function forms of
    :meth:`fistage.systems.System.charpoly` on the packed vector P."""
    return _charpoly(system, pid, P, c, np.empty(64))


@njit(cache=True)
def _charpoly(system, pid, P, c, w):
    """:func:`charpoly` with a work array ``w`` (64 floats): no allocation in the corrector's loop."""
    fs, fc, vs, s0, s1, s2, vr = P[kernels.FS], P[kernels.FC], P[kernels.VS], P[kernels.S0], \
        P[kernels.S1], P[kernels.S2], P[kernels.VR]
    e = np.exp(-(vr / vs) ** 2)
    fk = fc + (fs - fc) * e
    az = abs(vr) * s0 / fk
    azv = -2.0 * (fs - fc) * e / fk * vr * vr / (vs * vs)      # −ρ_f·v_r²/v_s² (Eq. 25)
    dffdv = s2 + s1 * azv
    nf = _set(w[0:2], dffdv, s0 * azv + s2 * az)
    lag = _set(w[2:4], 1.0, az)
    t1, t2, t3 = w[8:16], w[16:24], w[24:32]
    if system == kernels.ALPHA:
        m = P[kernels.MT] + P[kernels.MB]
        if pid:
            n1 = _mul(lag, 2, _set(w[32:36], m, P[kernels.KD], P[kernels.KP], P[kernels.KI]), 4, t1)
            n2 = _mul(_set(w[36:39], 1.0, 0.0, 0.0), 3, nf, 2, t2)
        else:
            n1 = _mul(lag, 2, _set(w[32:35], m, P[kernels.KD], P[kernels.KP]), 3, t1)
            n2 = _mul(_set(w[36:38], 1.0, 0.0), 2, nf, 2, t2)
        n = n1
        for k in range(n1):
            c[k] = t1[k]
        for k in range(n2):
            c[n1 - n2 + k] += t2[k]
    else:
        mt, mb, kf, cf = P[kernels.MT], P[kernels.MB], P[kernels.KFI], P[kernels.CFI]
        bearing = w[40:44]
        nb = _mul(_set(w[32:35], mb, cf, kf), 3, lag, 2, bearing)
        s_ = _set(w[36:38], 1.0, 0.0)
        _mul(s_, 2, nf, 2, t2)
        for k in range(3):
            bearing[nb - 3 + k] += t2[k]
        k2 = w[44:47]
        ck = _set(w[48:50], cf, kf)
        _mul(ck, 2, ck, 2, k2)
        if pid:
            n1 = _mul(_set(w[52:56], mt, P[kernels.KD] + cf, P[kernels.KP] + kf, P[kernels.KI]), 4, bearing, 4, t1)
            nl = _mul(s_, 2, lag, 2, t3)
            n2 = _mul(t3, nl, k2, 3, t2)
        else:
            n1 = _mul(_set(w[52:55], mt, P[kernels.KD] + cf, P[kernels.KP] + kf), 3, bearing, 4, t1)
            n2 = _mul(lag, 2, k2, 3, t2)
        n = n1
        for k in range(n1):
            c[k] = t1[k]
        for k in range(n2):
            c[n1 - n2 + k] -= t2[k]
    lead = c[0]
    for k in range(n):
        c[k] /= lead
    return n - 1


@njit(cache=True)
def _params_at(u, gf, gi, p0, P):
    """The packed parameters at internal point u = (X, Y, W)."""
    for k in range(p0.shape[0]):
        P[k] = p0[k]
    if gf[4] > 0.5:
        x = gf[0] * np.exp(u[0] * np.log(gf[1] / gf[0]))
    else:
        x = gf[0] + u[0] * (gf[1] - gf[0])
    if gf[5] > 0.5:
        y = gf[2] * np.exp(u[1] * np.log(gf[3] / gf[2]))
    else:
        y = gf[2] + u[1] * (gf[3] - gf[2])
    ix, iy = gi[2], gi[3]
    P[ix] = gf[6] * x
    if iy == ix:
        P[iy] = P[iy] * y
    else:
        P[iy] = gf[7] * y


@njit(cache=True)
def omega_of(w, gf):
    return gf[8] * np.sinh(W_SCALE * w)


@njit(cache=True)
def _residual(u, gf, gi, p0, P, c, F):
    """Scaled (Re p(iω), Im p(iω)/ω) at u into F[0:2]; ``c`` holds 8 coefficients and a 64-float work area."""
    _params_at(u, gf, gi, p0, P)
    n = _charpoly(gi[0], gi[1] != 0, P, c, c[8:])
    om = omega_of(u[2], gf)
    k = om * om
    r, sr, im, si = 0.0, 0.0, 0.0, 0.0
    kp = 1.0                      # κ^{⌊j/2⌋}
    for j in range(n + 1):
        cj = c[n - j]
        if j % 2 == 0:
            if j > 0:
                kp *= k
            sign = 1.0 if (j // 2) % 2 == 0 else -1.0
            r += sign * cj * kp
            sr += abs(cj) * kp
        else:
            sign = 1.0 if ((j - 1) // 2) % 2 == 0 else -1.0
            im += sign * cj * kp
            si += abs(cj) * kp
    F[0] = r / sr
    F[1] = im / si


@njit(cache=True)
def _jacobian(u, gf, gi, p0, P, c, F, Ju):
    """F at u into F and the 2×3 F_u by central differences into Ju."""
    Fp = c[72:74]
    Fm = c[74:76]
    v = c[76:79]
    for k in range(3):
        v[k] = u[k]
    for k in range(3):
        h = 1e-6 * min(max(abs(u[k]), 1e-3), 1.0)     # relative near 0: the curve's ends (kp → 0, ω → 0)
        v[k] = u[k] + h
        _residual(v, gf, gi, p0, P, c, Fp)
        v[k] = u[k] - h
        _residual(v, gf, gi, p0, P, c, Fm)
        v[k] = u[k]
        Ju[0, k] = (Fp[0] - Fm[0]) / (2 * h)
        Ju[1, k] = (Fp[1] - Fm[1]) / (2 * h)
    _residual(u, gf, gi, p0, P, c, F)


@njit(cache=True)
def _solve3(A, b, x):
    """3×3 linear solve by Gaussian elimination with partial pivoting; False if singular."""
    M = A.copy()
    r = b.copy()
    for col in range(3):
        piv = col
        for row in range(col + 1, 3):
            if abs(M[row, col]) > abs(M[piv, col]):
                piv = row
        if M[piv, col] == 0.0:
            return False
        if piv != col:
            for k in range(3):
                M[col, k], M[piv, k] = M[piv, k], M[col, k]
            r[col], r[piv] = r[piv], r[col]
        for row in range(col + 1, 3):
            f = M[row, col] / M[col, col]
            for k in range(col, 3):
                M[row, k] -= f * M[col, k]
            r[row] -= f * r[col]
    for row in range(2, -1, -1):
        s = r[row]
        for k in range(row + 1, 3):
            s -= M[row, k] * x[k]
        x[row] = s / M[row, row]
    return True


@njit(cache=True)
def correct(u, a, d, gf, gi, p0, tol, max_newton, out):
    """Newton on F(u) = 0, a·u = d from u into ``out``; returns the iterations used, or −1."""
    P = np.empty(p0.shape[0])
    c = np.zeros(80)
    F = np.empty(2)
    Ju = np.empty((2, 3))
    A = np.empty((3, 3))
    b = np.empty(3)
    du = np.empty(3)
    for k in range(3):
        out[k] = u[k]
    for it in range(1, max_newton + 1):
        _jacobian(out, gf, gi, p0, P, c, F, Ju)
        for k in range(3):
            A[0, k] = Ju[0, k]
            A[1, k] = Ju[1, k]
            A[2, k] = a[k]
        b[0] = -F[0]
        b[1] = -F[1]
        b[2] = d - (a[0] * out[0] + a[1] * out[1] + a[2] * out[2])
        if not _solve3(A, b, du):
            return -1
        step = 0.0
        for k in range(3):
            out[k] += du[k]
            step = max(step, abs(du[k]))
        if not np.isfinite(step):
            return -1
        if step < tol:
            _residual(out, gf, gi, p0, P, c, F)
            if abs(F[0]) < 1e3 * tol and abs(F[1]) < 1e3 * tol:
                return it
    return -1


@njit(cache=True)
def tangent(u, gf, gi, p0, out):
    """Unit null vector of F_u at u (the cross product of its two rows)."""
    P = np.empty(p0.shape[0])
    c = np.zeros(80)
    F = np.empty(2)
    Ju = np.empty((2, 3))
    _jacobian(u, gf, gi, p0, P, c, F, Ju)
    out[0] = Ju[0, 1] * Ju[1, 2] - Ju[0, 2] * Ju[1, 1]
    out[1] = Ju[0, 2] * Ju[1, 0] - Ju[0, 0] * Ju[1, 2]
    out[2] = Ju[0, 0] * Ju[1, 1] - Ju[0, 1] * Ju[1, 0]
    norm = np.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2)
    for k in range(3):
        out[k] /= norm


# end codes of a traced direction
MAX_POINTS, LEFT_BOX, CLOSED, STEP_FAILED, OMEGA_ZERO, JOINS = 0, 1, 2, 3, 4, 5


@njit(cache=True)
def _trace(u0, t0, gf, gi, p0, h0, h_min, h_max, grow, easy, max_newton, tol, max_turn, max_points,
           others, us, ts, outside):
    """Pseudo-arclength continuation from u0 along t0; points into us, tangents into ts.
    Returns (number of points, end code); on LEFT_BOX the first corrected point outside the
    box is in ``outside``, on OMEGA_ZERO the first point with W < 0 is. A point within half a
    step of a point of ``others`` (earlier curves) ends it with JOINS."""
    t = np.empty(3)
    tn = np.empty(3)
    pred = np.empty(3)
    new = np.empty(3)
    for k in range(3):
        us[0, k] = u0[k]
        ts[0, k] = t0[k]
    count = 1
    h = h0
    travelled = 0.0
    cos_turn = np.cos(max_turn)
    while count < max_points:
        for k in range(3):
            t[k] = ts[count - 1, k]
            pred[k] = us[count - 1, k] + h * t[k]
        d = t[0] * pred[0] + t[1] * pred[1] + t[2] * pred[2]
        it = correct(pred, t, d, gf, gi, p0, tol, max_newton, new)
        ok = it > 0
        if ok:
            tangent(new, gf, gi, p0, tn)
            dot = tn[0] * t[0] + tn[1] * t[1] + tn[2] * t[2]
            if dot < 0:
                for k in range(3):
                    tn[k] = -tn[k]
                dot = -dot
            dist = np.sqrt((new[0] - pred[0]) ** 2 + (new[1] - pred[1]) ** 2 + (new[2] - pred[2]) ** 2)
            ok = dot > cos_turn and dist < h
        if not ok:
            h *= 0.5
            if h < h_min:
                return count, STEP_FAILED
            continue
        if new[2] * us[count - 1, 2] <= 0.0:
            for k in range(3):
                outside[k] = new[k]
            return count, OMEGA_ZERO
        if new[0] < 0.0 or new[0] > 1.0 or new[1] < 0.0 or new[1] > 1.0:
            for k in range(3):
                outside[k] = new[k]
            return count, LEFT_BOX
        for j in range(others.shape[0]):
            dd = 0.0
            for k in range(3):
                dd += (new[k] - others[j, k]) ** 2
            if np.sqrt(dd) < 0.5 * h:
                for k in range(3):
                    us[count, k] = others[j, k]
                    ts[count, k] = tn[k]
                return count + 1, JOINS
        travelled += h
        # back at the start: the step passes within half a step of u0
        if travelled > 4 * h_max and count > 4:
            a0 = us[count - 1]
            seg = np.empty(3)
            rel = np.empty(3)
            for k in range(3):
                seg[k] = new[k] - a0[k]
                rel[k] = u0[k] - a0[k]
            ss = seg[0] ** 2 + seg[1] ** 2 + seg[2] ** 2
            s = (seg[0] * rel[0] + seg[1] * rel[1] + seg[2] * rel[2]) / ss
            if 0.0 <= s <= 1.0:
                dd = 0.0
                for k in range(3):
                    dd += (rel[k] - s * seg[k]) ** 2
                if np.sqrt(dd) < 0.25 * np.sqrt(ss):
                    for k in range(3):
                        us[count, k] = u0[k]
                        ts[count, k] = t0[k]
                    return count + 1, CLOSED
        for k in range(3):
            us[count, k] = new[k]
            ts[count, k] = tn[k]
        count += 1
        if it <= easy:
            h = min(h * grow, h_max)
    return count, MAX_POINTS


# -- test functions along a curve ------------------------------------------------------------------

@njit(cache=True)
def _hurwitz_det(b, m, order):
    """Hurwitz determinant Δ_order of b (degree m, highest first, b[0] = 1)."""
    if order <= 0:
        return 1.0
    H = np.zeros((order, order))
    for i in range(order):
        for j in range(order):
            k = 2 * (j + 1) - (i + 1)       # H_ij = b_{2j−i} (1-based)
            if 0 <= k <= m:
                H[i, j] = b[k]
    det = 1.0
    for col in range(order):
        piv = col
        for row in range(col + 1, order):
            if abs(H[row, col]) > abs(H[piv, col]):
                piv = row
        if H[piv, col] == 0.0:
            return 0.0
        if piv != col:
            for k in range(order):
                H[col, k], H[piv, k] = H[piv, k], H[col, k]
            det = -det
        det *= H[col, col]
        for row in range(col + 1, order):
            f = H[row, col] / H[col, col]
            for k in range(col, order):
                H[row, k] -= f * H[col, k]
    return det


@njit(cache=True)
def _routh(b, m):
    """Every root of b (degree m, b[0] > 0) has Re < 0: all Hurwitz determinants positive."""
    for k in range(1, m + 1):
        if b[k] <= 0:
            return False
    for order in range(1, m + 1):
        if _hurwitz_det(b, m, order) <= 0:
            return False
    return True


@njit(cache=True)
def tests(us, gf, gi, p0, out, stable_rest):
    """Per point: out[:, 0] = q(0) (zero–Hopf), out[:, 1] = Δ_{m−1}(q) (a second pair with
    λ1 + λ2 = 0), both scaled by the size of q's terms; ``stable_rest``: every other root of p
    has Re < 0 (the curve is the stability boundary there)."""
    P = np.empty(p0.shape[0])
    c = np.zeros(8)
    q = np.zeros(8)
    for i in range(us.shape[0]):
        _params_at(us[i], gf, gi, p0, P)
        n = charpoly(gi[0], gi[1] != 0, P, c)
        om = omega_of(us[i, 2], gf)
        k = om * om
        m = n - 2                           # q = p/(s² + ω²), highest first, synthetic division
        for j in range(m + 1):
            q[j] = c[j] - (k * q[j - 2] if j >= 2 else 0.0)
        scale = 0.0
        for j in range(m + 1):
            scale += abs(q[j]) * om ** (m - j)
        out[i, 0] = q[m] / scale
        # Δ_{m−1} has weight ω^{m(m−1)/2} in the scaled variable s/ω
        out[i, 1] = _hurwitz_det(q, m, m - 1) / max(om, 1e-300) ** ((m * (m - 1)) // 2) if m >= 2 else 1.0
        stable_rest[i] = _routh(q, m)


@njit(cache=True)
def stable_at(us, gf, gi, p0, out):
    """Routh–Hurwitz stability flag of p(s) at internal points us[:, :2] (the compiled fast path)."""
    P = np.empty(p0.shape[0])
    c = np.zeros(8)
    for i in range(us.shape[0]):
        _params_at(us[i], gf, gi, p0, P)
        n = charpoly(gi[0], gi[1] != 0, P, c)
        out[i] = _routh(c, n)


# -- the first Lyapunov coefficient -------------------------------------------------------------------

def _series_exp(u):
    """exp of a truncated power series u (last axis: coefficients of δ^0..δ^K)."""
    e = np.zeros_like(u)
    e[..., 0] = np.exp(u[..., 0])
    for k in range(1, u.shape[-1]):
        e[..., k] = sum(j * u[..., j] * e[..., k - j] for j in range(1, k + 1)) / k
    return e


def _series_div(a, b):
    out = np.zeros(np.broadcast_shapes(a.shape, b.shape))
    for k in range(out.shape[-1]):
        out[..., k] = (a[..., k] - sum(b[..., j] * out[..., k - j] for j in range(1, k + 1))) / b[..., 0]
    return out


def az_taylor(p: Params, order: int = 3):
    """Taylor coefficients a_0..a_order of a_z(v_r + δ) = σ0|v|/f_k(v) in δ (Eq. 2), exactly, by
    truncated power series: f_k = f_C + (f_S − f_C)·exp(−(v/v_s)²), exp of −(v_r + δ)²/v_s²."""
    vr, vs = np.asarray(p.vr, float), np.asarray(p.vs, float)
    shape = np.broadcast_shapes(vr.shape, vs.shape, np.shape(p.fS), np.shape(p.fC), np.shape(p.sigma0))
    K = order + 1
    u = np.zeros(shape + (K,))
    u[..., 0] = -(vr / vs) ** 2
    if K > 1:
        u[..., 1] = -2 * vr / vs**2
    if K > 2:
        u[..., 2] = -1 / vs**2
    e = _series_exp(u)
    den = (np.asarray(p.fS, float) - np.asarray(p.fC, float))[..., None] * e
    den[..., 0] += p.fC
    num = np.zeros(shape + (K,))
    sgn = np.sign(vr)
    num[..., 0] = sgn * vr * p.sigma0
    if K > 1:
        num[..., 1] = sgn * p.sigma0
    return _series_div(num, den)


@dataclass(frozen=True)
class Nonlinearity:
    """What B and C need: indices of the sliding velocity and of z, the sliding mass, σ1, z_0
    and the Taylor coefficients a_1..a_3 of a_z at v_r (arrays broadcast over points)."""

    iv: int
    iz: int
    mass: np.ndarray
    sigma1: np.ndarray
    z0: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    a3: np.ndarray


def nonlinearity(system: systems.System, p: Params, pid: bool) -> Nonlinearity:
    off = 0 if pid else 1
    iv = system.index(system.velocity_state()) - off
    iz = system.index("z") - off
    a = az_taylor(p)
    mass = p.m_alpha if system.name == "alpha" else p.m_b
    z0 = friction.h(p.vr, **p.friction)
    return Nonlinearity(iv, iz, np.asarray(mass, float), np.asarray(p.sigma1, float), np.asarray(z0, float),
                        a[..., 1], a[..., 2], a[..., 3])


def bilinear(nl: Nonlinearity, x, y):
    """B(x, y): second derivative of the right-hand side at the equilibrium (vectors on the last axis)."""
    xv, xz, yv, yz = x[..., nl.iv], x[..., nl.iz], y[..., nl.iv], y[..., nl.iz]
    bn = 2 * nl.a2 * nl.z0 * xv * yv + nl.a1 * (xv * yz + xz * yv)
    out = np.zeros(np.broadcast_shapes(x.shape, y.shape), dtype=np.result_type(x, y))
    out[..., nl.iz] = -bn
    out[..., nl.iv] = nl.sigma1 * bn / nl.mass
    return out


def trilinear(nl: Nonlinearity, x, y, w):
    """C(x, y, w): third derivative of the right-hand side at the equilibrium."""
    xv, xz, yv, yz, wv, wz = x[..., nl.iv], x[..., nl.iz], y[..., nl.iv], y[..., nl.iz], w[..., nl.iv], w[..., nl.iz]
    cn = 6 * nl.a3 * nl.z0 * xv * yv * wv + 2 * nl.a2 * (xv * yv * wz + xv * yz * wv + xz * yv * wv)
    out = np.zeros(np.broadcast_shapes(x.shape, y.shape, w.shape), dtype=np.result_type(x, y, w))
    out[..., nl.iz] = -cn
    out[..., nl.iv] = nl.sigma1 * cn / nl.mass
    return out


def eigenvectors(a, omega):
    """q with Aq = iωq, ⟨q, q⟩ = 1, and p with Aᵀp = −iωp, ⟨p, q⟩ = p̄ᵀq = 1, by two steps of inverse
    iteration on A − iω(1 + 10⁻⁹)I and its adjoint (batched over the leading axes)."""
    n = a.shape[-1]
    omega = np.asarray(omega, float)
    m = a - 1j * (omega * (1 + 1e-9))[..., None, None] * np.eye(n)
    q = np.ones(a.shape[:-1], complex)
    p = np.ones(a.shape[:-1], complex)
    mh = np.conj(np.swapaxes(m, -1, -2))
    for _ in range(2):
        q = _solve(m, q)
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        p = _solve(mh, p)                       # p̄ᵀ(A − iωI) = 0  ⇔  (A − iωI)ᴴp = 0
        p /= np.linalg.norm(p, axis=-1, keepdims=True)
    pq = np.sum(np.conj(p) * q, axis=-1)
    return q, p / np.conj(pq)[..., None]


def _dot(p, v):
    return np.sum(np.conj(p) * v, axis=-1)


def _solve(a, b):
    return np.linalg.solve(a, b[..., None])[..., 0]


def l1_from(a, omega, B, C):
    """Kuznetsov's l1 (Eq. 3.20) from the Jacobian A, ω and the multilinear forms B, C."""
    q, p = eigenvectors(a, omega)
    qb = np.conj(q)
    n = a.shape[-1]
    omega = np.asarray(omega, float)
    h11 = _solve(a.astype(complex), B(q, qb))
    h20 = _solve(2j * omega[..., None, None] * np.eye(n) - a, B(q, q))
    g = _dot(p, C(q, q, qb)) - 2 * _dot(p, B(q, h11)) + _dot(p, B(qb, h20))
    return g.real / (2 * omega)


def first_lyapunov(system: systems.System, p: Params, omega, *, pid: bool = True):
    """l1 at Hopf points (parameters ``p``, frequency ``omega`` rad/s, broadcast), analytic B and C."""
    nl = nonlinearity(system, p, pid)
    a = system.jacobian(p, pid=pid)

    def B(x, y):
        return bilinear(_expand(nl, x.shape[:-1]), x, y)

    def C(x, y, w):
        return trilinear(_expand(nl, x.shape[:-1]), x, y, w)

    return l1_from(a, np.broadcast_to(omega, a.shape[:-2]), B, C)


def _expand(nl: Nonlinearity, shape) -> Nonlinearity:
    f = {k: np.broadcast_to(getattr(nl, k), shape) for k in ("mass", "sigma1", "z0", "a1", "a2", "a3")}
    return Nonlinearity(nl.iv, nl.iz, **f)


# -- curves ------------------------------------------------------------------------------------------------

ENDS = ("max_points", "left_box", "closed", "step_failed", "bogdanov_takens", "joins_curve")
KINDS = ("bogdanov_takens", "zero_hopf", "double_hopf", "generalized_hopf")


@dataclass(frozen=True)
class SpecialPoint:
    kind: str                # one of KINDS
    x: float
    y: float
    omega: float             # rad/s
    curve: int               # index of the curve it lies on


@dataclass(frozen=True)
class Curve:
    """One traced Hopf curve: points in order, and how each end ends (one of ENDS)."""

    x: np.ndarray
    y: np.ndarray
    omega: np.ndarray        # rad/s
    l1: np.ndarray
    boundary: np.ndarray     # every other eigenvalue has Re < 0: the curve bounds the stable region
    ends: tuple[str, str]    # (start, end)
    u: np.ndarray = field(repr=False)        # internal coordinates (X, Y, W)
    t: np.ndarray = field(repr=False)        # unit tangents


@dataclass(frozen=True)
class HopfResult:
    plane: Plane
    curves: tuple[Curve, ...]
    special: tuple[SpecialPoint, ...]
    wref: float
    skipped: int             # seeds already on a traced curve (or not converging)


class _Tracer:
    def __init__(self, pl: Plane, wref: float, o: ContinuationOptions):
        self.pl, self.o, self.wref = pl, o, wref
        self.gf, self.gi, self.p0 = pl.geometry(wref)

    def correct(self, u, a, d):
        out = np.empty(3)
        it = correct(np.ascontiguousarray(u, float), np.ascontiguousarray(a, float), float(d), self.gf, self.gi,
                     self.p0, self.o.tol,
                     int(self.o.max_newton), out)
        return out if it > 0 else None

    def tangent(self, u):
        t = np.empty(3)
        tangent(np.ascontiguousarray(u, float), self.gf, self.gi, self.p0, t)
        return t

    def omega(self, w):
        return self.wref * np.sinh(W_SCALE * np.asarray(w, float))

    def w(self, omega):
        return np.arcsinh(np.asarray(omega, float) / self.wref) / W_SCALE

    def run(self, u0, t0, others):
        o = self.o
        us = np.empty((o.max_points + 1, 3))
        ts = np.empty_like(us)
        outside = np.empty(3)
        n, end = _trace(u0, t0, self.gf, self.gi, self.p0, o.h0, o.h_min, o.h_max, o.grow, int(o.easy),
                        int(o.max_newton), o.tol, o.max_turn, int(o.max_points), others, us, ts, outside)
        us, ts = us[:n].copy(), ts[:n].copy()
        kind = ENDS[end]
        if end == LEFT_BOX:
            edge = self._edge(us[-1], outside)
            if edge is not None:
                us, ts = np.vstack([us, edge]), np.vstack([ts, self.tangent(edge)])
        elif end == OMEGA_ZERO:
            kind = "bogdanov_takens"
            bt = self._locate(us[-1], ts[-1], outside, lambda u: u[2])
            if bt is not None:
                us, ts = np.vstack([us, bt]), np.vstack([ts, self.tangent(bt)])
        return us, ts, kind

    def _edge(self, inside, outside):
        """The curve's crossing of the box edge between an inside and an outside point, exactly on it."""
        best = None
        for k in (0, 1):
            for edge in (0.0, 1.0):
                if (outside[k] - edge) * (inside[k] - edge) < 0:
                    s = (edge - inside[k]) / (outside[k] - inside[k])
                    if best is None or s < best[0]:
                        best = (s, k, edge)
        if best is None:
            return None
        s, k, edge = best
        a = np.zeros(3)
        a[k] = 1.0
        u = self.correct(inside + s * (outside - inside), a, edge)
        if u is None:
            return None
        u[k] = edge
        return u

    def _locate(self, u0, t0, u1, g, iters=60):
        """The zero of the test function g between curve points u0 and u1 (regula falsi, Illinois)."""
        s1 = float(np.dot(t0, u1 - u0))
        if s1 == 0:
            return None

        def point(s):
            pred = u0 + s * t0
            return self.correct(pred, t0, float(np.dot(t0, pred)))

        a, b = 0.0, s1
        ga, gb = g(u0), g(u1)
        if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
            return None
        best = u1
        side = 0
        for _ in range(iters):
            s = b - gb * (b - a) / (gb - ga)
            u = point(s)
            if u is None:
                return None
            gs = g(u)
            best = u
            if gs == 0 or abs(b - a) < 1e-13 * max(1.0, abs(s1)):
                break
            if gs * gb < 0:
                a, ga = b, gb
                b, gb = s, gs
                side = 0
            else:
                b, gb = s, gs
                if side == -1:
                    ga *= 0.5
                side = -1
            if abs(b - a) < 1e-12 * abs(s1):
                break
        return best


def _distance_to(curves: list[np.ndarray], point: np.ndarray) -> float:
    """Distance (in X, Y) from a point to the nearest segment of the traced curves."""
    best = np.inf
    for u in curves:
        a, b = u[:-1, :2], u[1:, :2]
        seg = b - a
        ss = np.maximum(np.sum(seg**2, axis=1), 1e-300)
        s = np.clip(np.sum((point[:2] - a) * seg, axis=1) / ss, 0, 1)
        d = np.sqrt(np.sum((a + s[:, None] * seg - point[:2]) ** 2, axis=1))
        if len(d):
            best = min(best, float(d.min()))
        if len(u):
            best = min(best, float(np.sqrt(np.sum((u[0, :2] - point[:2]) ** 2))))
    return best


def seed_omega(pl: Plane, x: float, y: float) -> float:
    """The frequency of the eigenvalue pair nearest the imaginary axis at (x, y) (rad/s)."""
    lam = np.linalg.eigvals(pl.system.jacobian(pl.at(x, y), pid=pl.pid))
    cand = lam[lam.imag > 0]
    if len(cand) == 0:
        raise ValueError(f"no complex eigenvalue pair at {pl.x}={x:g}, {pl.y}={y:g}")
    return float(cand[np.argmin(np.abs(cand.real))].imag)


def seeds_by_bisection(pl: Plane, along: str, at: float, num: int = 241, rtol: float = 1e-3) -> list[tuple]:
    """Points (x, y) where the stability flag changes along the axis ``along`` (x or y) of the box,
    the other parameter fixed at ``at``: ``num`` samples (spaced as the axis), each sign change
    bisected on the Routh–Hurwitz flag to ``rtol`` (the corrector takes it from there)."""
    if along not in (pl.x, pl.y):
        raise ValueError(f"along must be {pl.x!r} or {pl.y!r} (got {along!r})")
    k = 0 if along == pl.x else 1
    lo, hi = pl.box[2 * k], pl.box[2 * k + 1]
    olo, ohi = pl.box[2 * (1 - k)], pl.box[2 * (1 - k) + 1]
    if not (min(olo, ohi) <= at <= max(olo, ohi)):
        raise ValueError(f"{pl.y if k == 0 else pl.x}={at:g} lies outside the box [{olo:g}, {ohi:g}]")
    gf, gi, p0 = pl.geometry(1.0)
    fixed = float(pl.to_internal(at, pl.box[2])[0] if k == 1 else pl.to_internal(pl.box[0], at)[1])

    def stable(v):
        u = np.zeros((len(v), 3))
        u[:, k], u[:, 1 - k] = v, fixed
        out = np.empty(len(v), dtype=np.bool_)
        stable_at(u, gf, gi, p0, out)
        return out

    line = np.linspace(0.0, 1.0, num)                # internal units: even on the axis's own scale
    s = stable(line)
    idx = np.flatnonzero(s[1:] != s[:-1])
    a, b = line[idx].copy(), line[idx + 1].copy()
    sa = s[idx]
    span = abs(np.log(hi / lo)) if pl.log[k] else abs(hi - lo) / max(abs(lo), abs(hi))
    while len(a) and np.max(b - a) * span > rtol:     # a relative width in the parameter
        m = 0.5 * (a + b)
        up = stable(m) == sa
        a = np.where(up, m, a)
        b = np.where(up, b, m)
    mid = _from_unit(0.5 * (a + b), lo, hi, pl.log[k])
    return [(float(v), float(at)) if k == 0 else (float(at), float(v)) for v in mid]


def continue_hopf(pl: Plane, seeds, options: ContinuationOptions | None = None, *, l1: bool = True) -> HopfResult:
    """Trace the Hopf curves through ``seeds`` (points (x, y) on or near them) inside the plane's box.

    Each seed is corrected onto the curve (ω from the eigenvalues there), then traced both ways
    until it leaves the box, closes, reaches ω = 0 or fails; a seed within
    ``options.seed_distance`` of a curve already traced is skipped. ``l1`` computes the first
    Lyapunov coefficient at every point and locates the generalized Hopf points."""
    o = options or ContinuationOptions()
    o.check()
    seeds = [(float(x), float(y)) for x, y in seeds]
    if not seeds:
        raise ValueError("no seed given")
    xs, ys = np.array([s[0] for s in seeds]), np.array([s[1] for s in seeds])
    inside = (xs >= pl.box[0]) & (xs <= pl.box[1]) & (ys >= pl.box[2]) & (ys <= pl.box[3])
    if not inside.any():
        raise ValueError(f"no seed inside the box {pl.x} ∈ [{pl.box[0]:g}, {pl.box[1]:g}], "
                         f"{pl.y} ∈ [{pl.box[2]:g}, {pl.box[3]:g}]")
    wref = None
    tracer = None
    traced: list[np.ndarray] = []
    curves_u: list[tuple[np.ndarray, np.ndarray, tuple[str, str]]] = []
    skipped = 0
    for (x, y), ok in zip(seeds, inside):
        if not ok:
            skipped += 1
            continue
        X, Y = pl.to_internal(x, y)
        if traced and _distance_to(traced, np.array([X, Y])) < o.seed_distance:
            skipped += 1
            continue
        try:
            om = seed_omega(pl, x, y)
        except ValueError:
            skipped += 1
            continue
        if tracer is None:
            wref = W_REF * om
            tracer = _Tracer(pl, wref, o)
        u = np.array([float(X), float(Y), float(tracer.w(om))])
        t = tracer.tangent(u)
        u = tracer.correct(u, t, float(np.dot(t, u)))
        if u is None or not (0 <= u[0] <= 1 and 0 <= u[1] <= 1) or u[2] <= 0:
            skipped += 1
            continue
        if traced and _distance_to(traced, u) < o.seed_distance:
            skipped += 1
            continue
        t = tracer.tangent(u)
        others = np.vstack(traced) if traced else np.empty((0, 3))
        fu, ft, fend = tracer.run(u, t, others)
        if fend == "closed":
            cu, ct, ends = fu, ft, ("closed", "closed")
        else:
            bu, bt, bend = tracer.run(u, -t, others)
            cu = np.vstack([bu[::-1], fu[1:]])
            ct = np.vstack([-bt[::-1], ft[1:]])
            ends = (bend, fend)
        traced.append(cu)
        curves_u.append((cu, ct, ends))
    if tracer is None:
        raise ValueError("no seed converged onto a Hopf curve inside the box")
    curves, special = [], []
    for ci, (cu, ct, ends) in enumerate(curves_u):
        curve, sp = _finish(tracer, ci, cu, ct, ends, l1)
        curves.append(curve)
        special += [a for a in sp if not any(a.kind == b.kind and np.isclose(a.x, b.x, rtol=1e-6)
                                             and np.isclose(a.y, b.y, rtol=1e-6) for b in special)]
    return HopfResult(pl, tuple(curves), tuple(special), float(wref), skipped)


def _values(tracer: _Tracer, u):
    pl = tracer.pl
    x, y = pl.from_internal(u[:, 0], u[:, 1])
    x = np.where(u[:, 0] == 0, pl.box[0], np.where(u[:, 0] == 1, pl.box[1], x))    # exactly on an edge
    y = np.where(u[:, 1] == 0, pl.box[2], np.where(u[:, 1] == 1, pl.box[3], y))
    return x, y, tracer.omega(u[:, 2])


def l1_at(pl: Plane, x, y, omega):
    """l1 at points (x, y) of the plane with frequency ω (arrays)."""
    return first_lyapunov(pl.system, pl.at(x, y), omega, pid=pl.pid)


def _finish(tracer: _Tracer, ci: int, cu, ct, ends, with_l1: bool):
    pl = tracer.pl
    x, y, om = _values(tracer, cu)
    tv = np.empty((len(cu), 2))
    rest = np.empty(len(cu), dtype=np.bool_)
    tests(cu, tracer.gf, tracer.gi, tracer.p0, tv, rest)
    l1 = l1_at(pl, x, y, om) if with_l1 else np.full(len(cu), np.nan)
    special = []
    if ends[0] == "bogdanov_takens":
        special.append(SpecialPoint("bogdanov_takens", float(x[0]), float(y[0]), float(om[0]), ci))
    if ends[1] == "bogdanov_takens":
        special.append(SpecialPoint("bogdanov_takens", float(x[-1]), float(y[-1]), float(om[-1]), ci))

    def single(col):
        def g(u):
            out = np.empty((1, 2))
            r = np.empty(1, dtype=np.bool_)
            tests(u[None, :], tracer.gf, tracer.gi, tracer.p0, out, r)
            return out[0, col]
        return g

    def g_l1(u):
        xx, yy, oo = _values(tracer, u[None, :])
        return float(l1_at(pl, xx, yy, oo)[0])

    checks = [("zero_hopf", tv[:, 0], single(0)), ("double_hopf", tv[:, 1], single(1))]
    if with_l1:
        checks.append(("generalized_hopf", l1, g_l1))
    for kind, values, g in checks:
        for i in np.flatnonzero(values[:-1] * values[1:] < 0):
            u = tracer._locate(cu[i], ct[i], cu[i + 1], g)
            if u is None:
                continue
            px, py, po = (float(v[0]) for v in _values(tracer, u[None, :]))
            if kind == "double_hopf" and not _second_pair(pl, px, py, po):
                continue          # λ1 + λ2 = 0 with a real pair ±a: a neutral saddle, not a bifurcation
            if any(s.kind == kind and np.isclose(s.x, px, rtol=1e-6) and np.isclose(s.y, py, rtol=1e-6)
                   for s in special):
                continue          # a curve through a double Hopf point twice (with the two frequencies)
            special.append(SpecialPoint(kind, px, py, po, ci))
    return Curve(x, y, om, l1, rest, tuple(ends), cu, ct), special


def _second_pair(pl: Plane, x, y, omega) -> bool:
    lam = np.linalg.eigvals(pl.system.jacobian(pl.at(x, y), pid=pl.pid))
    other = lam[np.abs(lam.imag - omega) > 1e-6 * omega]
    other = other[np.abs(other.imag + omega) > 1e-6 * omega]
    return bool(np.any((np.abs(other.real) < 1e-6 * np.abs(other)) & (np.abs(other.imag) > 0)))


def crossing(result: HopfResult, curve: int, k: int, value: float, start: int | None = None):
    """Where curve ``curve`` crosses the grid line {x, y}[k] = value: from the curve point nearest
    that line (or from point ``start`` of the curve), corrected with that coordinate fixed (None if
    it does not converge). Returns (x, y, ω)."""
    pl = result.plane
    tracer = _Tracer(pl, result.wref, ContinuationOptions())
    cu = result.curves[curve].u
    target = float(pl.to_internal(value, pl.box[2])[0] if k == 0 else pl.to_internal(pl.box[0], value)[1])
    i = int(np.argmin(np.abs(cu[:, k] - target))) if start is None else int(start)
    a = np.zeros(3)
    a[k] = 1.0
    u = tracer.correct(cu[i], a, target)
    if u is None:
        return None
    x, y, om = _values(tracer, u[None, :])
    return float(x[0]), float(y[0]), float(om[0])
