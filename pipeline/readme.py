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
from .claims import lyapunov_case, section_distinct


def _g(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def lyapunov_block(stores) -> str:
    lyap = D.role(stores["fig20"], "lyapunov")
    lam, se, lam_n = lyapunov_case(stores, "fig20", {"ki": 8e6})
    lam4, se4, _ = lyapunov_case(stores, "fig20", {"ki": 1e7})
    half, quarter, n = section_distinct(stores["fig20"]["chaos"])
    cfg = D.science(lyap.attrs)
    solver = cfg.get("solver", {})
    fig = cfg.get("figure", {})
    horizon = float(fig.get("solver", {}).get("horizon_tn", solver.get("horizon_tn")))
    transient = float(fig.get("solver", {}).get("lyapunov_transient_tn", solver.get("lyapunov_transient_tn")))
    blocks = int(fig.get("solver", {}).get("lyapunov_checkpoints", solver.get("lyapunov_checkpoints")))
    starts = int(fig.get("options", {}).get("lyapunov", {}).get("starts", 1))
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


#: block name → (the figures it reads, the function that writes it)
BLOCKS: dict[str, tuple[tuple[str, ...], Callable]] = {
    "lyapunov": (("fig20",), lyapunov_block),
    "eq35": (("fig29",), eq35_block),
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
