"""The LuGre friction law (Eq. 1–3) and the quantities derived from it (Eq. 24–25, 37).

    ż  = v − a_z(v)·z                                   (Eq. 1)
    a_z(v) = |v| / g(v),
    g(v) = (f_C + (f_S − f_C)·exp(−(v/v_s)²)) / σ0        (Eq. 2)
    f_f = σ0·z + σ1·ż + σ2·v                            (Eq. 3)

Every function is a NumPy ufunc composition: arguments broadcast against each
other, so one call evaluates a whole parameter grid.
"""

from __future__ import annotations

import numpy as np


def stribeck(v, fS, fC, vs):
    """Kinetic friction with the Stribeck structure, f_k = f_C + (f_S − f_C)·e^{−(v/v_s)²} (N)."""
    return fC + (fS - fC) * np.exp(-((v / vs) ** 2))


def g(v, fS, fC, vs, sigma0):
    """Bristle deflection at steady sliding, g(v) = f_k(v)/σ0 (m) (Eq. 2)."""
    return stribeck(v, fS, fC, vs) / sigma0


def a_z(v, fS, fC, vs, sigma0):
    """Bristle relaxation rate a_z(v) = |v|/g(v) (1/s) (Eq. 2)."""
    return np.abs(v) / g(v, fS, fC, vs, sigma0)


def da_z_dv(v, fS, fC, vs, sigma0):
    """∂a_z/∂v = sgn(v)·[g·v_s² + 2v²·(g − f_C/σ0)] / (g²·v_s²) (1/m) (Eq. 24)."""
    gv = g(v, fS, fC, vs, sigma0)
    return np.sign(v) * (gv * vs**2 + 2 * v**2 * (gv - fC / sigma0)) / (gv**2 * vs**2)


def h(v, fS, fC, vs, sigma0):
    """Slipping-equilibrium bristle deflection h(v) = v/a_z(v) = sgn(v)·g(v) (m) (Eq. 20)."""
    return np.sign(v) * g(v, fS, fC, vs, sigma0)


def rho_f(v, fS, fC, vs):
    """ρ_f(v) = 2 − 2f_C / (f_C + (f_S − f_C)·e^{−(v/v_s)²}), in (0, 2(f_S − f_C)/f_S] (Eq. 25).

    Evaluated as the equal 2(f_S − f_C)·e^{−(v/v_s)²} / f_k(v), which keeps its
    relative accuracy where ρ_f → 0 (|v| ≫ v_s) instead of cancelling to zero.
    """
    return 2.0 * (fS - fC) * np.exp(-((v / vs) ** 2)) / stribeck(v, fS, fC, vs)


def z_rate(v, z, fS, fC, vs, sigma0):
    """Bristle dynamics ż = v − a_z(v)·z (m/s) (Eq. 1)."""
    return v - a_z(v, fS, fC, vs, sigma0) * z


def force(v, z, fS, fC, vs, sigma0, sigma1, sigma2):
    """Friction force f_f = σ0·z + σ1·ż + σ2·v (N) (Eq. 3)."""
    return sigma0 * z + sigma1 * z_rate(v, z, fS, fC, vs, sigma0) + sigma2 * v


def steady_state_force(v, fS, fC, vs, sigma2):
    """Steady sliding friction f_ss = σ0·h(v) + σ2·v = sgn(v)·f_k(v) + σ2·v (N) (Eq. 37)."""
    return np.sign(v) * stribeck(v, fS, fC, vs) + sigma2 * v


def slope_at_equilibrium(v, fS, fC, vs):
    """a_{z,v} = ∂ż/∂v at z = h(v): 1 − z·∂a_z/∂v = −ρ_f(v)·v²/v_s² (Eq. 23, 25, 27).

    This is the coupling of the bristle state to the sliding velocity in the
    Jacobian; it vanishes in the friction-isolated limit ρ_f → 0.
    """
    return -rho_f(v, fS, fC, vs) * v**2 / vs**2
