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

import numpy as np

from . import dataset as D
from .claims import FIG22_DEFAULT, FIG22_VR, lyapunov_case, section_distinct


def _g(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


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


def cascade_block(stores) -> str:
    """Fig. 23: each branch's special points in branch order, the stable intervals of the period-1 branches and
    the period doublings of the cascade with the ratios of their intervals."""
    groups: dict[str, list] = {}
    for name, ds in stores["fig23"].items():
        if ds.attrs.get(D.ROLE) == "cycles":
            groups.setdefault(name.split("-pd")[0], []).append(ds)
    out = []
    for pname in sorted(groups):
        group = sorted(groups[pname], key=lambda ds: int(ds.attrs.get("level", 0)))
        first = group[0]
        par = str(first.attrs["parameter"])
        units = first[par].attrs.get("units", "")
        specials = [f"{str(k).replace('_', ' ')} {_g(float(v), 4)}"
                    for k, v in zip(first.special_kind.values, first[f"special_{par}"].values)]
        stable = ", ".join(f"{_g(float(a), 4)}–{_g(float(b), 4)}"
                           for a, b in zip(first.stable_from.values, first.stable_to.values))
        text = (f"along {par} ({units}), period-1 branch: {', '.join(specials)}; stable over {stable or 'nothing'}")
        starts = [float(ds[f"special_{par}"].values[0]) for ds in group[1:]]
        if starts:
            multiples = [int(ds.attrs.get("period_multiple", 2 ** (k + 1))) for k, ds in enumerate(group[1:])]
            last = group[-1]
            loses = np.flatnonzero((last.special_kind.values == "period_doubling")
                                   & (last.special_unstable_after.values > last.special_unstable_before.values))
            loses = loses[loses > 0]
            if loses.size:
                starts.append(float(last[f"special_{par}"].values[loses[0]]))
                multiples.append(2 * multiples[-1])
            ratios = [(starts[i + 1] - starts[i]) / (starts[i + 2] - starts[i + 1]) for i in range(len(starts) - 2)]
            text += ("; the cascade: " + ", ".join(f"period {m} at {_g(v, 4)}" for m, v in zip(multiples, starts))
                     + (f", ratios of successive intervals {_list(ratios, lambda r: f'{r:.3g}')}" if ratios else ""))
        out.append(text)
    return "Fig. 23's stores: " + "; ".join(out)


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


#: block name → (the figures it reads, the function that writes it)
BLOCKS: dict[str, tuple[tuple[str, ...], Callable]] = {
    "lyapunov": (("fig20",), lyapunov_block),
    "eq35": (("fig29",), eq35_block),
    "hopf": (("fig22",), hopf_block),
    "cascade": (("fig23",), cascade_block),
    "coexistence": (("fig25",), coexistence_block),
}

_BLOCK = re.compile(r"(<!-- report: (?P<name>[a-z0-9_]+) -->)(?P<body>.*?)(<!-- /report: (?P=name) -->)", re.S)


def render(stores) -> dict[str, str | None]:
    """Every block's text from the stores (None where a figure it reads is not stored)."""
    return {name: (fn(stores) if all(f in stores for f in figures) else None)
            for name, (figures, fn) in BLOCKS.items()}


def update(path: Path, stores) -> dict[str, str | None]:
    """Rewrite the marked blocks of ``path`` from the stores; return each block's new text (None: left as it
    was, its stores missing). A marked block with no writer is an error (ValueError naming it)."""
    text = Path(path).read_text(encoding="utf-8")
    unknown = sorted({m["name"] for m in _BLOCK.finditer(text)} - set(BLOCKS))
    if unknown:
        raise ValueError(f"{path}: no writer for the marked block(s) {', '.join(unknown)}")
    new = render(stores)

    def sub(m):
        body = new[m["name"]]
        return m.group(0) if body is None else f"{m.group(1)}\n{textwrap.fill(body, 80)}\n{m.group(4)}"

    out = _BLOCK.sub(sub, text)
    if out != text:
        Path(path).write_text(out, encoding="utf-8")
    return new
