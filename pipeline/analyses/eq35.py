"""``eq35``: Eq. 35 measured on the model — the critical k_d under PD as σ0 grows, its limit σ0 → ∞, and the
worst-case v_r by a 1-D optimisation (Fig. 29, beyond the paper; :mod:`fistage.eq35`).

Computed at once in the client (no grid: a few hundred bisections), one group ``eq35``:

* ``kd_crit`` / ``kd_crit_routh`` (system, sigma0): the lower edge of the stable k_d range at the params'
  k_p and v_r, by bisection on the eigenvalue margin and, independently, on Routh–Hurwitz, for σ0 = the
  params' σ0 times each of ``figure.options.eq35.sigma0_factors``;
* ``kd_extrapolated`` (system): those extrapolated to 1/σ0 → 0; ``kd_limit`` / ``kd_limit_roots`` (system):
  the critical k_d of the limit polynomial (Routh, and its companion-matrix roots);
* ``kd_sigma1`` (system, regime, sigma1_factor): the critical k_d with σ1 scaled, at the params' σ0 and at
  the largest σ0 of the sequence;
* ``vr_worst`` / ``kd_worst`` (system, regime): the v_r in ``vr_range`` where the critical k_d peaks (Brent),
  at the params' σ0 (``regime = sigma0``) and in the limit (``regime = limit``), with the scan that seeds it,
  ``kd_scan`` (system, regime, vr);
* ``eq35_printed`` / ``eq35_derived`` (vr): Eq. 35 as printed and as derived (with ρ_f's factor 2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from fistage import eq35, systems
from fistage.params import Params

from ..dataset import SYSTEM
from .base import Analysis, Context, OptionError

REGIMES = ("sigma0", "limit")


@dataclass(frozen=True)
class Settings:
    """``figure.options.eq35``."""

    #: σ0 of the sequence, as multiples of params.sigma0 (the first should be 1: the params' own σ0)
    sigma0_factors: list[float] = field(default_factory=lambda: [1.0, 10.0, 100.0, 1e3, 1e4])
    #: σ1 as multiples of params.sigma1 (σ1 stops mattering as σ0 → ∞)
    sigma1_factors: list[float] = field(default_factory=lambda: [0.0, 1.0, 2.0])
    #: where the worst-case v_r is searched (m/s)
    vr_range: list[float] = field(default_factory=lambda: [0.005, 0.025])
    #: log-spaced v_r values scanned to bracket the peak before Brent's method
    seeds: int = 41


@dataclass(frozen=True)
class Options:
    systems: tuple[str, ...]
    sigma0_factors: tuple[float, ...]
    sigma1_factors: tuple[float, ...]
    vr_range: tuple[float, float]
    seeds: int


@dataclass(frozen=True)
class Result:
    groups: dict


def _options(ctx: Context, s: Settings) -> Options:
    key = "figure.options.eq35"
    f0 = [float(v) for v in s.sigma0_factors]
    if len(f0) < 3 or not all(np.isfinite(f0)) or min(f0) <= 0 or any(b <= a for a, b in zip(f0, f0[1:])):
        raise OptionError(f"{key}.sigma0_factors", f"need ≥ 3 increasing values > 0 (got {f0})")
    f1 = [float(v) for v in s.sigma1_factors]
    if not f1 or not all(np.isfinite(f1)) or min(f1) < 0:
        raise OptionError(f"{key}.sigma1_factors", f"need values ≥ 0 (got {f1})")
    vr = [float(v) for v in s.vr_range]
    if len(vr) != 2 or not all(np.isfinite(vr)) or not 0 < vr[0] < vr[1]:
        raise OptionError(f"{key}.vr_range", f"need [lo, hi] with 0 < lo < hi (m/s) (got {vr})")
    if s.seeds < 5:
        raise OptionError(f"{key}.seeds", f"must be ≥ 5 (got {s.seeds})")
    systems_ = ctx.panel.systems if ctx.panel is not None else tuple(systems.SYSTEMS)
    return Options(tuple(systems_), tuple(f0), tuple(f1), (vr[0], vr[1]), int(s.seeds))


def whole(params: Params, o: Options) -> Result:
    p = params.replace(ki=0.0)                       # PD control: Eq. 35 is a PD statement
    sigma0 = float(p.sigma0) * np.asarray(o.sigma0_factors)
    sigma1 = float(p.sigma1) * np.asarray(o.sigma1_factors)
    n_sys = len(o.systems)
    kd = np.full((n_sys, len(sigma0)), np.nan)
    kd_routh = np.full_like(kd, np.nan)
    kd_s1 = np.full((n_sys, len(REGIMES), len(sigma1)), np.nan)
    kd_limit, kd_roots, kd_extra = (np.full(n_sys, np.nan) for _ in range(3))
    vr_worst, kd_worst = np.full((n_sys, len(REGIMES)), np.nan), np.full((n_sys, len(REGIMES)), np.nan)
    kd_scan = np.full((n_sys, len(REGIMES), o.seeds), np.nan)
    vr_scan = None
    for i, name in enumerate(o.systems):
        sys_ = systems.get(name)
        kd[i] = eq35.critical_kd(sys_, p.replace(sigma0=sigma0), "margin")
        kd_routh[i] = eq35.critical_kd(sys_, p.replace(sigma0=sigma0), "routh")
        kd_extra[i] = eq35.extrapolate(sigma0, kd[i])
        kd_limit[i] = float(eq35.critical_kd(sys_, p, "limit"))
        kd_roots[i] = float(eq35.critical_kd(sys_, p, "limit_roots"))
        for j, s0 in enumerate((float(p.sigma0), float(sigma0[-1]))):
            kd_s1[i, j] = eq35.critical_kd(sys_, p.replace(sigma0=s0, sigma1=sigma1), "routh")
        for j, route in enumerate(("margin", "limit")):
            vr_worst[i, j], kd_worst[i, j], vr_scan, kd_scan[i, j] = eq35.worst_case_vr(
                sys_, p, route, lo=o.vr_range[0], hi=o.vr_range[1], seeds=o.seeds)
    at = p.replace(vr=vr_scan)
    kd_units = {"units": "N·s/m"}
    ds = xr.Dataset(
        {"kd_crit": ((SYSTEM, "sigma0"), kd, {**kd_units, "long_name": "critical k_d (eigenvalue margin)",
                                              "description": "lower edge of the stable k_d range under PD at the "
                                                             "params' k_p and v_r, bisection on max Re λ"}),
         "kd_crit_routh": ((SYSTEM, "sigma0"), kd_routh, {**kd_units, "long_name": "critical k_d (Routh–Hurwitz)",
                                                          "description": "as kd_crit, bisection on Routh–Hurwitz"}),
         "kd_extrapolated": ((SYSTEM,), kd_extra, {**kd_units, "long_name": "critical k_d extrapolated to σ0 → ∞",
                                                   "description": "quadratic in 1/σ0 through the last three "
                                                                  "kd_crit, at 1/σ0 = 0"}),
         "kd_limit": ((SYSTEM,), kd_limit, {**kd_units, "long_name": "critical k_d of the σ0 → ∞ limit",
                                            "description": "Routh–Hurwitz on the limit characteristic polynomial "
                                                           "(friction → viscous damping σ2 − N(v_r))"}),
         "kd_limit_roots": ((SYSTEM,), kd_roots, {**kd_units, "long_name": "critical k_d of the limit (roots)",
                                                  "description": "as kd_limit, from the limit polynomial's roots"}),
         "kd_sigma1": ((SYSTEM, "regime", "sigma1"), kd_s1,
                       {**kd_units, "long_name": "critical k_d against σ1",
                        "description": "Routh–Hurwitz; regime sigma0: at the params' σ0, limit: at the largest σ0"}),
         "vr_worst": ((SYSTEM, "regime"), vr_worst, {"units": "m/s", "long_name": "worst-case v_r",
                                                     "description": "v_r where the critical k_d peaks (bounded "
                                                                    "Brent on the model; regime limit: σ0 → ∞)"}),
         "kd_worst": ((SYSTEM, "regime"), kd_worst, {**kd_units, "long_name": "critical k_d at the worst-case v_r"}),
         "kd_scan": ((SYSTEM, "regime", "vr"), kd_scan, {**kd_units, "long_name": "critical k_d against v_r",
                                                         "description": "the scan that brackets the peak"}),
         "eq35_printed": (("vr",), np.asarray(eq35.eq35_printed(at), float),
                          {**kd_units, "long_name": "Eq. 35 as printed: |v|(f_S − f_C)e^{−(v/v_s)²}/v_s² − σ2"}),
         "eq35_derived": (("vr",), np.asarray(eq35.eq35_derived(at), float),
                          {**kd_units, "long_name": "Eq. 35 derived: 2|v|(f_S − f_C)e^{−(v/v_s)²}/v_s² − σ2"})},
        coords={SYSTEM: list(o.systems),
                "sigma0": ("sigma0", sigma0, {"units": "N/m", "long_name": "bristle stiffness σ0"}),
                "sigma1": ("sigma1", sigma1, {"units": "N·s/m", "long_name": "micro-damping σ1"}),
                "regime": ("regime", list(REGIMES), {"long_name": "σ0: the params' value, or the limit σ0 → ∞"}),
                "vr": ("vr", vr_scan, {"units": "m/s", "long_name": "reference velocity v_r"})},
        attrs={"kp": float(p.kp), "vr_params": float(p.vr), "vs": float(p.vs),
               "eq35_printed_at_vr": float(eq35.eq35_printed(p)), "eq35_derived_at_vr": float(eq35.eq35_derived(p)),
               "vr_range": list(o.vr_range)})
    return Result({"eq35": ds})


def _identity(o: Options) -> dict:
    return {"systems": list(o.systems), "sigma0_factors": list(o.sigma0_factors),
            "sigma1_factors": list(o.sigma1_factors), "vr_range": list(o.vr_range), "seeds": o.seeds}


EQ35 = Analysis("eq35", _options, identity=_identity, whole=whole, roles=("eq35",))
