"""The paper's checkable claims (FIGURES.md), each evaluated from stored datasets.

A claim names the figures whose stores it reads and an evaluation that maps
those stores (figure → panel → dataset) to a :class:`Verdict`: the evidence
as a number, what that number is, the threshold it is held to, and whether
the claim holds. Every threshold is a named constant of this module; the
tests call these same functions on the coarse datasets they build
(tests/test_claims.py flips one stored value per claim and sees it fail).

The claims read what the compute stage stored. Where a claim needs a
reference the store cannot hold (the full system's eigenvalues far above
the Stribeck velocity, to judge the stored isolated limit; the slowest
linear mode at Fig. 12's map points, to know which stable points must have
settled by the tail), it is computed from the model by a route other than
the one that made the stored numbers, and the meaning says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import xarray as xr
from scipy.stats import spearmanr

from fistage import integrator, robust, stability, systems
from fistage.params import Params
from fistage.sections import at_crossings, distinct_counts, upward_crossings

from . import dataset as D
from .analyses import cycles as cycle_store

# -- thresholds: every number a claim is held to ----------------------------------------------------
OSCILLATING = 1e-4   # m/s: tail amplitude of ε̇ of a sustained oscillation at v_r = 10 mm/s
SETTLED = 1e-5       # m/s: tail amplitude of ε̇ of a run that has settled
DECAYING = 0.5       # late over early peak-to-peak of ε̇ in the tail below this: still decaying, not sustained
STICKING = 1e-4      # m/s: the sliding velocity comes this close to zero (or reverses) in a stick-slip cycle
                     # (solver.stick_velocity); a smooth oscillation keeps it away from zero
DECAYED = 10.0       # a linearly stable map point must have settled once its slowest mode decayed by e^-10
SECTION_TOL = 1e-3   # × |v_r|: section values closer than this are one point of an orbit (Fig. 24)
CHAOTIC = 0.01       # λ_max/ω_n above this is chaos; limit cycles measure |λ_max/ω_n| < 1e-3 (Fig. 24)
CYCLE_RATIO = 0.2    # "much smaller": β's limit-cycle amplitude below this fraction of α's (Fig. 15)
CHAOS_SPREAD = 100   # Poincaré spread of the chaotic case over that of the limit cycle (Fig. 20)
WORST_VR_RTOL = 0.1  # the interpolated worst-case v_r within 10 % of v_s/√2 (v_s is 41 % further away)
ISOLATED_CLEAR = 0.01    # grid points within 1 % of kp(kd + σ2) = m_α·ki are not judged (the boundary itself)
ISOLATED_VR = 5.0        # × v_s: the full system is evaluated here, where ρ_f ≈ 1e-11 (Eq. 36: ρ_f → 0)
HARDLY = 0.05        # "hardly moves": at most 5 % of the kp–kd grid changes verdict from ki = 0 to the default ki
SHIFT = 0.1          # decades: the stable region's centre (in log kp, log kd) moves at least this far (Fig. 6)
SMALL_KI_AGREE = 0.95    # C1: at Fig. 6's smallest ki > 0, the PID verdict is the PD one on ≥ 95 % of the grid
SATURATED = 0.1      # σ0: the verdict changes on the last σ0 step less than 10 % of the most it changes on one step
SIGNIFICANT = 2.0    # "significantly widens": the stable share changes by at least this factor over the family
PID_NARROWS = 0.5    # PID keeps at most half the υt–υb share of the nearly-PD lowest ki (Fig. 10 against Fig. 11)
SAME_PATTERN = 0.8   # C1: rank correlation of α's and β's stable shares along each family of Figs. 4 and 6
RELIABLE = 0.95      # C3: linear verdict and simulation agree at ≥ 95 % of the judged points of Figs. 12–14
RECOVERED = 0.05     # Figs. 18–19: every estimate within 5 % of the value that generated the data
MONOTONE_SLACK = 1e-3    # a trend's step may go the other way by 0.1 % of the plane: a few boundary cells (one
                         # grid line of a 161-point axis is 0.6 %); Fig. 11 gains 3 of 25 921 from ki = 1e4 to 1e5


@dataclass(frozen=True)
class Threshold:
    """What the evidence must satisfy: ``op`` one of ``<``, ``<=``, ``>``, ``>=``, ``==``, ``in`` (a closed
    interval ``[value, high]``)."""

    op: str
    value: float
    high: float | None = None

    def test(self, x: float) -> bool:
        x = float(x)
        if not np.isfinite(x):
            return False
        return {"<": x < self.value, "<=": x <= self.value, ">": x > self.value, ">=": x >= self.value,
                "==": x == self.value, "in": self.high is not None and self.value <= x <= self.high}[self.op]

    def __str__(self) -> str:
        if self.op == "in":
            return f"in [{self.value:.4g}, {self.high:.4g}]"
        return f"{self.op} {self.value:.4g}"


def below(v):
    return Threshold("<", v)


def at_most(v):
    return Threshold("<=", v)


def above(v):
    return Threshold(">", v)


def at_least(v):
    return Threshold(">=", v)


def equal(v):
    return Threshold("==", v)


def within(lo, hi):
    return Threshold("in", lo, hi)


@dataclass(frozen=True)
class Verdict:
    evidence: float
    meaning: str
    holds: bool
    threshold: str = ""


def judge(evidence: float, meaning: str, threshold: Threshold, *conditions: tuple[bool, str]) -> Verdict:
    """The verdict: the evidence meets the threshold and every ``(condition, what it says)`` holds; the
    conditions that do not hold are named in the meaning."""
    failed = [text for ok, text in conditions if not ok]
    if failed:
        meaning = f"{meaning}; not met: {'; '.join(failed)}"
    return Verdict(float(evidence), meaning, bool(threshold.test(evidence)) and not failed, str(threshold))


@dataclass(frozen=True)
class Claim:
    text: str
    figures: tuple[str, ...]
    evaluate: Callable[..., Verdict]

    @property
    def name(self) -> str:
        return self.evaluate.__name__


# -- reading helpers ---------------------------------------------------------------------------------

def _fraction(ds, system, var="stable"):
    return float(ds[var].sel(system=system).mean())


def family_shares(ds: xr.Dataset, system: str = "beta") -> tuple[np.ndarray, np.ndarray]:
    """A family panel's family values and the stable share of its plane at each (one family dimension)."""
    fam = D.families(ds)
    if len(fam) != 1:
        raise ValueError(f"panel {ds.attrs.get(D.PANEL)!r} has families {fam}, expected one")
    x, y = D.plane(ds)
    return ds[fam[0]].values, ds.stable.sel(system=system).mean([x, y]).values


def _monotone(values, sign: int) -> bool:
    """Non-decreasing (sign +1) or non-increasing (−1) stable shares, up to MONOTONE_SLACK per step."""
    return bool(np.all(sign * np.diff(np.asarray(values, float)) >= -MONOTONE_SLACK))


def _trend(values, sign: int):
    """(last over first stable share (∞ from 0), monotone in the stated direction)."""
    v = np.asarray(values, float)
    lo, hi = (v[0], v[-1]) if sign > 0 else (v[-1], v[0])
    return (hi / lo if lo > 0 else (np.inf if hi > 0 else 1.0)), _monotone(v, sign)


def _grid_params(ds: xr.Dataset, like: xr.DataArray) -> Params:
    """The parameters at every point of ``like`` (a variable of ``ds`` after selecting the system): the
    panel's parameters with each of its grid coordinates broadcast to ``like``'s shape."""
    p = D.params(ds)
    values = {k: xr.broadcast(like[k], like)[0].transpose(*like.dims).values
              for k in like.coords if k in p.as_dict() and like[k].ndim > 0}
    return p.replace(**values)


def _sliding_velocity(ds: xr.Dataset, system: str, case: int) -> np.ndarray:
    """The friction's sliding velocity v over a trajectory's tail (Eq. 14: ε̇ + v_r for α, ε̇_b + v_r for β)."""
    sub = ds.sel(system=system).isel(case=case)
    tail = ds[D.TN].values >= D.tail_start(ds)
    x = sub[f"x_{systems.get(system).velocity_state()}"].values[tail]
    return x + float(D.params(ds).vr)


def _late_over_early(ds: xr.Dataset, system: str, case: int) -> float:
    """Peak-to-peak of ε̇ over the last tenth of the run over that at 50–60 % of it: ≈ 1 sustained, ≪ 1 decaying."""
    x = ds.x_deps.sel(system=system).isel(case=case).values
    tn = ds[D.TN].values
    early, late = (tn > 0.5 * tn[-1]) & (tn < 0.6 * tn[-1]), tn > 0.9 * tn[-1]
    e = np.ptp(x[early]) if np.isfinite(x[early]).all() else np.nan
    return float(np.ptp(x[late]) / e) if e and np.isfinite(x[late]).all() else np.nan


def run_outcome(ds: xr.Dataset, system: str, case: int) -> str:
    """What one stored trajectory did: ``runaway`` (did not finish), ``settled`` (tail amplitude of ε̇
    below SETTLED, or still decaying: late/early below DECAYING), ``oscillating`` (amplitude above
    OSCILLATING and not decaying), or ``undecided``."""
    sub = ds.sel(system=system).isel(case=case)
    if int(sub.status) != integrator.FINISHED:
        return "runaway"
    amp, ratio = float(sub.amp_deps), _late_over_early(ds, system, case)
    if amp < SETTLED or ratio < DECAYING:
        return "settled"
    if amp > OSCILLATING:
        return "oscillating"
    return "undecided"


def linear_agrees(ds: xr.Dataset, system: str, case: int) -> bool:
    """The stored linear verdict predicts the run: stable settles, unstable oscillates or runs away."""
    out = run_outcome(ds, system, case)
    return out == "settled" if bool(ds.linear_stable.sel(system=system).isel(case=case)) else \
        out in ("oscillating", "runaway")


# -- Figs. 3–5: the friction isolator and the isolated limit --------------------------------------------

def fi_shrinks_pd(stores) -> Verdict:
    ds = stores["fig03"]["main"]
    a, b = _fraction(ds, "alpha"), _fraction(ds, "beta")
    return judge(b / a if a > 0 else np.nan, "stable share of the kp–kd grid, β over α (PD)", below(1.0),
                 (b > 0, "β keeps a stable region"))


def fi_shrinks_pid(stores) -> Verdict:
    ratios = [float((ds.stability_class.sel(system="beta") == 0).mean())
              / float((ds.stability_class.sel(system="alpha") == 0).mean()) for ds in stores["fig05"].values()]
    return judge(max(ratios), "stable share, β over α, worst of the kp–ki and kd–ki planes (PID)", below(1.0))


def kd_needed(ds: xr.Dataset, system: str) -> np.ndarray:
    """Fig. 4: per v_r of the family, the largest k_d on the refined PD boundary at low k_p (below 10 × the
    grid's smallest): the damping the system needs (−∞ where the boundary does not reach low k_p)."""
    sub = ds.sel(system=system)
    need = []
    for i in range(sub.sizes["vr"]):
        b = sub.isel(vr=i)
        y = b.boundary_y.where(b.boundary_x < 10 * float(b.kp.min())).values
        need.append(np.nanmax(y) if np.isfinite(y).any() else -np.inf)
    return np.array(need)


def parabola_peak(x, y) -> tuple[float, float, float]:
    """The peak of a sampled curve: the vertex of the parabola through its largest sample and the two
    beside it, and the bracket (those two neighbours' x). NaN if the largest sample is at an end or the
    three do not make a maximum."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    i = int(np.argmax(y))
    if i == 0 or i == len(x) - 1 or not np.isfinite(y[i - 1: i + 2]).all():
        return np.nan, np.nan, np.nan
    c = np.polyfit(x[i - 1: i + 2], y[i - 1: i + 2], 2)
    lo, hi = float(x[i - 1]), float(x[i + 1])
    vertex = -c[1] / (2 * c[0]) if c[0] < 0 else np.nan
    return (float(vertex) if lo <= vertex <= hi else np.nan), lo, hi


def alpha_worst_case_vr(stores) -> Verdict:
    ds = stores["fig04"]["main"]
    p = D.params(ds)
    target = p.vs / np.sqrt(2)
    peak, lo, hi = parabola_peak(ds.vr.values, kd_needed(ds, "alpha"))
    return judge(1e3 * peak, f"v_r (mm/s) at which α needs the largest k_d at low k_p (σ0 = {p.sigma0:.3g}): the "
                             f"vertex of the parabola through the family's top three, bracket {1e3 * lo:.4g}–"
                             f"{1e3 * hi:.4g} mm/s (width {1e3 * (hi - lo):.3g}); v_s/√2 = {1e3 * target:.4g}, "
                             f"v_s = {1e3 * p.vs:.4g} mm/s",
                 within(1e3 * target * (1 - WORST_VR_RTOL), 1e3 * target * (1 + WORST_VR_RTOL)))


def fig04_beta_narrower(stores) -> Verdict:
    ds = stores["fig04"]["main"]
    x, y = D.plane(ds)
    a = ds.stable.sel(system="alpha").mean([x, y]).values
    b = ds.stable.sel(system="beta").mean([x, y]).values
    judged = a < 1.0
    worst = float(np.max(b[judged] / a[judged])) if judged.any() else np.nan
    return judge(worst, f"largest stable share of β over α along the v_r family (the {int(judged.sum())} v_r at "
                        "which α is not stable on the whole grid)", below(1.0))


def alpha_isolated_criterion(stores) -> Verdict:
    agree = total = printed = 0
    n_stable = n_unstable = 0
    for ds in stores["fig05"].values():
        flag = ds.stable_isolated.sel(system="alpha")
        q = _grid_params(ds, flag)
        lhs, rhs = q.kp * (q.kd + q.sigma2), q.m_alpha * q.ki
        clear = np.abs(lhs - rhs) > ISOLATED_CLEAR * rhs
        stored = flag.values
        far = stability.margin(systems.ALPHA, q.replace(vr=ISOLATED_VR * q.vs)) < 0   # the whole 4-state Jacobian
        ok = (stored == (lhs > rhs)) & (stored == far)
        agree += int(ok[clear].sum())
        total += int(clear.sum())
        printed += int(((q.kp * (q.kd + q.sigma2) > q.ki) != stored)[clear].sum())
        n_stable += int((stored & clear).sum())
        n_unstable += int((~stored & clear).sum())
    share = agree / total if total else np.nan
    return judge(share, "share of the Fig. 5 grid points (off the criterion's own boundary by > 1 %) where three "
                        "verdicts agree: the stored isolated limit, kp(kd + σ2) > m_α·ki (Routh–Hurwitz on "
                        f"m_α s³ + (kd + σ2) s² + kp s + ki), and the full α eigenvalues at v_r = {ISOLATED_VR:g} v_s "
                        f"(ρ_f → 0); the criterion as printed, without m_α, disagrees at {printed} of {total}",
                 equal(1.0), (n_stable > 0 and n_unstable > 0, "both verdicts among the judged points"))


# -- Figs. 6–11: gains, friction and design parameters ------------------------------------------------

def _region_centre(mask: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    gx, gy = np.meshgrid(np.log10(x), np.log10(y), indexing="ij")
    return np.array([gx[mask].mean(), gy[mask].mean()]) if mask.any() else np.full(2, np.nan)


def _ki_family(stores):
    ds = stores["fig06"]["main"]
    x, y = D.plane(ds)
    return ds, x, y, {s: ds.stable.sel(system=s).transpose("ki", x, y).values for s in ds.system.values}


def fig06_ki_shrinks(stores) -> Verdict:
    ds, x, y, flags = _ki_family(stores)
    ratios, monotone = [], True
    for s, f in flags.items():
        share = f.mean(axis=(1, 2))
        ratios.append(share[-1] / share[0] if share[0] > 0 else np.nan)
        monotone &= _monotone(share, -1)
    return judge(max(ratios), f"stable share at the largest ki ({float(ds.ki[-1]):.3g}) over that at ki = 0, "
                              "larger of α and β", below(1.0),
                 (float(ds.ki[0]) == 0.0, "the family starts at ki = 0"),
                 (monotone, "the share never grows with ki"))


def fig06_ki_shifts_centre(stores) -> Verdict:
    ds, x, y, flags = _ki_family(stores)
    shifts, outside = {}, {}
    for s, f in flags.items():
        shifts[s] = float(np.hypot(*(_region_centre(f[-1], ds[x].values, ds[y].values)
                                     - _region_centre(f[0], ds[x].values, ds[y].values))))
        outside[s] = float((f[-1] & ~f[0]).sum() / max(f[-1].sum(), 1))
    return judge(min(shifts.values()), "decades the centre of the stable kp–kd region (in log kp, log kd) moves from "
                                       f"ki = 0 to ki = {float(ds.ki[-1]):.3g}, smaller of α and β; share of that "
                                       "region unstable under PD: "
                                       + ", ".join(f"{s} {v:.2f}" for s, v in outside.items()),
                 at_least(SHIFT))


def _default_ki_change(stores, system) -> Verdict:
    ds, x, y, flags = _ki_family(stores)
    default = float(D.params(ds).ki)
    i = int(np.argmin(np.abs(ds.ki.values - default)))
    f = flags[system]
    diff = f[i] != f[0]
    q = _grid_params(ds, ds.stable.sel(system=system, ki=ds.ki[i]).transpose(x, y))
    corner = (q.kp * (q.kd + q.sigma2) < q.m_alpha * q.ki) if system == "alpha" else np.zeros_like(diff)
    where = (f"; {int((diff & corner).sum())} of the {int(diff.sum())} changed points lie where kp(kd + σ2) < "
             "m_α·ki, the isolated criterion's corner" if system == "alpha" else "")
    return judge(float(diff.mean()), f"share of the kp–kd grid whose verdict differs between ki = 0 and the default "
                                     f"ki = {float(ds.ki[i]):.3g} ({system}){where}", at_most(HARDLY),
                 (float(ds.ki[0]) == 0.0 and ds.ki.values[i] == default, "the family holds ki = 0 and the default ki"))


def fig06_default_ki_hardly_moves_alpha(stores) -> Verdict:
    return _default_ki_change(stores, "alpha")


def fig06_default_ki_hardly_moves_beta(stores) -> Verdict:
    return _default_ki_change(stores, "beta")


def c1_pid_decided_by_pd(stores) -> Verdict:
    ds, x, y, flags = _ki_family(stores)
    same = {s: float((f[1] == f[0]).mean()) for s, f in flags.items()}
    return judge(min(same.values()), f"share of the kp–kd grid with the same verdict at ki = 0 (PD) and at the "
                                     f"smallest ki > 0 of Fig. 6 ({float(ds.ki[1]):.3g}), smaller of α and β",
                 at_least(SMALL_KI_AGREE), (float(ds.ki[0]) == 0.0, "the family starts at ki = 0"))


def c1_same_patterns(stores) -> Verdict:
    ds = stores["fig04"]["main"]
    x, y = D.plane(ds)
    a = ds.stable.sel(system="alpha").mean([x, y]).values
    b = ds.stable.sel(system="beta").mean([x, y]).values
    rho = float(spearmanr(a, b).statistic)
    return judge(rho, "rank correlation of α's and β's stable PD shares along Fig. 4's v_r family (the friction's "
                      "sliding velocity)", at_least(SAME_PATTERN))


def _friction_trend(stores, panel: str, sign: int) -> Verdict:
    values, share = family_shares(stores["fig07"][panel])
    change = sign * (share[-1] - share[0])
    word = "grows" if sign > 0 else "falls"
    return judge(change, f"change of β's stable kp–kd share from {panel} = {values[0]:.4g} to {values[-1]:.4g} "
                         f"(shares {', '.join(f'{v:.3g}' for v in share)}), counted positive where it {word}",
                 above(0.0), (_monotone(share, sign), f"the share {word} at every step"))


def fig07_vs_stabilises(stores) -> Verdict:
    return _friction_trend(stores, "vs", +1)


def fig07_fC_destabilises(stores) -> Verdict:
    return _friction_trend(stores, "fC", -1)


def fig07_sigma1_destabilises(stores) -> Verdict:
    return _friction_trend(stores, "sigma1", -1)


def fig07_sigma2_stabilises(stores) -> Verdict:
    return _friction_trend(stores, "sigma2", +1)


def fig07_sigma0_saturates(stores) -> Verdict:
    ds = stores["fig07"]["sigma0"]
    x, y = D.plane(ds)
    f = ds.stable.sel(system="beta").transpose("sigma0", x, y).values
    steps = np.array([float((f[i + 1] != f[i]).mean()) for i in range(len(f) - 1)])
    return judge(steps[-1] / steps.max() if steps.max() > 0 else np.nan,
                 f"share of the grid changing verdict on the last σ0 step ({float(ds.sigma0[-2]):.3g} → "
                 f"{float(ds.sigma0[-1]):.3g}) over the most on any step (per step: "
                 f"{', '.join(f'{v:.3g}' for v in steps)})", below(SATURATED))


def fig10_stiffer_damper_fi_is_more_stable(stores) -> Verdict:
    k = stores["fig10"]["uk_uc"].stable.sel(system="beta")
    ratios = {}
    for name in ("uk", "uc"):
        hi, lo = float(k.where(k[name] > 1).mean()), float(k.where(k[name] < 1).mean())
        ratios[name] = hi / lo if lo > 0 else (np.inf if hi > 0 else np.nan)
    f = k.transpose("uk", "uc").values.astype(int)
    losses = int((np.diff(f, axis=0) < 0).sum() + (np.diff(f, axis=1) < 0).sum())
    return judge(min(ratios.values()), "stable share of the υk–υc plane above υ = 1 over that below, smaller of υk and "
                                       f"υc ({losses} grid steps up υk or υc lose stability)", above(1.0),
                 (bool(k.sel(uk=1.0, uc=1.0, method="nearest")), "the default design is stable"))


def fig10_pid_narrows_masses(stores) -> Verdict:
    pid = float(stores["fig10"]["ut_ub"].stable.sel(system="beta").mean())
    values, share = family_shares(stores["fig11"]["ki"])
    return judge(pid / share[0] if share[0] > 0 else np.nan,
                 f"stable share of the υt–υb plane at the default ki (Fig. 10) over that at ki = {values[0]:.3g} "
                 "(Fig. 11, nearly PD)", below(PID_NARROWS), (pid > 0, "some mass ratios are stable"))


def fig11_lower_ki_widens(stores) -> Verdict:
    values, share = family_shares(stores["fig11"]["ki"])
    gain, monotone = _trend(share, -1)
    return judge(gain, f"stable υt–υb share at ki = {values[0]:.3g} over that at {values[-1]:.3g}",
                 at_least(SIGNIFICANT),
                 (monotone, "the share never grows with ki"))


def fig11_more_damping_widens(stores) -> Verdict:
    values, share = family_shares(stores["fig11"]["uc"])
    gain, monotone = _trend(share, +1)
    return judge(gain, f"stable υt–υb share at υc = {values[-1]:.3g} over that at {values[0]:.3g}",
                 at_least(SIGNIFICANT),
                 (monotone, "the share never falls with υc"))


def beta_usu_transition(stores) -> Verdict:
    changes, bad = [], 0
    for ds in stores["fig08"].values():
        s = ds.stable.sel(system="beta").values
        n = int(np.count_nonzero(np.diff(s.astype(int))))
        changes.append(n)
        bad += int(not (n == 2 and not s[0] and not s[-1]))
    return judge(float(bad), "sweeps of β (along kp, along kd) that are not unstable–stable–unstable (stability "
                             f"changes: {changes})", equal(0.0), (len(changes) >= 2, "both sweeps stored"))


def fi_stiffness_damping_widen(stores) -> Verdict:
    monotone, gains = True, []
    for name, ds in stores["fig09"].items():
        values, frac = family_shares(ds)
        d = D.family_default(ds, D.families(ds)[0])
        i = int(np.argmin(np.abs(values - (1.0 if d is None else d))))
        monotone &= _monotone(frac, +1)
        gains.append(frac[-1] / frac[i] if frac[i] > 0 else np.nan)
    return judge(min(gains), "stable share at the largest υ over that at υ = 1 (smaller of υk, υc)", above(1.0),
                 (monotone, "the share never falls as υk or υc grows"))


# -- Figs. 12–16: simulations against the linear verdict ---------------------------------------------

#: Fig. 13's cases (caption order) and what the paper says each run does: stable runs settle, unstable
#: ones oscillate; α (2) runs away.
FIG13_EXPECTED = {("alpha", 0): "settled", ("alpha", 1): "runaway", ("alpha", 2): "oscillating",
                  ("alpha", 3): "settled", ("beta", 0): "settled", ("beta", 1): "oscillating",
                  ("beta", 2): "oscillating", ("beta", 3): "oscillating"}


def fig13_cases(stores) -> Verdict:
    ds = stores["fig13"]["main"]
    off = [f"{s} ({c + 1}): {run_outcome(ds, s, c)}" for (s, c), want in FIG13_EXPECTED.items()
           if run_outcome(ds, s, c) != want]
    return judge(float(len(off)), "runs of Fig. 13 (of 8) whose outcome is not the stated one: (1) settles for both, "
                                  "(2) α runs away while β stays bounded, (3) both oscillate, (4) β only"
                 + (f" — {', '.join(off)}" if off else ""), equal(0.0))


def fig13_stick_slip(stores) -> Verdict:
    ds = stores["fig13"]["main"]
    unstable = [k for k, want in FIG13_EXPECTED.items() if want == "oscillating"]
    lows = {f"{s} ({c + 1})": float(np.min(_sliding_velocity(ds, s, c))) for s, c in unstable}
    stuck = {f"{s} ({c + 1})": float(ds.stuck.sel(system=s).isel(case=c)) for s, c in unstable}
    return judge(max(lows.values()), "largest tail minimum of the sliding velocity (m/s) over Fig. 13's bounded "
                                     f"instabilities {', '.join(lows)}: stick-slip brings it to zero (tail share "
                                     f"stuck: {', '.join(f'{v:.3g}' for v in stuck.values())})", at_most(STICKING),
                 (all(run_outcome(ds, s, c) == "oscillating" for s, c in unstable), "each of them oscillates"))


def fig13_case4_smallest_error(stores) -> Verdict:
    ds = stores["fig13"]["main"]
    amp = {(s, c): float(ds.amp_deps.sel(system=s).isel(case=c)) for (s, c), want in FIG13_EXPECTED.items()
           if want == "oscillating"}
    four = amp.pop(("beta", 3))
    return judge(four / min(amp.values()), "tail amplitude of ε̇ of β (4) over the smallest of the other bounded "
                                           "instabilities (α (3), β (2), β (3))", below(1.0))


def _case(ds: xr.Dataset, **values) -> int:
    """The index of the one case that sets these parameters to these values."""
    found = [c for c in range(ds.sizes[D.CASE])
             if all(D.case_params(ds, c).get(k) == float(v) for k, v in values.items())]
    if len(found) != 1:
        raise ValueError(f"expected one case with {values}, found {len(found)}")
    return found[0]


def fig14_only_ut_half(stores) -> Verdict:
    ds = stores["fig14"]["masses"]
    amp = ds.amp_deps.sel(system="beta").values
    half = _case(ds, ut=0.5)
    off = int(not amp[half] < SETTLED) + int(np.sum(np.delete(amp, half) <= OSCILLATING))
    return judge(float(off), f"mass scalings (of {len(amp)}) off the statement: υt = 0.5 settles (ε̇ tail amplitude "
                             f"{amp[half]:.2g} m/s), every other oscillates", equal(0.0))


def fig14_linear_predicts(stores) -> Verdict:
    off, n = [], 0
    for name, ds in stores["fig14"].items():
        for c in range(ds.sizes[D.CASE]):
            n += 1
            if not linear_agrees(ds, "beta", c):
                off.append(f"{name} ({c + 1})")
    return judge(float(len(off)), f"Fig. 14 runs (of {n}) where the linear verdict does not predict the simulation "
                                  "(stable settles, unstable oscillates)" + (f": {', '.join(off)}" if off else ""),
                 equal(0.0))


def fig14_fi_case4_smooth(stores) -> Verdict:
    ds = stores["fig14"]["fi"]
    c = _case(ds, uk=3.0, uc=0.25)
    low = float(np.min(_sliding_velocity(ds, "beta", c)))
    return judge(low, "tail minimum of β's sliding velocity (m/s) in FI case (4), υk = 3 and υc = 0.25: no sticking "
                      f"keeps it above {STICKING:g}", above(STICKING),
                 (run_outcome(ds, "beta", c) == "oscillating", "the run oscillates"))


def fig15_cycle_ratio(stores) -> Verdict:
    p = stores["fig15"]
    a = float(p["p1"].amp_deps.sel(system="alpha").isel(case=0))
    b = float(p["p2"].amp_deps.sel(system="beta").isel(case=0))
    return judge(b / a, "limit-cycle amplitude of ε̇, β (2) over α (1)", below(CYCLE_RATIO),
                 (a > OSCILLATING and b > OSCILLATING, "both oscillate"))


def fig15_bearing_stick_slip(stores) -> Verdict:
    ds = stores["fig15"]["p4"]
    low = float(np.min(_sliding_velocity(ds, "beta", 0)))
    stuck = float(ds.stuck.sel(system="beta").isel(case=0))
    return judge(low, f"tail minimum of the bearing's sliding velocity ε̇_b + v_r (m/s) in (4); tail share stuck "
                      f"{stuck:.3g}", at_most(STICKING),
                 (run_outcome(ds, "beta", 0) == "oscillating", "the run oscillates"),
                 (float(ds.amp_deps_b.sel(system="beta").isel(case=0)) > OSCILLATING, "the bearing oscillates"))


def fig15_chaos(stores) -> Verdict:
    p = stores["fig20"]

    def spread(ds):
        sub = ds.sel(system="beta").isel(case=0)
        x = sub.section_eps.values[: int(sub.n_crossings)]
        return float(np.ptp(x) / np.mean(np.abs(x)))

    ratio = spread(p["chaos"]) / max(spread(p["cycle"]), 1e-300)
    return judge(ratio, "spread of the Poincaré section of case (3) over that of the limit cycle (4)",
                 above(CHAOS_SPREAD))


def fig12_judgement(stores) -> dict[str, dict]:
    """Fig. 12, per system: the map points judged and how many agree with the stored linear verdict.

    Unstable points must oscillate (tail amplitude of ε̇ above OSCILLATING) or run away, and not be
    ``settled`` if the store says so. Stable points must settle: where the store holds ``settled``, that;
    otherwise (and where ``settled`` is false) a stable point is judged only if its slowest linear mode
    (the largest Re λ, from the model at the point) has decayed by e^-DECAYED before the tail starts, and
    then its amplitude must be below SETTLED and its run finished. The rest are counted as not judged.
    ``linear_off`` counts the points whose stored linear verdict (Routh–Hurwitz) is not the sign of the
    model's eigenvalue margin there."""
    sim = D.role(stores["fig12"], "map")
    solver = D.solver(sim.attrs)
    tail_tn = float(solver["horizon_tn"]) * (1 - float(solver["tail"]))
    out = {}
    for name in sim.system.values:
        s = sim.sel(system=name)
        stable = s.linear_stable.values.astype(bool)
        amp, finished = s.amp_deps.values, s.status.values == integrator.FINISHED
        settled = s.settled.values.astype(bool) if "settled" in s else np.zeros_like(stable)
        moving = ((amp > OSCILLATING) | ~finished) & ~settled
        q = _grid_params(sim, s.linear_stable)
        sys_ = systems.get(str(name))
        margin = stability.margin(sys_, q)
        decayed = margin * tail_tn / sys_.omega_n(q) < -DECAYED
        judged_stable = stable & (settled | decayed)
        ok_stable = settled | ((amp < SETTLED) & finished)
        out[str(name)] = {"unstable": int((~stable).sum()), "unstable_ok": int(moving[~stable].sum()),
                          "stable": int(judged_stable.sum()), "stable_ok": int(ok_stable[judged_stable].sum()),
                          "not_judged": int((stable & ~judged_stable).sum()),
                          "linear_off": int((stable != (margin < 0)).sum())}
    return out


def fig12_agreement(stores) -> Verdict:
    j = fig12_judgement(stores)
    good = sum(v["unstable_ok"] + v["stable_ok"] for v in j.values())
    total = sum(v["unstable"] + v["stable"] for v in j.values())
    detail = "; ".join(f"{s}: {v['unstable_ok']}/{v['unstable']} unstable move, {v['stable_ok']}/{v['stable']} "
                       f"stable settle, {v['not_judged']} stable still decaying" for s, v in j.items())
    return judge(good / total if total else np.nan, "share of judged map points whose simulation matches the linear "
                                                    f"verdict ({detail})", equal(1.0),
                 (all(v["unstable"] > 0 and v["stable"] > 0 for v in j.values()),
                  "each system has judged stable and unstable points"),
                 (all(v["linear_off"] == 0 for v in j.values()),
                  "the stored linear verdict is the sign of the eigenvalue margin at every map point"))


def c3_fi_bounds_and_shrinks_cycles(stores) -> Verdict:
    p = stores["fig16"]
    a = float(p["alpha"].amp_deps.sel(system="alpha").isel(case=0))
    b = float(p["beta"].amp_deps.sel(system="beta").isel(case=0))
    ds = stores["fig13"]["main"]
    three = float(ds.amp_deps.sel(system="beta").isel(case=2) / ds.amp_deps.sel(system="alpha").isel(case=2))
    return judge(b / a, "limit-cycle amplitude of ε̇, β over α, of Fig. 16's cycles (in Fig. 13 (3), where both "
                        f"stick-slip, β over α is {three:.3g})", below(1.0),
                 (run_outcome(ds, "alpha", 1) == "runaway" and run_outcome(ds, "beta", 1) == "oscillating",
                  "Fig. 13 (2): α runs away, β stays bounded"))


def c3_linear_reliable(stores) -> Verdict:
    j = fig12_judgement(stores)
    good = sum(v["unstable_ok"] + v["stable_ok"] for v in j.values())
    total = sum(v["unstable"] + v["stable"] for v in j.values())
    for fig in ("fig13", "fig14"):
        for ds in stores[fig].values():
            for s in ds.system.values:
                for c in range(ds.sizes[D.CASE]):
                    total += 1
                    good += int(linear_agrees(ds, str(s), c))
    return judge(good / total, f"share of the {total} judged simulations of Figs. 12–14 whose outcome the linear "
                               "verdict at the slipping equilibrium predicts", at_least(RELIABLE))


# -- Figs. 18–19: identification ---------------------------------------------------------------------

def _recovery(ds: xr.Dataset) -> Verdict:
    est, prior = ds.estimate.values, ds.prior.values
    inside = (ds.ci_low.values <= prior) & (prior <= ds.ci_high.values)
    names = [str(n) for n in ds.parameter.values]
    off = np.abs(est / prior - 1)
    return judge(float(off.max()), f"largest relative error of the identified {', '.join(names)} against the values "
                                   "that generated the shipped synthetic measurements (Table 1)", below(RECOVERED),
                 (bool(inside.all()), "every generating value inside its interval ("
                  + ", ".join(n for n, ok in zip(names, inside) if not ok) + " outside)"))


def fig18_recovers(stores) -> Verdict:
    return _recovery(D.role(stores["fig18"], "steady_state"))


def fig19_recovers(stores) -> Verdict:
    return _recovery(D.role(stores["fig19"], "frf"))


# -- Figs. 22–25 (beyond the paper): Hopf curves, cycles, orbits, coexistence -----------------------

FLOQUET_TOL = 1e-6   # |trivial Floquet multiplier − 1| of a smooth cycle
HOPF_START = 0.05    # a branch's first orbit: parameter and period within 5 % of the Hopf point's, amplitude → 0
PD_BELOW = 8e6       # N/(m·s): the period doubling sits below the chaotic k_i of Fig. 15 (3)
CURVE_TOL = 1e-6     # relative distance of a refined grid-boundary vertex from the continued Hopf curve
BAND_POINTS = 8      # distinct section points in the chaotic band: more than this


def _branches(stores, panel=None, cascade=False):
    """The stored limit-cycle branches of Fig. 23 (of one panel: it and its doubled branches; with ``cascade``
    the levels of its cascade only, side branches such as a period-2 bubble left out)."""
    return {str(ds.attrs["branch"]): ds for name, group in cycle_store.cycle_branches(stores["fig23"]).items()
            if panel in (None, name) for ds in group if not cascade or cycle_store.in_cascade(ds)}


def fig23_trivial_multiplier(stores) -> Verdict:
    worst = 0.0
    for ds in _branches(stores).values():
        smooth = ~ds.sticking.values                  # before the onset of sticking: a smooth vector field
        if smooth.any():
            worst = max(worst, float(ds.trivial_error.values[smooth].max()))
    return judge(worst, "largest |trivial Floquet multiplier − 1| over the branch points before sticking",
                 below(FLOQUET_TOL), (bool(_branches(stores)), "branches stored"))


def fig23_starts_at_hopf(stores) -> Verdict:
    worst = 0.0
    for name, ds in _branches(stores).items():
        if "-pd" in name:
            continue
        kinds = list(ds.special_kind.values)
        if kinds[0] != "hopf":
            return judge(np.nan, f"branch {name} does not start at a Hopf point", below(HOPF_START))
        omega = float(ds.special_multiplier_imag.values[0])           # the eigenvalue iω there
        par = str(ds.attrs["parameter"])
        gap = abs(float(ds[par].values[0]) / float(ds[f"special_{par}"].values[0]) - 1)
        period = abs(float(ds.period.values[0]) * omega / (2 * np.pi) - 1)
        small = float(ds.amp_deps.values[0]) / float(ds.amp_deps.values.max())
        worst = max(worst, gap, period, small)
    return judge(worst, "largest of: first orbit's parameter and period (× ω/2π) off the Hopf point (relative), "
                        "its amplitude over the branch's largest", below(HOPF_START))


def fig23_period_doubling_below_chaos(stores) -> Verdict:
    pds = [float(v) for ds in _branches(stores, "a", cascade=True).values()
           for v, k in zip(ds[f"special_{ds.attrs['parameter']}"].values, ds.special_kind.values)
           if k == "period_doubling"]
    return judge(min(pds) if pds else np.nan, "lowest k_i of a period doubling on branch (a) (N/(m·s))",
                 below(PD_BELOW))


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
    at8 = int(np.argmin(np.abs(np.log(ki / 8e6))))
    at3 = int(np.argmin(np.abs(np.log(ki / 3e6))))
    return judge(float(lam[at8]), f"λ_max/ω_n at k_i = 8e6 (at 3e6, on the period-1 cycle: {lam[at3]:.2g})",
                 above(CHAOTIC), (abs(lam[at3]) < 0.1 * CHAOTIC, f"|λ_max/ω_n| < {0.1 * CHAOTIC:g} at 3e6"),
                 (counts[at3] == 1, "one section point at 3e6"))


def fig24_branches(stores) -> Verdict:
    ki, counts, lam, hopf = _orbit(stores)
    above_hopf = ki >= 1.1 * hopf[0] if len(hopf) else np.zeros_like(ki, bool)
    single = bool(above_hopf.any()) and counts[np.argmax(above_hopf)] == 1
    band = int(counts[lam > CHAOTIC].max()) if (lam > CHAOTIC).any() else 0
    return judge(float(band), "most distinct section points where λ_max > 0 (one branch at 1.1 × the Hopf k_i)",
                 above(BAND_POINTS), (single, "one section point at 1.1 × the Hopf k_i"))


def fig24_route(stores) -> Verdict:
    f = period_changes(stores)
    return judge(f["chaos"], "k_i where chaos (λ_max/ω_n > 0.01) begins, after period 1, 2, 4 "
                 f"(first at {f['period 1']:.3g}, {f['period 2']:.3g}, {f['period 4']:.3g})", above(f["period 4"]),
                 (bool(f["period 1"] < f["period 2"] < f["period 4"]), "period 1, 2, 4 in that order"))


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
    return judge(float(n_stable), "linearly stable grid points where end states coexist", at_least(1),
                 (bool((~both | near).all()), "every coexisting point next to the linear boundary"))


def cascade_doublings(stores) -> list[float]:
    """Fig. 23: the k_i of every period doubling on branch (a) and the doubled branches of its cascade (side
    branches, e.g. a period-2 bubble, left out: they are off the route to chaos) at which the branch changes
    stability (a doubling on an already unstable branch cannot show in an orbit diagram)."""
    out = []
    for ds in _branches(stores, "a", cascade=True).values():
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
    return judge(worst, f"largest distance, in Fig. 24 grid steps, from a period doubling continued in Fig. 23 "
                        f"(k_i = {where}) to a change in the number of section points", at_most(1.0))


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
    return judge(share, f"share of the {n} linearly stable coexisting points of Fig. 25 beside a subcritical "
                        "(l1 > 0) stretch of the continued Hopf boundary", equal(1.0), (n >= 1, "a coexisting point"))


def fig22_curves_match_boundary(stores) -> Verdict:
    worst = 0.0
    for ds in stores["fig22"].values():
        d = ds.boundary_hopf_distance.values
        worst = max(worst, float(np.nanmax(np.where(np.isnan(d), 0.0, d))))
    return judge(worst, "largest relative distance of a refined grid-boundary vertex from the continued Hopf curve",
                 at_most(CURVE_TOL))


#: Fig. 22's panels at the default v_r (10 mm/s) and its v_r rows (β, PD, Fig. 4's plane)
FIG22_DEFAULT, FIG22_VR = ("kp_kd", "kp_ki"), ("vr5", "vr20")


def fig22_boundary_supercritical(stores) -> Verdict:
    sub, total = 0, 0
    for name in FIG22_DEFAULT:
        ds = stores["fig22"][name]
        onb = ds.hopf_on_boundary.values
        sub += int(((ds.hopf_criticality.values == 1) & onb).sum())
        total += int((onb & (ds.hopf_criticality.values != 0)).sum())
    return judge(float(sub), f"Hopf points on the stability boundary with l1 > 0 (of {total})", equal(0.0),
                 (total > 0, "Hopf points on the boundary"))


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
    return judge(float(n_sub), f"boundary points with l1 > 0 at v_r = 5 and 20 mm/s (β, PD); {changes} sign "
                               f"changes of l1 along the curves, {unmatched} without a generalized Hopf point "
                               "between their two points", at_least(1),
                 (changes > 0, "l1 changes sign along a curve"),
                 (unmatched == 0, "every sign change bracketed by a generalized Hopf point"))


# -- the registry: every claim the report evaluates, in figure order ----------------------------------
# A new claim is a function above returning judge(...) and a line here; tests/test_claims.py needs a flip
# case for it (a change of the stored data that must make it fail), or its test fails.

CLAIMS = [
    Claim("Adding the FI shrinks the stable PD gain region (Fig. 3).", ("fig03",), fi_shrinks_pd),
    Claim("α under PD: the worst-case v_r is v_s/√2, not v_s (Fig. 4, Eq. 35), read off the v_r family.",
          ("fig04",), alpha_worst_case_vr),
    Claim("Fig. 4: the stable PD gain region is narrower for β than for α at every v_r.", ("fig04",),
          fig04_beta_narrower),
    Claim("Adding the FI shrinks the stable PID gain region (Fig. 5).", ("fig05",), fi_shrinks_pid),
    Claim("In the isolated limit α under PID is stable iff kp(kd + σ2) > m_α·ki (Fig. 5).", ("fig05",),
          alpha_isolated_criterion),
    Claim("Fig. 6: raising ki shrinks the stable kp–kd region, for α and β.", ("fig06",), fig06_ki_shrinks),
    Claim("Fig. 6: raising ki shifts the centre of the stable kp–kd region rather than shrinking it in place.",
          ("fig06",), fig06_ki_shifts_centre),
    Claim("Fig. 6: the default ki hardly moves α's PD boundary.", ("fig06",), fig06_default_ki_hardly_moves_alpha),
    Claim("Fig. 6: the default ki hardly moves β's PD boundary.", ("fig06",), fig06_default_ki_hardly_moves_beta),
    Claim("C1: for fixed friction and FI parameters PID stability is first decided by the PD gains (Fig. 6).",
          ("fig06",), c1_pid_decided_by_pd),
    Claim("C1: the friction acts on β with the same pattern as on α (Fig. 4, along v_r).", ("fig04",),
          c1_same_patterns),
    Claim("Fig. 7 (β): larger v_s (with v_r = v_s) improves stability.", ("fig07",), fig07_vs_stabilises),
    Claim("Fig. 7 (β): larger fC (fS/fC kept) worsens stability.", ("fig07",), fig07_fC_destabilises),
    Claim("Fig. 7 (β): σ1 plays a negative role at the default parameters.", ("fig07",), fig07_sigma1_destabilises),
    Claim("Fig. 7 (β): larger σ2 improves stability.", ("fig07",), fig07_sigma2_stabilises),
    Claim("Fig. 7 (β): the boundary stops changing once σ0 is very large.", ("fig07",), fig07_sigma0_saturates),
    Claim("β shows an unstable–stable–unstable transition along kp and along kd (Fig. 8).", ("fig08",),
          beta_usu_transition),
    Claim("Larger kfi or cfi widens the stable gain range (Fig. 9).", ("fig09",), fi_stiffness_damping_widen),
    Claim("Fig. 10: larger υk and υc improve stability (the default design stable).", ("fig10",),
          fig10_stiffer_damper_fi_is_more_stable),
    Claim("Fig. 10: PID significantly narrows the stable mt–mb range.", ("fig10", "fig11"), fig10_pid_narrows_masses),
    Claim("Fig. 11: reducing ki significantly widens the stable υt–υb range.", ("fig11",), fig11_lower_ki_widens),
    Claim("Fig. 11: increasing cfi significantly widens the stable υt–υb range.", ("fig11",),
          fig11_more_damping_widens),
    Claim("The linear boundary and the simulated amplitude map agree, both ways (Fig. 12).", ("fig12",),
          fig12_agreement),
    Claim("Fig. 13: (2) and (3) unstable for both systems, (4) for β only; α in (2) runs away, β stays bounded.",
          ("fig13",), fig13_cases),
    Claim("Fig. 13: every instability except α (2) is stick-slip.", ("fig13",), fig13_stick_slip),
    Claim("Fig. 13: (4) has a smaller oscillation error than the other unstable cases.", ("fig13",),
          fig13_case4_smallest_error),
    Claim("Fig. 14: the linear analysis predicts every case's stability.", ("fig14",), fig14_linear_predicts),
    Claim("Fig. 14 (υk, υc case (4)): the instability oscillates without sticking.", ("fig14",), fig14_fi_case4_smooth),
    Claim("Fig. 14 (υt, υb cases): only υt = 0.5 is stable.", ("fig14",), fig14_only_ut_half),
    Claim("Fig. 15: β's limit cycle in (2) is much smaller than α's in (1).", ("fig15",), fig15_cycle_ratio),
    Claim("Fig. 15 (3) is chaotic (Poincaré section, Fig. 20).", ("fig20",), fig15_chaos),
    Claim("Fig. 15 (4): the bearing itself performs a stick-slip limit cycle.", ("fig15",), fig15_bearing_stick_slip),
    Claim("C2/C3: the FI can prevent an unbounded error and reduces the limit-cycle amplitude (Figs. 13, 16).",
          ("fig13", "fig16"), c3_fi_bounds_and_shrinks_cycles),
    Claim("C3: linear analysis at the slipping equilibrium reliably predicts the simulated stability (Figs. 12–14).",
          ("fig12", "fig13", "fig14"), c3_linear_reliable),
    Claim("Fig. 18: the identification recovers fC, fS, vs and σ2 (Table 1) within its intervals.", ("fig18",),
          fig18_recovers),
    Claim("Fig. 19: the identification recovers σ0 and σ1 (Table 1) within its intervals.", ("fig19",),
          fig19_recovers),
    Claim("Fig. 22: the continued Hopf curves pass through every refined grid-boundary vertex to 1e-6 relative.",
          ("fig22",), fig22_curves_match_boundary),
    Claim("Fig. 22: at the default parameters the stability boundary of Figs. 3 and 5's planes is supercritical "
          "everywhere (l1 < 0): no linearly stable point there coexists with a large cycle born at the boundary.",
          ("fig22",), fig22_boundary_supercritical),
    Claim("Fig. 22: for β under PD at v_r = 5 and 20 mm/s part of the stability boundary is subcritical (l1 > 0): "
          "there the linear map is optimistic; l1 changes sign only at located generalized Hopf points.",
          ("fig22",), fig22_subcritical_stretches),
    Claim("Fig. 23: the trivial Floquet multiplier of every stored cycle is 1 within 1e-6 (before sticking).",
          ("fig23",), fig23_trivial_multiplier),
    Claim("Fig. 23: each limit-cycle branch starts at the equilibrium's Hopf point (period 2π/ω, amplitude → 0).",
          ("fig23",), fig23_starts_at_hopf),
    Claim("Fig. 23: along k_i the cycle period-doubles below k_i = 8e6, the chaotic case of Fig. 15 (3).",
          ("fig23",), fig23_period_doubling_below_chaos),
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


# == Eq. 35 measured, Lyapunov exponents with an uncertainty (issue 13, items 2 and 4) ==================
# Their claims go below as `CLAIMS += [...]`, each returning judge(evidence, meaning, threshold, ...), their
# thresholds as named constants here; each needs a flip case in tests/test_claims.py (FLIPS).

EQ35_MATCH = 1e-6       # relative: the model's σ0 → ∞ critical k_d against a closed form or another route
EQ35_ROUTES = 1e-8      # relative: eigenvalue against Routh–Hurwitz bisection, limit Routh against limit roots
EQ35_OFF = 0.1          # relative: a formula further than this from the model disagrees with it
EQ35_SIGMA1 = 1e-4      # relative change of the critical k_d with σ1 from 0 to 2σ1 at the largest σ0
EQ35_VR_LIMIT = 1e-5    # relative: the worst-case v_r as σ0 → ∞ against v_s/√2 (Brent on a bisected k_d)
EQ35_VR_ALPHA = 1e-2    # relative: α's worst-case v_r at the default σ0 against v_s/√2 (v_s is 41 % away)
EQ35_VR_BETA = 5e-2     # relative: β's, the same


def _eq35(stores):
    return D.role(stores["fig29"], "eq35")


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float)) / np.abs(np.asarray(b, float))))


def eq35_limit_as_derived(stores) -> Verdict:
    a = _eq35(stores).sel(system="alpha")
    derived, printed = float(a.attrs["eq35_derived_at_vr"]), float(a.attrs["eq35_printed_at_vr"])
    model = float(a.kd_limit)
    gap = max(_rel(model, derived), _rel(a.kd_extrapolated, derived))
    off = _rel(printed, model)
    return judge(gap, f"relative gap of α's σ0 → ∞ critical k_d on the model ({model:.6g} N·s/m, limit polynomial; "
                        f"{float(a.kd_extrapolated):.6g} extrapolated from σ0 up to {float(a.sigma0[-1]):.3g}) from "
                        f"Eq. 35 derived ({derived:.6g}); Eq. 35 as printed gives {printed:.6g}, {100 * off:.0f} % off",
                 below(EQ35_MATCH), (off > EQ35_OFF, f"Eq. 35 as printed more than {EQ35_OFF:.0%} off the model"))


def eq35_converges(stores) -> Verdict:
    ds = _eq35(stores)
    gap = _rel(ds.kd_extrapolated, ds.kd_limit)
    routes = max(_rel(ds.kd_crit, ds.kd_crit_routh), _rel(ds.kd_limit_roots, ds.kd_limit))
    first = ", ".join(f"{s} {float(ds.kd_crit.sel(system=s)[0]):.5g} → {float(ds.kd_limit.sel(system=s)):.5g}"
                      for s in ds.system.values)
    return judge(gap, f"largest relative gap, α and β, between the critical k_d extrapolated from the σ0 sequence "
                        f"and that of the limit polynomial (default σ0 → ∞: {first} N·s/m); eigenvalue and Routh "
                        f"routes agree to {routes:.1g}", below(EQ35_MATCH),
                 (routes < EQ35_ROUTES, f"eigenvalue and Routh–Hurwitz routes within {EQ35_ROUTES:g}"))


def eq35_sigma1_drops_out(stores) -> Verdict:
    ds = _eq35(stores)
    k = ds.kd_sigma1
    own = k.isel(sigma1=int(np.argmin(np.abs(k.sigma1.values - float(D.params(ds).sigma1)))))   # at the params' σ1
    change = (k.max("sigma1") - k.min("sigma1")) / own
    large, default = change.sel(regime="limit"), change.sel(regime="sigma0")
    worst = float(large.max())
    return judge(worst, f"largest relative change, α and β, of the critical k_d with σ1 from {float(k.sigma1[0]):g} "
                          f"to {float(k.sigma1[-1]):g} N·s/m at σ0 = {float(ds.sigma0[-1]):.3g} N/m (at the default "
                          f"σ0: α {float(default.sel(system='alpha')):.2g}, β {float(default.sel(system='beta')):.2g})",
                 below(EQ35_SIGMA1),
                 (bool((large < 0.01 * default).all()), "σ1's effect at the largest σ0 < 1 % of that at the default"))


def _worst_vr(stores, system):
    ds = _eq35(stores)
    target = float(ds.attrs["vs"]) / np.sqrt(2)
    w = ds.vr_worst.sel(system=system)
    return (float(w.sel(regime="limit")) / target - 1, float(w.sel(regime="sigma0")) / target - 1,
            float(w.sel(regime="sigma0")), float(ds.sigma0[0]))


def eq35_alpha_worst_vr(stores) -> Verdict:
    lim, default, vr, s0 = _worst_vr(stores, "alpha")
    return judge(default, f"α: worst-case v_r at σ0 = {s0:.3g} N/m by Brent on the model, {1e3 * vr:.5g} mm/s, "
                            f"relative to v_s/√2 (σ0 → ∞: {lim:.1g})",
                 within(-EQ35_VR_ALPHA, EQ35_VR_ALPHA),
                 (abs(lim) < EQ35_VR_LIMIT, f"v_s/√2 within {EQ35_VR_LIMIT:g} as σ0 → ∞"))


def eq35_beta_worst_vr(stores) -> Verdict:
    lim, default, vr, s0 = _worst_vr(stores, "beta")
    return judge(default, f"β: worst-case v_r at σ0 = {s0:.3g} N/m by Brent on the model, {1e3 * vr:.5g} mm/s, "
                            f"relative to v_s/√2 (σ0 → ∞: {lim:.1g})",
                 within(-EQ35_VR_BETA, EQ35_VR_BETA),
                 (abs(lim) < EQ35_VR_LIMIT, f"v_s/√2 within {EQ35_VR_LIMIT:g} as σ0 → ∞"))


CLAIMS += [
    Claim("Eq. 35 (α, PD, σ0 → ∞): the critical k_d on the model is N(v) − σ2 with "
          "N = 2(f_S − f_C)|v|e^{−(v/v_s)²}/v_s² (the Stribeck curve's negative slope), Eq. 35 as derived "
          "from Eq. 33–34; as printed (without ρ_f's factor 2) it is not.", ("fig29",), eq35_limit_as_derived),
    Claim("Eq. 35: the critical k_d of α and β converges as σ0 grows to that of the σ0 → ∞ limit of the "
          "characteristic polynomial (eigenvalue and Routh–Hurwitz routes agree).", ("fig29",), eq35_converges),
    Claim("Eq. 35: as σ0 → ∞ the micro-damping σ1 stops mattering (α and β).", ("fig29",), eq35_sigma1_drops_out),
    Claim("α under PD: the worst-case v_r, by a 1-D optimisation on the model, is v_s/√2 as σ0 → ∞ and within 1 % "
          "of it at the default σ0 (Eq. 35, Fig. 4).", ("fig29",), eq35_alpha_worst_vr),
    Claim("β's worst-case v_r behaves like α's: v_s/√2 as σ0 → ∞, within 5 % of it at the default σ0 (Fig. 4).",
          ("fig29",), eq35_beta_worst_vr),
]


CHAOS_SE = 3.0          # "chaotic": λ_max beyond this many standard errors above zero, and a Poincaré section that
NOT_FINITE_MIN = 100    # is not finite: its later half has at least this many distinct points (ε at the crossing,
NOT_FINITE_GROWTH = 1.5  # NOT_FINITE_TOL × |v_r|/ω_n apart), this many times those of its last quarter (a finite
NOT_FINITE_TOL = 1e-5    # set of points, a period-m orbit, has as many in both); 10 × the solver's rtol (1e-6)


def lyapunov_case(stores, figure, case):
    """λ_max, its standard error and λ_max/ω_n of β stored by ``figure``'s lyapunov panel at the case setting
    ``case`` (a dict of parameter values)."""
    lyap = D.role(stores[figure], "lyapunov").sel(system="beta")
    for i in range(lyap.sizes["case"]):
        if D.case_params(lyap, i) == case:
            c = lyap.isel(case=i)
            return float(c.lyapunov), float(c.lyapunov_stderr), float(c.lyapunov_n)
    raise KeyError(f"{figure}: no stored Lyapunov exponent at {case}")


def section_distinct(ds) -> tuple[int, int, int]:
    """Distinct points in the later half and in the last quarter of a stored Poincaré section (β, its one case),
    and the number of crossings in that later half."""
    sub = ds.sel(system="beta").isel(case=0)
    n = int(sub.n_crossings)
    x = sub.section_eps.values[:n]
    p = D.params(ds)
    tol = NOT_FINITE_TOL * abs(float(p.vr)) / float(np.sqrt(p.kp / p.mt))    # a length: |v_r|/ω_n,β
    return int(distinct_counts(x[n // 2:], tol)), int(distinct_counts(x[n - n // 4:], tol)), n - n // 2


def chaotic(lam: float, stderr: float, half: int, quarter: int) -> bool:
    """The report's "chaotic": λ_max > CHAOS_SE standard errors and a Poincaré section that is not finite: ``half``
    distinct points in its later half, ≥ NOT_FINITE_MIN and ≥ NOT_FINITE_GROWTH × the ``quarter`` of its last
    quarter (more crossings show more points)."""
    return bool(lam > CHAOS_SE * stderr and half >= NOT_FINITE_MIN and half >= NOT_FINITE_GROWTH * quarter)


def fig15_chaotic_by_exponent(stores) -> Verdict:
    panels = stores["fig20"]
    lam, se, lam_n = lyapunov_case(stores, "fig20", {"ki": 8e6})
    h, q, n = section_distinct(panels["chaos"])
    lam4, se4, _ = lyapunov_case(stores, "fig20", {"ki": 1e7})
    h4, q4, n4 = section_distinct(panels["cycle"])
    return judge(lam / se, f"λ_max of Fig. 15 (3) in standard errors: {lam:.3g} ± {se:.2g} 1/s (λ_max/ω_n = "
                             f"{lam_n:.3g}); distinct section points: {h} in the later {n} crossings, {q} in the last "
                             f"{n // 2}. Case (4): {lam4:.2g} ± {se4:.2g} 1/s, {h4} and {q4} of {n4} and {n4 // 2} "
                             "(not chaotic by the same test)",
                 above(CHAOS_SE), (chaotic(lam, se, h, q), "case (3)'s Poincaré section not finite"),
                 (not chaotic(lam4, se4, h4, q4), "case (4) not chaotic by the same test"))


CLAIMS += [
    Claim("Fig. 15 (3) is chaotic: λ_max > 3 standard errors (several initial states, block means) and a Poincaré "
          "section that is not finite; the limit cycle of Fig. 15 (4) fails the same test (Fig. 20).", ("fig20",),
          fig15_chaotic_by_exponent),
]


def fig24_exponents_beyond_error(stores) -> Verdict:
    lyap = D.role(stores["fig24"], "lyapunov").sel(system="beta")
    ki = lyap.ki.values

    def at(value):
        c = lyap.isel(ki=int(np.argmin(np.abs(np.log(ki / value)))))
        return float(c.ki), float(c.lyapunov), float(c.lyapunov_stderr)

    k8, lam8, se8 = at(8e6)
    k3, lam3, se3 = at(3e6)
    return judge(lam8 / se8, f"λ_max at k_i = {k8:.3g} in standard errors ({lam8:.3g} ± {se8:.2g} 1/s, block means); "
                               f"at {k3:.3g}, on the period-1 cycle: {lam3:.2g} ± {se3:.2g} 1/s",
                 above(CHAOS_SE),
                 (abs(lam3) <= CHAOS_SE * se3, f"zero within {CHAOS_SE:g} standard errors at {k3:.3g}"))


CLAIMS += [
    Claim("Fig. 24: λ_max at k_i = 8e6 is positive beyond 3 standard errors; on the period-1 cycle at k_i = 3e6 it "
          "is zero within 3 standard errors.", ("fig24",), fig24_exponents_beyond_error),
]


# -- Fig. 26, the design atlas: read lazily (a chunk at a time), never the whole grid at once -------------

def _atlas(stores):
    return stores["fig26"][D.MAIN].stable.sel(system="beta")


def _share_along(st, name: str) -> np.ndarray:
    """The stable share along one dimension: the other four summed out (dask, chunk by chunk)."""
    return (st.sum([d for d in st.dims if d != name], dtype="int64") / (st.size // st.sizes[name])).values


def atlas_kd_rises_then_falls(stores) -> Verdict:
    share = _share_along(_atlas(stores), "kd")
    top = int(np.argmax(share))
    interior = 0 < top < len(share) - 1
    return judge(float(share[-1] / share[top]), "stable share at the largest k_d over its maximum", below(1.0),
                 (interior, "the maximum inside the k_d range"),
                 (share[0] < 0.5 * share[top], "the smallest k_d below half of the maximum"))


def atlas_ki_narrows(stores) -> Verdict:
    share = _share_along(_atlas(stores), "ki")
    return judge(float(share[-1] / share[0]), "stable share at the largest k_i over that at the smallest", below(1.0),
                 (bool(np.all(np.diff(share) <= 0)), "non-increasing along k_i"))


#: the ranges of Fig. 9's families, over which a larger υ is claimed to widen the region
FIG09_RANGE = {"uk": (0.3, 30.0), "uc": (0.3, 100.0)}


def atlas_fi_widens(stores) -> Verdict:
    st = _atlas(stores)
    ok, gains = True, []
    for name, (lo, hi) in FIG09_RANGE.items():
        share = _share_along(st, name)
        values = st[name].values
        inside = (values >= lo) & (values <= hi)
        ok &= inside.sum() >= 2 and bool(np.all(np.diff(share[inside]) >= 0))
        gains.append(share[inside][-1] / max(share[inside][0], 1e-12))
    return judge(float(min(gains)), "stable share at the top of Fig. 9's range over that at its bottom (smaller of "
                 "υk, υc)", above(1.0), (bool(ok), "non-decreasing inside the range"))


def atlas_default_design_usu(stores) -> Verdict:
    st = _atlas(stores)
    default = D.params(stores["fig26"][D.MAIN])
    changes, ends = [], True
    for name in ("kp", "kd"):
        at = {d: getattr(default, d) for d in st.dims if d != name}
        s = st.sel(at, method="nearest").values
        changes.append(int(np.count_nonzero(np.diff(s.astype(int)))))
        ends &= (not s[0]) and (not s[-1])
    return judge(float(max(changes)), "stability changes along kp and along kd through the default design (nearest "
                 "grid values)", equal(2), (changes == [2, 2], "two along each"), (bool(ends), "both ends unstable"))


def atlas_fig09_comparison(stores) -> tuple[int, int, int]:
    """The atlas's kp–kd slices against Fig. 9's stable regions where (kp, kd, ki, υk, υc) coincide: the grid
    points compared, how many differ, and how many of Fig. 9's members were on the atlas's grid."""
    st = _atlas(stores)
    compared, differ, members = 0, 0, 0
    for panel, ds in stores["fig09"].items():
        (name,) = D.families(ds)
        other = "uc" if name == "uk" else "uk"
        at = D.params(ds)                      # the panel's ki and the other scaling
        lin = ds.stable.sel(system="beta")
        for value in lin[name].values:
            axes = {"ki": float(at.ki), name: float(value), other: float(getattr(at, other))}
            picks = {d: np.flatnonzero(np.isclose(st[d].values, v, rtol=1e-12, atol=0)) for d, v in axes.items()}
            kp = np.flatnonzero(np.isin(st.kp.values, lin.kp.values))
            kd = np.flatnonzero(np.isin(st.kd.values, lin.kd.values))
            if any(len(i) == 0 for i in picks.values()) or len(kp) < 2 or len(kd) < 2:
                continue        # this member of Fig. 9 is not on the atlas's grid
            a = st.isel({d: int(i[0]) for d, i in picks.items()}).isel(kp=kp, kd=kd).transpose("kp", "kd").values
            b = lin.sel({name: value}).sel(kp=st.kp.values[kp], kd=st.kd.values[kd]).transpose("kp", "kd").values
            compared += a.size
            differ += int(np.count_nonzero(a != b))
            members += 1
    return compared, differ, members


def atlas_matches_fig09(stores) -> Verdict:
    compared, differ, _ = atlas_fig09_comparison(stores)
    return judge(float(differ), f"grid points where the atlas's slices and Fig. 9's panels differ, of {compared} "
                 "at the same (kp, kd, ki, υk, υc)", equal(0), (compared > 0, "some points compared"))


CLAIMS += [
    Claim("Fig. 26: over the whole design atlas the stable share along kd rises to a maximum inside the range and "
          "falls beyond it: β needs enough, but not too much, derivative gain (Figs. 3–5).", ("fig26",),
          atlas_kd_rises_then_falls),
    Claim("Fig. 26: the stable share falls as ki grows (Figs. 6, 11: reducing ki widens the stable range).",
          ("fig26",), atlas_ki_narrows),
    Claim("Fig. 26: a larger FI stiffness or damping widens the stable design space over Fig. 9's range (Figs. 9–10).",
          ("fig26",), atlas_fi_widens),
    Claim("Fig. 26: through the default design β is unstable–stable–unstable along kp and along kd (Fig. 8).",
          ("fig26",), atlas_default_design_usu),
    Claim("Fig. 26: the atlas's kp–kd slices equal Fig. 9's stable regions point for point where their values "
          "coincide (two sweeps, one criterion).", ("fig26", "fig09"), atlas_matches_fig09),
]


# -- robust design (Figs. 27–28, beyond the paper): a self-contained block -------------------------------

ROBUST_SLACK = 1e-9          # 1/s: the worst case may equal the nominal margin to round-off
WORST_NEAR = (0.8, 1.25)     # × v_s/√2: "near" it, for the worst v_r of a point robustness changes
WORST_NEAR_SHARE = 0.9       # … at ≥ 90 % of those points


def _robust_panels(stores):
    return [(name, ds.sel(system=s), s) for name, ds in stores["fig27"].items() for s in ds.system.values]


def fig27_robust_inside_nominal(stores) -> Verdict:
    bad = 0
    for _, sub, _ in _robust_panels(stores):
        bad += int((sub.margin_worst < sub.margin - ROBUST_SLACK).sum()) + int((sub.stable_robust & ~sub.stable).sum())
    return judge(float(bad), "grid points where the worst case is better than the nominal point or robustly "
                             "stable but nominally unstable (the nominal point lies in the set)", equal(0))


def fig27_robust_smaller_for_beta(stores) -> Verdict:
    ratios = [float(sub.stable_robust.mean()) / float(sub.stable.mean())
              for _, sub, s in _robust_panels(stores) if s == "beta" and float(sub.stable.mean()) > 0]
    return judge(max(ratios, default=np.nan), "robust over nominal stable share, β, largest of the kp–kd and kp–ki "
                 "planes", below(1.0))


def fig27_worst_velocity_inside(stores) -> Verdict:
    """Where the robust verdict differs from the nominal one, the worst v_r sits inside the range near v_s/√2."""
    near, total = 0, 0
    for _, sub, _ in _robust_panels(stores):
        differ = (sub.stable & ~sub.stable_robust).values
        ratio = (sub.worst_vr / (sub.worst_vs / np.sqrt(2.0))).values[differ]
        near += int(((ratio > WORST_NEAR[0]) & (ratio < WORST_NEAR[1])).sum())
        total += int(differ.sum())
    share = near / max(total, 1)
    return judge(share, f"share of the {total} points stable nominally but not robustly whose worst v_r is within "
                        f"{WORST_NEAR[0]}–{WORST_NEAR[1]} × v_s/√2", above(WORST_NEAR_SHARE),
                 (total > 0, "robustness changes the verdict somewhere"))


def fig28_fi_scalings_help(stores) -> Verdict:
    ds = stores["fig28"]["pareto"]
    gain = float(ds.margin_worst.sel(front="beta").min() - ds.margin_worst.sel(front="beta_fi").min())
    return judge(gain, "best least worst-case margin of β, gains alone minus gains with υk, υc free (1/s)",
                 at_least(0.0))


def fig28_bandwidth_costs_margin(stores) -> Verdict:
    ds = stores["fig28"]["pareto"]
    costs = [float(ds.margin_worst.sel(front=f).isel(point=-1) - ds.margin_worst.sel(front=f).min())
             for f in ds.front.values]
    return judge(min(costs), "least, over the fronts, of the margin lost from the front's best to its largest "
                             "bandwidth (1/s)", above(0.0))


#: 1/s: how far a converged front may miss (a design beating its best point, a fall past it, a rise before it)
FRONT_TOL = 0.05
def fig28_design_not_beyond_front(stores) -> Verdict:
    """The design optimum over every variable (the search of ``make design`` at the front's bounds) beats no
    front: each front's best point has at most its worst-case margin."""
    ds = stores["fig28"]["pareto"]
    beyond = [float(ds.margin_worst.sel(front=f).min() - ds.design_margin.sel(front=f)) for f in ds.front.values]
    return judge(max(beyond), "largest, over the fronts, of the front's best worst-case margin minus the design "
                              "optimum's (1/s; > 0: the design lies beyond the front)", at_most(FRONT_TOL))


def fig28_fronts_monotone(stores) -> Verdict:
    """Each front falls to its best point and rises past it: no point past the best is dominated by a neighbour
    with more bandwidth and less margin, and none before it misses what its neighbour's gains reach."""
    ds = stores["fig28"]["pareto"]
    worst = max(robust.monotone_violation(ds.margin_worst.sel(front=f).values) for f in ds.front.values)
    return judge(worst, "largest departure, over the fronts, of the least worst-case margin from monotone about "
                        "the front's best point (1/s)", at_most(FRONT_TOL))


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
    Claim("Fig. 28: no design lies beyond its front: the best point of every front has at most the worst-case "
          "margin of the design optimum (make design's search at the same bounds).", ("fig28",),
          fig28_design_not_beyond_front),
    Claim("Fig. 28: every front is monotone about its best point, so non-dominated past it.", ("fig28",),
          fig28_fronts_monotone),
]
