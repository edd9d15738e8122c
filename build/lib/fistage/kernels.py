"""Compiled (numba) right-hand sides and Jacobians of System α and β.

The same equations as :mod:`fistage.systems` (Eq. 1–3, 10, 12, 16), written
for one trajectory at a time so the stiff integrator can call them in its
inner loop. The tests check them against the NumPy versions at random states.

A trajectory's parameters are one float64 vector; ``pack`` builds it, with the
design scalings already applied.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .params import Params

# layout of the parameter vector
MT, MB, FS, FC, KFI, CFI, VS, S0, S1, S2, KI, KP, KD, VR = range(14)
N_PARAMS = 14
ALPHA, BETA = 0, 1
SYSTEM_ID = {"alpha": ALPHA, "beta": BETA}
N_STATES = {ALPHA: 4, BETA: 6}


def pack(p: Params) -> np.ndarray:
    """Parameter vectors, shape S + (N_PARAMS,), for a (broadcast) parameter set of shape S."""
    b = p.broadcast()
    cols = [b.m_t, b.m_b, b.fS, b.fC, b.k_fi, b.c_fi, b.vs, b.sigma0, b.sigma1, b.sigma2, b.ki, b.kp, b.kd, b.vr]
    return np.ascontiguousarray(np.stack(cols, axis=-1))


@njit(cache=True, inline="always")
def _friction(v, z, P):
    """a_z(v), ∂a_z/∂v, ż and f_f at sliding velocity v and bristle state z (Eq. 1–3, 24)."""
    fk = P[FC] + (P[FS] - P[FC]) * np.exp(-(v / P[VS]) ** 2)
    g = fk / P[S0]
    az = abs(v) / g
    sgn = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
    daz = sgn * (g * P[VS] ** 2 + 2.0 * v * v * (g - P[FC] / P[S0])) / (g * g * P[VS] ** 2)
    zdot = v - az * z
    ff = P[S0] * z + P[S1] * zdot + P[S2] * v
    return az, daz, zdot, ff


@njit(cache=True)
def rhs(system, x, P, out):
    """ẋ for state x (order of systems.ALPHA/BETA.states) into ``out``."""
    if system == ALPHA:
        ei, e, de, z = x[0], x[1], x[2], x[3]
        v = de + P[VR]
        az, daz, zdot, ff = _friction(v, z, P)
        u = -ei - P[KP] * e - P[KD] * de
        out[0] = P[KI] * e
        out[1] = de
        out[2] = (-ff + u) / (P[MT] + P[MB])
        out[3] = zdot
    else:
        ei, e, eb, de, deb, z = x[0], x[1], x[2], x[3], x[4], x[5]
        v = deb + P[VR]
        az, daz, zdot, ff = _friction(v, z, P)
        ffi = P[KFI] * (eb - e) + P[CFI] * (deb - de)
        u = -ei - P[KP] * e - P[KD] * de
        out[0] = P[KI] * e
        out[1] = de
        out[2] = deb
        out[3] = (ffi + u) / P[MT]
        out[4] = (-ffi - ff) / P[MB]
        out[5] = zdot


@njit(cache=True)
def jacobian(system, x, P, J):
    """∂ẋ/∂x at state x into ``J`` (zeroed here)."""
    J[:, :] = 0.0
    if system == ALPHA:
        v = x[2] + P[VR]
        az, daz, zdot, ff = _friction(v, x[3], P)
        azv = 1.0 - x[3] * daz
        m = P[MT] + P[MB]
        J[0, 1] = P[KI]
        J[1, 2] = 1.0
        J[2, 0] = -1.0 / m
        J[2, 1] = -P[KP] / m
        J[2, 2] = -(P[KD] + P[S2] + P[S1] * azv) / m
        J[2, 3] = -(P[S0] - P[S1] * az) / m
        J[3, 2] = azv
        J[3, 3] = -az
    else:
        v = x[4] + P[VR]
        az, daz, zdot, ff = _friction(v, x[5], P)
        azv = 1.0 - x[5] * daz
        mt, mb, k, c = P[MT], P[MB], P[KFI], P[CFI]
        J[0, 1] = P[KI]
        J[1, 3] = 1.0
        J[2, 4] = 1.0
        J[3, 0] = -1.0 / mt
        J[3, 1] = -(k + P[KP]) / mt
        J[3, 2] = k / mt
        J[3, 3] = -(c + P[KD]) / mt
        J[3, 4] = c / mt
        J[4, 1] = k / mb
        J[4, 2] = -k / mb
        J[4, 3] = c / mb
        J[4, 4] = -(c + P[S2] + P[S1] * azv) / mb
        J[4, 5] = -(P[S0] - P[S1] * az) / mb
        J[5, 4] = azv
        J[5, 5] = -az
