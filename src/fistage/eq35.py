"""Eq. 35 measured: the critical k_d under PD as σ0 → ∞, and the worst-case v_r.

Under PD control (k_i = 0) at fixed k_p, the *critical* k_d is the lower edge of
the stable k_d range: the equilibrium is unstable just below it and stable just
above. Three routes give it:

* on the model at a finite σ0, by bisection on the stability verdict along k_d —
  the eigenvalue margin of the Jacobian (``route="margin"``) or Routh–Hurwitz on
  the characteristic polynomial (``route="routh"``), two independent routes;
* in the limit σ0 → ∞, from the limit of the characteristic polynomial, by
  Routh–Hurwitz (``route="limit"``) or its roots (``route="limit_roots"``).
  The linearised friction acts on the sliding velocity as the dynamic damping
  (Eq. 23–25)

      F(s) = σ2 + a_{z,v}·(σ0 + σ1·s)/(s + a_z),   a_{z,v} = −ρ_f·v²/v_s²,  a_z = σ0·|v|/f_k(v),

  which tends, for every fixed s, to σ2 + a_{z,v}·f_k/|v| = σ2 − N(v) with

      N(v) = 2(f_S − f_C)·|v|·e^{−(v/v_s)²}/v_s² = −df_k/d|v|,

  the negative slope of the Stribeck curve; σ1 drops out. The limit PD
  polynomials are α: m_α s² + (k_d + σ2 − N)s + k_p, stable iff k_d > N − σ2;
  β: T(s)·(m_b s² + (c_fi + σ2 − N)s + k_fi) − (c_fi s + k_fi)² with
  T(s) = m_t s² + (k_d + c_fi)s + k_p + k_fi.

Eq. 35 as derived from Eq. 33–34 (b1·b2 − b3 to leading order in σ0) is therefore
k_d + σ2 > N(v) = 2(f_S − f_C)|v|e^{−(v/v_s)²}/v_s²; the paper prints the same term
without the factor 2 of ρ_f (:func:`eq35_printed`). Both peak at v = v_s/√2.
The worst-case v_r is found by a bounded 1-D optimisation (Brent) of the
critical k_d over v_r, seeded from a coarse scan so that the global peak is bracketed.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from . import stability
from .params import Params
from .systems import System

ROUTES = ("margin", "routh", "limit", "limit_roots")


def negative_slope(v, fS, fC, vs):
    """N(v) = 2(f_S − f_C)·|v|·e^{−(v/v_s)²}/v_s² = −d f_k/d|v| (N·s/m): the Stribeck curve's negative slope."""
    return 2.0 * (fS - fC) * np.abs(v) * np.exp(-((v / vs) ** 2)) / vs**2


def eq35_derived(p: Params):
    """The critical k_d of α under PD as σ0 → ∞, N(v_r) − σ2 (Eq. 35 with ρ_f's factor 2) (N·s/m)."""
    return negative_slope(p.vr, p.fS, p.fC, p.vs) - p.sigma2


def eq35_printed(p: Params):
    """The critical k_d of α as Eq. 35 prints it: |v|(f_S − f_C)e^{−(v/v_s)²}/v_s² − σ2 (N·s/m)."""
    return 0.5 * negative_slope(p.vr, p.fS, p.fC, p.vs) - p.sigma2


def limit_charpoly(system: System, p: Params):
    """The PD characteristic polynomial in the limit σ0 → ∞ (highest power first, not monic)."""
    damping = p.sigma2 - negative_slope(p.vr, p.fS, p.fC, p.vs)     # lim F(s): σ1 and σ0 drop out
    if system.name == "alpha":
        parts = (p.m_alpha, p.kd + damping, p.kp)
        return np.stack(np.broadcast_arrays(*(np.asarray(c, float) for c in parts)), axis=-1)
    mt, mb, k, c = p.m_t, p.m_b, p.k_fi, p.c_fi
    t2, t1, t0 = mt, p.kd + c, p.kp + k                 # table T(s)
    b2, b1, b0 = mb, c + damping, k                     # bearing with the limit friction damping
    parts = (t2 * b2, t2 * b1 + t1 * b2, t2 * b0 + t1 * b1 + t0 * b2 - c * c,
             t1 * b0 + t0 * b1 - 2 * c * k, t0 * b0 - k * k)
    return np.stack(np.broadcast_arrays(*(np.asarray(q, float) for q in parts)), axis=-1)


def limit_margin(system: System, p: Params):
    """max Re of the roots of :func:`limit_charpoly` (1/s), from companion-matrix eigenvalues."""
    q = limit_charpoly(system, p)
    q = q / q[..., :1]
    n = q.shape[-1] - 1
    comp = np.zeros(q.shape[:-1] + (n, n))
    comp[..., 0, :] = -q[..., 1:]
    comp[..., np.arange(1, n), np.arange(n - 1)] = 1.0
    return np.linalg.eigvals(comp).real.max(axis=-1)


def _stable(system: System, p: Params, route: str):
    if route == "margin":
        return stability.margin(system, p) < 0
    if route == "routh":
        return stability.is_stable(system, p)
    if route == "limit":
        return stability.routh_stable(limit_charpoly(system, p))
    if route == "limit_roots":
        return limit_margin(system, p) < 0
    raise ValueError(f"route: unknown {route!r}; known: {', '.join(ROUTES)}")


def critical_kd(system: System, p: Params, route: str = "margin", *, kd_min: float = 1e-2, kd_max: float = 1e5,
                scan: int = 241, rtol: float = 1e-12):
    """The lower edge of the stable k_d range under PD at every point of ``p`` (its k_d and k_i ignored).

    A log scan of ``scan`` k_d values in [kd_min, kd_max] finds the first stable one; bisection in log k_d
    between it and its unstable neighbour narrows the edge to ``rtol`` relative. NaN where no scanned k_d
    is stable or the smallest already is (the edge lies outside the scan).
    """
    if route not in ROUTES:
        raise ValueError(f"route: unknown {route!r}; known: {', '.join(ROUTES)}")
    if not 0 < kd_min < kd_max:
        raise ValueError(f"kd range: need 0 < kd_min < kd_max (got {kd_min}, {kd_max})")
    b = p.replace(ki=0.0).broadcast()
    shape = b.shape
    grid = np.logspace(np.log10(kd_min), np.log10(kd_max), scan)
    fields = {k: np.asarray(v)[..., None] for k, v in b.as_dict().items()}
    stable = np.asarray(_stable(system, Params(**{**fields, "kd": grid + np.zeros(shape + (1,))}), route))
    first = np.argmax(stable, axis=-1)
    found = stable.any(axis=-1) & (first > 0)
    lo = np.log(grid[np.maximum(first - 1, 0)])
    hi = np.log(grid[first])
    flat = {k: np.broadcast_to(np.asarray(v), shape) for k, v in b.as_dict().items()}
    for _ in range(200):
        if np.all(hi - lo <= rtol):
            break
        mid = 0.5 * (lo + hi)
        ok = np.asarray(_stable(system, Params(**{**flat, "kd": np.exp(mid)}), route))
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return np.where(found, np.exp(0.5 * (lo + hi)), np.nan)


def extrapolate(sigma0, kd):
    """Richardson extrapolation of kd(σ0) to σ0 → ∞, assuming kd = kd∞ + a/σ0 + b/σ0² + …

    Takes the last three points (any spacing): the quadratic in 1/σ0 through them, at 1/σ0 = 0.
    """
    x, y = 1.0 / np.asarray(sigma0, float)[-3:], np.asarray(kd, float)[-3:]
    return float(np.polyval(np.polyfit(x, y, 2), 0.0))


def worst_case_vr(system: System, p: Params, route: str = "margin", *, lo: float, hi: float, seeds: int = 41,
                  xatol: float = 1e-9):
    """The v_r in [lo, hi] at which the critical k_d is largest: Brent's bounded method on −k_d(v_r) over the
    bracket of the best of ``seeds`` log-spaced values. Returns (v_r, k_d there, the scan's v_r, its k_d)."""
    if not 0 < lo < hi:
        raise ValueError(f"vr range: need 0 < lo < hi (got {lo}, {hi})")
    vr = np.geomspace(lo, hi, seeds)
    kd = critical_kd(system, p.replace(vr=vr), route)
    if not np.isfinite(kd).any():
        raise ValueError(f"{system.name}: no critical k_d found for v_r in [{lo}, {hi}]")
    i = int(np.nanargmax(kd))
    a, b = vr[max(i - 1, 0)], vr[min(i + 1, seeds - 1)]

    def f(x):
        return -float(critical_kd(system, p.replace(vr=float(x)), route))

    res = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": xatol * a})
    return float(res.x), -float(res.fun), vr, kd
