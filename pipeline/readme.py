"""The measured numbers README.md quotes, regenerated from the stored datasets by ``make report``.

README.md marks each such passage ``<!-- report: NAME -->`` … ``<!-- /report: NAME -->``; :data:`BLOCKS`
names the function that writes it from the stores (figure → panel → dataset, as the report loads them).
``python -m pipeline.report --readme README.md`` (``make report``) rewrites every block whose figures are
stored and current, prints each, and leaves a block whose stores are missing as it was, saying so.
Nothing here computes physics: it formats what the compute stage stored.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path
from typing import Callable

import dask
import numpy as np

from fistage import robust

from . import claims
from . import dataset as D
from .analyses import cycles as cycle_store
from .analyses.pareto import Settings
from .claims import FIG22_DEFAULT, FIG22_VR, lyapunov_case, section_distinct
from .plots import ATLAS_SLICES, atlas_reductions


def _g(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def _pct(x: float, digits: int = 2) -> str:
    return f"{100 * x:.{digits}g} %"


def identification_block(stores) -> str:
    """Figs. 18–19: each identified value against the Table 1 value that generated the shipped synthetic
    measurements, relative, and whether that value lies inside its interval (the claims' numbers)."""
    parts, worst, outside, level = [], (0.0, ""), [], None
    for figure, role, stage in (("fig18", "steady_state", "stage 1, Eq. 37"), ("fig19", "frf", "stage 2, Eq. 40")):
        ds = D.role(stores[figure], role)
        est, prior = ds.estimate.values, ds.prior.values
        off = np.abs(est / prior - 1)
        names = [str(n) for n in ds.parameter.values]
        inside = (ds.ci_low.values <= prior) & (prior <= ds.ci_high.values)
        outside += [n for n, ok in zip(names, inside) if not ok]
        level = float(ds.attrs["confidence"])
        parts.append(", ".join(f"{n} {_pct(o)}" for n, o in zip(names, off)) + f" ({stage})")
        top = int(np.argmax(off))
        worst = max(worst, (float(off[top]), names[top]))
    where = "every Table 1 value lies inside" if not outside else f"{_list(outside, str)} outside"
    return (f"relative errors of the identified values: {'; '.join(parts)}; the largest {_pct(worst[0])} "
            f"({worst[1]}); {where} its {_g(100 * level)} % interval (Figs. 18–19's stores)")


def lyapunov_block(stores) -> str:
    lyap = D.role(stores["fig20"], "lyapunov")
    lam, se, lam_n = lyapunov_case(stores, "fig20", {"ki": 8e6})
    lam4, se4, _ = lyapunov_case(stores, "fig20", {"ki": 1e7})
    half, quarter, n = section_distinct(stores["fig20"]["chaos"])
    solver = D.solver(lyap.attrs)
    horizon, transient = float(solver["horizon_tn"]), float(solver["lyapunov_transient_tn"])
    blocks = int(solver["lyapunov_checkpoints"])
    starts = int(D.science(lyap.attrs).get("figure", {}).get("options", {}).get("lyapunov", {}).get("starts", 1))
    return (f"for the chaotic case Fig. 15 (3) λ_max = {_g(lam)} ± {_g(se, 2)} 1/s (λ_max/ω_n = {_g(lam_n)}, "
            f"{_g(lam / se)} standard errors above zero; {starts} initial states × {blocks} blocks of "
            f"{(horizon - transient) / blocks:g} t_n after a transient of {transient:g} t_n; its Poincaré "
            f"section has {half} distinct points among its last {n} crossings and {quarter} among the last "
            f"{n // 2}), against {_g(lam4, 2)} ± {_g(se4, 2)} 1/s on "
            f"the limit cycle of Fig. 15 (4) (Fig. 20's `lyapunov` panel)")


def eq35_block(stores) -> str:
    ds = D.role(stores["fig29"], "eq35")
    a, b = ds.sel(system="alpha"), ds.sel(system="beta")
    target = float(ds.attrs["vs"]) / np.sqrt(2)

    def worst(sub, regime):
        v = float(sub.vr_worst.sel(regime=regime))
        return f"{1e3 * v:.5g} mm/s (relative {v / target - 1:+.2g})"

    return (f"At k_p = {_g(float(ds.attrs['kp']))} N/m and v_r = {_g(1e3 * float(ds.attrs['vr_params']))} mm/s, "
            f"α's critical k_d is {float(a.kd_crit[0]):.5g} N·s/m at σ0 = {_g(float(ds.sigma0[0]))} N/m and "
            f"{float(a.kd_limit):.6g} as σ0 → ∞ (the limit polynomial; extrapolated from σ0 up to "
            f"{_g(float(ds.sigma0[-1]))}: {float(a.kd_extrapolated):.6g}). Eq. 35 as derived gives "
            f"{float(ds.attrs['eq35_derived_at_vr']):.6g}, as printed {float(ds.attrs['eq35_printed_at_vr']):.4g}: "
            f"the printed term is half the model's. β's critical k_d goes from {float(b.kd_crit[0]):.5g} to "
            f"{float(b.kd_limit):.5g} N·s/m. σ1 from 0 to {_g(float(ds.sigma1[-1]))} N·s/m moves the critical k_d "
            f"at the default σ0 by {_g(_sigma1(a, 'sigma0'), 2)} (α) and {_g(_sigma1(b, 'sigma0'), 2)} (β) "
            f"relative, at the largest σ0 by {_g(_sigma1(a, 'limit'), 2)} and {_g(_sigma1(b, 'limit'), 2)}. The "
            f"worst-case v_r (Brent on the model, v_s/√2 = {1e3 * target:.5g} mm/s): α {worst(a, 'sigma0')} at "
            f"the default σ0, {worst(a, 'limit')} as σ0 → ∞; β {worst(b, 'sigma0')} and {worst(b, 'limit')}, "
            f"where its critical k_d peaks at {float(b.kd_worst.sel(regime='sigma0')):.4g} and "
            f"{float(b.kd_worst.sel(regime='limit')):.4g} N·s/m (α: {float(a.kd_worst.sel(regime='sigma0')):.4g} "
            f"and {float(a.kd_worst.sel(regime='limit')):.4g})")


def _sigma1(sub, regime) -> float:
    k = sub.kd_sigma1.sel(regime=regime).values
    return float((k.max() - k.min()) / np.median(k))


def _list(values, fmt=_g) -> str:
    values = [fmt(v) for v in values]
    return values[0] if len(values) == 1 else ", ".join(values[:-1]) + " and " + values[-1] if values else "none"


def hopf_block(stores) -> str:
    """Fig. 22: how close the continued curves pass the refined grid vertices, the criticality on the boundary at
    v_r = 10 mm/s, and the special points and subcritical stretches of β's boundary at v_r = 5 and 20 mm/s."""
    panels = stores["fig22"]
    worst = max(float(np.nanmax(np.where(np.isnan(d := ds.boundary_hopf_distance.values), 0.0, d)))
                for ds in panels.values())
    onb = sup = 0
    for name in FIG22_DEFAULT:
        ds = panels[name]
        on, crit = ds.hopf_on_boundary.values, ds.hopf_criticality.values
        onb += int((on & (crit != 0)).sum())
        sup += int((on & (crit == -1)).sum())
    rows = []
    for name in FIG22_VR:
        sub = panels[name].sel(system="beta")
        meanings = sub.special_kind.attrs["flag_meanings"].split()
        kind, sx, sy = sub.special_kind.values, sub.special_x.values, sub.special_y.values
        points = [f"{meanings[int(k)].replace('_', ' ')} at ({_g(x)}, {_g(y, 4)})" for k, x, y in zip(kind, sx, sy)
                  if k >= 0]
        on, crit, hx = sub.hopf_on_boundary.values, sub.hopf_criticality.values, sub.hopf_x.values
        red = hx[on & (crit == 1)]
        stretch = f"subcritical for k_p {_g(red.min())}–{_g(red.max())}" if red.size else "nowhere subcritical"
        rows.append(f"at v_r = {_g(1e3 * float(D.params(sub).vr))} mm/s the boundary is {stretch}; special points "
                    f"(k_p N/m, k_d N·s/m): {'; '.join(points) or 'none'}")
    return (f"The continued curves pass through every refined grid-boundary vertex to {_g(worst, 2)} relative; on the "
            f"v_r = 10 mm/s planes {sup} of the {onb} Hopf points on the boundary are supercritical. β under PD: "
            + "; ".join(rows) + " (Fig. 22's stores)")


def _cascades(stores) -> dict[str, tuple[list, str, list[int], list[float]]]:
    """Fig. 23 per panel: its branches in level order, the continuation parameter, and the period multiples
    of the cascade with the parameter value where each begins (the doubled branches' first special points,
    then the doubling where the last one loses stability); side branches (a doubled branch that does not double
    again, e.g. a period-2 bubble) are among the branches but not in the cascade."""
    groups = cycle_store.cycle_branches(stores["fig23"])
    out = {}
    for pname in sorted(groups):
        group = groups[pname]
        levels = [ds for ds in group if cycle_store.in_cascade(ds)]
        par = str(group[0].attrs["parameter"])
        starts = [float(ds[f"special_{par}"].values[0]) for ds in levels[1:]]
        multiples = [int(ds.attrs.get("period_multiple", 2 ** (k + 1))) for k, ds in enumerate(levels[1:])]
        if starts:
            last = levels[-1]
            loses = np.flatnonzero((last.special_kind.values == "period_doubling")
                                   & (last.special_unstable_after.values > last.special_unstable_before.values))
            loses = loses[loses > 0]
            if loses.size:
                starts.append(float(last[f"special_{par}"].values[loses[0]]))
                multiples.append(2 * multiples[-1])
        out[pname] = (group, par, multiples, starts)
    return out


def cascade_block(stores) -> str:
    """Fig. 23: how far the trivial Floquet multiplier is from 1 before and past the onset of sticking, each
    branch's special points in branch order, the stable intervals of the period-1 branches and the period
    doublings of the cascade with the ratios of their intervals."""
    cascades = _cascades(stores)
    branches = [ds for group, *_ in cascades.values() for ds in group]
    smooth = [float(ds.trivial_error.values[~ds.sticking.values].max()) for ds in branches
              if (~ds.sticking.values).any()]
    sticking = [float(ds.trivial_error.values[ds.sticking.values].max()) for ds in branches
                if ds.sticking.values.any()]
    trivial = (f"the trivial multiplier is 1 within {_g(max(smooth), 2)} before sticking"
               + (f" and within {_g(max(sticking), 2)} past it" if sticking else "") if smooth else "")
    out = [trivial] if trivial else []
    for group, par, multiples, starts in cascades.values():
        first = group[0]
        units = first[par].attrs.get("units", "")
        specials = [f"{str(k).replace('_', ' ')} {_g(float(v), 4)}"
                    for k, v in zip(first.special_kind.values, first[f"special_{par}"].values)]
        stable = ", ".join(f"{_g(float(a), 4)}–{_g(float(b), 4)}"
                           for a, b in zip(first.stable_from.values, first.stable_to.values))
        text = (f"along {par} ({units}), period-1 branch: {', '.join(specials)}; stable over {stable or 'nothing'}")
        if starts:
            ratios = [(starts[i + 1] - starts[i]) / (starts[i + 2] - starts[i + 1]) for i in range(len(starts) - 2)]
            text += ("; the cascade: " + ", ".join(f"period {m} at {_g(v, 4)}" for m, v in zip(multiples, starts))
                     + (f", ratios of successive intervals {_list(ratios, lambda r: f'{r:.3g}')}" if ratios else ""))
        out.append(text)
    return "Fig. 23's stores: " + "; ".join(out)


def _runs(runs) -> str:
    return ", ".join(f"{m} from {_g(a, 4)}" + (f" to {_g(b, 4)}" if b > a else " (one value)") for m, a, b in runs)


def orbit_block(stores) -> str:
    """Fig. 24 along k_i: the runs of equal numbers of distinct section points before and after the chaotic
    band (pipeline.claims' counting), where chaos begins and how large λ_max/ω_n gets; with Fig. 23, how far the
    continued period doublings (those that change a branch's stability, as the claim takes them) lie from the
    diagram's splits (the claim's number), and which of them lie closer together than a grid step of the diagram."""
    ki, counts, lam, hopf = claims._orbit(stores)
    runs = claims.period_runs(stores)
    chaotic = lam > claims.CHAOTIC
    head = (f"Fig. 24's stores, {len(ki)} values of k_i from {_g(ki[0])} to {_g(ki[-1])} N/(m·s)"
            + (f", the linear Hopf point at {_g(hopf[0], 4)}" if len(hopf) else ""))
    if not chaotic.any():
        return head + f": distinct section points along k_i (0: no crossing left) {_runs(runs)}; no chaos " \
                      f"(λ_max/ω_n at most {_g(lam.max(), 2)})"
    lo, hi = float(ki[chaotic][0]), float(ki[chaotic][-1])
    band = (ki >= lo) & (ki <= hi)
    where = (f"at {_g(lo, 4)} alone" if lo == hi else
             f"from {_g(lo, 4)} to {_g(hi, 4)}, at {int(chaotic.sum())} of the {int(band.sum())} values there")
    text = (head + f": distinct section points along k_i (0: no crossing left) {_runs([r for r in runs if r[2] < lo])}"
            f"; chaos (λ_max/ω_n > {claims.CHAOTIC:g}) {where}, λ_max/ω_n up to {_g(lam.max(), 2)}")
    after = [r for r in runs if r[1] > hi]
    text += f"; then {_runs(after)}" if after else "; chaotic up to the end of the range"
    doublings = claims.cascade_doublings(stores)
    worst, judged = claims.doublings_off_splits(doublings, ki, counts, lam)
    text += (f". The period doublings continued in Fig. 23 at k_i = {_list(judged, lambda x: _g(x, 4))} lie at most "
             f"{_g(worst, 2)} grid steps from a change of the count") if judged else \
        ". No period doubling continued in Fig. 23 is judged against the diagram's splits"
    step = float(np.median(np.diff(np.log(ki))))
    close = [(a, b) for a, b in zip(doublings, doublings[1:]) if np.log(b / a) < step]
    grid = _pct(np.exp(step) - 1)
    text += (f"; continued doublings closer together than the diagram's grid step of {grid}: "
             + _list([f"{_g(a, 4)} and {_g(b, 4)} ({_pct(b / a - 1)} apart)" for a, b in close], str)
             if close else f"; no two continued doublings closer together than the diagram's grid step of {grid}")
    return text


def coexistence_block(stores) -> str:
    """Fig. 25: where a linearly stable point keeps another end state, its amplitudes, and the generalized Hopf
    points bounding the subcritical stretch of the continued boundary."""
    co = D.role(stores["fig25"], "coexistence").sel(system="beta")
    hp = D.role(stores["fig25"], "hopf").sel(system="beta")
    both = (co.coexist & co.linear_stable).values
    amp = co.amp_deps.max("initial").values[both]
    meanings = hp.special_kind.attrs["flag_meanings"].split()
    gh = hp.special_kind.values == meanings.index("generalized_hopf")
    xname, yname = D.plane(co)
    span = f" (largest tail amplitude of ε̇ {_g(1e3 * amp.min(), 2)}–{_g(1e3 * amp.max(), 2)} mm/s)" if amp.size else ""
    return (f"At v_r = {_g(1e3 * float(D.params(co).vr))} mm/s, {int(both.sum())} linearly stable grid points of "
            f"{co.sizes[xname]} × {co.sizes[yname]} keep an end state other "
            f"than the equilibrium{span}; the generalized Hopf points on the continued boundary lie at "
            f"k_p = {_list(sorted(hp.special_x.values[gh]))} N/m (Fig. 25's stores)")


_SYMBOL = {"kp": "k_p", "kd": "k_d", "ki": "k_i", "uk": "υ_k", "uc": "υ_c"}


def atlas_block(stores) -> str:
    """Fig. 26: the stable share over the atlas, along each dimension (what the figure's top row draws:
    pipeline.plots.atlas_reductions), the largest step of the υ_c share, the kp–kd slices, and the claims'
    numbers (the end share of k_d over its peak, the growth over Fig. 9's range, the comparison with Fig. 9)."""
    ds = stores["fig26"][D.MAIN]
    st = ds.stable.sel(system="beta")
    lazy = atlas_reductions(ds, "beta")
    keys = [("share", d) for d in ("kp", "kd", "ki", "uk", "uc") if ("share", d) in lazy]
    slices = [k for k in lazy if k[0] == "slice" and ATLAS_SLICES[k[1]][:2] == ("kp", "kd")]
    total = st.sum(dtype="int64") / st.size
    done = dict(zip(["total", *keys, *slices], dask.compute(total, *(lazy[k] for k in keys),
                                                            *(lazy[k] for k in slices))))
    rows = []
    for key in keys:
        name = key[1]
        share, x = np.asarray(done[key].values, float), st[name].values
        top = int(np.argmax(share))
        peak = f", its maximum {_pct(share[top], 3)} at {_g(x[top])}" if 0 < top < len(x) - 1 else ""
        rows.append(f"{_SYMBOL.get(name, name)} from {_pct(share[0], 3)} at {_g(x[0])} to {_pct(share[-1], 3)} at "
                    f"{_g(x[-1])}{peak}")
    text = (f"Fig. 26's store: {_pct(float(done['total']), 3)} of the {_g(st.size)} designs are stable. The stable "
            "share along each dimension, over all values of the other four: " + "; ".join(rows))
    if "uc" in st.dims:
        share, x = np.asarray(done[("share", "uc")].values, float), st.uc.values
        j = int(np.argmax(np.diff(share)))
        cfi = float(D.params(ds).cfi)
        text += (f". The share's largest step along υ_c is from {_pct(share[j], 3)} at {_g(x[j])} to "
                 f"{_pct(share[j + 1], 3)} at {_g(x[j + 1])} (c_fi = {_g(x[j + 1] * cfi)} N·s/m)")
    ranges = ", ".join(f"{_SYMBOL[n]} {_g(lo)}–{_g(hi)}" for n, (lo, hi) in claims.FIG09_RANGE.items())
    text += (f". The k_d share at the largest k_d is {_g(claims.atlas_kd_rises_then_falls(stores).evidence, 2)} of its "
             f"peak; over Fig. 9's ranges ({ranges}) the share grows by ×{_g(claims.atlas_fi_widens(stores).evidence)} "
             "at least")
    parts = []
    for key in slices:
        da = done[key]
        fixed = ", ".join(f"{_SYMBOL.get(d, d)} = {_g(float(da[d]))}" for d in ("ki", "uk", "uc") if d in da.coords)
        parts.append(f"{_pct(float(da.mean()), 3)} at {fixed}")
    text += ". Stable share of the k_p–k_d slices (nearest grid values): " + "; ".join(parts)
    compared, differ, members = claims.atlas_fig09_comparison(stores)
    compared = f"{compared:,}".replace(",", " ")
    return text + (f". The slices equal Fig. 9's stable regions where (k_p, k_d, k_i, υ_k, υ_c) coincide: {compared} "
                   f"points of {members} of Fig. 9's members, {differ} differ")


_SYSTEM = {"alpha": "α", "beta": "β"}


def robust_block(stores) -> str:
    """Fig. 27: the share of each panel's grid stable at the nominal point and for every member of the set (a
    table), and where the worst v_r lies at the points robustness changes (the claim's number)."""
    rows = ["| panel | plane | grid | stable nominally | stable for every member |", "|---|---|---|---|---|"]
    uset = ""
    for name, ds in stores["fig27"].items():
        x, y = D.plane(ds)
        uset = uset or str(D.science(ds.attrs).get("uncertainty", {}).get("name", ""))
        control = "PID" if float(D.params(ds).ki) > 0 or "ki" in (x, y) else "PD"
        for system in ds.system.values:
            sub = ds.sel(system=system)
            rows.append(f"| {_SYSTEM.get(str(system), str(system))}, {control} (`{name}`) | "
                        f"{_SYMBOL.get(x, x)}–{_SYMBOL.get(y, y)} | {sub.sizes[x]} × {sub.sizes[y]} | "
                        f"{_pct(float(sub.stable.mean()), 3)} | {_pct(float(sub.stable_robust.mean()), 3)} |")
    near, total = 0, 0
    for _, sub, _ in claims._robust_panels(stores):
        differ = (sub.stable & ~sub.stable_robust).values
        ratio = (sub.worst_vr / (sub.worst_vs / np.sqrt(2.0))).values[differ]
        near += int(((ratio > claims.WORST_NEAR[0]) & (ratio < claims.WORST_NEAR[1])).sum())
        total += int(differ.sum())
    lo, hi = claims.WORST_NEAR
    return ("\n".join(rows) + f"\n\nOn the `{uset}` set (Fig. 27's stores): at {near} of the {total} grid points that "
            f"are stable nominally but not robustly, the worst v_r lies within {lo:g}–{hi:g} × v_s/√2")


def _pareto_bounds(ds) -> dict[str, tuple[float, float]]:
    """The design variables' bounds the front was computed within: the analysis's defaults, with the figure's
    ``figure.options.pareto`` on top (as stored in the dataset's config)."""
    stored = D.science(ds.attrs).get("figure", {}).get("options", {}).get("pareto", {})
    return {n: tuple(map(float, stored.get(n, getattr(Settings(), n)))) for n in ("kp", "kd", "ki", "uk", "uc")}


def pareto_block(stores) -> str:
    """Fig. 28: each front's best point (its least worst-case margin, the bandwidth and the gains that attain
    it, re-certified), the design optimum it was continued from, the largest gap between search and
    certification, how far the fronts depart from monotone and how many dominance passes they needed."""
    ds = stores["fig28"]["pareto"].load()
    bounds = _pareto_bounds(ds)
    rows, monotone, passes = [], [], []
    for front in ds.front.values:
        sub = ds.sel(front=front)
        i = int(np.nanargmin(sub.margin_worst.values))
        names = str(sub.front_variables.values).split()
        gains = []
        for n in names:
            v = float(sub[n].values[i])
            lo, hi = bounds.get(n, (np.nan, np.nan))
            at = " = its upper bound" if np.isclose(v, hi, rtol=1e-3) else " = its lower bound" \
                if np.isclose(v, lo, rtol=1e-3) else ""
            gains.append(f"{_SYMBOL.get(n, n)} = {_g(v, 4)}{at}")
        gap = float(np.nanmax(np.abs(sub.margin_certified.values - sub.margin_worst.values)))
        label = f"{_SYSTEM.get(str(sub.front_system.values), str(sub.front_system.values))}, " + \
            ("gains only" if set(names) <= {"kp", "kd", "ki"} else "with " + ", ".join(
                _SYMBOL.get(n, n) for n in names if n not in ("kp", "kd", "ki")) + " free")
        rows.append(f"{label} (`{front}`): {float(sub.margin_worst.values[i]):.4g} 1/s at "
                    f"{_g(float(sub.bandwidth.values[i]))} rad/s ({', '.join(gains)}), re-certified "
                    f"{float(sub.margin_certified.values[i]):.4g} 1/s, the largest gap between search and "
                    f"certification over the front {_g(gap, 2)} 1/s; the design optimum it was continued from "
                    f"{float(sub.design_margin):.4g} 1/s at k_p = {float(sub.design_kp):.5g}")
        monotone.append(float(robust.monotone_violation(sub.margin_worst.values)))
        passes.append(int(sub.dominance_passes))
    return ("Fig. 28's store, the best point of each front: " + "; ".join(rows)
            + f". The largest departure of a front from monotone about its best point is {_g(max(monotone), 2)} "
            f"1/s; dominance passes: {_list(passes, str)}")


#: block name → (the figures it reads, the function that writes it)
BLOCKS: dict[str, tuple[tuple[str, ...], Callable]] = {
    "identification": (("fig18", "fig19"), identification_block),
    "lyapunov": (("fig20",), lyapunov_block),
    "eq35": (("fig29",), eq35_block),
    "hopf": (("fig22",), hopf_block),
    "cascade": (("fig23",), cascade_block),
    "orbit": (("fig23", "fig24"), orbit_block),
    "coexistence": (("fig25",), coexistence_block),
    "atlas": (("fig26", "fig09"), atlas_block),
    "robust": (("fig27",), robust_block),
    "pareto": (("fig28",), pareto_block),
}

def marked_blocks(kind: str) -> re.Pattern:
    """The README's regenerated passages of one kind: ``<!-- KIND: NAME -->`` … ``<!-- /KIND: NAME -->``
    (``report`` for :func:`update`, ``bench`` for :func:`pipeline.bench.update_readme`)."""
    return re.compile(rf"(<!-- {kind}: (?P<name>[A-Za-z0-9_-]+) -->)(?P<body>.*?)(<!-- /{kind}: (?P=name) -->)",
                      re.S)


def rewrite_blocks(path: Path, pattern: re.Pattern, bodies: dict[str, str | None], wrap: Callable) -> None:
    """Replace the body of every block ``pattern`` finds in ``path`` by ``wrap(bodies[name])``; a block whose body
    is None (or absent) is left as it was. The file is written only if it changed."""
    text = Path(path).read_text(encoding="utf-8")

    def sub(m):
        body = bodies.get(m["name"])
        return m.group(0) if body is None else f"{m.group(1)}{wrap(body)}{m.group(4)}"

    out = pattern.sub(sub, text)
    if out != text:
        Path(path).write_text(out, encoding="utf-8")


_BLOCK = marked_blocks("report")


def render(stores) -> dict[str, str | None]:
    """Every block's text from the stores (None where a figure it reads is not stored)."""
    return {name: (fn(stores) if all(f in stores for f in figures) else None)
            for name, (figures, fn) in BLOCKS.items()}


#: a number and its unit stay on one line: the space between them is held by a no-break space while wrapping
_UNIT = re.compile(r"(?<=\d) (?=%|1/s|mm/s|N/m|N·s/m|N/\(m·s\)|rad/s|t_n)")


def _fill(body: str) -> str:
    """A block's text wrapped at 80 columns, paragraph by paragraph, never between a number and its unit; the
    lines of a table (``| … |``) as they are."""
    out = []
    for para in body.split("\n\n"):
        lines = para.split("\n")
        table = all(ln.startswith("|") for ln in lines)
        out.append(para if table else textwrap.fill(_UNIT.sub("\u00a0", " ".join(lines)), 80).replace("\u00a0", " "))
    return "\n\n".join(out)


def update(path: Path, stores) -> dict[str, str | None]:
    """Rewrite the marked blocks of ``path`` from the stores; return each block's new text (None: left as it
    was, its stores missing). A marked block with no writer is an error (ValueError naming it)."""
    text = Path(path).read_text(encoding="utf-8")
    unknown = sorted({m["name"] for m in _BLOCK.finditer(text)} - set(BLOCKS))
    if unknown:
        raise ValueError(f"{path}: no writer for the marked block(s) {', '.join(unknown)}")
    new = render(stores)
    rewrite_blocks(path, _BLOCK, new, lambda body: f"\n{_fill(body)}\n")
    return new
