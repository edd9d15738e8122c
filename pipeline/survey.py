"""``make survey``: every special point of the Hopf curves on the paper's linear planes, in one table.

    python -m pipeline.survey [FIGURE …] [--resolution N] [OVERRIDE …]

For each figure (default: the paper's linear figures, Figs. 3–7 and 9–11; Fig. 8 is a root locus)
the compute stage runs the figure's own config as a ``hopf`` analysis (``figure.analysis=hopf``,
every panel that names its own analysis too, ``figure.isolated=false``), through
:func:`pipeline.api.run`: the results are the cached zarr stores under ``outputs/data`` and a
second survey reuses them. The grid only seeds the continuation (its refined boundary vertices);
the curves, ω, l1 and the special points come from pseudo-arclength continuation to its corrector
tolerance, so a coarse seed grid (``figure.resolution``, default 61 points per axis) is enough.

From the stores :func:`table` reads, per figure, panel, system and family member:

* the special points of the Hopf curves — generalized Hopf (l1 = 0), double Hopf (two pairs ±iω₁,
  ±iω₂), Bogdanov–Takens (ω → 0, a double zero eigenvalue), zero–Hopf (λ = 0 beside ±iω) — with
  their coordinates, ω, and whether they lie on the stability boundary: every eigenvalue of the
  Jacobian at the slipping equilibrium there has Re λ ≤ ``ON_BOUNDARY_RTOL`` · max |λ| (the
  critical ones sit on the imaginary axis, so max Re λ = 0 exactly when the rest are stable);
* the subcritical stretches of the stability boundary: runs of continued curve points on the
  boundary with l1 > 0, as ranges of the plane's x (and y).

It prints one table and writes the same as JSON to ``outputs/survey/hopf.json``. A figure whose
compute fails is reported in the table and the JSON (exit status 1 at the end), not fatal; bad
input (an unknown figure, a bad override) is one line and exit status 2 before anything runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from fistage import hopf, stability, systems
from fistage.params import UNITS

from . import api
from . import dataset as D
from .analyses import hopf as hopf_analysis
from .cli import fail
from .conf import ConfDirError, compose, conf_dir
from .grid import point_params
from .spec import ConfigError

#: The paper's figures drawn from the linear analysis over a plane (Fig. 8 is a root locus).
PAPER_FIGURES = ("fig03", "fig04", "fig05", "fig06", "fig07", "fig09", "fig10", "fig11")
RESOLUTION = 61
#: A point is on the stability boundary when max Re λ ≤ this × max |λ| (the critical eigenvalues are on the axis).
ON_BOUNDARY_RTOL = 1e-7
KIND_TEXT = {"generalized_hopf": "generalized Hopf", "double_hopf": "double Hopf",
             "bogdanov_takens": "Bogdanov–Takens", "zero_hopf": "zero–Hopf", "left_box": "edge of the plane"}


@dataclass(frozen=True)
class Special:
    figure: str
    panel: str
    system: str
    member: dict                    # family parameter → value ({} without families)
    kind: str                       # one of fistage.hopf.KINDS
    x_name: str
    x: float
    y_name: str
    y: float
    omega: float                    # rad/s
    on_boundary: bool
    max_re_rel: float               # max Re λ / max |λ| at the point


@dataclass(frozen=True)
class Stretch:
    figure: str
    panel: str
    system: str
    member: dict
    x_name: str
    x_min: float
    x_max: float
    y_name: str
    y_min: float
    y_max: float
    l1_max: float                   # largest l1 along the stretch (> 0)
    points: int                     # continued curve points in it
    #: what bounds it at each end: a special point's kind (fistage.hopf.KINDS), how its curve ends there
    #: (fistage.hopf.ENDS, e.g. left_box), or "curve point" (it leaves the boundary between two points)
    ends: tuple[str, str]


@dataclass(frozen=True)
class Survey:
    special: tuple[Special, ...]
    stretches: tuple[Stretch, ...]
    members: tuple[dict, ...]       # every (figure, panel, system, member) looked at, with its curve count
    failed: tuple[dict, ...]        # {"figure", "error"} of the figures whose compute failed


def overrides(figure: str, resolution: int = RESOLUTION, extra: list[str] | tuple[str, ...] = ()) -> list[str]:
    """The overrides that run ``figure``'s own config as a hopf continuation: the figure's analysis and
    plot, every panel that sets its own linear analysis, the isolated limit off (a hopf panel has none)."""
    fig = compose([f"figure={figure}", *extra]).figure
    out = ["figure.analysis=hopf", "figure.plot=hopf", "figure.isolated=false", f"figure.resolution={resolution}"]
    for name, panel in (fig.panels or {}).items():
        if panel.get("analysis") == "linear":
            out.append(f"figure.panels.{name}.analysis=hopf")
    return out + list(extra)


def _members(ds: xr.Dataset) -> list[dict]:
    fams = D.families(ds)
    return [dict(zip(fams, idx)) for idx in np.ndindex(*(ds.sizes[f] for f in fams))] or [{}]


def _max_re_rel(system: str, ds: xr.Dataset, member: dict, x_name: str, x: float, y_name: str, y: float) -> float:
    """max Re λ / max |λ| of the Jacobian at the slipping equilibrium at (x, y) of this member."""
    fields = {**D.params(ds).as_dict(), **member, x_name: x, y_name: y}
    p = point_params(fields, D.derived(ds))
    lam = stability.eigenvalues(systems.get(system), p, pid=bool(p.ki != 0))
    return float(lam.real.max() / np.abs(lam).max())


def _runs(mask: np.ndarray, curve: np.ndarray):
    """Slices of consecutive True entries of ``mask`` that stay on one curve."""
    start = None
    for i in range(len(mask) + 1):
        inside = i < len(mask) and mask[i] and (start is None or curve[i] == curve[start])
        if start is not None and not inside:
            yield slice(start, i)
            start = None
        if i < len(mask) and mask[i] and start is None:
            start = i


def _between(points: list[Special], hx, hy, curve, end: int, nxt: int) -> Special | None:
    """The special point on the curve segment from point ``end`` to its neighbour ``nxt`` (where a
    subcritical boundary stretch stops: l1 = 0, or a double Hopf corner), if any."""
    if not (0 <= nxt < len(hx)) or curve[nxt] != curve[end]:
        return None
    lo_x, hi_x = sorted((hx[end], hx[nxt]))
    lo_y, hi_y = sorted((hy[end], hy[nxt]))
    inside = [p for p in points if lo_x * (1 - 1e-9) <= p.x <= hi_x * (1 + 1e-9)
              and lo_y * (1 - 1e-9) <= p.y <= hi_y * (1 + 1e-9)]
    return min(inside, key=lambda p: abs(p.x - hx[end]) + abs(p.y - hy[end])) if inside else None


def table(figure: str, panels: dict[str, xr.Dataset]) -> Survey:
    """The special points and subcritical boundary stretches of one figure's stored hopf panels."""
    special, stretches, members = [], [], []
    for pname, ds in panels.items():
        if ds.attrs.get(D.ROLE) != hopf_analysis.HOPF.name:
            continue
        x_name, y_name = D.plane(ds)
        for system in (str(s) for s in ds["system"].values):
            for index in _members(ds):
                sub = ds.sel(system=system).isel(index)
                member = {k: float(ds[k].values[i]) for k, i in index.items()}
                ends = sub["hopf_curve_end"].values
                members.append({"figure": figure, "panel": pname, "system": system, "member": member,
                                "curves": int((ends[:, 0] >= 0).sum())})
                for code, x, y, w in zip(sub["special_kind"].values, sub["special_x"].values,
                                         sub["special_y"].values, sub["special_omega"].values):
                    if code < 0:
                        continue
                    rel = _max_re_rel(system, ds, member, x_name, float(x), y_name, float(y))
                    special.append(Special(figure, pname, system, member, hopf.KINDS[int(code)], x_name, float(x),
                                           y_name, float(y), float(w), rel <= ON_BOUNDARY_RTOL, rel))
                hx, hy, l1 = sub["hopf_x"].values, sub["hopf_y"].values, sub["hopf_l1"].values
                curve, ends_of = sub["hopf_curve_index"].values, sub["hopf_curve_end"].values
                on_b = sub["hopf_on_boundary"].values
                sub_crit = (sub["hopf_criticality"].values == hopf_analysis.SUBCRITICAL) & on_b
                points = special[len(special) - int((sub["special_kind"].values >= 0).sum()):]
                for run in _runs(sub_crit, curve):
                    xs, ys, ends = [*hx[run]], [*hy[run]], []
                    for side, (end, nxt) in enumerate(((run.start, run.start - 1), (run.stop - 1, run.stop))):
                        sp = _between(points, hx, hy, curve, end, nxt)
                        if sp is not None:
                            ends.append(sp.kind)
                        elif not (0 <= nxt < len(hx)) or curve[nxt] != curve[end]:    # the curve's own end
                            code = int(ends_of[curve[end], side])
                            ends.append(hopf.ENDS[code] if code >= 0 else "curve end")
                        else:
                            ends.append("curve point")
                        if sp is not None:
                            xs.append(sp.x)
                            ys.append(sp.y)
                    stretches.append(Stretch(figure, pname, system, member, x_name, float(min(xs)), float(max(xs)),
                                             y_name, float(min(ys)), float(max(ys)), float(l1[run].max()),
                                             run.stop - run.start, tuple(ends)))
    return Survey(tuple(special), tuple(stretches), tuple(members), ())


def merge(parts: list[Survey]) -> Survey:
    return Survey(*(tuple(x for s in parts for x in getattr(s, f)) for f in ("special", "stretches", "members",
                                                                             "failed")))


def _value(name: str, v: float) -> str:
    units = UNITS.get(name, "")
    return f"{name} = {v:.6g}" + (f" {units}" if units not in ("", "1") else "")


def _member_text(member: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in member.items()) or "–"


def render(s: Survey) -> str:
    """The survey as text: special points, subcritical stretches, failures."""
    rows = [("figure", "panel", "system", "member", "special point", "x", "y", "ω (rad/s)", "on boundary")]
    rows += [(p.figure, p.panel, p.system, _member_text(p.member), KIND_TEXT[p.kind], _value(p.x_name, p.x),
              _value(p.y_name, p.y), f"{p.omega:.6g}", "yes" if p.on_boundary else "no") for p in s.special]
    lines = [f"special points of the Hopf curves ({len(s.special)}, over {len(s.members)} figure/panel/system/"
             "member planes):"]
    lines += _columns(rows) if s.special else ["  none"]
    rows = [("figure", "panel", "system", "member", "subcritical boundary (l1 > 0): x range", "y range",
             "max l1", "points", "bounded by")]
    rows += [(t.figure, t.panel, t.system, _member_text(t.member), f"{t.x_name} ∈ [{t.x_min:.6g}, {t.x_max:.6g}]",
              f"{t.y_name} ∈ [{t.y_min:.6g}, {t.y_max:.6g}]", f"{t.l1_max:.3g}", str(t.points),
              " – ".join(KIND_TEXT.get(e, e) for e in t.ends)) for t in s.stretches]
    lines += ["", f"subcritical stretches of the stability boundary ({len(s.stretches)}):"]
    lines += _columns(rows) if s.stretches else ["  none"]
    if s.failed:
        lines += ["", "failed:"] + [f"  {f['figure']}: {f['error']}" for f in s.failed]
    return "\n".join(lines)


def _columns(rows: list[tuple]) -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]


def as_json(s: Survey, settings: dict) -> dict:
    return {"settings": settings, "special": [asdict(p) for p in s.special],
            "subcritical_stretches": [asdict(t) for t in s.stretches], "planes": list(s.members),
            "failed": list(s.failed)}


def _known_figures() -> list[str]:
    return sorted(p.stem for p in (conf_dir() / "figure").glob("fig*.yaml"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Special points and subcritical stretches of the Hopf curves on the "
                                             "paper's linear planes (computed or reused stores).")
    ap.add_argument("items", nargs="*", metavar="FIGURE|OVERRIDE",
                    help=f"figures (default: {' '.join(PAPER_FIGURES)}) and Hydra overrides for every one of them")
    ap.add_argument("--resolution", type=int, default=RESOLUTION, help="seed grid points per plane axis")
    args = ap.parse_intermixed_args(argv)
    try:
        known = _known_figures()
    except ConfDirError as exc:
        fail(str(exc))
    figures = [a for a in args.items if "=" not in a] or list(PAPER_FIGURES)
    extra = [a for a in args.items if "=" in a]
    for f in figures:
        if f not in known:
            fail(f"figure: unknown figure {f!r}; known: {', '.join(known)}")
    if args.resolution < 2:
        fail(f"--resolution: must be ≥ 2 (got {args.resolution})")
    runs = {}
    for f in figures:                 # every config checked before anything runs
        try:
            runs[f] = overrides(f, args.resolution, extra)
            api.resolve(f, runs[f])
        except (ConfigError, ConfDirError) as exc:
            fail(f"{f}: {exc}")
        except Exception as exc:      # a bad override: Hydra's own error
            fail(f"{f}: {str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__}")
    parts, start = [], time.perf_counter()
    for i, f in enumerate(figures, 1):
        print(f"[{i}/{len(figures)}] {f}: hopf continuation, {' '.join(runs[f])}", file=sys.stderr, flush=True)
        try:
            parts.append(table(f, api.panels(api.run(f, runs[f]))))
        except KeyboardInterrupt:
            raise
        except Exception as exc:
            line = str(exc).strip().splitlines()
            parts.append(Survey((), (), (), ({"figure": f, "error": line[0] if line else type(exc).__name__},)))
            print(f"[{i}/{len(figures)}] {f}: failed: {parts[-1].failed[0]['error']}", file=sys.stderr, flush=True)
    survey = merge(parts)
    print(render(survey))
    outputs = api.resolve(figures[0], runs[figures[0]]).outputs
    path = Path(outputs) / "survey" / "hopf.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    settings = {"figures": figures, "overrides": runs, "on_boundary_rtol": ON_BOUNDARY_RTOL}
    path.write_text(json.dumps(as_json(survey, settings), indent=1, ensure_ascii=False) + "\n")
    print(f"\nwrote {path} ({time.perf_counter() - start:.1f} s)", file=sys.stderr)
    return 1 if survey.failed else 0


def entry() -> None:
    """``fistage-survey``: the console script."""
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("\ninterrupted; rerun the same command to resume", file=sys.stderr, flush=True)
        sys.exit(130)


if __name__ == "__main__":
    entry()
