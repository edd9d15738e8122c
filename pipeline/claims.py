"""The paper's checkable claims (FIGURES.md), each evaluated from stored datasets.

A claim names the figures whose stores it reads and an evaluation that maps
those stores (figure → panel → dataset) to a :class:`Verdict`: the evidence
as a number, what that number is, and whether the claim holds. Nothing here
computes physics; it reads what the compute stage stored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import dataset as D

OSCILLATING = 1e-4   # m/s: tail amplitude of ε̇ of a sustained oscillation at v_r = 10 mm/s
SETTLED = 1e-5       # m/s


@dataclass(frozen=True)
class Verdict:
    evidence: float
    meaning: str
    holds: bool


@dataclass(frozen=True)
class Claim:
    text: str
    figures: tuple[str, ...]
    evaluate: Callable[..., Verdict]


def _fraction(ds, system, var="stable"):
    return float(ds[var].sel(system=system).mean())


def fi_shrinks_pd(stores) -> Verdict:
    ds = stores["fig03"]["main"]
    ratio = _fraction(ds, "beta") / _fraction(ds, "alpha")
    return Verdict(ratio, "stable share of the kp–kd grid, β over α (PD)", ratio < 1)


def fi_shrinks_pid(stores) -> Verdict:
    ratios = [float((ds.stability_class.sel(system="beta") == 0).mean())
              / float((ds.stability_class.sel(system="alpha") == 0).mean()) for ds in stores["fig05"].values()]
    return Verdict(max(ratios), "stable share, β over α, worst of the kp–ki and kd–ki planes (PID)", max(ratios) < 1)


def alpha_worst_case_vr(stores) -> Verdict:
    ds = stores["fig04"]["main"].sel(system="alpha")
    vs = float(D.params(ds).vs)
    need = []
    for i in range(ds.sizes["vr"]):
        b = ds.isel(vr=i)
        y = b.boundary_y.where(b.boundary_x < 10 * float(b.kp.min())).values
        need.append(np.nanmax(y) if np.isfinite(y).any() else -np.inf)
    worst = float(ds.vr.values[int(np.argmax(need))])
    return Verdict(1e3 * worst, "v_r (mm/s) at which α needs the largest k_d (low k_p)",
                   bool(np.isclose(worst, vs / np.sqrt(2), rtol=1e-6)))


def alpha_isolated_criterion(stores) -> Verdict:
    agree, total = 0, 0
    for ds in stores["fig05"].values():
        p = D.params(ds)
        a = ds.sel(system="alpha")
        kp = a.kp if "kp" in a.dims else p.kp
        kd = a.kd if "kd" in a.dims else p.kd
        lhs, rhs = kp * (kd + p.sigma2), p.m_alpha * a.ki
        clear = (abs(lhs - rhs) > 1e-6 * rhs).transpose(*a.stable_isolated.dims).values
        crit = (lhs > rhs).transpose(*a.stable_isolated.dims).values
        agree += int((a.stable_isolated.values == crit)[clear].sum())
        total += int(clear.sum())
    share = agree / total
    return Verdict(share, "share of grid points where α isolated is stable exactly when kp(kd+σ2) > m_α·ki",
                   share == 1.0)


def beta_usu_transition(stores) -> Verdict:
    changes = []
    ends_unstable = True
    for ds in stores["fig08"].values():
        s = ds.stable.sel(system="beta").values
        changes.append(int(np.count_nonzero(np.diff(s.astype(int)))))
        ends_unstable &= (not s[0]) and (not s[-1])
    return Verdict(float(max(changes)), "stability changes of β along kp and along kd (each should be 2)",
                   all(c == 2 for c in changes) and ends_unstable)


def fi_stiffness_damping_widen(stores) -> Verdict:
    ok, gains = True, []
    for name, ds in stores["fig09"].items():
        frac = ds.stable.sel(system="beta").mean(["kp", "kd"]).values
        ok &= bool(np.all(np.diff(frac) >= 0))
        gains.append(frac[-1] / max(frac[1], 1e-12))
    return Verdict(min(gains), "stable share at the largest υ over that at υ = 1 (smaller of υk, υc)",
                   ok and min(gains) > 1)


def fig13_cases(stores) -> Verdict:
    ds = stores["fig13"]["main"]
    st = {s: ds.status.sel(system=s).values for s in ("alpha", "beta")}
    amp = {s: ds.amp_deps.sel(system=s).values for s in ("alpha", "beta")}
    moving = {s: (amp[s] > OSCILLATING) | (st[s] != 0) for s in amp}
    holds = (moving["alpha"][1] and moving["beta"][1] and moving["alpha"][2] and moving["beta"][2]
             and not moving["alpha"][3] and moving["beta"][3] and st["alpha"][1] == 1 and st["beta"][1] == 0)
    return Verdict(float(amp["beta"][1]), "tail amplitude of ε̇ of β in case (2) (m/s), bounded while α runs away",
                   bool(holds))


def fig14_only_ut_half(stores) -> Verdict:
    ds = stores["fig14"]["masses"]
    amp = ds.amp_deps.sel(system="beta").values
    settled = [D.case_params(ds, int(i)) for i in np.flatnonzero(amp < SETTLED)]
    return Verdict(float(len(settled)), "number of mass scalings that settle (only υt = 0.5 should)",
                   settled == [{"ut": 0.5, "ub": 1.0}])


def fig15_cycle_ratio(stores) -> Verdict:
    p = stores["fig15"]
    a = float(p["p1"].amp_deps.sel(system="alpha").isel(case=0))
    b = float(p["p2"].amp_deps.sel(system="beta").isel(case=0))
    return Verdict(b / a, "limit-cycle amplitude of ε̇, β (2) over α (1)", b / a < 0.2)


def fig15_chaos(stores) -> Verdict:
    p = stores["fig20"]

    def spread(ds):
        sub = ds.sel(system="beta").isel(case=0)
        x = sub.section_eps.values[: int(sub.n_crossings)]
        return float(np.ptp(x) / np.mean(np.abs(x)))

    ratio = spread(p["chaos"]) / max(spread(p["cycle"]), 1e-300)
    return Verdict(ratio, "spread of the Poincaré section of case (3) over that of the limit cycle (4)", ratio > 100)


def fig12_agreement(stores) -> Verdict:
    sim = D.role(stores["fig12"], "map")
    good, total = 0, 0
    for name in sim.system.values:
        s = sim.sel(system=name)
        stable = s.linear_stable.values          # the linear verdict stored at the map's own points
        moving = (s.amp_deps.values > OSCILLATING) | (s.status.values != 0)
        good += int((moving[~stable]).sum())
        total += int((~stable).sum())
    share = good / max(total, 1)
    return Verdict(share, "share of linearly unstable map points that oscillate or run away in simulation",
                   share == 1.0)


def _branches(stores, panel=None):
    """The stored limit-cycle branches of Fig. 23 (of one panel: it and its doubled branches)."""
    return {name: ds for name, ds in stores["fig23"].items() if ds.attrs.get(D.ROLE) == "cycles"
            and (panel is None or name.split("-pd")[0] == panel)}


def fig23_trivial_multiplier(stores) -> Verdict:
    worst = 0.0
    for ds in _branches(stores).values():
        smooth = ~ds.sticking.values                  # before the onset of sticking: a smooth vector field
        if smooth.any():
            worst = max(worst, float(ds.trivial_error.values[smooth].max()))
    return Verdict(worst, "largest |trivial Floquet multiplier − 1| over the branch points before sticking",
                   worst < 1e-6)


def fig23_starts_at_hopf(stores) -> Verdict:
    worst = 0.0
    for name, ds in _branches(stores).items():
        if "-pd" in name:
            continue
        kinds = list(ds.special_kind.values)
        if kinds[0] != "hopf":
            return Verdict(np.nan, f"branch {name} does not start at a Hopf point", False)
        omega = float(ds.special_multiplier_imag.values[0])           # the eigenvalue iω there
        par = str(ds.attrs["parameter"])
        gap = abs(float(ds[par].values[0]) / float(ds[f"special_{par}"].values[0]) - 1)
        period = abs(float(ds.period.values[0]) * omega / (2 * np.pi) - 1)
        small = float(ds.amp_deps.values[0]) / float(ds.amp_deps.values.max())
        worst = max(worst, gap, period, small)
    return Verdict(worst, "largest of: first orbit's parameter and period (× ω/2π) off the Hopf point (relative), "
                          "its amplitude over the branch's largest", worst < 0.05)


def fig23_period_doubling_below_chaos(stores) -> Verdict:
    pds = [float(v) for ds in _branches(stores, "a").values()
           for v, k in zip(ds[f"special_{ds.attrs['parameter']}"].values, ds.special_kind.values)
           if k == "period_doubling"]
    lowest = min(pds) if pds else np.nan
    return Verdict(lowest, "lowest k_i of a period doubling on branch (a) (N/(m·s))", bool(pds) and lowest < 8e6)


CLAIMS = [
    Claim("Adding the FI shrinks the stable PD gain region (Fig. 3).", ("fig03",), fi_shrinks_pd),
    Claim("Adding the FI shrinks the stable PID gain region (Fig. 5).", ("fig05",), fi_shrinks_pid),
    Claim("α under PD: the worst-case v_r is v_s/√2, not v_s (Fig. 4, Eq. 35).", ("fig04",), alpha_worst_case_vr),
    Claim("In the isolated limit α under PID is stable iff kp(kd + σ2) > m_α·ki (Fig. 5).", ("fig05",),
          alpha_isolated_criterion),
    Claim("β shows an unstable–stable–unstable transition along kp and along kd (Fig. 8).", ("fig08",),
          beta_usu_transition),
    Claim("Larger kfi or cfi widens the stable gain range (Fig. 9).", ("fig09",), fi_stiffness_damping_widen),
    Claim("Fig. 13: (2) and (3) unstable for both systems, (4) for β only; α in (2) runs away, β stays bounded.",
          ("fig13",), fig13_cases),
    Claim("Fig. 14 (υt, υb cases): only υt = 0.5 is stable.", ("fig14",), fig14_only_ut_half),
    Claim("Fig. 15: β's limit cycle in (2) is much smaller than α's in (1).", ("fig15",), fig15_cycle_ratio),
    Claim("Fig. 15 (3) is chaotic (Poincaré section, Fig. 20).", ("fig20",), fig15_chaos),
    Claim("The linear boundary and the simulated amplitude map agree (Fig. 12).", ("fig12",), fig12_agreement),
    Claim("Fig. 23: the trivial Floquet multiplier of every stored cycle is 1 within 1e-6 (before sticking).",
          ("fig23",), fig23_trivial_multiplier),
    Claim("Fig. 23: each limit-cycle branch starts at the equilibrium's Hopf point (period 2π/ω, amplitude → 0).",
          ("fig23",), fig23_starts_at_hopf),
    Claim("Fig. 23: along k_i the cycle period-doubles below k_i = 8e6, the chaotic case of Fig. 15 (3).",
          ("fig23",), fig23_period_doubling_below_chaos),
]


def fig22_curves_match_boundary(stores) -> Verdict:
    worst = 0.0
    for ds in stores["fig22"].values():
        d = ds.boundary_hopf_distance.values
        worst = max(worst, float(np.nanmax(np.where(np.isnan(d), 0.0, d))))
    return Verdict(worst, "largest relative distance of a refined grid-boundary vertex from the continued Hopf curve",
                   worst <= 1e-6)


#: Fig. 22's panels at the default v_r (10 mm/s) and its v_r rows (β, PD, Fig. 4's plane)
FIG22_DEFAULT, FIG22_VR = ("kp_kd", "kp_ki"), ("vr5", "vr20")


def fig22_boundary_supercritical(stores) -> Verdict:
    sub, total = 0, 0
    for name in FIG22_DEFAULT:
        ds = stores["fig22"][name]
        onb = ds.hopf_on_boundary.values
        sub += int(((ds.hopf_criticality.values == 1) & onb).sum())
        total += int((onb & (ds.hopf_criticality.values != 0)).sum())
    return Verdict(float(sub), f"Hopf points on the stability boundary with l1 > 0 (of {total})",
                   total > 0 and sub == 0)


def fig22_subcritical_stretches(stores) -> Verdict:
    """β under PD at v_r = 5 and 20 mm/s: boundary points with l1 > 0 exist, and every sign change of l1
    between consecutive points of a curve is bracketed by a located generalized Hopf point."""
    n_sub, unmatched, changes = 0, 0, 0
    for name in FIG22_VR:
        sub = stores["fig22"][name].sel(system="beta")
        gh = sub.special_kind.attrs["flag_meanings"].split().index("generalized_hopf")
        meaning = dict(zip(sub.hopf_criticality.attrs["flag_meanings"].split(),
                           sub.hopf_criticality.attrs["flag_values"]))
        crit, onb, idx = (sub[v].values for v in ("hopf_criticality", "hopf_on_boundary", "hopf_curve_index"))
        x, y = sub.hopf_x.values, sub.hopf_y.values
        kind = sub.special_kind.values
        gx, gy = sub.special_x.values[kind == gh], sub.special_y.values[kind == gh]
        n_sub += int(((crit == meaning["subcritical"]) & onb).sum())
        flips = np.flatnonzero((idx[:-1] >= 0) & (idx[:-1] == idx[1:]) & (crit[:-1] * crit[1:] == -1))
        for i in flips:
            changes += 1
            inside = ((gx >= min(x[i], x[i + 1]) * (1 - 1e-9)) & (gx <= max(x[i], x[i + 1]) * (1 + 1e-9))
                      & (gy >= min(y[i], y[i + 1]) * (1 - 1e-9)) & (gy <= max(y[i], y[i + 1]) * (1 + 1e-9)))
            unmatched += int(not inside.any())
    return Verdict(float(n_sub), f"boundary points with l1 > 0 at v_r = 5 and 20 mm/s (β, PD); {changes} sign "
                                 f"changes of l1 along the curves, {unmatched} without a generalized Hopf point "
                                 "between their two points", n_sub > 0 and changes > 0 and unmatched == 0)


CLAIMS += [
    Claim("Fig. 22: the continued Hopf curves pass through every refined grid-boundary vertex to 1e-6 relative.",
          ("fig22",), fig22_curves_match_boundary),
    Claim("Fig. 22: at the default parameters the stability boundary of Figs. 3 and 5's planes is supercritical "
          "everywhere (l1 < 0): no linearly stable point there coexists with a large cycle born at the boundary.",
          ("fig22",), fig22_boundary_supercritical),
    Claim("Fig. 22: for β under PD at v_r = 5 and 20 mm/s part of the stability boundary is subcritical (l1 > 0): "
          "there the linear map is optimistic; l1 changes sign only at located generalized Hopf points.",
          ("fig22",), fig22_subcritical_stretches),
]
