"""The ``uncertainty`` config group: a box of uncertain parameters, checked, and the shipped identified set.

:func:`resolve` turns the group (``conf/uncertainty/NAME.yaml``, selected by ``uncertainty=NAME``) into a
:class:`fistage.robust.UncertaintySet` and :class:`fistage.robust.SearchOptions`, raising
:class:`~pipeline.analyses.base.OptionError` with one line naming the key (``uncertainty.ranges.fS: …``) on
an unknown parameter, an empty or reversed interval, or a non-physical range (a mass or friction level
≤ 0 somewhere in the box, f_S < f_C for some member).

``python -m pipeline.uncertainty`` rewrites ``conf/uncertainty/identified.yaml`` from the identification
of Figs. 18–19: the same fits of the same measurement files, their 95 % intervals, and the velocity
range 2–50 mm/s.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from fistage import robust
from fistage.params import LONG_NAMES, UNITS, Params

from . import spec
from .analyses import identification as ident
from .analyses.robust import resolve_set
from .conf import compose

#: The velocity range of the shipped identified set (m/s).
IDENTIFIED_VR = (0.002, 0.05)


def resolve(raw, nominal: Params, key: str = "uncertainty") -> tuple[robust.UncertaintySet, robust.SearchOptions]:
    """The set and the search options of an ``uncertainty`` config (a DictConfig or plain dict)."""
    if isinstance(raw, DictConfig):
        raw = OmegaConf.to_container(raw, resolve=True)
    return resolve_set(raw, nominal, key)


def identified_text(fits: dict, vr: tuple[float, float] = IDENTIFIED_VR) -> str:
    """``conf/uncertainty/identified.yaml``: every identified parameter's interval, and the velocity range."""
    lines = ["# The identified friction with its intervals (Figs. 18–19), over the reference velocities",
             f"# {1e3 * vr[0]:g}–{1e3 * vr[1]:g} mm/s. Written by `python -m pipeline.uncertainty` from the fits of:"]
    for source, fit in fits.items():
        lines.append(f"#   {source}: {', '.join(fit.names)} ({100 * fit.confidence:g} % intervals, loss={fit.loss})")
    lines += ["defaults:", "  - uncertainty_schema", "  - _self_", "", "name: identified",
              "description: identified friction (95 % intervals of Figs. 18–19), vr 2–50 mm/s", "ranges:"]
    for fit in fits.values():
        for n, lo, hi in zip(fit.names, fit.ci_low, fit.ci_high):
            lines.append(f"  {n}: [{float(lo)!r}, {float(hi)!r}]   # {UNITS[n]}, {LONG_NAMES[n]}")
    lines.append(f"  vr: [{vr[0]!r}, {vr[1]!r}]   # m/s, reference velocity range")
    return "\n".join(lines) + "\n"


def identified_fits(overrides: list[str] = ()) -> dict:
    """The identification of Figs. 18–19 (the fits of the ``identification`` config's files)."""
    res = spec.resolve(compose(["figure=fig18", *overrides]))
    panel = res.sweep.panels[0]
    return ident.whole(res.sweep.params, panel.options).fits


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "conf/uncertainty/identified.yaml"))
    args = ap.parse_args(argv)
    Path(args.out).write_text(identified_text(identified_fits()), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
