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

from fistage.sections import at_crossings, distinct_counts, upward_crossings

from . import dataset as D

OSCILLATING = 1e-4   # m/s: tail amplitude of ε̇ of a sustained oscillation at v_r = 10 mm/s
SETTLED = 1e-5       # m/s
SECTION_TOL = 1e-3   # × |v_r|: section values closer than this are one point of an orbit (Fig. 24)
CHAOTIC = 0.01       # λ_max/ω_n above this is chaos; limit cycles measure |λ_max/ω_n| < 1e-3 (Fig. 24)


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


def _orbit(stores):
    """Fig. 24 along k_i: (k_i, distinct section points, λ_max/ω_n, the linear (Hopf) k_i values)."""
    panels = stores["fig24"]
    sec = D.role(panels, "poincare").sel(system="beta")
    lyap = D.role(panels, "lyapunov").sel(system="beta")
    lin = D.role(panels, "linear").sel(system="beta")
    tol = SECTION_TOL * abs(float(D.params(sec).vr))
    counts = distinct_counts(sec.section_deps.values, tol, tol)
    up, w = upward_crossings(lin.margin.values)
    hopf = np.exp(at_crossings(np.log(lin.ki.values), np.flatnonzero(up), w))
    return sec.ki.values, counts, lyap.lyapunov_n.values, hopf


def period_runs(stores) -> list[tuple[int, float, float]]:
    """Fig. 24 along k_i: runs of equal counts of distinct section points, (count, first k_i, last k_i)."""
    ki, counts, _, _ = _orbit(stores)
    edges = [0, *(np.flatnonzero(np.diff(counts)) + 1), len(ki)]
    return [(int(counts[a]), float(ki[a]), float(ki[b - 1])) for a, b in zip(edges[:-1], edges[1:])]


def period_changes(stores) -> dict[str, float]:
    """Fig. 24: the first k_i of the runs of 1, 2 and 4 section points that lead into chaos (the last such runs
    before the first λ_max/ω_n > CHAOTIC), and that first chaotic k_i."""
    ki, counts, lam, _ = _orbit(stores)
    chaos = float(ki[np.argmax(lam > CHAOTIC)]) if (lam > CHAOTIC).any() else np.inf
    out = {f"period {m}": np.nan for m in (1, 2, 4)}
    for m, first, _ in period_runs(stores):
        if first < chaos and m in (1, 2, 4):
            out[f"period {m}"] = first
    out["chaos"] = chaos
    return out


def fig24_exponents(stores) -> Verdict:
    ki, counts, lam, _ = _orbit(stores)
    chaos = float(lam[np.argmin(np.abs(np.log(ki / 8e6)))])
    cycle = float(lam[np.argmin(np.abs(np.log(ki / 3e6)))])
    return Verdict(chaos, f"λ_max/ω_n at k_i = 8e6 (at 3e6, on the period-1 cycle: {cycle:.2g})",
                   chaos > CHAOTIC and abs(cycle) < 0.1 * CHAOTIC and counts[np.argmin(np.abs(np.log(ki / 3e6)))] == 1)


def fig24_branches(stores) -> Verdict:
    ki, counts, lam, hopf = _orbit(stores)
    above = ki >= 1.1 * hopf[0] if len(hopf) else np.zeros_like(ki, bool)
    single = bool(above.any()) and counts[np.argmax(above)] == 1
    band = int(counts[lam > CHAOTIC].max()) if (lam > CHAOTIC).any() else 0
    return Verdict(float(band), "most distinct section points where λ_max > 0 (one branch at 1.1 × the Hopf k_i)",
                   single and band > 8)


def fig24_route(stores) -> Verdict:
    f = period_changes(stores)
    return Verdict(f["chaos"], "k_i where chaos (λ_max/ω_n > 0.01) begins, after period 1, 2, 4 "
                   f"(first at {f['period 1']:.3g}, {f['period 2']:.3g}, {f['period 4']:.3g})",
                   bool(f["period 1"] < f["period 2"] < f["period 4"] < f["chaos"]))


def fig25_coexistence(stores) -> Verdict:
    co = D.role(stores["fig25"], "coexistence").sel(system="beta")
    x, y = D.plane(co)
    both = co.coexist.transpose(x, y).values
    stable = co.linear_stable.transpose(x, y).values
    pad = np.pad(stable, 1, mode="edge")
    near = np.zeros_like(stable)                      # a grid neighbour (diagonals too) of the other linear verdict
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            near |= pad[1 + dx: pad.shape[0] - 1 + dx, 1 + dy: pad.shape[1] - 1 + dy] != stable
    n_stable = int((both & stable).sum())
    return Verdict(float(n_stable), "linearly stable grid points where end states coexist (every coexisting point "
                   f"next to the linear boundary: {bool((~both | near).all())})",
                   n_stable >= 1 and bool((~both | near).all()))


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


def cascade_doublings(stores) -> list[float]:
    """Fig. 23: the k_i of every period doubling on branch (a) and its doubled branches at which the branch
    changes stability (a doubling on an already unstable branch cannot show in an orbit diagram)."""
    out = []
    for ds in _branches(stores, "a").values():
        par, stable = str(ds.attrs["parameter"]), ds.stable.values
        for kind, index, value in zip(ds.special_kind.values, ds.special_index.values, ds[f"special_{par}"].values):
            if str(kind) == "period_doubling" and 0 < int(index) < len(stable) and stable[index - 1] != stable[index]:
                out.append(float(value))
    return sorted(set(out))


def doublings_off_splits(doublings, ki, counts, lam) -> tuple[float, list[float]]:
    """How far (in grid steps of the log-spaced ``ki``) each period doubling on the route to chaos lies from
    the nearest change of the orbit diagram's number of distinct section points ``counts``; returns the
    largest distance and the doublings judged: those inside the diagram before its first λ_max/ω_n >
    CHAOTIC (``lam``) and at least a grid step from every other one (the diagram can resolve them). NaN if none."""
    ki, counts, lam = np.asarray(ki, float), np.asarray(counts), np.asarray(lam, float)
    chaos = float(ki[np.argmax(lam > CHAOTIC)]) if (lam > CHAOTIC).any() else np.inf
    step = float(np.median(np.diff(np.log(ki))))
    changes = np.sqrt(ki[:-1] * ki[1:])[np.diff(counts) != 0]
    pds = [x for x in doublings if ki[0] < x < chaos]
    judged = [x for i, x in enumerate(pds) if all(abs(np.log(x / y)) >= step for j, y in enumerate(pds) if j != i)]
    if not judged or not changes.size:
        return np.nan, judged
    return max(float(np.min(np.abs(np.log(x / changes)))) / step for x in judged), judged


def fig23_doublings_split_fig24(stores) -> Verdict:
    ki, counts, lam, _ = _orbit(stores)
    worst, judged = doublings_off_splits(cascade_doublings(stores), ki, counts, lam)
    where = ", ".join(f"{x:.4g}" for x in judged) or "none"
    return Verdict(worst, f"largest distance, in Fig. 24 grid steps, from a period doubling continued in Fig. 23 "
                          f"(k_i = {where}) to a change in the number of section points", bool(worst <= 1.0))

def coexistence_on_subcritical(kp_coexisting, kp_curve, criticality) -> tuple[float, int]:
    """The share of ``kp_coexisting`` (plane-x values of linearly stable points with coexisting end states)
    whose nearest point (in log x) of the stability boundary's Hopf curve (``kp_curve``, with ``criticality``
    +1 subcritical, −1 supercritical) is subcritical; and how many points were judged."""
    x = np.asarray(kp_coexisting, float)
    curve, crit = np.asarray(kp_curve, float), np.asarray(criticality)
    if not x.size or not curve.size:
        return np.nan, int(x.size)
    nearest = np.argmin(np.abs(np.log(x[:, None] / curve[None, :])), axis=1)
    return float(np.mean(crit[nearest] == 1)), int(x.size)


def fig25_coexistence_is_subcritical(stores) -> Verdict:
    co = D.role(stores["fig25"], "coexistence").sel(system="beta")
    hp = D.role(stores["fig25"], "hopf").sel(system="beta")
    xname, yname = D.plane(co)
    both = (co.coexist & co.linear_stable).transpose(xname, yname).values
    xs = np.broadcast_to(co[xname].values[:, None], both.shape)[both]
    onb = hp.hopf_on_boundary.values & np.isfinite(hp.hopf_x.values)
    share, n = coexistence_on_subcritical(xs, hp.hopf_x.values[onb], hp.hopf_criticality.values[onb])
    return Verdict(share, f"share of the {n} linearly stable coexisting points of Fig. 25 beside a subcritical "
                          "(l1 > 0) stretch of the continued Hopf boundary", bool(n >= 1 and share == 1.0))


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
    Claim("Fig. 24: λ_max > 0 at k_i = 8e6 (chaos) and ≈ 0 on the period-1 cycle at k_i = 3e6.", ("fig24",),
          fig24_exponents),
    Claim("Fig. 24: one branch just above the Hopf k_i; more than 8 distinct section points in the chaotic band.",
          ("fig24",), fig24_branches),
    Claim("Fig. 24: the route to chaos along k_i is period doubling: 1, 2, 4 points, then λ_max > 0.", ("fig24",),
          fig24_route),
    Claim("Fig. 25: end states coexist only next to the linear boundary, on its stable side too "
          "(there the linear map is optimistic).", ("fig25",), fig25_coexistence),
    Claim("Figs. 23–24: every period doubling continued on the route to chaos sits where the orbit diagram's "
          "branches split (within one of its grid steps).", ("fig23", "fig24"), fig23_doublings_split_fig24),
    Claim("Figs. 22 and 25: a linearly stable point has a coexisting hunting cycle only beside a subcritical "
          "stretch of the Hopf boundary (l1 > 0) — the normal form predicts where the linear map is optimistic.",
          ("fig25",), fig25_coexistence_is_subcritical),
]


# -- robust design (Figs. 27–28, beyond the paper): a self-contained block -------------------------------

def _robust_panels(stores):
    return [(name, ds.sel(system=s), s) for name, ds in stores["fig27"].items() for s in ds.system.values]


def fig27_robust_inside_nominal(stores) -> Verdict:
    bad = 0
    for _, sub, _ in _robust_panels(stores):
        bad += int((sub.margin_worst < sub.margin - 1e-9).sum()) + int((sub.stable_robust & ~sub.stable).sum())
    return Verdict(float(bad), "grid points where the worst case is better than the nominal point or robustly "
                               "stable but nominally unstable (the nominal point lies in the set)", bad == 0)


def fig27_robust_smaller_for_beta(stores) -> Verdict:
    ratios = [float(sub.stable_robust.mean()) / float(sub.stable.mean())
              for _, sub, s in _robust_panels(stores) if s == "beta" and float(sub.stable.mean()) > 0]
    return Verdict(max(ratios), "robust over nominal stable share, β, largest of the kp–kd and kp–ki planes",
                   bool(ratios) and max(ratios) < 1)


def fig27_worst_velocity_inside(stores) -> Verdict:
    """Where the robust verdict differs from the nominal one, the worst v_r sits inside the range near v_s/√2."""
    near, total = 0, 0
    for _, sub, _ in _robust_panels(stores):
        differ = (sub.stable & ~sub.stable_robust).values
        ratio = (sub.worst_vr / (sub.worst_vs / np.sqrt(2.0))).values[differ]
        near += int(((ratio > 0.8) & (ratio < 1.25)).sum())
        total += int(differ.sum())
    share = near / max(total, 1)
    return Verdict(share, f"share of the {total} points stable nominally but not robustly whose worst v_r is within "
                          "0.8–1.25 × v_s/√2 (inside the 2–50 mm/s range)", total > 0 and share > 0.9)


def fig28_fi_scalings_help(stores) -> Verdict:
    ds = stores["fig28"]["pareto"]
    gain = float(ds.margin_worst.sel(front="beta").min() - ds.margin_worst.sel(front="beta_fi").min())
    return Verdict(gain, "best least worst-case margin of β, gains alone minus gains with υk, υc free (1/s)",
                   gain >= 0)


def fig28_bandwidth_costs_margin(stores) -> Verdict:
    ds = stores["fig28"]["pareto"]
    costs = [float(ds.margin_worst.sel(front=f).isel(point=-1) - ds.margin_worst.sel(front=f).min())
             for f in ds.front.values]
    return Verdict(min(costs), "least, over the fronts, of the margin lost from the front's best to its largest "
                               "bandwidth (1/s)", min(costs) > 0)


CLAIMS += [
    Claim("Fig. 27: the gains stable for every member of the uncertainty set are stable at the nominal point, "
          "and their worst-case margin is never better than the nominal one.", ("fig27",),
          fig27_robust_inside_nominal),
    Claim("Fig. 27: over the identified friction and v_r = 2–50 mm/s, β's robustly stable region is smaller "
          "than its nominal one in both planes.", ("fig27",), fig27_robust_smaller_for_beta),
    Claim("Fig. 27: where robustness changes the verdict, the worst reference velocity lies inside the range, "
          "near v_s/√2.", ("fig27",), fig27_worst_velocity_inside),
    Claim("Fig. 28: freeing the FI scalings υk, υc never loses worst-case margin for β.", ("fig28",),
          fig28_fi_scalings_help),
    Claim("Fig. 28: past the front's best margin, bandwidth costs worst-case margin (every front).", ("fig28",),
          fig28_bandwidth_costs_margin),
]
