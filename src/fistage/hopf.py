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
t·(u − u_pred) = 0, each step followed by a chord step through the same factors, whose size
is the error estimate (from the second-order predictor one Newton step usually suffices). A
step is halved when Newton fails, needs too many iterations, or turns the tangent by more
than ``max_turn``; it grows by ``grow`` after an easy one, within [h_min, h_max]. F_u comes
from differences of the coefficients (the residual itself is exact; only the two axis slots
of the packed parameters are reset for them), all compiled with numba on the packed
parameter vector of :mod:`fistage.kernels`. On a plane of two gains (k_p, k_d, k_i) the
coefficients are affine in each, c = c0 + x·∂c/∂x + y·∂c/∂y (:func:`dpoly`): there the residual
and F_u are scalar code on c0 and the slopes, the same forward differences in closed form. And for a
given ω the defining equations are then linear in the two gains: the curve is the graph over ω of
their 2×2 solution (the D-decomposition, :func:`_gains_point`), so the corrector is explicit: a step's
point is the curve's point at the predictor's W, its tangent du/dW (exactly on the curve, the
residual at rounding level); the box edges and the special points are solved for in W alone
(:func:`_correct_gains`, :func:`_locate_gains`). Where the 2×2 system is singular (ω constant along
the curve, as in the k_d–k_i plane) Newton's corrector above takes over.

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

Compiled code. Every real division is IEEE's (``error_model="numpy"``: 0/0 is NaN, rather than a
ZeroDivisionError out of the driver; a seed whose tangent is not finite is skipped). l1 has no complex
division (numba's raises on a zero divisor): reciprocals by one real division (:func:`_cinv`), a
complex over a real as numba's division computes it (:func:`_cdivr`). The kernels that loop over
points or steps (:func:`_bisect_line_into`, :func:`_trace`, :func:`_values`,
:func:`_special_points`, :func:`_locate`, :func:`_locate_gains`, :func:`_pair_beta`,
:func:`_second_visit`), and the drivers around them that allocate nothing (:func:`_trace_from`,
:func:`_run`, :func:`_edge`, :func:`_bt_point`, :func:`_finish_into`, :func:`_finish_curves`,
:func:`_write_packed`), take their work arrays from their caller and are compiled without numba's
reference counting (``_nrt=False``; their callees are compiled so too, so nothing that allocates can
be called from them). With it, each array an inlined helper takes or a slice makes costs an atomic
increment and decrement, about as much as a point's arithmetic here: per point, a call that took five
arrays cost 100–140 ns with them and 35–41 ns without (:func:`_l1_lanes` and :func:`_test_lanes` below
are compiled so too). Along a curve, l1 and the test functions run on four points at once
(:func:`_l1_lanes`, :func:`_test_lanes`, on :data:`fistage.vec4.F4`): the scalar :func:`_l1_with`'s and
:func:`_test_at`'s operations in their order, so the same numbers to the bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from . import friction, kernels, systems, vec4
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
#: a plane of two gains: the 2×2 system of the D-decomposition counts as singular below this relative
#: determinant (there the general corrector takes over; e.g. α in the k_d–k_i plane, where ω is constant)
GAINS_CONDITION = 1e-9
#: :func:`_gains_point`'s failures
SINGULAR, NO_POINT = 2, 1
#: slots of the float geometry vector gf (Plane.packed); G_DC: on a plane of two gains, the
#: coefficients' derivatives in each (8 + 8 floats, highest power first), G_C0 the coefficients with
#: both gains 0 (8 floats): c = c0 + f_x·x·∂c/∂x + f_y·y·∂c/∂y there
G_WREF, G_LX, G_LY, G_FRICTION, G_DC, G_C0 = 8, 9, 10, 11, 15, 31
#: on a plane of two gains, Re p(iω) and Im p(iω)/ω as polynomials in z = ω² (lowest power first, 4 floats
#: each, signs applied): of c0, of ∂c/∂x and of ∂c/∂y for Re (G_ZR), then for Im (G_ZI); f_x, f_y as in c
G_ZR, G_ZI = 39, 51
#: the gains: the characteristic polynomial is affine in each (its slope constant over a plane of two)
GAIN_SLOTS = {kernels.KP, kernels.KD, kernels.KI}
#: slots of the packed parameters the friction's linearisation at the equilibrium depends on
FRICTION_SLOTS = {kernels.FS, kernels.FC, kernels.VS, kernels.S0, kernels.S1, kernels.S2, kernels.VR}


@dataclass(frozen=True)
class ContinuationOptions:
    """Step control and tolerances of the continuation (steps in box fractions of the plane)."""

    h0: float = 0.005            # first step
    h_min: float = 1e-7          # smallest step before a curve is given up
    h_max: float = 0.02          # largest step (also the spacing of the stored points)
    grow: float = 1.5            # step factor after an easy step
    easy: int = 3                # Newton iterations that count as easy
    max_newton: int = 8          # Newton iterations before a step is halved
    tol: float = 1e-10           # corrector: its error estimate (in u) and the scaled residual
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

    #: the numba-side description, packed once: floats [x_min, x_max, y_min, y_max, log_x, log_y, f_x, f_y,
    #: ω_ref, ln(x_max/x_min), ln(y_max/y_min), a_z, a_{z,v}, ∂f_f/∂z, ∂f_f/∂v, ∂c/∂x (8), ∂c/∂y (8)], ints
    #: [system, pid, slot_x, slot_y, friction fixed over the plane, both axes gains], the packed parameters
    packed: tuple = field(init=False, repr=False, compare=False)
    #: the seed lines asked of this plane (:func:`_line_of`): (along, at) → :func:`_line`'s answer
    lines: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        p0 = kernels.pack(self.params).astype(float)
        (ix, ox), (iy, oy) = SLOTS[self.x], SLOTS[self.y]
        d = self.params.as_dict()
        fx = float(d[ox]) if ox is not None and ox != self.y else 1.0
        fy = float(d[oy]) if oy is not None and oy != self.x else 1.0
        lx = math.log(self.box[1] / self.box[0]) if self.log[0] else 0.0
        ly = math.log(self.box[3] / self.box[2]) if self.log[1] else 0.0
        fixed = not ({ix, iy} & FRICTION_SLOTS)          # the friction's linearisation is the plane's
        gains = {ix, iy} <= GAIN_SLOTS and ix != iy
        sid = kernels.SYSTEM_ID[self.system.name]
        dc = np.zeros(24)
        if gains:
            for k, slot in enumerate((ix, iy)):
                dpoly(sid, self.pid, p0, slot, dc[8 * k:8 * k + 8])
            zero = p0.copy()
            zero[ix] = zero[iy] = 0.0
            charpoly(sid, self.pid, zero, dc[16:])
        # Re p(iω) = Σ_k (−1)^k c_2k z^k, Im p(iω)/ω = Σ_k (−1)^k c_(2k+1) z^k (c_j of s^j: dc[n − j] of a block)
        zr, zi = np.zeros(12), np.zeros(12)
        if gains:
            n = (4 if sid == kernels.ALPHA else 6) - (0 if self.pid else 1)
            for b, block in enumerate((16, 0, 8)):           # c0, ∂c/∂x, ∂c/∂y
                for j in range(n + 1):
                    k, sign = j // 2, (1.0 if (j // 2) % 2 == 0 else -1.0)
                    (zr if j % 2 == 0 else zi)[4 * b + k] = sign * dc[block + n - j]
        gf = np.array([*self.box, float(self.log[0]), float(self.log[1]), fx, fy, 0.0, lx, ly, *_sliding(p0)[:4], *dc,
                       *zr, *zi])
        gi = np.array([sid, int(self.pid), ix, iy, int(fixed), int(gains)], dtype=np.int64)
        object.__setattr__(self, "packed", (gf, gi, p0))
        object.__setattr__(self, "lines", {})

    def geometry(self, wref: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(gf, gi, p0) for the compiled kernels, with ω_ref = ``wref``."""
        gf, gi, p0 = self.packed
        gf = gf.copy()
        gf[G_WREF] = wref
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


CHORD = 2              # chord steps after a Newton step in the corrector
CHORD_RATE = 1e-2      # and the contraction each must show
SEED_RESIDUAL = 1e-3   # a seed's ω from the polynomial when its scaled Re p(iω) is below this

# -- compiled characteristic polynomial and defining equations -------------------------------------
#
# Everything the continuation does per point runs in these numba functions on preallocated work
# arrays: the polynomial, the residual and its Jacobian (the ω column analytic, the X and Y columns
# central differences of the coefficients), the corrector, the stepping, the test functions, l1
# and the location of the special points. Python only sets up a plane and wraps the results.
# Those called once or more per point that allocate nothing (the corrector, the Jacobian, the residual,
# the test functions, l1, _xyw, _distance), and the loops over points and steps that call them (module
# docstring), are compiled without numba's runtime (``_nrt=False``): no reference counting of their array
# arguments, which are their callers' (with it, NRT_incref and NRT_decref took ≈ 15 % of a continuation on
# Fig. 3's β plane, by perf, before the loops went without it; the numbers are the same).

@njit(cache=True, error_model="numpy", inline="always")
def _sliding(P):
    """a_z, a_{z,v}, ∂f_f/∂z, ∂f_f/∂v at the slipping equilibrium (Eq. 23–25, 27) and f_k(v_r)."""
    fs, fc, vs, s0, s1, s2, vr = P[kernels.FS], P[kernels.FC], P[kernels.VS], P[kernels.S0], \
        P[kernels.S1], P[kernels.S2], P[kernels.VR]
    e = np.exp(-(vr / vs) ** 2)
    fk = fc + (fs - fc) * e
    az = abs(vr) * s0 / fk
    azv = -2.0 * (fs - fc) * e / fk * vr * vr / (vs * vs)      # −ρ_f·v_r²/v_s² (Eq. 25)
    return az, azv, s0 - s1 * az, s2 + s1 * azv, fk


@njit(cache=True, error_model="numpy")
def charpoly(system, pid, P, c):
    """Monic characteristic polynomial of the Jacobian at the slipping equilibrium into ``c``
    (highest power first); returns its degree. The transfer-function forms of
    :meth:`fistage.systems.System.charpoly` on the packed vector P, expanded:

        α: (s + a_z)(m_α s² + k_d s + k_p) + s·N_f(s)             (PD; PID: ·s + k_i, s²·N_f)
        β: (m_t s² + (k_d + c) s + k_p + k) B(s) − (s + a_z)(c s + k)²   (PID: ·s + k_i, s(s + a_z))
           B(s) = (m_b s² + c s + k)(s + a_z) + s·N_f(s),  N_f = ∂f_f/∂v·s + σ0·a_{z,v} + σ2·a_z."""
    az, azv, _, dffdv, _ = _sliding(P)
    return _poly(system, pid, P, c, az, azv, dffdv)


@njit(cache=True, error_model="numpy", inline="always")
def _poly(system, pid, P, c, az, azv, dffdv):
    """:func:`charpoly` given the friction's a_z, a_{z,v} and ∂f_f/∂v at the equilibrium."""
    n0 = P[kernels.S0] * azv + P[kernels.S2] * az
    kp, kd, ki = P[kernels.KP], P[kernels.KD], P[kernels.KI]
    if system == kernels.ALPHA:
        m = P[kernels.MT] + P[kernels.MB]
        im = 1.0 / m
        c[0] = 1.0
        c[1] = (kd + az * m + dffdv) * im
        c[2] = (kp + az * kd + n0) * im
        if pid:
            c[3] = (ki + az * kp) * im
            c[4] = az * ki * im
            return 4
        c[3] = az * kp * im
        return 3
    mt, mb, kf, cf = P[kernels.MT], P[kernels.MB], P[kernels.KFI], P[kernels.CFI]
    b0, b1, b2, b3 = mb, cf + az * mb + dffdv, kf + az * cf + n0, az * kf           # B(s)
    g0, g1, g2, g3 = mt, kd + cf, kp + kf, (ki if pid else 0.0)
    inv = 1.0 / (g0 * b0)
    c[0] = 1.0
    c[1] = (g0 * b1 + g1 * b0) * inv
    # minus (s + a_z)(cs + k)² (PD) or s(s + a_z)(cs + k)² (PID), aligned at s^(n−2)
    c[2] = (g0 * b2 + g1 * b1 + g2 * b0 - cf * cf) * inv
    c[3] = (g0 * b3 + g1 * b2 + g2 * b1 + g3 * b0 - 2.0 * cf * kf - az * cf * cf) * inv
    c[4] = (g1 * b3 + g2 * b2 + g3 * b1 - kf * kf - 2.0 * az * cf * kf) * inv
    c[5] = (g2 * b3 + g3 * b2 - az * kf * kf) * inv
    if pid:
        c[6] = g3 * b3 * inv
        return 6
    return 5


@njit(cache=True, error_model="numpy")
def dpoly(system, pid, P, slot, dc):
    """∂c/∂g of :func:`charpoly`'s monic coefficients (highest power first) in the gain g of packed slot
    ``slot`` (k_p, k_d or k_i) into dc[:n + 1]; returns n. c is affine in each gain: the slope depends on
    the other parameters only. α: c_1 = (k_d + ·)/m, c_2 = (k_p + a_z k_d + ·)/m, c_3 = (k_i + a_z k_p)/m
    (PD: a_z k_p/m), c_4 = a_z k_i/m; β: c_j = Σ_i g_i b_{j−i}/(m_t m_b) − …, with g_1 = k_d + c,
    g_2 = k_p + k, g_3 = k_i: ∂c_j/∂k_d = b_{j−1}, ∂c_j/∂k_p = b_{j−2}, ∂c_j/∂k_i = b_{j−3}, over m_t m_b."""
    az, azv, _, dffdv, _ = _sliding(P)
    n = (4 if system == kernels.ALPHA else 6) - (0 if pid else 1)
    for j in range(8):
        dc[j] = 0.0
    if slot == kernels.KI and not pid:
        return n                                         # k_i does not enter under PD
    if system == kernels.ALPHA:
        im = 1.0 / (P[kernels.MT] + P[kernels.MB])
        first = 1 if slot == kernels.KD else (2 if slot == kernels.KP else 3)
        dc[first] = im
        if first + 1 <= n:
            dc[first + 1] = az * im
        return n
    mb, kf, cf = P[kernels.MB], P[kernels.KFI], P[kernels.CFI]
    n0 = P[kernels.S0] * azv + P[kernels.S2] * az
    b = (mb, cf + az * mb + dffdv, kf + az * cf + n0, az * kf)
    inv = 1.0 / (P[kernels.MT] * mb)
    lag = 1 if slot == kernels.KD else (2 if slot == kernels.KP else 3)
    for i in range(4):
        if lag + i <= n:
            dc[lag + i] = b[i] * inv
    return n


@njit(cache=True, error_model="numpy", inline="always")
def _axis(U, k, gf):
    """The plane's coordinate k (0: x, 1: y) at internal value U."""
    if gf[4 + k] > 0.5:
        return gf[2 * k] * np.exp(U * gf[G_LX + k])
    return gf[2 * k] + U * (gf[2 * k + 1] - gf[2 * k])


@njit(cache=True, error_model="numpy", inline="always")
def _set_axes(x, y, gf, gi, P):
    """The plane's two parameters at coordinates (x, y) into the packed P."""
    ix, iy = gi[2], gi[3]
    P[ix] = gf[6] * x
    if iy == ix:
        P[iy] = P[iy] * y
    else:
        P[iy] = gf[7] * y


@njit(cache=True, error_model="numpy", inline="always")
def _params_at(X, Y, gf, gi, p0, P):
    """The packed parameters at internal point (X, Y) into P."""
    for k in range(p0.shape[0]):
        P[k] = p0[k]
    _set_axes(_axis(X, 0, gf), _axis(Y, 1, gf), gf, gi, P)


@njit(cache=True, error_model="numpy", inline="always")
def _poly_at(gf, gi, P, c):
    """The characteristic polynomial at packed parameters P into c; returns its degree. The friction's
    part is taken from the plane (gf[G_FRICTION:]) when neither axis moves it (gi[4])."""
    if gi[4]:
        az, azv, dffdv = gf[G_FRICTION], gf[G_FRICTION + 1], gf[G_FRICTION + 3]
    else:
        az, azv, _, dffdv, _ = _sliding(P)
    return _poly(gi[0], gi[1] != 0, P, c, az, azv, dffdv)


@njit(cache=True, error_model="numpy", inline="always")
def _coeffs(X, Y, gf, gi, p0, P, c):
    """The characteristic polynomial at internal point (X, Y) into c (P: the packed parameters there);
    returns its degree (:func:`_poly_at`)."""
    _params_at(X, Y, gf, gi, p0, P)
    return _poly_at(gf, gi, P, c)


@njit(cache=True, error_model="numpy", inline="always")
def _sinh_cosh(z):
    """sinh z and cosh z from one exp (|z| ≥ 0.5: no cancellation worse than coth 0.5 < 2.2), np.sinh and
    np.cosh below."""
    if abs(z) < 0.5:
        return np.sinh(z), np.cosh(z)
    e = np.exp(z)
    ie = 1.0 / e
    return 0.5 * (e - ie), 0.5 * (e + ie)


@njit(cache=True, error_model="numpy", inline="always")
def omega_of(w, gf):
    return gf[G_WREF] * _sinh_cosh(W_SCALE * w)[0]


@njit(cache=True, error_model="numpy", inline="always")
def _scaled(c, n, om, deriv):
    """Scaled (Re p(iω), Im p(iω)/ω) of the coefficients c (degree n) and, with ``deriv``, their
    derivatives in ω (else 0): (F0, F1, dF0/dω, dF1/dω)."""
    r, sr, im, si = 0.0, 0.0, 0.0, 0.0
    dr, dsr, dim, dsi = 0.0, 0.0, 0.0, 0.0
    pw = 1.0                       # ω^(j − 1) before the update of term j, ω^j after
    prev = 0.0                     # ω^(j − 2)
    for j in range(n + 1):
        cj = c[n - j]
        if j % 2 == 0:             # Re: (−1)^(j/2) c_j ω^j
            sign = 1.0 if (j // 2) % 2 == 0 else -1.0
            wj = pw * om if j > 0 else 1.0
            r += sign * cj * wj
            sr += abs(cj) * wj
            if deriv and j > 0:
                dr += sign * cj * j * pw
                dsr += abs(cj) * j * pw
        else:                      # Im/ω: (−1)^((j−1)/2) c_j ω^(j−1)
            sign = 1.0 if ((j - 1) // 2) % 2 == 0 else -1.0
            wj = pw * om           # ω^j
            im += sign * cj * pw
            si += abs(cj) * pw
            if deriv and j > 1:
                dim += sign * cj * (j - 1) * prev
                dsi += abs(cj) * (j - 1) * prev
        prev = pw
        pw = wj if j > 0 else 1.0
    f0, f1 = r / sr, im / si
    if deriv:
        return f0, f1, (dr - f0 * dsr) / sr, (dim - f1 * dsi) / si
    return f0, f1, 0.0, 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _residual(u, gf, gi, p0, P, c, F):
    """Scaled (Re p(iω), Im p(iω)/ω) at u = (X, Y, W) into F[0:2] (``c``: 16 floats of work)."""
    n = _coeffs(u[0], u[1], gf, gi, p0, P, c)
    F[0], F[1], _, _ = _scaled(c, n, omega_of(u[2], gf), False)


@njit(cache=True, error_model="numpy", inline="always")
def _scaled_along(c, cp, n, om, h, f0, f1):
    """The derivatives of the scaled residual (f0, f1 at coefficients c) along the coefficient change
    (cp − c)/h, by the chain rule: ∂F0/∂c_j = ω^j(±1 − F0·sgn c_j)/Σ_even|c_i|ω^i for even j, and
    likewise F1 with ω^(j−1) for odd j."""
    sr, si, g0, g1 = 0.0, 0.0, 0.0, 0.0
    pw = 1.0                       # ω^j
    for j in range(n + 1):
        cj, dc = c[n - j], (cp[n - j] - c[n - j]) / h
        sgn = 1.0 if cj > 0 else (-1.0 if cj < 0 else 0.0)
        if j % 2 == 0:
            sign = 1.0 if (j // 2) % 2 == 0 else -1.0
            sr += abs(cj) * pw
            g0 += (sign - f0 * sgn) * pw * dc
        else:
            sign = 1.0 if ((j - 1) // 2) % 2 == 0 else -1.0
            wj = pw / om if om != 0 else (1.0 if j == 1 else 0.0)      # ω^(j−1)
            si += abs(cj) * wj
            g1 += (sign - f1 * sgn) * wj * dc
        pw *= om
    return g0 / sr, g1 / si


@njit(cache=True, error_model="numpy", _nrt=False)
def _jacobian(u, gf, gi, p0, P, c, F, Ju):
    """F at u into F and the 2×3 F_u into Ju (c: 16 floats). ∂/∂W analytic; ∂/∂X and ∂/∂Y by the chain
    rule through the coefficients, their change from forward differences (c depends smoothly on the
    parameters, where the residual need not: near ω → 0 it is a ratio of two vanishing sums).

    On a plane of two gains (gi[5]) c is affine in each axis parameter: the same forward difference in
    closed form, ∂c/∂g (gf[G_DC:]) times the axis's difference quotient, without evaluating c twice
    more (:func:`_jacobian_gains`)."""
    if gi[5]:
        _jacobian_gains(u, gf, gi, p0, P, c, F, Ju)
        return
    om = omega_of(u[2], gf)
    for k in range(p0.shape[0]):
        P[k] = p0[k]
    x, y = _axis(u[0], 0, gf), _axis(u[1], 1, gf)
    _set_axes(x, y, gf, gi, P)
    n = _poly_at(gf, gi, P, c)
    f0, f1, d0, d1 = _scaled(c, n, om, True)
    F[0], F[1] = f0, f1
    dom = gf[G_WREF] * W_SCALE * np.cosh(W_SCALE * u[2])
    Ju[0, 2] = d0 * dom
    Ju[1, 2] = d1 * dom
    cp = c[8:16]
    ix, iy = gi[2], gi[3]
    keep_x, keep_y = P[ix], P[iy]
    for k in range(2):
        h = 1e-6 * min(max(abs(u[k]), 1e-3), 1.0)     # relative near 0: the curve's ends (kp → 0)
        # only the two axis slots move: set them at the shifted coordinate, as _params_at would
        P[ix], P[iy] = p0[ix], p0[iy]
        if k == 0:
            _set_axes(_axis(u[0] + h, 0, gf), y, gf, gi, P)
        else:
            _set_axes(x, _axis(u[1] + h, 1, gf), gf, gi, P)
        _poly_at(gf, gi, P, cp)
        Ju[0, k], Ju[1, k] = _scaled_along(c, cp, n, om, h, f0, f1)
    P[ix], P[iy] = keep_x, keep_y


@njit(cache=True, error_model="numpy", inline="always")
def _slope(U, v, k, gf):
    """f·(v(U + h) − v(U))/h of axis k at internal U (v = v(U)) for :func:`_jacobian_gains`, h its
    forward-difference step."""
    h = 1e-6 * min(max(abs(U), 1e-3), 1.0)
    if gf[4 + k] > 0.5:
        hl = h * gf[G_LX + k]
        return gf[6 + k] * v * gf[G_LX + k] * (1.0 + 0.5 * hl * (1.0 + hl / 3.0))
    return gf[6 + k] * (gf[2 * k + 1] - gf[2 * k])


@njit(cache=True, error_model="numpy", inline="always")
def _jacobian_gains(u, gf, gi, p0, P, c, F, Ju):
    """:func:`_jacobian` on a plane of two gains, in scalars (as :func:`_residual_gains`). The general
    path's forward difference of the coefficients along X is (c(X + h) − c(X))/h = ∂c/∂g·f_x·(x(X + h) −
    x(X))/h exactly (c affine in g); on a log axis (x(X + h) − x(X))/h = x·(e^{hL} − 1)/h =
    x·L·(1 + hL/2·(1 + hL/3)), hL ≤ 1e-5 (the series' next term is below 1e-16 of it), on a linear one
    x_max − x_min. The chain rule of :func:`_scaled_along` is summed as ∂F0 = (Σ± ω^j ∂c_j − F0·Σ sgn c_j
    ω^j ∂c_j)/Σ|c_j|ω^j (even j; F1 likewise with ω^(j−1), odd j). P and c are not used."""
    n = _degree(gi)
    x, y = _axis(u[0], 0, gf), _axis(u[1], 1, gf)
    px, py = gf[6] * x, gf[7] * y
    sh, ch = _sinh_cosh(W_SCALE * u[2])
    om = gf[G_WREF] * sh
    sx, sy = _slope(u[0], x, 0, gf), _slope(u[1], y, 1, gf)
    r, sr, dr, dsr = 0.0, 0.0, 0.0, 0.0          # even terms: Re, Σ|·|, their ω-derivatives
    im, si, dim, dsi = 0.0, 0.0, 0.0, 0.0        # odd terms
    ax0, bx0, ay0, by0 = 0.0, 0.0, 0.0, 0.0      # even: Σ± ω^j ∂c_j, Σ sgn c_j ω^j ∂c_j along X, Y
    ax1, bx1, ay1, by1 = 0.0, 0.0, 0.0, 0.0      # odd, with ω^(j−1)
    pj, pm1, pm2 = 1.0, 0.0, 0.0                 # ω^j, ω^(j−1), ω^(j−2)
    for j in range(n + 1):
        i = n - j
        dx, dy = gf[G_DC + i] * sx, gf[G_DC + 8 + i] * sy
        cj = gf[G_C0 + i] + px * gf[G_DC + i] + py * gf[G_DC + 8 + i]
        sgn = 1.0 if cj > 0 else (-1.0 if cj < 0 else 0.0)
        if j % 2 == 0:
            sign = 1.0 if (j // 2) % 2 == 0 else -1.0
            r += sign * cj * pj
            sr += abs(cj) * pj
            if j > 0:
                dr += sign * cj * j * pm1
                dsr += abs(cj) * j * pm1
            ax0 += sign * pj * dx
            bx0 += sgn * pj * dx
            ay0 += sign * pj * dy
            by0 += sgn * pj * dy
        else:
            sign = 1.0 if ((j - 1) // 2) % 2 == 0 else -1.0
            im += sign * cj * pm1
            si += abs(cj) * pm1
            if j > 1:
                dim += sign * cj * (j - 1) * pm2
                dsi += abs(cj) * (j - 1) * pm2
            ax1 += sign * pm1 * dx
            bx1 += sgn * pm1 * dx
            ay1 += sign * pm1 * dy
            by1 += sgn * pm1 * dy
        pm2, pm1, pj = pm1, pj, pj * om
    f0, f1 = r / sr, im / si
    F[0], F[1] = f0, f1
    dom = gf[G_WREF] * W_SCALE * ch
    Ju[0, 2] = (dr - f0 * dsr) / sr * dom
    Ju[1, 2] = (dim - f1 * dsi) / si * dom
    Ju[0, 0], Ju[1, 0] = (ax0 - f0 * bx0) / sr, (ax1 - f1 * bx1) / si
    Ju[0, 1], Ju[1, 1] = (ay0 - f0 * by0) / sr, (ay1 - f1 * by1) / si


@njit(cache=True, error_model="numpy", inline="always")
def _factor3(A, piv):
    """Gaussian elimination with partial pivoting of the 3×3 A in place: U above the diagonal, the
    multipliers below, the pivot row of each column in piv; False if singular. :func:`_solve_factored`
    then solves with them, b going through the same operations as in one elimination of A and b."""
    for col in range(3):
        p = col
        for row in range(col + 1, 3):
            if abs(A[row, col]) > abs(A[p, col]):
                p = row
        if A[p, col] == 0.0:
            return False
        piv[col] = p
        if p != col:                             # the multipliers of earlier columns stay with their rows
            for k in range(col, 3):
                A[col, k], A[p, k] = A[p, k], A[col, k]
        for row in range(col + 1, 3):
            f = A[row, col] / A[col, col]
            for k in range(col + 1, 3):
                A[row, k] -= f * A[col, k]
            A[row, col] = f
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _solve_factored(A, piv, b, x):
    """x = A⁻¹b from :func:`_factor3`'s factors (b overwritten)."""
    for col in range(3):
        p = piv[col]
        if p != col:
            b[col], b[p] = b[p], b[col]
        for row in range(col + 1, 3):
            b[row] -= A[row, col] * b[col]
    for row in range(2, -1, -1):
        s = b[row]
        for k in range(row + 1, 3):
            s -= A[row, k] * x[k]
        x[row] = s / A[row, row]


@njit(cache=True, error_model="numpy", inline="always")
def _finite3(v):
    return np.isfinite(v[0]) and np.isfinite(v[1]) and np.isfinite(v[2])


@njit(cache=True, error_model="numpy", inline="always")
def _cross(Ju, out):
    """Unit null vector of the 2×3 Ju (the cross product of its rows); NaN where the rows are parallel."""
    out[0] = Ju[0, 1] * Ju[1, 2] - Ju[0, 2] * Ju[1, 1]
    out[1] = Ju[0, 2] * Ju[1, 0] - Ju[0, 0] * Ju[1, 2]
    out[2] = Ju[0, 0] * Ju[1, 1] - Ju[0, 1] * Ju[1, 0]
    norm = np.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2)
    for k in range(3):
        out[k] /= norm


@njit(cache=True, error_model="numpy", inline="always")
def _work(n_params):
    """The corrector's work arrays: P (packed parameters), c (16 floats: coefficients and the
    Jacobian's scratch), F (2), Ju (2×3), A (3×3: the Newton matrix, factored, kept for the chord
    steps), b, du (3), piv (3 ints: A's pivots). The floats are views of one zeroed buffer: two
    allocations, not eight (each costs about as much as a curve point's arithmetic)."""
    n = n_params
    w = np.zeros(n + 39)
    return (w[:n], w[n:n + 16], w[n + 16:n + 18], w[n + 18:n + 24].reshape((2, 3)),
            w[n + 24:n + 33].reshape((3, 3)), w[n + 33:n + 36], w[n + 36:n + 39], np.zeros(3, np.int64))


@njit(cache=True, error_model="numpy", inline="always")
def _residual_moved(u, gf, gi, p0, P, c, F):
    """:func:`_residual` when P already holds p0 but for the two axis slots (after :func:`_jacobian`):
    only those are reset."""
    if gi[5]:
        F[0], F[1] = _residual_gains(u[0], u[1], u[2], gf, gi)
        return
    ix, iy = gi[2], gi[3]
    P[ix], P[iy] = p0[ix], p0[iy]
    _set_axes(_axis(u[0], 0, gf), _axis(u[1], 1, gf), gf, gi, P)
    n = _poly_at(gf, gi, P, c)
    F[0], F[1], _, _ = _scaled(c, n, omega_of(u[2], gf), False)


@njit(cache=True, error_model="numpy", inline="always")
def _degree(gi):
    return (4 if gi[0] == kernels.ALPHA else 6) - (0 if gi[1] else 1)


@njit(cache=True, error_model="numpy", inline="always")
def _residual_gains(X, Y, W, gf, gi):
    """:func:`_scaled`'s (F0, F1) on a plane of two gains, in scalars: c_j = c0_j + f_x·x·∂c_j/∂x +
    f_y·y·∂c_j/∂y (gf[G_C0:], gf[G_DC:]) term by term, no coefficient array."""
    n = _degree(gi)
    px, py = gf[6] * _axis(X, 0, gf), gf[7] * _axis(Y, 1, gf)
    om = omega_of(W, gf)
    r, sr, im, si = 0.0, 0.0, 0.0, 0.0
    pj, pm1 = 1.0, 0.0             # ω^j, ω^(j−1)
    for j in range(n + 1):
        i = n - j
        cj = gf[G_C0 + i] + px * gf[G_DC + i] + py * gf[G_DC + 8 + i]
        if j % 2 == 0:             # Re: (−1)^(j/2) c_j ω^j
            r += cj * pj if (j // 2) % 2 == 0 else -cj * pj
            sr += abs(cj) * pj
        else:                      # Im/ω: (−1)^((j−1)/2) c_j ω^(j−1)
            im += cj * pm1 if ((j - 1) // 2) % 2 == 0 else -cj * pm1
            si += abs(cj) * pm1
        pm1, pj = pj, pj * om
    return r / sr, im / si


@njit(cache=True, error_model="numpy", _nrt=False)
def _correct(u, a, d, gf, gi, p0, tol, max_newton, out, wk):
    """Newton on F(u) = 0, a·u = d from u into ``out``; returns the iterations used, or −1. On
    success wk's Ju holds F_u at the last Newton iterate: the tangent there (within the last step,
    ≲ the predictor's error, of ``out``).

    After each Newton step the residual at the new iterate is taken through the same factors
    (chord steps, δ = −M⁻¹(F, 0), applied): up to ``CHORD`` of them while each shrinks by at least
    ``CHORD_RATE`` (the chord iteration contracts by ≈ the size of the last Newton step). Converged
    when a chord step |δ| < tol (its own error is then ≈ |δ| times the contraction, far below
    tol), or, as before, when a Newton step is below tol or (quadratic convergence, e_{k+1} ≈
    C·e_k² with C from the last two steps) the next one would be; in both cases the residual
    must be small too, measured as the distance |F_k|/|∇F_k| to each equation's zero set (near
    ω → 0 the scaled residual's rounding floor grows, its gradient with it). The Newton matrix is
    factored once per Newton step (:func:`_factor3`), its chord steps reuse the factors."""
    P, c, F, Ju, A, b, du, piv = wk
    for k in range(3):
        out[k] = u[k]
    last = np.inf
    for it in range(1, max_newton + 1):
        _jacobian(out, gf, gi, p0, P, c, F, Ju)
        for k in range(3):
            A[0, k] = Ju[0, k]
            A[1, k] = Ju[1, k]
            A[2, k] = a[k]
        b[0] = -F[0]
        b[1] = -F[1]
        b[2] = d - (a[0] * out[0] + a[1] * out[1] + a[2] * out[2])
        if not _factor3(A, piv):
            return -1
        _solve_factored(A, piv, b, du)
        step = 0.0
        for k in range(3):
            out[k] += du[k]
            step = max(step, abs(du[k]))
        if not _finite3(du):
            return -1                               # (not on step: max(0.0, nan) is 0.0)
        g0 = np.sqrt(Ju[0, 0] ** 2 + Ju[0, 1] ** 2 + Ju[0, 2] ** 2)
        g1 = np.sqrt(Ju[1, 0] ** 2 + Ju[1, 1] ** 2 + Ju[1, 2] ** 2)
        _residual_moved(out, gf, gi, p0, P, c, F)
        small = abs(F[0]) < 1e3 * tol * max(g0, 1.0) and abs(F[1]) < 1e3 * tol * max(g1, 1.0)
        if step < tol or (it > 1 and step < 1e-4 and step**3 < tol * last**2):
            if small:
                return it
        elif small:
            prev = step
            for _ in range(CHORD):
                b[0] = -F[0]
                b[1] = -F[1]
                b[2] = d - (a[0] * out[0] + a[1] * out[1] + a[2] * out[2])
                _solve_factored(A, piv, b, du)
                chord = 0.0
                for k in range(3):
                    chord = max(chord, abs(du[k]))
                if not chord < CHORD_RATE * prev:
                    break                       # not contracting fast enough: a new Newton step
                for k in range(3):
                    out[k] += du[k]
                if chord < tol:
                    return it
                prev = chord
                _residual_moved(out, gf, gi, p0, P, c, F)
            step = prev
        last = step
    return -1


# -- the explicit corrector of a plane of two gains (D-decomposition) ---------------------------------
#
# On a plane of two gains c = c0 + p_x·∂c/∂x + p_y·∂c/∂y (p_x = f_x·x, p_y = f_y·y), so for a given ω the
# unscaled Re p(iω) = R0 + p_x·Rx + p_y·Ry and Im p(iω)/ω = I0 + p_x·Ix + p_y·Iy are linear in (p_x, p_y):
# the Hopf curve is the graph u(W) = (X(p_x(ω)), Y(p_y(ω)), W) of the 2×2 solution (the D-decomposition),
# W strictly monotone along every branch (the scaled defining equations share the unscaled ones' zeros).
# The corrector then is Newton's method in W alone on a·u(W) = d, with u(W) and du/dW explicit: its points
# satisfy F = 0 to rounding, its tangent is du/dW.

@njit(cache=True, error_model="numpy", inline="always")
def _gains_point(W, gf, gi, out, du):
    """u(W) into out and du/dW into du on a plane of two gains; returns 0, or SINGULAR where the 2×2
    system is (near) singular (GAINS_CONDITION), NO_POINT where its solution has a non-positive gain on a
    log axis or is not finite (no point of the box)."""
    sh, ch = _sinh_cosh(W_SCALE * W)
    om = gf[G_WREF] * sh
    dom = gf[G_WREF] * W_SCALE * ch
    z = om * om
    # Horner in z = ω² on the six polynomials (gf[G_ZR:], gf[G_ZI:]), values and z-derivatives; d/dω = 2ω·d/dz
    r0, rx, ry, i0, ix, iy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dr0, drx, dry, di0, dix, diy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(3, -1, -1):
        dr0, drx, dry = dr0 * z + r0, drx * z + rx, dry * z + ry
        di0, dix, diy = di0 * z + i0, dix * z + ix, diy * z + iy
        r0, rx, ry = r0 * z + gf[G_ZR + k], rx * z + gf[G_ZR + 4 + k], ry * z + gf[G_ZR + 8 + k]
        i0, ix, iy = i0 * z + gf[G_ZI + k], ix * z + gf[G_ZI + 4 + k], iy * z + gf[G_ZI + 8 + k]
    two = 2.0 * om
    dr0, drx, dry, di0, dix, diy = two * dr0, two * drx, two * dry, two * di0, two * dix, two * diy
    det = rx * iy - ry * ix
    if not abs(det) > GAINS_CONDITION * (abs(rx * iy) + abs(ry * ix)):
        return SINGULAR if np.isfinite(det) else NO_POINT
    idet = 1.0 / det
    px = (ry * i0 - r0 * iy) * idet
    py = (ix * r0 - rx * i0) * idet
    # (M p)' + r0' = 0: M p' = −(M' p + r0')
    bx = -(drx * px + dry * py + dr0)
    by = -(dix * px + diy * py + di0)
    dpx = (bx * iy - ry * by) * idet
    dpy = (rx * by - ix * bx) * idet
    for k in range(2):
        p, dp = (px, dpx) if k == 0 else (py, dpy)
        v = p / gf[6 + k]
        if gf[4 + k] > 0.5:
            if not v > 0.0:
                return NO_POINT
            out[k] = np.log(v / gf[2 * k]) / gf[G_LX + k]
            du[k] = dp / (p * gf[G_LX + k]) * dom
        else:
            span = gf[2 * k + 1] - gf[2 * k]
            out[k] = (v - gf[2 * k]) / span
            du[k] = dp / (gf[6 + k] * span) * dom
    out[2] = W
    du[2] = 1.0
    return 0 if np.isfinite(out[0]) and np.isfinite(out[1]) and np.isfinite(du[0]) and np.isfinite(du[1]) \
        else NO_POINT


@njit(cache=True, error_model="numpy", _nrt=False)
def _correct_gains(u, a, d, gf, gi, tol, max_newton, out, tn):
    """:func:`_correct` on a plane of two gains: the point u(W) of the curve with a·u(W) = d, by Newton's
    method in W from W = u[2] (u(W) explicit, :func:`_gains_point`), into ``out``, and the unit tangent
    du/dW there into ``tn`` (W increasing); returns the iterations used, −1, or −2 where the D-decomposition
    is singular (:func:`_corrector` then takes the general corrector). Converged when the last Newton step
    moved u by less than tol, or (quadratic convergence, as :func:`_correct`) the next would."""
    W = u[2]
    last = np.inf
    for it in range(1, max_newton + 1):
        status = _gains_point(W, gf, gi, out, tn)
        if status != 0:
            return -2 if status == SINGULAR else -1
        g = a[0] * out[0] + a[1] * out[1] + a[2] * out[2] - d
        dg = a[0] * tn[0] + a[1] * tn[1] + a[2] * tn[2]
        if dg == 0.0:
            return -1
        dW = -g / dg
        norm = np.sqrt(tn[0] ** 2 + tn[1] ** 2 + tn[2] ** 2)
        step = abs(dW) * norm
        if not np.isfinite(step):
            return -1
        W += dW
        if step < tol or (it > 1 and step < 1e-4 and step**3 < tol * last**2):
            status = _gains_point(W, gf, gi, out, tn)
            if status != 0:
                return -2 if status == SINGULAR else -1
            norm = np.sqrt(tn[0] ** 2 + tn[1] ** 2 + tn[2] ** 2)
            for k in range(3):
                tn[k] /= norm
            return it
        last = step
    return -1


@njit(cache=True, error_model="numpy", inline="always")
def _corrector(u, a, d, gf, gi, p0, tol, max_newton, out, wk):
    """:func:`_correct_gains` on a plane of two gains, else (or where it is singular) :func:`_correct`."""
    if gi[5]:
        it = _correct_gains(u, a, d, gf, gi, tol, max_newton, out, wk[5])
        if it != -2:
            return it
    return _correct(u, a, d, gf, gi, p0, tol, max_newton, out, wk)


@njit(cache=True, error_model="numpy", inline="always")
def _tangent(u, gf, gi, p0, wk, out):
    """The unit tangent at curve point u, in no particular orientation: du/dW on a plane of two gains
    (:func:`_gains_point` at W = u[2]), else the null vector of F_u."""
    if gi[5] and _gains_point(u[2], gf, gi, wk[6], out) == 0:
        norm = np.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2)
        for k in range(3):
            out[k] /= norm
        return
    _jacobian(u, gf, gi, p0, wk[0], wk[1], wk[2], wk[3])
    _cross(wk[3], out)


@njit(cache=True, error_model="numpy")
def correct(u, a, d, gf, gi, p0, tol, max_newton, out):
    """Newton on F(u) = 0, a·u = d from u into ``out``; returns the iterations used, or −1."""
    return _correct(u, a, d, gf, gi, p0, tol, max_newton, out, _work(p0.shape[0]))


@njit(cache=True, error_model="numpy")
def tangent(u, gf, gi, p0, out):
    """Unit null vector of F_u at u."""
    wk = _work(p0.shape[0])
    _jacobian(u, gf, gi, p0, wk[0], wk[1], wk[2], wk[3])
    _cross(wk[3], out)


# end codes of a traced direction
MAX_POINTS, LEFT_BOX, CLOSED, STEP_FAILED, OMEGA_ZERO, JOINS = 0, 1, 2, 3, 4, 5


@njit(cache=True, error_model="numpy", _nrt=False)
def _trace(u0, t0, gf, gi, p0, fo, io, others, us, ts, outside, wk, tw):
    """Pseudo-arclength continuation from u0 along t0 (a second-order predictor, Newton's corrector on
    the hyperplane through it normal to the last tangent; on a plane of two gains the curve's point at
    the predictor's W, :func:`_gains_point`); points into us, tangents into ts.
    fo = [h0, h_min, h_max, grow, tol, max_turn], io = [easy, max_newton, max_points].
    Returns (number of points, end code); on LEFT_BOX the first corrected point outside the
    box is in ``outside``, on OMEGA_ZERO the first point with W < 0 is. A point within half a
    step of a point of ``others`` (earlier curves) ends it with JOINS. Work: wk (:func:`_work`), tw (4×3:
    the tangent, the new tangent, the predictor, the new point)."""
    h0, h_min, h_max, grow, tol, max_turn = fo[0], fo[1], fo[2], fo[3], fo[4], fo[5]
    easy, max_newton, max_points = io[0], io[1], io[2]
    Ju = wk[3]
    t, tn, pred, new = tw[0], tw[1], tw[2], tw[3]
    for k in range(3):
        us[0, k] = u0[k]
        ts[0, k] = t0[k]
    count = 1
    h = h0
    travelled = 0.0
    cos_turn = np.cos(max_turn)
    while count < max_points:
        # predictor: the tangent line, bent by the curvature (t_k − t_{k−1})/s_k of the last step
        s_prev = 0.0
        if count >= 2:
            for k in range(3):
                s_prev += (us[count - 1, k] - us[count - 2, k]) ** 2
            s_prev = np.sqrt(s_prev)
        for k in range(3):
            t[k] = ts[count - 1, k]
            bend = 0.5 * h * h * (t[k] - ts[count - 2, k]) / s_prev if s_prev > 0 else 0.0
            pred[k] = us[count - 1, k] + h * t[k] + bend
        d = t[0] * pred[0] + t[1] * pred[1] + t[2] * pred[2]
        it = -2
        if gi[5]:                     # a plane of two gains: the curve's point at the predictor's W, du/dW
            status = _gains_point(pred[2], gf, gi, new, tn)
            it = 1 if status == 0 else (-2 if status == SINGULAR else -1)
            if it == 1:
                norm = np.sqrt(tn[0] ** 2 + tn[1] ** 2 + tn[2] ** 2)
                for k in range(3):
                    tn[k] /= norm
        explicit = it != -2
        if not explicit:
            it = _correct(pred, t, d, gf, gi, p0, tol, max_newton, new, wk)
        ok = it > 0
        if ok:
            if not explicit:
                _cross(Ju, tn)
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
            ss, sr = 0.0, 0.0
            for k in range(3):
                ss += (new[k] - us[count - 1, k]) ** 2
                sr += (new[k] - us[count - 1, k]) * (u0[k] - us[count - 1, k])
            s = sr / ss
            if 0.0 <= s <= 1.0:
                dd = 0.0
                for k in range(3):
                    dd += (u0[k] - us[count - 1, k] - s * (new[k] - us[count - 1, k])) ** 2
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

@njit(cache=True, error_model="numpy", _nrt=False)
def _hurwitz_det(b, m, order, H):
    """Hurwitz determinant Δ_order of b (degree m, highest first, b[0] = 1); H: (≥ order)² work."""
    if order <= 0:
        return 1.0
    for i in range(order):
        for j in range(order):
            k = 2 * (j + 1) - (i + 1)       # H_ij = b_{2j−i} (1-based)
            H[i, j] = b[k] if 0 <= k <= m else 0.0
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


@njit(cache=True, error_model="numpy", inline="always")
def _hurwitz_last(b, m, H):
    """Δ_{m−1} of b (degree m): in closed form for m ≤ 4 (every q of :func:`_test_at`), Δ_1 = b_1,
    Δ_2 = b_1 b_2 − b_0 b_3, Δ_3 = b_1 b_2 b_3 − b_1² b_4 − b_0 b_3² (the Hurwitz matrix's expansion);
    :func:`_hurwitz_det` above."""
    if m == 2:
        return b[1]
    if m == 3:
        return b[1] * b[2] - b[0] * b[3]
    if m == 4:
        return b[1] * b[2] * b[3] - b[1] * b[1] * b[4] - b[0] * b[3] * b[3]
    return _hurwitz_det(b, m, m - 1, H)


@njit(cache=True, error_model="numpy", inline="always")
def _routh(b, m, rw):
    """Every root of b (degree m ≤ 8, b[0] > 0) has Re < 0: all coefficients and the first column of
    the Routh array positive (equivalently all Hurwitz determinants; as :func:`fistage.stability.routh_stable`).
    rw: ≥ 10 floats of work, the current row pair (s^k: b0 b2 b4 … at rw[0:5], s^(k−1): b1 b3 … at rw[5:10])."""
    for k in range(1, m + 1):
        if b[k] <= 0:
            return False
    nu, nl = m // 2 + 1, (m + 1) // 2
    for j in range(5):
        rw[j] = b[2 * j] if j < nu else 0.0
        rw[5 + j] = b[2 * j + 1] if j < nl else 0.0
    for _ in range(m):
        pivot = rw[5]
        if not pivot > 0:
            return False
        ratio = rw[0] / pivot
        # next row r_j = u_{j+1} − u_0·l_{j+1}/l_0; then upper ← lower, lower ← next
        for j in range(5):
            nxt = rw[j + 1] - ratio * rw[6 + j] if j < 4 else 0.0
            rw[j] = rw[5 + j]
            rw[5 + j] = nxt
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _test_work(n_params):
    """The work of the test functions and of their location: P (packed parameters), c, q (8 floats each),
    H (8×10; its last row also the Routh array's 10 floats), tv (2), v (3×3: three 3-vectors), and the
    lanes along a curve (:func:`_values`): l1's staging block (L1_ROWS × 4) and 4 results, the test
    functions' staging block (TL_ROWS × 4); views of one zeroed buffer."""
    n = n_params
    a = n + 111 + 4 * L1_ROWS             # the end of l1's results, then the test functions' staging block
    w = np.zeros(a + 4 * TL_ROWS)
    return (w[:n], w[n:n + 8], w[n + 8:n + 16], w[n + 16:n + 96].reshape((8, 10)), w[n + 96:n + 98],
            w[n + 98:n + 107].reshape((3, 3)), w[n + 107:n + 107 + 4 * L1_ROWS], w[a - 4:a], w[a:])


@njit(cache=True, error_model="numpy", _nrt=False)
def _test_point(u, gf, gi, p0, P, c, q, H, out):
    """At curve point u: out[0] = q(0) (zero–Hopf), out[1] = Δ_{m−1}(q) (a second pair with λ1 + λ2 = 0),
    both scaled by the size of q's terms, q = p/(s² + ω²); returns whether every root of q has Re < 0.
    Work: q (8 floats), H (8×10; the Hurwitz matrix, and its last row the Routh array's 10 floats)."""
    _params_at(u[0], u[1], gf, gi, p0, P)
    return _test_at(P, omega_of(u[2], gf), gf, gi, c, q, H, out)


@njit(cache=True, error_model="numpy", inline="always")
def _test_at(P, om, gf, gi, c, q, H, out):
    """:func:`_test_point` at packed parameters P (the curve point's) and frequency ω."""
    n = _poly_at(gf, gi, P, c)
    k = om * om
    m = n - 2                           # q, highest first, by synthetic division
    for j in range(m + 1):
        q[j] = c[j] - (k * q[j - 2] if j >= 2 else 0.0)
    scale = 0.0
    for j in range(m + 1):
        scale += abs(q[j]) * om ** (m - j)
    out[0] = q[m] / scale
    # Δ_{m−1} has weight ω^{m(m−1)/2} in the scaled variable s/ω
    out[1] = _hurwitz_last(q, m, H) / max(om, 1e-300) ** ((m * (m - 1)) // 2) if m >= 2 else 1.0
    return _routh(q, m, H[7])


#: rows of the test functions' lanes' staging block (4 floats each): the coefficients c_0…c_7, ω, q_0…q_4,
#: the Routh array's two rows (10), the results (the two test functions and the stability flag as 1/0)
TL_C, TL_OM, TL_Q, TL_RW, TL_OUT = 0, 8, 9, 14, 24
TL_ROWS = TL_OUT + 3


@njit(cache=True, error_model="numpy", inline="always")
def _ipow4(a, e):
    """a ** e per lane for an integer e ≥ 0, as numba computes a float to an integer power (repeated
    squaring: r = 1; while e: if e & 1: r *= a; e >>= 1; a *= a)."""
    r = vec4.splat(1.0)
    while e != 0:
        if e & 1:
            r = r * a
        e >>= 1
        a = a * a
    return r


@njit(cache=True, error_model="numpy", _nrt=False)
def _test_lanes(n, st):
    """:func:`_test_at` on the four lanes of st (TL_ROWS × 4 floats: the coefficients of degree n ≤ 6 and ω
    staged per lane) into its TL_OUT rows, to the bit: q by synthetic division, the two scaled test
    functions, and the Routh flag as 1.0 or 0.0. Every step of the scalar code is done on every lane; the
    scalar's early returns from the Routh array are its failed checks, so the flag is their conjunction."""
    ld, sv = vec4.load, vec4.store
    om = ld(st, 4 * TL_OM)
    k = om * om
    m = n - 2
    zero, one = vec4.splat(0.0), vec4.splat(1.0)
    for j in range(m + 1):
        cj = ld(st, 4 * (TL_C + j))
        sv(st, 4 * (TL_Q + j), cj - k * ld(st, 4 * (TL_Q + j - 2)) if j >= 2 else cj - 0.0)
    scale = zero
    for j in range(m + 1):
        scale = scale + abs(ld(st, 4 * (TL_Q + j))) * _ipow4(om, m - j)
    q0, q1, qm = ld(st, 4 * TL_Q), ld(st, 4 * (TL_Q + 1)), ld(st, 4 * (TL_Q + m))
    sv(st, 4 * TL_OUT, qm / scale)
    if m >= 2:
        q2 = ld(st, 4 * (TL_Q + 2))
        if m == 2:
            hl = q1
        elif m == 3:
            hl = q1 * q2 - q0 * ld(st, 4 * (TL_Q + 3))
        else:
            q3, q4 = ld(st, 4 * (TL_Q + 3)), ld(st, 4 * (TL_Q + 4))
            hl = q1 * q2 * q3 - q1 * q1 * q4 - q0 * q3 * q3
        sv(st, 4 * (TL_OUT + 1), hl / _ipow4(vec4.vmax(om, vec4.splat(1e-300)), (m * (m - 1)) // 2))
    else:
        sv(st, 4 * (TL_OUT + 1), one)
    # the Routh array (:func:`_routh`): a failed check sets the lane's flag to 0
    flag = one
    for j in range(1, m + 1):
        flag = vec4.where_ge(zero, ld(st, 4 * (TL_Q + j)), zero, flag)         # b_k <= 0
    nu, nl = m // 2 + 1, (m + 1) // 2
    for j in range(5):
        sv(st, 4 * (TL_RW + j), ld(st, 4 * (TL_Q + 2 * j)) if j < nu else zero)
        sv(st, 4 * (TL_RW + 5 + j), ld(st, 4 * (TL_Q + 2 * j + 1)) if j < nl else zero)
    for _ in range(m):
        pivot = ld(st, 4 * (TL_RW + 5))
        flag = vec4.where_gt(pivot, zero, flag, zero)                         # not pivot > 0
        ratio = ld(st, 4 * TL_RW) / pivot
        for j in range(5):
            nxt = ld(st, 4 * (TL_RW + j + 1)) - ratio * ld(st, 4 * (TL_RW + 6 + j)) if j < 4 else zero
            sv(st, 4 * (TL_RW + j), ld(st, 4 * (TL_RW + 5 + j)))
            sv(st, 4 * (TL_RW + 5 + j), nxt)
    sv(st, 4 * (TL_OUT + 2), flag)


@njit(cache=True, error_model="numpy", inline="always")
def _stage_test(ts, j, c, n, om):
    """Lane j of the test functions' staging block ts: the coefficients c[0:n + 1] and ω."""
    for r in range(n + 1):
        ts[4 * (TL_C + r) + j] = c[r]
    ts[4 * TL_OM + j] = om


@njit(cache=True, error_model="numpy", inline="always")
def _flush_tests(ts, n, k, rest, tv, i0):
    """The test functions of the first k (1…4) lanes staged in ts into rest[i0:i0 + k], tv[i0:i0 + k]
    (:func:`_test_lanes`; lanes k… copy lane 0)."""
    for j in range(k, 4):
        for r in range(n + 1):
            ts[4 * (TL_C + r) + j] = ts[4 * (TL_C + r)]
        ts[4 * TL_OM + j] = ts[4 * TL_OM]
    _test_lanes(n, ts)
    for j in range(k):
        tv[i0 + j, 0] = ts[4 * TL_OUT + j]
        tv[i0 + j, 1] = ts[4 * (TL_OUT + 1) + j]
        rest[i0 + j] = ts[4 * (TL_OUT + 2) + j] != 0.0


@njit(cache=True, error_model="numpy")
def tests_at(gf, gi, Ps, omega, rest, tv):
    """:func:`_test_at` at packed parameter rows Ps[i] and frequencies omega[i] of the plane (gf, gi): the
    flags into rest, the two test functions into tv's rows (compiled)."""
    c, q, H, ti = np.zeros(8), np.zeros(8), np.zeros((8, 10)), np.zeros(2)
    for i in range(Ps.shape[0]):
        rest[i] = _test_at(Ps[i], omega[i], gf, gi, c, q, H, ti)
        tv[i, 0], tv[i, 1] = ti[0], ti[1]


@njit(cache=True, error_model="numpy")
def tests_at_lanes(gf, gi, Ps, omega, rest, tv):
    """:func:`tests_at` four points at a time (:func:`_test_lanes`): the same numbers to the bit."""
    c, ts = np.zeros(8), np.zeros(4 * TL_ROWS)
    n_pts, k, n = Ps.shape[0], 0, 0
    for i in range(n_pts):
        n = _poly_at(gf, gi, Ps[i], c)
        _stage_test(ts, k, c, n, omega[i])
        k += 1
        if k == 4 or i == n_pts - 1:
            _flush_tests(ts, n, k, rest, tv, i + 1 - k)
            k = 0


@njit(cache=True, error_model="numpy", inline="always")
def _stable_on_line(k, v, fixed, pfix, gf, gi, p0, P, c, rw):
    """The Routh–Hurwitz flag at internal coordinate v of axis k, the other at ``fixed`` (on a plane of
    two gains: its parameter times f there, ``pfix``, and c = c0 + f_x·x·∂c/∂x + f_y·y·∂c/∂y)."""
    if gi[5]:
        n = _degree(gi)
        pv = gf[6 + k] * _axis(v, k, gf)
        px, py = (pv, pfix) if k == 0 else (pfix, pv)
        for i in range(n + 1):
            c[i] = gf[G_C0 + i] + px * gf[G_DC + i] + py * gf[G_DC + 8 + i]
    else:
        n = _coeffs(v, fixed, gf, gi, p0, P, c) if k == 0 else _coeffs(fixed, v, gf, gi, p0, P, c)
    return _routh(c, n, rw)


@njit(cache=True, error_model="numpy")
def _bisect_line(k, fixed, num, span, rtol, gf, gi, p0, out):
    """The stability flag's sign changes along internal axis k (the other at ``fixed``): ``num``
    samples on [0, 1], each change bisected until its bracket times ``span`` is ≤ rtol; the bracket
    midpoints into ``out``, their number returned (:func:`_bisect_line_into` with its work)."""
    return _bisect_line_into(k, fixed, num, span, rtol, gf, gi, p0, out, np.empty(p0.shape[0]), np.zeros(8),
                             np.zeros(10))


@njit(cache=True, error_model="numpy", _nrt=False)
def _bisect_line_into(k, fixed, num, span, rtol, gf, gi, p0, out, P, c, rw):
    """:func:`_bisect_line` given its work: P (packed parameters), c (8 floats), rw (10)."""
    found = 0
    pfix = gf[7 - k] * _axis(fixed, 1 - k, gf)
    prev = _stable_on_line(k, 0.0, fixed, pfix, gf, gi, p0, P, c, rw)
    for i in range(1, num):
        a, b = (i - 1) / (num - 1), i / (num - 1)
        s = _stable_on_line(k, b, fixed, pfix, gf, gi, p0, P, c, rw)
        if s != prev:
            while (b - a) * span > rtol:
                m = 0.5 * (a + b)
                if not a < m < b:
                    break                # a and b adjacent floats: rtol below the axis's resolution
                if _stable_on_line(k, m, fixed, pfix, gf, gi, p0, P, c, rw) == prev:
                    a = m
                else:
                    b = m
            out[found] = 0.5 * (a + b)
            found += 1
        prev = s
    return found


# -- compiled first Lyapunov coefficient ----------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _eq_jacobian(system, pid, P, A):
    """The Jacobian at the slipping equilibrium (systems.jacobian: Eq. 22, 26–29) into A (zeroed here; ε_i's
    row and column dropped under PD); returns (n, index of the sliding velocity, index of z, the sliding
    mass) in A's state order."""
    az, azv, dffdz, dffdv, _ = _sliding(P)
    o = 0 if pid else 1
    n = (4 if system == kernels.ALPHA else 6) - o
    for i in range(n):
        for j in range(n):
            A[i, j] = 0.0
    if system == kernels.ALPHA:
        m = P[kernels.MT] + P[kernels.MB]
        if pid:
            A[0, 1] = P[kernels.KI]
            A[2, 0] = -1.0 / m
        A[1 - o, 2 - o] = 1.0
        A[2 - o, 1 - o] = -P[kernels.KP] / m
        A[2 - o, 2 - o] = -(P[kernels.KD] + dffdv) / m
        A[2 - o, 3 - o] = -dffdz / m
        A[3 - o, 2 - o] = azv
        A[3 - o, 3 - o] = -az
        return n, 2 - o, 3 - o, m
    mt, mb, k, cc = P[kernels.MT], P[kernels.MB], P[kernels.KFI], P[kernels.CFI]
    if pid:
        A[0, 1] = P[kernels.KI]
        A[3, 0] = -1.0 / mt
    A[1 - o, 3 - o] = 1.0
    A[2 - o, 4 - o] = 1.0
    A[3 - o, 1 - o] = -(k + P[kernels.KP]) / mt
    A[3 - o, 2 - o] = k / mt
    A[3 - o, 3 - o] = -(cc + P[kernels.KD]) / mt
    A[3 - o, 4 - o] = cc / mt
    A[4 - o, 1 - o] = k / mb
    A[4 - o, 2 - o] = -k / mb
    A[4 - o, 3 - o] = cc / mb
    A[4 - o, 4 - o] = -(cc + dffdv) / mb
    A[4 - o, 5 - o] = -dffdz / mb
    A[5 - o, 4 - o] = azv
    A[5 - o, 5 - o] = -az
    return n, 4 - o, 5 - o, mb


@njit(cache=True, error_model="numpy", _nrt=False)
def _cabs1(z):
    return abs(z.real) + abs(z.imag)


@njit(cache=True, error_model="numpy", inline="always")
def _cinv(z):
    """1/z by one real division (numba's complex division scales and branches)."""
    d = 1.0 / (z.real * z.real + z.imag * z.imag)
    return complex(z.real * d, -z.imag * d)


@njit(cache=True, error_model="numpy")
def _lu(M, n, perm):
    """In-place LU with partial pivoting of the complex M[:n, :n]: row i of the factors is row perm[i]
    of M (LAPACK's getrf with |Re| + |Im| as the pivot size)."""
    for i in range(n):
        perm[i] = i
    for col in range(n):
        piv = col
        big = _cabs1(M[col, col])
        for row in range(col + 1, n):
            a = _cabs1(M[row, col])
            if a > big:
                piv, big = row, a
        if piv != col:
            for k in range(n):
                M[col, k], M[piv, k] = M[piv, k], M[col, k]
            perm[col], perm[piv] = perm[piv], perm[col]
        if big == 0:
            continue
        inv = _cinv(M[col, col])
        for row in range(col + 1, n):
            f = M[row, col] * inv
            M[row, col] = f
            for k in range(col + 1, n):
                M[row, k] -= f * M[col, k]


@njit(cache=True, error_model="numpy")
def _lu_solve(M, n, perm, b, x):
    """x = M⁻¹b from :func:`_lu`'s factors (x and b may not alias)."""
    for i in range(n):
        s = b[perm[i]]
        for k in range(i):
            s -= M[i, k] * x[k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= M[i, k] * x[k]
        x[i] = s * _cinv(M[i, i])


@njit(cache=True, error_model="numpy")
def _lu_solve_adjoint(M, n, perm, b, x, w):
    """x = (Mᴴ)⁻¹b from :func:`_lu`'s factors of M (PM = LU, so Mᴴ = UᴴLᴴP); w: work."""
    for i in range(n):                       # Uᴴ v = b (lower triangular)
        s = b[i]
        for k in range(i):
            s -= np.conj(M[k, i]) * w[k]
        w[i] = s * np.conj(_cinv(M[i, i]))
    for i in range(n - 1, -1, -1):           # Lᴴ (Px) = v (unit upper triangular)
        s = w[i]
        for k in range(i + 1, n):
            s -= np.conj(M[k, i]) * w[k]
        w[i] = s
    for i in range(n):
        x[perm[i]] = w[i]


@njit(cache=True, error_model="numpy")
def _az_series(P):
    """Taylor coefficients a_1, a_2, a_3 of a_z(v_r + δ) = σ0|v|/f_k(v) in δ (as :func:`az_taylor`):
    exp of the series −(v_r + δ)²/v_s², then the quotient of σ0·sgn(v_r)(v_r + δ) by f_k's series."""
    fs, fc, vs, s0, vr = P[kernels.FS], P[kernels.FC], P[kernels.VS], P[kernels.S0], P[kernels.VR]
    u1, u2 = -2.0 * vr / vs**2, -1.0 / vs**2
    e0 = np.exp(-(vr / vs) ** 2)
    e1 = u1 * e0
    e2 = (u1 * e1 + 2 * u2 * e0) / 2
    e3 = (u1 * e2 + 2 * u2 * e1) / 3
    d0, d1, d2, d3 = fc + (fs - fc) * e0, (fs - fc) * e1, (fs - fc) * e2, (fs - fc) * e3
    sgn = 1.0 if vr > 0 else (-1.0 if vr < 0 else 0.0)
    a0 = sgn * vr * s0 / d0
    a1 = (sgn * s0 - d1 * a0) / d0
    a2 = -(d1 * a1 + d2 * a0) / d0
    a3 = -(d1 * a2 + d2 * a1 + d3 * a0) / d0
    return a1, a2, a3


@njit(cache=True, error_model="numpy", _nrt=False)
def _l1(system, pid, P, om):
    """Kuznetsov's l1 (module docstring) at packed parameters P with Hopf frequency ω, in closed form.

    The Jacobian's chain structure (ε̇ rows, the ż row) gives, for λ = iω, the right eigenvector q
    (Aq = λq, ε = 1: ε_i = k_i/λ, ε̇ = λ, and for β ε_b = D_t(λ)/(k + cλ), ε̇_b = λε_b,
    D_t(s) = m_t s² + (c + k_d)s + k + k_p + k_i/s; z = a_{z,v}·v/(λ + a_z), v the sliding velocity),
    normalised ⟨q, q⟩ = 1, and the left one w (wA = λw, so p̄ = w/(w·q); w_ε̇ = 1) by back
    substitution. B and C live in the ż and sliding-velocity rows only: B(x, y) = B_N(x, y)·ρ with
    ρ_v = σ1/m, ρ_z = −1, so h11 = A⁻¹B(q, q̄) = B_N(q, q̄)·(0, …, 1/a_z) (a static deflection of z
    alone) and h20 = (2λI − A)⁻¹B(q, q) = B_N(q, q)·x(2λ), x(s) = (sI − A)⁻¹ρ, whose sliding-velocity
    and z components are (α: v = ε̇, β: v = ε̇_b)

        v(s) = s·(σ1 + ∂f_f/∂z/(s + a_z))/D(s),   z(s) = (a_{z,v}·v(s) − 1)/(s + a_z),
        α: D = m_α s² + (k_d + ∂f_f/∂v)s + k_p + k_i/s + ∂f_f/∂z·a_{z,v}s/(s + a_z),
        β: D = s·[m_b s² + (c + ∂f_f/∂v)s + k − (k + cs)²/D_t(s) + ∂f_f/∂z·a_{z,v}s/(s + a_z)]/s.

    :func:`first_lyapunov` (general linear algebra, no structure) checks it."""
    return _l1_with(system, pid, P, om, _l1_friction(P))


@njit(cache=True, error_model="numpy", inline="always")
def _l1_friction(P):
    """What :func:`_l1` needs of the friction at the equilibrium: a_z, a_{z,v}, ∂f_f/∂z, ∂f_f/∂v, z_0 and
    the Taylor coefficients a_1, a_2, a_3 (fixed over a plane whose axes do not move the friction)."""
    az, azv, dffdz, dffdv, fk = _sliding(P)
    a1, a2, a3 = _az_series(P)
    vr = P[kernels.VR]
    z0 = (1.0 if vr > 0 else (-1.0 if vr < 0 else 0.0)) * fk / P[kernels.S0]       # h(v_r) = v_r/a_z(v_r)
    return az, azv, dffdz, dffdv, z0, a1, a2, a3


@njit(cache=True, error_model="numpy", inline="always")
def _abs2(z):
    return z.real * z.real + z.imag * z.imag


@njit(cache=True, error_model="numpy", inline="always")
def _cdivr(z, b):
    """z/b for a real b ≠ 0, to the bit as numba divides a complex by a complex (CPython's algorithm: for
    |Re b| ≥ |Im b|, ratio = Im b/Re b, then (Re z + Im z·ratio, Im z − Re z·ratio)/(Re b + Im b·ratio)),
    with Im b = 0: the ratio is 0/b = ±0 without its division, the denominator b + 0·(±0) = b."""
    ratio = math.copysign(0.0, b)
    return complex((z.real + z.imag * ratio) / b, (z.imag - z.real * ratio) / b)


@njit(cache=True, error_model="numpy", inline="always")
def _l1_with(system, pid, P, om, fr):
    """:func:`_l1` given :func:`_l1_friction`'s ``fr`` (complex divisions as products with :func:`_cinv`,
    by a real as :func:`_cdivr`); inlined, so that what is fixed along a curve is computed once."""
    if om == 0:
        return np.nan                               # a Bogdanov–Takens end: no pair to normalise on
    az, azv, dffdz, dffdv, z0, a1, a2, a3 = fr
    s1 = P[kernels.S1]
    kp, kd, ki = P[kernels.KP], P[kernels.KD], (P[kernels.KI] if pid else 0.0)
    lam = 1j * om
    ilam = complex(0.0, -1.0 / om)                  # 1/λ
    s2 = 2.0 * lam
    is2 = 0.5 * ilam
    iz1 = _cinv(lam + az)                           # 1/(λ + a_z)
    iz2 = _cinv(s2 + az)                            # 1/(2λ + a_z)
    if system == kernels.ALPHA:
        m = P[kernels.MT] + P[kernels.MB]
        # q = (ε_i, ε, ε̇, z) with ε = 1
        qi, qe, qv = ki * ilam, 1.0 + 0j, lam
        qz = azv * qv * iz1
        nrm = np.sqrt(_abs2(qe) + _abs2(qv) + _abs2(qz) + (_abs2(qi) if pid else 0.0))
        # w with w_ε̇ = 1: columns z, ε_i, ε of wA = λw
        wv = 1.0 + 0j
        wz = -dffdz / m * iz1
        wi = -1.0 / m * ilam
        we = (ki * wi - kp / m) * ilam
        wq = we * qe + wv * qv + wz * qz + (wi * qi if pid else 0.0)
        mass = m
        d = m * s2 * s2 + (kd + dffdv) * s2 + kp + ki * is2 + dffdz * azv * s2 * iz2
    else:
        mt, mb, k, c = P[kernels.MT], P[kernels.MB], P[kernels.KFI], P[kernels.CFI]
        # q = (ε_i, ε, ε_b, ε̇, ε̇_b, z) with ε = 1
        qi, qe = ki * ilam, 1.0 + 0j
        ikc = _cinv(k + c * lam)
        qb = (mt * lam * lam + (c + kd) * lam + k + kp + ki * ilam) * ikc
        qd, qv = lam, lam * qb
        qz = azv * qv * iz1
        nrm = np.sqrt(_abs2(qe) + _abs2(qb) + _abs2(qd) + _abs2(qv) + _abs2(qz) + (_abs2(qi) if pid else 0.0))
        # w with w_ε̇ = 1: columns ε_i, e (for w_ε̇b), ε̇, ε_b, z of wA = λw
        wd = 1.0 + 0j
        wi = -1.0 / mt * ilam
        wv = mb * (lam * lam + _cdivr(lam * (c + kd), mt) + (k + kp) / mt + ki / mt * ilam) * ikc
        we = lam + (c + kd) / mt - _cdivr(c * wv, mb)
        wb = (k / mt - _cdivr(k * wv, mb)) * ilam
        wz = _cdivr(-dffdz * wv, mb) * iz1
        wq = we * qe + wb * qb + wd * qd + wv * qv + wz * qz + (wi * qi if pid else 0.0)
        mass = mb
        dt = mt * s2 * s2 + (c + kd) * s2 + k + kp + ki * is2
        kc2 = k + c * s2
        d = mb * s2 * s2 + (c + dffdv) * s2 + k - kc2 * kc2 * _cinv(dt) + dffdz * azv * s2 * iz2
    inrm = 1.0 / nrm
    qv, qz, wq = qv * inrm, qz * inrm, wq * inrm
    qbv, qbz = np.conj(qv), np.conj(qz)
    xv = s2 * (s1 + dffdz * iz2) * _cinv(d)         # x(2λ) = (2λI − A)⁻¹ρ
    xz = (azv * xv - 1.0) * iz2
    b11 = 2 * a2 * z0 * qv * qbv + a1 * (qv * qbz + qz * qbv)
    b20 = 2 * a2 * z0 * qv * qv + a1 * (qv * qz + qz * qv)
    hz = _cdivr(b11, az)                                # h11 = (0, …, 0, b11/a_z): its v component is 0
    gv, gz = b20 * xv, b20 * xz                     # h20
    cn = 6 * a3 * z0 * qv * qv * qbv + 2 * a2 * (qv * qv * qbz + qv * qz * qbv + qz * qv * qbv)
    g = cn - 2 * (a1 * qv * hz) + (2 * a2 * z0 * qbv * gv + a1 * (qbv * gz + qbz * gv))
    wp = (_cdivr(wv * s1, mass) - wz) * _cinv(wq)          # ⟨p, B⟩ = B_N·(p̄_v σ1/m − p̄_z), p̄ = w/(w·q)
    return (wp * g).real / (2 * om)


@njit(cache=True, error_model="numpy")
def l1_points(system, pid, Ps, omega, out):
    """l1 at packed parameter rows Ps[i] with frequencies omega[i] into out (compiled)."""
    for i in range(Ps.shape[0]):
        out[i] = _l1(system, pid, Ps[i], omega[i])


# --- l1 on four points at once ---------------------------------------------------------------------------------
#
# :func:`_l1_with` on the four lanes of :data:`fistage.vec4.F4`, for :func:`_values`: a complex number is a pair
# (re, im) of F4, and every operation is the one numba compiles for the scalar code, in its order, so that a lane
# is the scalar l1 to the bit: a real in a complex operation is the complex (r, 0) (numba casts it so), a product
# (a + ib)(c + id) = (ac − bd, ad + bc) (CPython's, as numba's), a sum componentwise, a negation −0 − x, and the
# reciprocals and divisions by a real as :func:`_cinv` and :func:`_cdivr`. tests/test_hopf.py holds the lanes to
# :func:`_l1` byte for byte on random parameters, α and β, PD and PID. One difference is possible: the sign of a
# NaN result where a NaN is among the inputs (x86 returns the first NaN operand, and LLVM may order a commutative
# operation's operands either way); finite and infinite inputs give the same bits.

#: rows of the lanes' staging block (4 floats each): ω, the parameters l1 reads, then :func:`_l1_friction`'s
#: eight values
L1_OM, L1_S1, L1_KP, L1_KD, L1_KI, L1_MT, L1_MB, L1_K, L1_C, L1_FR = range(10)
L1_ROWS = L1_FR + 8


@njit(cache=True, error_model="numpy", inline="always")
def _stage_l1(st, j, P, om, pid, fr):
    """Lane j of the staging block st (L1_ROWS × 4 floats): ω and P's slots l1 reads (k_i 0 without ``pid``,
    as :func:`_l1_with`), then the friction's ``fr`` (:func:`_l1_friction`)."""
    st[4 * L1_OM + j] = om
    st[4 * L1_S1 + j] = P[kernels.S1]
    st[4 * L1_KP + j] = P[kernels.KP]
    st[4 * L1_KD + j] = P[kernels.KD]
    st[4 * L1_KI + j] = P[kernels.KI] if pid else 0.0
    st[4 * L1_MT + j] = P[kernels.MT]
    st[4 * L1_MB + j] = P[kernels.MB]
    st[4 * L1_K + j] = P[kernels.KFI]
    st[4 * L1_C + j] = P[kernels.CFI]
    for r in range(8):
        st[4 * (L1_FR + r) + j] = fr[r]


@njit(cache=True, error_model="numpy", inline="always")
def _cm(x, y):
    """x·y: (ac − bd, ad + bc)."""
    return x[0] * y[0] - x[1] * y[1], x[0] * y[1] + x[1] * y[0]


@njit(cache=True, error_model="numpy", inline="always")
def _cmr(x, r):
    """x·r (or r·x) for a real r, as numba computes x·(r, 0): (a·r − b·0, a·0 + b·r); (r, 0)·x differs only in
    the order of each product's and sum's operands, which IEEE arithmetic does not see."""
    return x[0] * r - x[1] * 0.0, x[0] * 0.0 + x[1] * r


@njit(cache=True, error_model="numpy", inline="always")
def _ca(x, y):
    return x[0] + y[0], x[1] + y[1]


@njit(cache=True, error_model="numpy", inline="always")
def _cs(x, y):
    return x[0] - y[0], x[1] - y[1]


@njit(cache=True, error_model="numpy", inline="always")
def _car(x, r):
    """x + r for a real r: x + (r, 0)."""
    return x[0] + r, x[1] + 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _rca(r, x):
    """r + x for a real r: (r, 0) + x."""
    return r + x[0], 0.0 + x[1]


@njit(cache=True, error_model="numpy", inline="always")
def _csr(x, r):
    """x − r for a real r: x − (r, 0)."""
    return x[0] - r, x[1] - 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _rsc(r, x):
    """r − x for a real r: (r, 0) − x."""
    return r - x[0], 0.0 - x[1]


@njit(cache=True, error_model="numpy", inline="always")
def _neg(a):
    """numba's −a of a float: −0 − a."""
    return -0.0 - a


@njit(cache=True, error_model="numpy", inline="always")
def _cinv4(z):
    """:func:`_cinv` per lane."""
    d = 1.0 / (z[0] * z[0] + z[1] * z[1])
    return z[0] * d, _neg(z[1]) * d


@njit(cache=True, error_model="numpy", inline="always")
def _cdivr4(z, b):
    """:func:`_cdivr` per lane."""
    ratio = vec4.vcopysign(vec4.splat(0.0), b)
    return (z[0] + z[1] * ratio) / b, (z[1] - z[0] * ratio) / b


@njit(cache=True, error_model="numpy", inline="always")
def _abs24(z):
    return z[0] * z[0] + z[1] * z[1]


@njit(cache=True, error_model="numpy", inline="always")
def _conj4(z):
    return z[0], _neg(z[1])


@njit(cache=True, error_model="numpy", _nrt=False)
def _l1_lanes(system, pid, st, out):
    """:func:`_l1_with` at the four lanes of the staging block st (:func:`_stage_l1`) into out[0:4], to the
    bit; a lane with ω = 0 (a Bogdanov–Takens end) gives NaN, as there."""
    ld = vec4.load
    om, s1 = ld(st, 4 * L1_OM), ld(st, 4 * L1_S1)
    kp, kd, ki = ld(st, 4 * L1_KP), ld(st, 4 * L1_KD), ld(st, 4 * L1_KI)
    az, azv, dffdz = ld(st, 4 * L1_FR), ld(st, 4 * (L1_FR + 1)), ld(st, 4 * (L1_FR + 2))
    dffdv, z0 = ld(st, 4 * (L1_FR + 3)), ld(st, 4 * (L1_FR + 4))
    a1, a2, a3 = ld(st, 4 * (L1_FR + 5)), ld(st, 4 * (L1_FR + 6)), ld(st, 4 * (L1_FR + 7))
    zero, one = vec4.splat(0.0), vec4.splat(1.0)
    lam = _cm((zero, one), (om, zero))                      # 1j·ω
    ilam = (zero, -1.0 / om)                                # complex(0, −1/ω)
    s2 = _cmr(lam, 2.0)
    is2 = _cmr(ilam, 0.5)
    iz1 = _cinv4(_car(lam, az))
    iz2 = _cinv4(_car(s2, az))
    qe = (one, zero)
    if system == kernels.ALPHA:
        m = ld(st, 4 * L1_MT) + ld(st, 4 * L1_MB)
        qi, qv = _cmr(ilam, ki), lam
        qz = _cm(_cmr(qv, azv), iz1)
        sq = _abs24(qe) + _abs24(qv) + _abs24(qz)
        nrm = vec4.vsqrt(sq + _abs24(qi) if pid else sq + 0.0)
        wv = (one, zero)
        wz = _cmr(iz1, _neg(dffdz) / m)
        wi = _cmr(ilam, -1.0 / m)
        we = _cm(_csr(_cmr(wi, ki), kp / m), ilam)
        wq = _ca(_ca(_cm(we, qe), _cm(wv, qv)), _cm(wz, qz))
        wq = _ca(wq, _cm(wi, qi)) if pid else _ca(wq, (zero, zero))
        mass = m
        d = _car(_ca(_cm(_cmr(s2, m), s2), _cmr(s2, kd + dffdv)), kp)
        d = _ca(_ca(d, _cmr(is2, ki)), _cm(_cmr(s2, dffdz * azv), iz2))
    else:
        mt, mb, k, c = ld(st, 4 * L1_MT), ld(st, 4 * L1_MB), ld(st, 4 * L1_K), ld(st, 4 * L1_C)
        qi = _cmr(ilam, ki)
        ikc = _cinv4(_rca(k, _cmr(lam, c)))                 # 1/(k + c·λ)
        t = _car(_car(_ca(_cm(_cmr(lam, mt), lam), _cmr(lam, c + kd)), k), kp)
        qb = _cm(_ca(t, _cmr(ilam, ki)), ikc)
        qd, qv = lam, _cm(lam, qb)
        qz = _cm(_cmr(qv, azv), iz1)
        sq = _abs24(qe) + _abs24(qb) + _abs24(qd) + _abs24(qv) + _abs24(qz)
        nrm = vec4.vsqrt(sq + _abs24(qi) if pid else sq + 0.0)
        wd = (one, zero)
        wi = _cmr(ilam, -1.0 / mt)
        t = _car(_ca(_cm(lam, lam), _cdivr4(_cmr(lam, c + kd), mt)), (k + kp) / mt)
        wv = _cm(_cmr(_ca(t, _cmr(ilam, ki / mt)), mb), ikc)
        we = _cs(_car(lam, (c + kd) / mt), _cdivr4(_cmr(wv, c), mb))
        wb = _cm(_rsc(k / mt, _cdivr4(_cmr(wv, k), mb)), ilam)
        wz = _cm(_cdivr4(_cmr(wv, _neg(dffdz)), mb), iz1)
        wq = _ca(_ca(_ca(_ca(_cm(we, qe), _cm(wb, qb)), _cm(wd, qd)), _cm(wv, qv)), _cm(wz, qz))
        wq = _ca(wq, _cm(wi, qi)) if pid else _ca(wq, (zero, zero))
        mass = mb
        dt = _car(_car(_ca(_cm(_cmr(s2, mt), s2), _cmr(s2, c + kd)), k), kp)
        dt = _ca(dt, _cmr(is2, ki))
        kc2 = _rca(k, _cmr(s2, c))
        d = _car(_ca(_cm(_cmr(s2, mb), s2), _cmr(s2, c + dffdv)), k)
        d = _ca(_cs(d, _cm(_cm(kc2, kc2), _cinv4(dt))), _cm(_cmr(s2, dffdz * azv), iz2))
    inrm = 1.0 / nrm
    qv, qz, wq = _cmr(qv, inrm), _cmr(qz, inrm), _cmr(wq, inrm)
    qbv, qbz = _conj4(qv), _conj4(qz)
    xv = _cm(_cm(s2, _rca(s1, _cmr(iz2, dffdz))), _cinv4(d))   # s2·(σ1 + ∂f_f/∂z/(2λ + a_z))/d
    xz = _cm(_csr(_cmr(xv, azv), 1.0), iz2)
    b11 = _ca(_cm(_cmr(qv, 2.0 * a2 * z0), qbv), _cmr(_ca(_cm(qv, qbz), _cm(qz, qbv)), a1))
    b20 = _ca(_cm(_cmr(qv, 2.0 * a2 * z0), qv), _cmr(_ca(_cm(qv, qz), _cm(qz, qv)), a1))
    hz = _cdivr4(b11, az)
    gv, gz = _cm(b20, xv), _cm(b20, xz)
    t = _ca(_ca(_cm(_cm(qv, qv), qbz), _cm(_cm(qv, qz), qbv)), _cm(_cm(qz, qv), qbv))
    cn = _ca(_cm(_cm(_cmr(qv, 6.0 * a3 * z0), qv), qbv), _cmr(t, 2.0 * a2))
    g = _cs(cn, _cmr(_cm(_cmr(qv, a1), hz), 2.0))
    g = _ca(g, _ca(_cm(_cmr(qbv, 2.0 * a2 * z0), gv), _cmr(_ca(_cm(qbv, gz), _cm(qbz, gv)), a1)))
    wp = _cm(_cs(_cdivr4(_cmr(wv, s1), mass), wz), _cinv4(wq))
    vec4.store(out, 0, (wp[0] * g[0] - wp[1] * g[1]) / (2.0 * om))
    for j in range(4):
        if st[4 * L1_OM + j] == 0:
            out[j] = np.nan


@njit(cache=True, error_model="numpy", inline="always")
def _flush_l1(system, pid, st, k, out, i0, r):
    """l1 of the first k (1…4) lanes staged in st into out[i0:i0 + k] (:func:`_l1_lanes`; lanes k… copy lane
    0, so that every lane computes a staged point's l1). r: 4 floats of work."""
    for j in range(k, 4):
        for row in range(L1_ROWS):
            st[4 * row + j] = st[4 * row]
    _l1_lanes(system, pid, st, r)
    for j in range(k):
        out[i0 + j] = r[j]


@njit(cache=True, error_model="numpy")
def l1_points_lanes(system, pid, Ps, omega, out):
    """:func:`l1_points` four points at a time (:func:`_l1_lanes`): the same numbers to the bit."""
    st, r = np.empty(4 * L1_ROWS), np.empty(4)
    n, k = Ps.shape[0], 0
    for i in range(n):
        P = Ps[i]
        _stage_l1(st, k, P, omega[i], pid, _l1_friction(P))
        k += 1
        if k == 4 or i == n - 1:
            _flush_l1(system, pid, st, k, out, i + 1 - k, r)
            k = 0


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


class _FromPacked:
    """``HopfResult.curves`` and ``.special`` of a result :func:`continue_hopf` made: built from its compiled
    driver's output (``_packed``: the buffer and its head as floats, :func:`_packed`) when first read, and
    kept in the instance dict. A non-data descriptor: a result made by ``__init__`` has both in its dict,
    which is looked up first, so this is reached only while they are not set."""

    __slots__ = ("second",)

    def __init__(self, second: bool):
        self.second = second

    def __get__(self, obj, cls=None):
        if obj is None:
            return self
        d = obj.__dict__
        packed = d.get("_packed")
        if packed is None:
            raise AttributeError(f"{type(obj).__name__!r} object has no attribute "
                                 f"{'special' if self.second else 'curves'!r}")
        d["curves"], d["special"] = curves, special = _unpack(*packed)
        return special if self.second else curves


HopfResult.curves, HopfResult.special = _FromPacked(False), _FromPacked(True)


# -- the compiled driver: one seed to one curve, one curve to its test functions and special points ---

ZERO_HOPF, DOUBLE_HOPF, GENERALIZED_HOPF, BT_TEST = 1, 2, 3, 4     # test functions of _g (1–3: KINDS)


@njit(cache=True, error_model="numpy", _nrt=False)
def _xyw(u, gf, out):
    """The plane's (x, y, ω) at internal u, exactly on an edge when u is (as from_internal)."""
    for k in range(2):
        lo, hi = gf[2 * k], gf[2 * k + 1]
        if u[k] == 0.0:
            out[k] = lo
        elif u[k] == 1.0:
            out[k] = hi
        elif gf[4 + k] > 0.5:
            out[k] = lo * np.exp(u[k] * gf[G_LX + k])
        else:
            out[k] = lo + u[k] * (hi - lo)
    out[2] = omega_of(u[2], gf)


@njit(cache=True, error_model="numpy")
def _eigenvalues(X, Y, gf, gi, p0):
    P = np.empty(p0.shape[0])
    A = np.empty((6, 6), np.complex128)
    _params_at(X, Y, gf, gi, p0, P)
    n, _, _, _ = _eq_jacobian(gi[0], gi[1] != 0, P, A)
    return np.linalg.eigvals(np.ascontiguousarray(A[:n, :n]))


@njit(cache=True, error_model="numpy", inline="always")
def _seed_omega(X, Y, gf, gi, p0, P, c):
    """The frequency of the eigenvalue pair nearest the imaginary axis at (X, Y) (rad/s), −1 if none.

    At a seed on (or very near) the curve it is a positive zero z = ω² of the odd part
    Im p(iω)/ω = c_1 − c_3 z + c_5 z² (degree ≤ 6: at most quadratic in z) at which the even part
    Re p(iω) nearly vanishes too (scaled by its terms, below SEED_RESIDUAL; of two such zeros, near a
    double Hopf point, the one nearer to it): no eigenvalue call. Otherwise from the eigenvalues.
    Work: P (packed parameters), c (≥ 8 floats)."""
    n = _coeffs(X, Y, gf, gi, p0, P, c)
    a0 = c[n - 1]
    a1 = -c[n - 3] if n >= 3 else 0.0
    a2 = c[n - 5] if n >= 5 else 0.0
    z0, z1 = 0.0, 0.0
    nz = 0
    if a2 == 0.0:
        if a1 != 0.0:
            z0 = -a0 / a1
            nz = 1
    else:
        disc = a1 * a1 - 4.0 * a2 * a0
        if disc >= 0.0:
            qq = -0.5 * (a1 + (np.sqrt(disc) if a1 >= 0 else -np.sqrt(disc)))
            if qq != 0.0:
                z0, z1 = qq / a2, a0 / qq
                nz = 2
    best, res = -1.0, SEED_RESIDUAL
    start, start_res = -1.0, np.inf
    for i in range(nz):
        zi = z0 if i == 0 else z1
        if zi > 0:
            om = np.sqrt(zi)
            r, sr = 0.0, 0.0
            for j in range(0, n + 1, 2):
                term = c[n - j] * om ** j
                r += term if (j // 2) % 2 == 0 else -term
                sr += abs(term)
            if abs(r) / sr < res:
                best, res = om, abs(r) / sr
            if abs(r) / sr < start_res:
                start, start_res = om, abs(r) / sr
    if best > 0:
        return best
    if start > 0:
        om = _pair_nearest_axis(c, n, start)
        if om > 0:
            return om
    best, dist = -1.0, np.inf
    for lam in _eigenvalues(X, Y, gf, gi, p0):
        if lam.imag > 0 and abs(lam.real) < dist:
            best, dist = lam.imag, abs(lam.real)
    return best


@njit(cache=True, error_model="numpy")
def _pair_nearest_axis(c, n, om0):
    """Im λ of the root λ of p (c, degree n, monic, highest first) that Newton's method reaches from iω0,
    when it is provably the eigenvalue pair nearest the imaginary axis (what :func:`_seed_omega` reads
    off the eigenvalues): every root of the deflated q = p/(s² − 2Re λ·s + |λ|²) has Re < −|Re λ|, by
    the Routh test on q(s − |Re λ|). Otherwise (no convergence, Im λ ≤ 10⁻⁶|Re λ|, or another root as
    near) −1, and the caller asks the eigenvalues."""
    s = complex(0.0, om0)
    done = False
    for _ in range(40):
        pv = complex(c[0], 0.0)
        dp = complex(0.0, 0.0)
        for j in range(1, n + 1):
            dp = dp * s + pv
            pv = pv * s + c[j]
        if dp == 0:
            return -1.0
        ds = pv * _cinv(dp)
        s -= ds
        if abs(ds.real) + abs(ds.imag) <= 1e-15 * (abs(s.real) + abs(s.imag)):
            done = True
            break
    if not done or not s.imag > 1e-6 * abs(s.real):
        return -1.0                             # (a real root's iterates keep a rounding-level Im)
    b, e = -2.0 * s.real, s.real * s.real + s.imag * s.imag
    m = n - 2
    q = np.zeros(8)
    for j in range(m + 1):                      # p = (s² + b s + e)·q + remainder
        q[j] = c[j] - (b * q[j - 1] if j >= 1 else 0.0) - (e * q[j - 2] if j >= 2 else 0.0)
    a = abs(s.real)
    for i in range(m):                          # q(s − a): Taylor shift by Horner
        for j in range(1, m - i + 1):
            q[j] -= a * q[j - 1]
    if m == 0:
        return s.imag
    rw = np.zeros(10)
    return s.imag if _routh(q, m, rw) else -1.0


@njit(cache=True, error_model="numpy", inline="always")
def _second_pair(u, gf, gi, p0, tw):
    """At a zero of Δ_{m−1}(q) (q = p/(s² + ω²)), q has a root pair λ1 + λ2 = 0, a factor s² + β whose
    β is the ratio of the entries of the Routh array's s² row (its auxiliary polynomial). β > 0: the
    pair ±i√β is on the imaginary axis too (a double Hopf point); β < 0: ±√−β, a neutral saddle."""
    return _pair_beta(u, gf, gi, p0, tw) > 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _pair_beta(u, gf, gi, p0, tw):
    """β of :func:`_second_pair` at u, NaN where the Routh array breaks down before its s² row. It is
    continuous along the curve, so a sign change of Δ_{m−1}(q) between two points where β < 0 at both
    is a neutral saddle: no need to locate it. Work: tw (:func:`_test_work`)."""
    P, c, q, rw = tw[0], tw[1], tw[2], tw[3][7]
    n = _coeffs(u[0], u[1], gf, gi, p0, P, c)
    om = omega_of(u[2], gf)
    m = n - 2
    if m < 2:
        return np.nan
    for j in range(m + 1):
        q[j] = c[j] - (om * om * q[j - 2] if j >= 2 else 0.0)
    nu, nl = m // 2 + 1, (m + 1) // 2
    for j in range(5):
        rw[j] = q[2 * j] if j < nu else 0.0
        rw[5 + j] = q[2 * j + 1] if j < nl else 0.0
    for _ in range(m - 2):                      # down to the s² row
        if rw[5] == 0:
            return np.nan
        ratio = rw[0] / rw[5]
        for j in range(5):
            nxt = rw[j + 1] - ratio * rw[6 + j] if j < 4 else 0.0
            rw[j] = rw[5 + j]
            rw[5 + j] = nxt
    return rw[1] / rw[0] if rw[0] != 0 else np.nan


@njit(cache=True, error_model="numpy", _nrt=False)
def _distance(others, starts, X, Y):
    """Distance (in X, Y) from (X, Y) to the nearest segment or first point of the traced curves,
    curve i being others[starts[i]:starts[i + 1]]."""
    best = np.inf
    for ci in range(starts.shape[0] - 1):
        a, b = starts[ci], starts[ci + 1]
        if b > a:
            best = min(best, np.sqrt((others[a, 0] - X) ** 2 + (others[a, 1] - Y) ** 2))
        for j in range(a, b - 1):
            sx, sy = others[j + 1, 0] - others[j, 0], others[j + 1, 1] - others[j, 1]
            ss = max(sx * sx + sy * sy, 1e-300)
            s = min(max(((X - others[j, 0]) * sx + (Y - others[j, 1]) * sy) / ss, 0.0), 1.0)
            best = min(best, np.sqrt((others[j, 0] + s * sx - X) ** 2 + (others[j, 1] + s * sy - Y) ** 2))
    return best


@njit(cache=True, error_model="numpy", _nrt=False)
def _g(kind, u, gf, gi, p0, P, c, q, H, tv):
    """Test function ``kind`` at curve point u."""
    if kind == BT_TEST:
        return u[2]
    if kind == GENERALIZED_HOPF:
        _params_at(u[0], u[1], gf, gi, p0, P)
        return _l1(gi[0], gi[1] != 0, P, omega_of(u[2], gf))
    _test_point(u, gf, gi, p0, P, c, q, H, tv)
    return tv[0] if kind == ZERO_HOPF else tv[1]


@njit(cache=True, error_model="numpy", inline="always")
def _illinois(a, ga, b, gb, s, gs, side):
    """One update of the Illinois regula falsi's bracket [a, b] (values ga, gb) by the new iterate s (value gs):
    (a, ga, b, gb, side), the retained end's value halved when the same side is kept twice."""
    if gs * gb < 0:
        return b, gb, s, gs, 0
    if side == -1:
        ga *= 0.5
    return a, ga, s, gs, -1


@njit(cache=True, error_model="numpy", _nrt=False)
def _locate(u0, t0, u1, kind, gf, gi, p0, tol, max_newton, out, wk, tw, iters=60):
    """The zero of test function ``kind`` between curve points u0 and u1 (regula falsi, Illinois, on the
    arclength s along t0, each point corrected onto the curve) into ``out``; False if none. On a plane of
    two gains, regula falsi in W on the curve's explicit points (:func:`_locate_gains`) where it applies.
    Work: wk (:func:`_work`), tw (:func:`_test_work`)."""
    if gi[5]:
        found = _locate_gains(u0, u1, kind, gf, gi, p0, out, iters, tw)
        if found != -2:
            return found == 1
    P, c, q, H, tv = tw[0], tw[1], tw[2], tw[3], tw[4]
    pred, u = tw[5][0], tw[5][1]
    s1 = t0[0] * (u1[0] - u0[0]) + t0[1] * (u1[1] - u0[1]) + t0[2] * (u1[2] - u0[2])
    if s1 == 0:
        return False
    a, b = 0.0, s1
    ga, gb = _g(kind, u0, gf, gi, p0, P, c, q, H, tv), _g(kind, u1, gf, gi, p0, P, c, q, H, tv)
    if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
        return False
    for k in range(3):
        out[k] = u1[k]
    side = 0
    s_out = s1                 # out is on the curve, t0·(out − u0) = s_out: the next predictor starts there
    for _ in range(iters):
        s = b - gb * (b - a) / (gb - ga)
        for k in range(3):
            pred[k] = out[k] + (s - s_out) * t0[k]
        d = t0[0] * (u0[0] + s * t0[0]) + t0[1] * (u0[1] + s * t0[1]) + t0[2] * (u0[2] + s * t0[2])
        if _corrector(pred, t0, d, gf, gi, p0, tol, max_newton, u, wk) < 0:
            return False
        gs = _g(kind, u, gf, gi, p0, P, c, q, H, tv)
        for k in range(3):
            out[k] = u[k]
        s_out = s
        if gs == 0 or abs(b - a) < 1e-13 * max(1.0, abs(s1)):
            break
        a, ga, b, gb, side = _illinois(a, ga, b, gb, s, gs, side)
        if abs(b - a) < 1e-12 * abs(s1):
            break
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _locate_gains(u0, u1, kind, gf, gi, p0, out, iters, tw):
    """:func:`_locate` on a plane of two gains: regula falsi (Illinois) in W between the curve points u0
    and u1, every iterate the curve's point u(W) itself (:func:`_gains_point`), into ``out``. Returns 1
    (found), 0 (no sign change, or no point), −2 (the D-decomposition is singular there: :func:`_locate`
    takes the corrector's way). Work: tw (:func:`_test_work`)."""
    P, c, q, H, tv = tw[0], tw[1], tw[2], tw[3], tw[4]
    u, du = tw[5][1], tw[5][2]
    w0, w1 = u0[2], u1[2]
    if w1 == w0:
        return -2
    a, b = w0, w1
    ga, gb = _g(kind, u0, gf, gi, p0, P, c, q, H, tv), _g(kind, u1, gf, gi, p0, P, c, q, H, tv)
    if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
        return 0
    for k in range(3):
        out[k] = u1[k]
    side = 0
    span = abs(w1 - w0)
    for _ in range(iters):
        w = b - gb * (b - a) / (gb - ga)
        status = _gains_point(w, gf, gi, u, du)
        if status != 0:
            return -2 if status == SINGULAR else 0
        gs = _g(kind, u, gf, gi, p0, P, c, q, H, tv)
        for k in range(3):
            out[k] = u[k]
        if gs == 0 or abs(b - a) < 1e-13 * max(1.0, span):
            break
        a, ga, b, gb, side = _illinois(a, ga, b, gb, w, gs, side)
        if abs(b - a) < 1e-12 * span:
            break
    return 1


@njit(cache=True, error_model="numpy", _nrt=False)
def _edge(inside, outside, gf, gi, p0, tol, max_newton, out, wk, a, pred):
    """The curve's crossing of the box edge between an inside and an outside point, exactly on it.
    Work: wk (:func:`_work`), a and pred (3 floats each)."""
    best_s, best_k, best_e = np.inf, -1, 0.0
    for k in range(2):
        for edge in (0.0, 1.0):
            if (outside[k] - edge) * (inside[k] - edge) < 0:
                s = (edge - inside[k]) / (outside[k] - inside[k])
                if s < best_s:
                    best_s, best_k, best_e = s, k, edge
    if best_k < 0:
        return False
    for k in range(3):
        a[k] = 1.0 if k == best_k else 0.0
        pred[k] = inside[k] + best_s * (outside[k] - inside[k])
    if _corrector(pred, a, best_e, gf, gi, p0, tol, max_newton, out, wk) < 0:
        return False
    out[best_k] = best_e
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _bt_point(u, gf, gi, p0, out, wk):
    """The Bogdanov–Takens point where a curve reaching ω → 0 ends: p(0) = p'(0) = 0 (a double zero
    root, c_0 = c_1 = 0), by Newton in (X, Y) from the curve's last point, W = 0. The scaled residual
    is 0/0 there, the coefficients are not: they are smooth in the parameters. Work: wk (:func:`_work`:
    its P, its c as the coefficients and their shifted copy, the corner of its A as the 2×2 Jacobian)."""
    P, c, cp = wk[0], wk[1][:8], wk[1][8:]
    J = wk[4]
    X, Y = u[0], u[1]
    for _ in range(30):
        n = _coeffs(X, Y, gf, gi, p0, P, c)
        f0, f1 = c[n], c[n - 1]
        for k in range(2):
            h = 1e-7 * min(max(abs(X if k == 0 else Y), 1e-3), 1.0)
            if k == 0:
                _coeffs(X + h, Y, gf, gi, p0, P, cp)
            else:
                _coeffs(X, Y + h, gf, gi, p0, P, cp)
            J[0, k], J[1, k] = (cp[n] - f0) / h, (cp[n - 1] - f1) / h
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        if det == 0 or not np.isfinite(det):
            return False
        dX = -(J[1, 1] * f0 - J[0, 1] * f1) / det
        dY = -(-J[1, 0] * f0 + J[0, 0] * f1) / det
        X, Y = X + dX, Y + dY
        if max(abs(dX), abs(dY)) < 1e-14:
            out[0], out[1], out[2] = X, Y, 0.0
            return abs(X - u[0]) + abs(Y - u[1]) < 0.1      # near the curve's end, not another zero
    return False


@njit(cache=True, error_model="numpy", _nrt=False)
def _run(u0, t0, gf, gi, p0, fo, io, others, us, ts, wk, sv):
    """One direction of a curve (:func:`_trace`), ended exactly on the box edge or at ω = 0 (the
    Bogdanov–Takens point, :func:`_bt_point`). Returns (points, end code). Work: wk (:func:`_work`),
    rows 4–10 of sv (:func:`_trace_seed`'s)."""
    outside = sv[4]
    n, end = _trace(u0, t0, gf, gi, p0, fo, io, others, us, ts, outside, wk, sv[5:9])
    tol, max_newton = fo[4], io[1]
    if end == LEFT_BOX or end == OMEGA_ZERO:
        ok = _edge(us[n - 1], outside, gf, gi, p0, tol, max_newton, us[n], wk, sv[9], sv[10]) \
            if end == LEFT_BOX else \
            _bt_point(us[n - 1], gf, gi, p0, us[n], wk)
        if ok and end == OMEGA_ZERO:
            for k in range(3):                       # the tangent there: along the last step
                ts[n, k] = us[n, k] - us[n - 1, k]
            norm = np.sqrt(ts[n, 0] ** 2 + ts[n, 1] ** 2 + ts[n, 2] ** 2)
            for k in range(3):
                ts[n, k] /= norm
            n += 1
        elif ok:
            _tangent(us[n], gf, gi, p0, wk, ts[n])
            if ts[n, 0] * ts[n - 1, 0] + ts[n, 1] * ts[n - 1, 1] + ts[n, 2] * ts[n - 1, 2] < 0:
                for k in range(3):
                    ts[n, k] = -ts[n, k]
            n += 1
    return n, end


@njit(cache=True, error_model="numpy", inline="always")
def _trace_seed(X, Y, gf, gi, p0, fo, io, others, starts, cu, ct, fu, ft, wk, sv):
    """A seed (X, Y) to its whole curve in cu, ct (2·io[2] + 2 rows; fu, ft: io[2] + 1 rows of work):
    ω from the eigenvalues there (the first seed sets ω_ref = W_REF·ω in gf), corrected onto the
    curve, traced both ways. Returns (points, start end, last end); points 0 when the seed is
    skipped (near a traced curve, no complex pair, no convergence). Work: wk (:func:`_work`), sv
    (SEED_ROWS × 3: the seed, its tangent, the corrected seed, du/dW there; :func:`_run`'s rows 4–10;
    the backward tangent)."""
    if starts.shape[0] > 1 and _distance(others, starts, X, Y) < fo[6]:
        return 0, -1, -1
    om = _seed_omega(X, Y, gf, gi, p0, wk[0], wk[1])
    if om <= 0:
        return 0, -1, -1
    return _trace_from(X, Y, om, gf, gi, p0, fo, io, others, starts, cu, ct, fu, ft, wk, sv)


@njit(cache=True, error_model="numpy", _nrt=False)
def _trace_from(X, Y, om, gf, gi, p0, fo, io, others, starts, cu, ct, fu, ft, wk, sv):
    """:func:`_trace_seed` from the seed (X, Y) on, given the frequency ω > 0 of its pair there, without
    numba's reference counting (its rows and slices of the work are views: each would cost an atomic
    increment and decrement; :func:`_seed_omega`, which may ask LAPACK for the eigenvalues, allocates,
    and so stays in :func:`_trace_seed`)."""
    seed_distance = fo[6]
    tol, max_newton, max_points = fo[4], io[1], io[2]
    if gf[G_WREF] <= 0:
        gf[G_WREF] = W_REF * om
    u, t, v, tg, back = sv[0], sv[1], sv[2], sv[3], sv[11]
    u[0], u[1], u[2] = X, Y, np.arcsinh(om / gf[G_WREF]) / W_SCALE
    _jacobian(u, gf, gi, p0, wk[0], wk[1], wk[2], wk[3])
    _cross(wk[3], t)
    if not _finite3(t):
        return 0, -1, -1                 # F_u's rows parallel (their cross product 0): no tangent to correct along
    if _corrector(u, t, t[0] * u[0] + t[1] * u[1] + t[2] * u[2], gf, gi, p0, tol, max_newton, v, wk) < 0:
        return 0, -1, -1
    if not (0 <= v[0] <= 1 and 0 <= v[1] <= 1) or v[2] <= 0:
        return 0, -1, -1
    if starts.shape[0] > 1 and _distance(others, starts, v[0], v[1]) < seed_distance:
        return 0, -1, -1
    _jacobian(v, gf, gi, p0, wk[0], wk[1], wk[2], wk[3])
    _cross(wk[3], t)
    if not _finite3(t):
        return 0, -1, -1
    if gi[5]:                            # du/dW there, oriented as the null vector of F_u
        _tangent(v, gf, gi, p0, wk, tg)
        sgn = 1.0 if tg[0] * t[0] + tg[1] * t[1] + tg[2] * t[2] >= 0 else -1.0
        for k in range(3):
            t[k] = sgn * tg[k]
    nf, ef = _run(v, t, gf, gi, p0, fo, io, others, fu, ft, wk, sv)
    if ef == CLOSED:
        for i in range(nf):
            for k in range(3):
                cu[i, k] = fu[i, k]
                ct[i, k] = ft[i, k]
        return nf, CLOSED, CLOSED
    for k in range(3):
        back[k] = -t[k]
    nb, eb = _run(v, back, gf, gi, p0, fo, io, others, cu[max_points + 1:], ct[max_points + 1:], wk, sv)
    for i in range(nb):                      # backward half reversed, its tangents turned
        for k in range(3):
            cu[i, k] = cu[max_points + nb - i, k]
            ct[i, k] = -ct[max_points + nb - i, k]
    for i in range(1, nf):
        for k in range(3):
            cu[nb - 1 + i, k] = fu[i, k]
            ct[nb - 1 + i, k] = ft[i, k]
    return nb + nf - 1, eb, ef


@njit(cache=True, error_model="numpy")
def _finish(cu, ct, gf, gi, p0, with_l1, tol, max_newton):
    """Values along a traced curve: x, y, ω (rows of xyw), l1, the boundary flag, and its special
    points (kinds as KINDS indices, their internal u and (x, y, ω)), each located on its test function
    (:func:`_finish_into`, given its arrays and work here)."""
    n = cu.shape[0]
    xyw = np.empty((n, 3))
    l1 = np.empty(n)
    rest = np.empty(n, np.bool_)
    kinds = np.empty(3 * n, np.int64)
    spu = np.empty((3 * n, 3))
    spv = np.empty((3 * n, 3))
    found = _finish_into(cu, ct, gf, gi, p0, with_l1, tol, max_newton, xyw, l1, rest, kinds, spu, spv,
                         np.empty((n, 2)), _work(p0.shape[0]), _test_work(p0.shape[0]), np.empty((2, 3)))
    return xyw, l1, rest, kinds[:found], spu[:found], spv[:found]


@njit(cache=True, error_model="numpy", _nrt=False)
def _finish_into(cu, ct, gf, gi, p0, with_l1, tol, max_newton, xyw, l1, rest, kinds, spu, spv, tv, wk, tw, uv):
    """:func:`_finish` into the caller's arrays (xyw, l1, rest: a row per point; kinds, spu, spv: 3 per
    point), l1 NaN without ``with_l1``; returns the special points found. Work: tv (a row of 2 per point),
    wk (:func:`_work`), tw (:func:`_test_work`), uv (2×3)."""
    if not with_l1:
        for i in range(cu.shape[0]):
            l1[i] = np.nan
    _values(cu, gf, gi, p0, with_l1, xyw, l1, rest, tv, tw)
    return _special_points(cu, ct, gf, gi, p0, with_l1, tol, max_newton, tv, l1, kinds, spu, spv, wk, tw, uv)


@njit(cache=True, error_model="numpy", _nrt=False)
def _values(cu, gf, gi, p0, with_l1, xyw, l1, rest, tv, tw):
    """At every point of the curve cu: its (x, y, ω) into xyw, l1 (with ``with_l1``), the boundary flag
    into rest and the two test functions of :func:`_test_at` into tv. The test functions and l1 four
    points at a time (:func:`_test_lanes`, :func:`_l1_lanes`: the scalar code's numbers to the bit).
    Work: tw (:func:`_test_work`)."""
    P, c, st, r, ts = tw[0], tw[1], tw[6], tw[7], tw[8]
    fr = _l1_friction(p0)         # the friction's part of l1, when the plane's axes do not move it (gi[4])
    system, pid = gi[0], gi[1] != 0
    for k in range(p0.shape[0]):
        P[k] = p0[k]              # only the two axis slots change along the curve (:func:`_set_axes`)
    n, staged, deg = cu.shape[0], 0, 0
    for i in range(n):
        # the packed parameters at the point (as _params_at), and its (x, y, ω) from the same axis values
        # (as _xyw, which is exactly on the box's edge when the point is)
        X, Y = cu[i, 0], cu[i, 1]
        x, y = _axis(X, 0, gf), _axis(Y, 1, gf)
        om = omega_of(cu[i, 2], gf)
        _set_axes(x, y, gf, gi, P)
        xyw[i, 0] = gf[0] if X == 0.0 else (gf[1] if X == 1.0 else x)
        xyw[i, 1] = gf[2] if Y == 0.0 else (gf[3] if Y == 1.0 else y)
        xyw[i, 2] = om
        deg = _poly_at(gf, gi, P, c)
        _stage_test(ts, staged, c, deg, om)
        if with_l1:
            _stage_l1(st, staged, P, om, pid, fr if gi[4] else _l1_friction(P))
        staged += 1
        if staged == 4 or i == n - 1:
            _flush_tests(ts, deg, staged, rest, tv, i + 1 - staged)
            if with_l1:
                _flush_l1(system, pid, st, staged, l1, i + 1 - staged, r)
            staged = 0


@njit(cache=True, error_model="numpy", inline="always")
def _near(a, b):
    """numpy.isclose(a, b, rtol=1e-6): |a − b| ≤ 1e-8 + 1e-6·|b| (:func:`_close` on Python's floats)."""
    return abs(a - b) <= 1e-8 + 1e-6 * abs(b)


@njit(cache=True, error_model="numpy", _nrt=False)
def _special_points(cu, ct, gf, gi, p0, with_l1, tol, max_newton, tv, l1, kinds, spu, spv, wk, tw, uv):
    """The special points of a traced curve (cu, ct) from the sign changes of its test functions (tv and
    l1 of :func:`_values`), each located (:func:`_locate`): kinds, internal u and (x, y, ω) into kinds, spu,
    spv (3·points rows); returns how many. Work: wk (:func:`_work`), tw (:func:`_test_work`), uv (2×3)."""
    n = cu.shape[0]
    found = 0
    u, val = uv[0], uv[1]
    for kind in (ZERO_HOPF, DOUBLE_HOPF, GENERALIZED_HOPF):
        if kind == GENERALIZED_HOPF and not with_l1:
            continue
        for i in range(n - 1):
            g0 = tv[i, 0] if kind == ZERO_HOPF else (tv[i, 1] if kind == DOUBLE_HOPF else l1[i])
            g1 = tv[i + 1, 0] if kind == ZERO_HOPF else (tv[i + 1, 1] if kind == DOUBLE_HOPF else l1[i + 1])
            if not g0 * g1 < 0:
                continue
            if kind == DOUBLE_HOPF and _pair_beta(cu[i], gf, gi, p0, tw) < 0 \
                    and _pair_beta(cu[i + 1], gf, gi, p0, tw) < 0:
                continue          # a neutral saddle at both ends (see _pair_beta): not located
            if kind == DOUBLE_HOPF and _second_visit(cu[i], cu[i + 1], kinds[:found], spu[:found], gf, gi, p0,
                                                     tw):
                continue          # the double Hopf point found, with its other frequency: the duplicate below
            if not _locate(cu[i], ct[i], cu[i + 1], kind, gf, gi, p0, tol, max_newton, u, wk, tw):
                continue
            if kind == DOUBLE_HOPF and not _second_pair(u, gf, gi, p0, tw):
                continue          # λ1 + λ2 = 0 with a real pair ±a: a neutral saddle, not a bifurcation
            _xyw(u, gf, val)
            dup = False           # a curve through a double Hopf point twice (with the two frequencies)
            for j in range(found):
                if kinds[j] == kind and _near(spv[j, 0], val[0]) and _near(spv[j, 1], val[1]):
                    dup = True
            if dup:
                continue
            kinds[found] = kind
            for k in range(3):
                spu[found, k] = u[k]
                spv[found, k] = val[k]
            found += 1
    return found


@njit(cache=True, error_model="numpy", _nrt=False)
def _second_visit(u0, u1, kinds, spu, gf, gi, p0, tw):
    """Whether the step u0 → u1 passes through a double Hopf point already found (kinds, spu) with its
    other frequency: the point (X*, Y*, W(ω2)), ω2 = √β of :func:`_pair_beta` there, within a quarter of
    the step of the chord, between its ends. The curve runs through (x*, y*) once per frequency of the
    two pairs; locating it again would give the same (x*, y*), dropped as a duplicate by
    :func:`_special_points`. Work: tw (:func:`_test_work`)."""
    for j in range(kinds.shape[0]):
        if kinds[j] != DOUBLE_HOPF:
            continue
        beta = _pair_beta(spu[j], gf, gi, p0, tw)
        if not beta > 0:
            continue
        w2 = np.arcsinh(np.sqrt(beta) / gf[G_WREF]) / W_SCALE
        dd, wd = 0.0, 0.0
        for k in range(3):
            dk = u1[k] - u0[k]
            dd += dk * dk
            wd += ((spu[j, k] if k < 2 else w2) - u0[k]) * dk
        s = wd / dd if dd > 0 else -1.0
        if not 0.0 <= s <= 1.0:
            continue
        off = 0.0
        for k in range(3):
            off += ((spu[j, k] if k < 2 else w2) - u0[k] - s * (u1[k] - u0[k])) ** 2
        if off <= 0.0625 * dd:
            return True
    return False


@njit(cache=True, error_model="numpy", inline="always")
def _rows(a, need):
    """``a`` (rows × 3) with room for ``need`` rows, its rows kept (doubled, so appends stay linear)."""
    if need <= a.shape[0]:
        return a
    b = np.empty((max(need, 2 * a.shape[0]), 3))
    b[:a.shape[0]] = a
    return b


#: floats at the head of :func:`_continue`'s output: curves, points, special points, ω_ref, seeds given
#: (then the rest of its head, :func:`_packed`)
HEAD = 5


#: rows of :func:`_trace_seed`'s work sv (3 floats each)
SEED_ROWS = 12


@njit(cache=True, error_model="numpy")
def _continue(XY, n_given, gf, gi, p0, fo, io, with_l1, cap, out):
    """:func:`_continue_with` given its work here."""
    return _continue_with(XY, n_given, gf, gi, p0, fo, io, with_l1, cap, out, _work(p0.shape[0]),
                          _test_work(p0.shape[0]))


@njit(cache=True, error_model="numpy", inline="always")
def _continue_with(XY, n_given, gf, gi, p0, fo, io, with_l1, cap, out, wk, tw):
    """The whole continuation of :func:`continue_hopf` in one compiled call: every seed (internal
    coordinates, rows of XY; ``n_given`` the seeds given, inside the box or not) to its curve by
    :func:`_trace_seed` (skipped near a curve already traced), then every curve's values and special
    points by :func:`_finish`. gf is not written (ω_ref is set in a copy by the first seed with a
    complex pair).

    io[2] is max_points; the trace buffers hold ``cap`` points per direction and grow (×8, up to
    max_points, kept for the later seeds) when they, not max_points, end a curve: the curve is traced
    again. Writes one float array into ``out`` (:func:`_packed`: its return value). Work: wk
    (:func:`_work`), tw (:func:`_test_work`)."""
    gf = gf.copy()
    max_points = io[2]
    iw = io.copy()
    n_seeds = XY.shape[0]
    U = np.empty((256, 3))
    T = np.empty((256, 3))
    starts = np.zeros(n_seeds + 1, np.int64)
    ends = np.empty((n_seeds, 2), np.int64)
    nc, total = 0, 0
    sv = np.empty((SEED_ROWS, 3))
    cu, ct, fu, ft = _buffers(cap)
    for s in range(n_seeds):
        while True:
            iw[2] = cap
            n, e0, e1 = _trace_seed(XY[s, 0], XY[s, 1], gf, gi, p0, fo, iw, U[:total], starts[:nc + 1],
                                    cu, ct, fu, ft, wk, sv)
            if not ((e0 == MAX_POINTS or e1 == MAX_POINTS) and n > 0 and cap < max_points):
                break
            cap = min(8 * cap, max_points)       # the buffers, not max_points, ended it: grow, trace again
            cu, ct, fu, ft = _buffers(cap)
        if n > 0:
            U = _rows(U, total + n)
            T = _rows(T, total + n)
            U[total:total + n] = cu[:n]
            T[total:total + n] = ct[:n]
            total += n
            ends[nc, 0], ends[nc, 1] = e0, e1
            nc += 1
            starts[nc] = total
    return _packed(U, T, starts, ends, nc, total, n_given, gf, gi, p0, fo, iw, with_l1, out, wk, tw)


@njit(cache=True, error_model="numpy", inline="always")
def _buffers(cap):
    """cu, ct (2·cap + 2 rows) and fu, ft (cap + 1 rows) for :func:`_trace_seed`, in one allocation."""
    buf = np.empty((6 * cap + 6, 3))
    return buf[:2 * cap + 2], buf[2 * cap + 2:4 * cap + 4], buf[4 * cap + 4:5 * cap + 5], buf[5 * cap + 5:]


@njit(cache=True, error_model="numpy")
def _continue_along(k, fixed, num, span, rtol, gf, gi, p0, fo, io, with_l1, cap, out):
    """:func:`seeds_by_bisection`'s seed line (internal axis k, the other at ``fixed``) and :func:`_continue`
    from its seeds in one compiled call. The seeds take the way they take through Python: the bracket
    midpoints to the plane's coordinate (as seeds_by_bisection), kept inside the box and back to internal
    coordinates (as _setup), by the same operations. Writes _continue's output into ``out`` and returns what
    it returns; when there is no seed, or none inside the box, only the HEAD floats (the seeds given, out[4],
    0 or −1) and HEAD."""
    wk, tw = _work(p0.shape[0]), _test_work(p0.shape[0])
    mid = np.empty(num)
    found = _bisect_line_into(k, fixed, num, span, rtol, gf, gi, p0, mid, tw[0], tw[1], tw[3][7])
    lo, hi = gf[2 * k], gf[2 * k + 1]
    log = gf[4 + k] > 0.5
    scale = gf[G_LX + k]                         # ln(hi/lo), as math.log(hi / lo)
    XY = np.empty((found, 2))
    n = 0
    for i in range(found):
        v = lo * np.exp(mid[i] * scale) if log else lo + mid[i] * (hi - lo)
        if lo <= v <= hi:
            XY[n, k] = np.log(v / lo) / scale if log else (v - lo) / (hi - lo)
            XY[n, 1 - k] = fixed
            n += 1
    if n == 0:
        out[:HEAD] = 0.0
        out[4] = 0 if found == 0 else -1
        return HEAD
    return _continue_with(XY[:n], found, gf, gi, p0, fo, io, with_l1, cap, out, wk, tw)


@njit(cache=True, error_model="numpy", inline="always")
def _packed(U, T, starts, ends, nc, total, n_given, gf, gi, p0, fo, io, with_l1, out, wk, tw):
    """The traced curves (rows starts[i]:starts[i + 1] of U, T; end codes ends[i]) with their values and
    special points (:func:`_finish_into`), written into the float array ``out`` (given by the caller: numba
    unpickles a dtype for every array it returns). First its head, h floats that Python reads as one list:
    the HEAD floats nc, total, ns (the result's special points), ω_ref, n_given; the curves' starts
    (nc + 1) and end codes (2 per curve), the special points' kinds (KINDS indices), curves and (x, y, ω)
    (3 each), integers as floats (exact). Then the points' arrays, total floats each: x, y, ω, l1; then
    U and T (3 per point: internal u, unit tangents); then the boundary flags as bytes (total of them, in
    (total + 7) // 8 floats: a bool view of them is the flag). Returns h, or minus the length ``out``
    needs when it is shorter (nothing written).

    The special points are the result's (:func:`_special_table`). Work: wk (:func:`_work`), tw
    (:func:`_test_work`)."""
    rest_all = np.empty(total, np.bool_)
    xyw_all = np.empty((total, 3))
    l1_all = np.empty(total)
    sp_kind = np.empty(3 * total, np.int64)
    sp_curve = np.empty(3 * total, np.int64)
    sp_u = np.empty((3 * total, 3))
    sp_xyw = np.empty((3 * total, 3))
    found = _finish_curves(U, T, starts, nc, gf, gi, p0, fo, io, with_l1, xyw_all, l1_all, rest_all, sp_kind,
                           sp_curve, sp_u, sp_xyw, np.empty((total, 2)), wk, tw, np.empty((2, 3)))
    fk = np.empty(found + 2 * nc, np.int64)
    fc = np.empty(found + 2 * nc, np.int64)
    fv = np.empty((found + 2 * nc, 3))
    ns = _special_table(starts, ends, nc, xyw_all, sp_kind, sp_curve, sp_xyw, found, fk, fc, fv)
    return _write_packed(U, T, starts, ends, nc, total, n_given, gf, xyw_all, l1_all, rest_all, ns, fk, fc, fv,
                         out)


@njit(cache=True, error_model="numpy", _nrt=False)
def _finish_curves(U, T, starts, nc, gf, gi, p0, fo, io, with_l1, xyw_all, l1_all, rest_all, sp_kind, sp_curve,
                   sp_u, sp_xyw, tv, wk, tw, uv):
    """:func:`_finish_into` on every curve of :func:`_packed` (rows starts[i]:starts[i + 1]), into its
    arrays; the special points' curves into sp_curve; returns how many special points (no reference
    counting: the slices are views)."""
    found = 0
    for ci in range(nc):
        a, b = starts[ci], starts[ci + 1]
        nf = _finish_into(U[a:b], T[a:b], gf, gi, p0, with_l1, fo[4], io[1], xyw_all[a:b], l1_all[a:b],
                          rest_all[a:b], sp_kind[found:], sp_u[found:], sp_xyw[found:], tv[a:b], wk, tw, uv)
        for j in range(found, found + nf):
            sp_curve[j] = ci
        found += nf
    return found


@njit(cache=True, error_model="numpy", _nrt=False)
def _write_packed(U, T, starts, ends, nc, total, n_given, gf, xyw_all, l1_all, rest_all, ns, fk, fc, fv, out):
    """:func:`_packed`'s output written into ``out``: returns h, or minus the length it needs."""
    h = HEAD + 3 * nc + 1 + 5 * ns
    nb = (total + 7) // 8
    need = h + 10 * total + nb
    if need > out.shape[0]:
        return -need
    out[0], out[1], out[2], out[3], out[4] = nc, total, ns, gf[G_WREF], n_given
    o = HEAD
    for i in range(nc + 1):
        out[o + i] = starts[i]
    o += nc + 1
    for i in range(nc):
        out[o + 2 * i], out[o + 2 * i + 1] = ends[i, 0], ends[i, 1]
    o += 2 * nc
    for j in range(ns):
        out[o + j] = fk[j]
        out[o + ns + j] = fc[j]
        for k in range(3):
            out[o + 2 * ns + 3 * j + k] = fv[j, k]
    o = h
    for i in range(total):
        out[o + i] = xyw_all[i, 0]
        out[o + total + i] = xyw_all[i, 1]
        out[o + 2 * total + i] = xyw_all[i, 2]
        out[o + 3 * total + i] = l1_all[i]
        for k in range(3):
            out[o + 4 * total + 3 * i + k] = U[i, k]
            out[o + 7 * total + 3 * i + k] = T[i, k]
    o += 10 * total
    for i in range(nb):
        out[o + i] = 0.0
    flags = out[o:o + nb].view(np.uint8)
    for i in range(total):
        flags[i] = 1 if rest_all[i] else 0
    return h


@njit(cache=True, error_model="numpy", _nrt=False)
def _special_table(starts, ends, nc, xyw, sp_kind, sp_curve, sp_xyw, found, fk, fc, fv):
    """The result's special points into fk (KINDS indices), fc (curves), fv ((x, y, ω) rows); returns
    how many. Per curve, in order: its Bogdanov–Takens ends (start, then end: the end point's (x, y, ω),
    xyw's rows), then the points located on it (sp_*: ``found`` rows, in curve order), each dropped
    when a point of an earlier curve has its kind and (x, y) (:func:`_near`, b the earlier point's)."""
    ns, j = 0, 0
    for ci in range(nc):
        earlier = ns
        for side in range(2):
            if ends[ci, side] == OMEGA_ZERO:
                r = starts[ci] if side == 0 else starts[ci + 1] - 1
                ns = _keep(0, ci, xyw[r, 0], xyw[r, 1], xyw[r, 2], earlier, ns, fk, fc, fv)
        while j < found and sp_curve[j] == ci:
            ns = _keep(sp_kind[j], ci, sp_xyw[j, 0], sp_xyw[j, 1], sp_xyw[j, 2], earlier, ns, fk, fc, fv)
            j += 1
    return ns


@njit(cache=True, error_model="numpy", inline="always")
def _keep(kind, ci, x, y, w, earlier, ns, fk, fc, fv):
    """Row ns of the special-point table (:func:`_special_table`) unless one of its first ``earlier``
    rows has this kind and (x, y); returns the rows then."""
    for i in range(earlier):
        if fk[i] == kind and _near(x, fv[i, 0]) and _near(y, fv[i, 1]):
            return ns
    fk[ns], fc[ns] = kind, ci
    fv[ns, 0], fv[ns, 1], fv[ns, 2] = x, y, w
    return ns + 1


# -- the Python side --------------------------------------------------------------------------------------

class _Tracer:
    """The corrector and tangent on one plane with a fixed ω_ref (for :func:`crossing`)."""

    def __init__(self, pl: Plane, wref: float, o: ContinuationOptions):
        self.pl, self.o, self.wref = pl, o, wref
        self.gf, self.gi, self.p0 = pl.geometry(wref)

    def correct(self, u, a, d):
        out = np.empty(3)
        it = correct(np.ascontiguousarray(u, float), np.ascontiguousarray(a, float), float(d), self.gf, self.gi,
                     self.p0, self.o.tol, int(self.o.max_newton), out)
        return out if it > 0 else None

    def tangent(self, u):
        t = np.empty(3)
        tangent(np.ascontiguousarray(u, float), self.gf, self.gi, self.p0, t)
        return t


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
    _check_line(num, rtol)
    k, fixed, span, at = _line(pl, along, at)
    gf, gi, p0 = pl.packed
    out = np.empty(num)
    found = _bisect_line(k, fixed, int(num), span, float(rtol), gf, gi, p0, out)
    lo, hi = pl.box[2 * k], pl.box[2 * k + 1]
    # Plane.from_internal on Python floats (a few values: numpy's per-call cost dominates)
    if pl.log[k]:
        scale = math.log(hi / lo)
        mid = [lo * math.exp(u * scale) for u in out[:found].tolist()]
    else:
        mid = [lo + u * (hi - lo) for u in out[:found].tolist()]
    return [(v, at) if k == 0 else (at, v) for v in mid]


def _check_line(num, rtol) -> None:
    """ValueError unless ``num`` (the seed line's samples) is an integer ≥ 2 and ``rtol`` a positive number."""
    if not (type(num) is int or isinstance(num, np.integer)) or num < 2:
        raise ValueError(f"num: the seed line needs an integer number of samples ≥ 2 (got {num!r})")
    if not 0 < rtol < math.inf:
        raise ValueError(f"rtol: must be a positive number (got {rtol!r})")


def _line(pl: Plane, along: str, at: float):
    """The seed line of :func:`seeds_by_bisection`, checked: (k, the other axis's internal coordinate, the
    span :func:`_bisect_line` scales its brackets by, ``at`` as a float)."""
    if along not in (pl.x, pl.y):
        raise ValueError(f"along must be {pl.x!r} or {pl.y!r} (got {along!r})")
    k = 0 if along == pl.x else 1
    lo, hi = pl.box[2 * k], pl.box[2 * k + 1]
    olo, ohi = pl.box[2 * (1 - k)], pl.box[2 * (1 - k) + 1]
    if not (min(olo, ohi) <= at <= max(olo, ohi)):
        raise ValueError(f"{pl.y if k == 0 else pl.x}={at:g} lies outside the box [{olo:g}, {ohi:g}]")
    at = float(at)
    # Plane.to_internal on a Python float
    fixed = math.log(at / olo) / math.log(ohi / olo) if pl.log[1 - k] else (at - olo) / (ohi - olo)
    span = abs(math.log(hi / lo)) if pl.log[k] else abs(hi - lo) / max(abs(lo), abs(hi))
    return k, fixed, span, at


def _checked(options: ContinuationOptions | None):
    """The options (the defaults for None), checked, and packed for the compiled driver as (fo, io)."""
    o = options or DEFAULT_OPTIONS
    known = _CHECKED.get(id(o))
    if known is None or known[0] is not o:
        o.check()
        fo = np.array([o.h0, o.h_min, o.h_max, o.grow, o.tol, o.max_turn, o.seed_distance])
        io = np.array([o.easy, o.max_newton, o.max_points], np.int64)
        if len(_CHECKED) > 8:
            _CHECKED.clear()
        known = _CHECKED[id(o)] = (o, fo, io)          # the compiled driver reads them, never writes
    return known


def _setup(pl: Plane, seeds, options: ContinuationOptions | None):
    """The checked options, the seeds inside the box in internal coordinates, and the packed plane
    (gf with ω_ref unset: the compiled driver sets it in a copy, gi, p0) and options (fo, io)."""
    o, fo, io = _checked(options)
    gf, gi, p0 = pl.packed
    # the internal coordinates of the seeds inside the box (Plane.to_internal, on Python floats: a few
    # seeds; ln(x_max/x_min), ln(y_max/y_min) as gf holds them)
    (lx, ly), (x0, x1, y0, y1) = pl.log, pl.box
    sx, sy = (float(gf[G_LX]) if lx else x1 - x0), (float(gf[G_LY]) if ly else y1 - y0)
    n, XY = 0, []
    for x, y in seeds:
        x, y = float(x), float(y)
        n += 1
        if x0 <= x <= x1 and y0 <= y <= y1:
            XY.append(((math.log(x / x0) if lx else x - x0) / sx, (math.log(y / y0) if ly else y - y0) / sy))
    if not n:
        raise ValueError("no seed given")
    if not XY:
        raise ValueError(f"no seed inside the box {pl.x} ∈ [{x0:g}, {x1:g}], {pl.y} ∈ [{y0:g}, {y1:g}]")
    return o, n, XY, gf, gi, p0, fo, io


#: options objects checked by :func:`_setup` (frozen: checked once), with their packed (fo, io)
_CHECKED: dict = {}
DEFAULT_OPTIONS = ContinuationOptions()


def continue_hopf(pl: Plane, seeds, options: ContinuationOptions | None = None, *, l1: bool = True) -> HopfResult:
    """Trace the Hopf curves through ``seeds`` (points (x, y) on or near them) inside the plane's box.

    Each seed is corrected onto the curve (ω from the eigenvalues there), then traced both ways
    until it leaves the box, closes, reaches ω = 0 or fails; a seed within
    ``options.seed_distance`` of a curve already traced is skipped. ``l1`` computes the first
    Lyapunov coefficient at every point and locates the generalized Hopf points.

    One compiled call (:func:`_continue`) does the tracing and the values along the curves; the
    same numbers as :func:`continue_hopf_reference`, which drives the same kernels from Python. The
    result's curves and special points are built from its flat arrays when first read."""
    o, n_seeds, XY, gf, gi, p0, fo, io = _setup(pl, seeds, options)
    XY = np.array(XY)
    out = np.empty(OUT_FLOATS)
    h = _continue(XY, n_seeds, gf, gi, p0, fo, io, bool(l1), min(o.max_points, 2048), out)
    if h < 0:                                   # the buffer was short: again into one that holds it
        out = np.empty(-h)
        h = _continue(XY, n_seeds, gf, gi, p0, fo, io, bool(l1), min(o.max_points, 2048), out)
    return _result(pl, out, out[:h].tolist())


def continue_hopf_along(pl: Plane, along: str, at: float, num: int = 241, rtol: float = 1e-3,
                        options: ContinuationOptions | None = None, *, l1: bool = True) -> HopfResult:
    """``continue_hopf(pl, seeds_by_bisection(pl, along, at, num, rtol), options, l1=l1)`` in one compiled
    call (:func:`_continue_along`): the seed line, the seeds' internal coordinates and the continuation.
    The same numbers to the bit (the seeds take the same way through the plane's coordinates)."""
    _check_line(num, rtol)
    k, fixed, span, at = _line_of(pl, along, at)
    o, fo, io = _checked(options)
    gf, gi, p0 = pl.packed
    out = np.empty(OUT_FLOATS)
    h = _continue_along(k, fixed, int(num), span, float(rtol), gf, gi, p0, fo, io, bool(l1),
                        min(o.max_points, 2048), out)
    if h < 0:                                   # the buffer was short: again into one that holds it
        out = np.empty(-h)
        h = _continue_along(k, fixed, int(num), span, float(rtol), gf, gi, p0, fo, io, bool(l1),
                            min(o.max_points, 2048), out)
    head = out[:h].tolist()
    if head[4] <= 0:
        if head[4] == 0:
            raise ValueError("no seed given: the stability flag does not change along "
                             f"{along} at {pl.y if k == 0 else pl.x}={at:g}")
        raise ValueError(f"no seed inside the box {pl.x} ∈ [{pl.box[0]:g}, {pl.box[1]:g}], "
                         f"{pl.y} ∈ [{pl.box[2]:g}, {pl.box[3]:g}]")
    return _result(pl, out, head)


#: floats of the output buffer the compiled driver is first given (≈ 800 curve points; a longer output
#: gets a buffer of its size and the call again, the same numbers)
OUT_FLOATS = 8192


def _line_of(pl: Plane, along: str, at):
    """:func:`_line`, kept in the plane for the last few lines asked of it (a plane is frozen: the line is a
    function of its fields, along and at)."""
    if type(at) is not float:
        return _line(pl, along, at)
    lines = pl.lines
    known = lines.get((along, at))
    if known is None:
        known = _line(pl, along, at)
        if len(lines) >= 16:
            lines.clear()
        lines[along, at] = known
    return known


def _result(pl: Plane, out: np.ndarray, head: list) -> HopfResult:
    """The :class:`HopfResult` of :func:`_continue`'s output (``out``, its head as floats), its curves and
    special points built from it when first read (:class:`_FromPacked`)."""
    wref = head[3]
    if wref <= 0:
        raise ValueError("no seed converged onto a Hopf curve inside the box")
    result = object.__new__(HopfResult)
    result.__dict__.update(plane=pl, wref=wref, skipped=int(head[4]) - int(head[0]), _packed=(out, head))
    return result


#: ENDS and KINDS by their codes, looked up with the codes as floats (2.0 finds 2's entry)
_ENDS_OF, _KINDS_OF = dict(enumerate(ENDS)), dict(enumerate(KINDS))


def _unpack(out: np.ndarray, head: list):
    """The curves and special points of :func:`_continue`'s output (``out``, its head as floats, see
    :func:`_packed`), the curves' arrays views of it: per curve seven slices, and the objects' instance
    dicts filled at once: the objects their ``__init__`` makes (frozen dataclasses with no ``__post_init__``,
    whose ``__init__`` sets each field through ``object.__setattr__``, ≈ 0.3 µs a field). The special
    points come as the result lists them (:func:`_special_table`)."""
    h = len(head)
    nc, total, ns = int(head[0]), int(head[1]), int(head[2])
    o = HEAD + nc + 1                                 # the end codes, then the special points'
    ok = o + 2 * nc
    y0, w0, l0 = h + total, h + 2 * total, h + 3 * total
    ut = out[h + 4 * total:h + 10 * total].reshape(2 * total, 3)                # U, then T
    rest = np.frombuffer(out, np.bool_, total, 8 * (h + 10 * total))          # the boundary flags' bytes
    new = object.__new__
    curves, special = [], []
    a = 0
    for ci in range(nc):
        b = int(head[HEAD + ci + 1])
        c = new(Curve)
        c.__dict__.update(x=out[h + a:h + b], y=out[y0 + a:y0 + b], omega=out[w0 + a:w0 + b],
                          l1=out[l0 + a:l0 + b], boundary=rest[a:b],
                          ends=(_ENDS_OF[head[o + 2 * ci]], _ENDS_OF[head[o + 2 * ci + 1]]),
                          u=ut[a:b], t=ut[total + a:total + b])
        curves.append(c)
        a = b
    for j in range(ns):
        v = ok + 2 * ns + 3 * j
        sp = new(SpecialPoint)
        sp.__dict__.update(kind=_KINDS_OF[head[ok + j]], x=head[v], y=head[v + 1], omega=head[v + 2],
                           curve=int(head[ok + ns + j]))
        special.append(sp)
    return tuple(curves), tuple(special)


def continue_hopf_reference(pl: Plane, seeds, options: ContinuationOptions | None = None, *,
                            l1: bool = True) -> HopfResult:
    """:func:`continue_hopf` driven from Python, seed after seed and curve after curve (the
    reference its compiled driver is tested against)."""
    o, n_seeds, XY, gf, gi, p0, fo, io = _setup(pl, seeds, options)
    gf = gf.copy()                              # ω_ref (0 there): set by the first seed with a complex pair
    io = io.copy()                              # its max_points slot is set to the buffers' size below
    others, starts = np.empty((0, 3)), np.zeros(1, np.int64)
    curves_u = []
    cap = min(o.max_points, 2048)               # points per direction the buffers hold (grown on demand)
    bufs = _buffers(cap)
    wk, sv = _work(p0.shape[0]), np.empty((SEED_ROWS, 3))
    for Xs, Ys in XY:
        while True:
            io[2] = cap
            n, e0, e1 = _trace_seed(Xs, Ys, gf, gi, p0, fo, io, others, starts, *bufs, wk, sv)
            if not (MAX_POINTS in (e0, e1) and n > 0 and cap < o.max_points):
                break
            cap = min(8 * cap, o.max_points)    # the buffers, not max_points, ended it: grow, trace again
            bufs = _buffers(cap)
        cu, ct = bufs[0], bufs[1]
        if n > 0:
            curves_u.append((cu[:n].copy(), ct[:n].copy(), (ENDS[e0], ENDS[e1])))
            others = np.concatenate([others, curves_u[-1][0]])
            starts = np.append(starts, len(others))
    skipped = n_seeds - len(curves_u)
    if gf[G_WREF] <= 0:
        raise ValueError("no seed converged onto a Hopf curve inside the box")
    curves, special = [], []
    for ci, (u, t, ends) in enumerate(curves_u):
        xyw, l1v, rest, kinds, _, spv = _finish(u, t, gf, gi, p0, bool(l1), o.tol, int(o.max_newton))
        curve = Curve(xyw[:, 0], xyw[:, 1], xyw[:, 2], l1v, rest, ends, u, t)
        curves.append(curve)
        sp = [SpecialPoint("bogdanov_takens", float(xyw[k, 0]), float(xyw[k, 1]), float(xyw[k, 2]), ci)
              for k, e in ((0, ends[0]), (-1, ends[1])) if e == "bogdanov_takens"]
        sp += [SpecialPoint(KINDS[k], float(v[0]), float(v[1]), float(v[2]), ci) for k, v in zip(kinds, spv)]
        special += [a for a in sp if not any(a.kind == b.kind and _close(a.x, b.x) and _close(a.y, b.y)
                                             for b in special)]
    return HopfResult(pl, tuple(curves), tuple(special), float(gf[G_WREF]), skipped)


def _close(a: float, b: float) -> bool:
    """numpy.isclose(a, b, rtol=1e-6) for two floats."""
    return abs(a - b) <= 1e-8 + 1e-6 * abs(b)


def l1_at(pl: Plane, x, y, omega):
    """l1 at points (x, y) of the plane with frequency ω (arrays broadcast; the compiled :func:`_l1`,
    which :func:`first_lyapunov` checks)."""
    x, y, omega = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(omega, float))
    Ps = kernels.pack(pl.at(x, y)).reshape(-1, kernels.N_PARAMS)
    Ps = np.ascontiguousarray(np.broadcast_to(Ps, (x.size, kernels.N_PARAMS)))
    out = np.empty(x.size)
    l1_points(kernels.SYSTEM_ID[pl.system.name], pl.pid, Ps, np.ascontiguousarray(omega.ravel()), out)
    return out.reshape(x.shape)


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
    out = np.empty(3)
    _xyw(u, tracer.gf, out)
    return float(out[0]), float(out[1]), float(out[2])
