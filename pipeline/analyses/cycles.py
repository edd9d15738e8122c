"""``cycles``: limit-cycle branches by shooting continuation, with Floquet multipliers (beyond the paper).

A whole analysis, computed in the client (no grid): each panel continues the periodic orbit born at
the first Hopf point of the equilibrium in the range of its continuation parameter
(``continuation.parameter``, ``start``, ``stop``, …: :class:`fistage.cycles.CycleOptions`), for its
one system, at the params config with the panel's fixed values; with ``continuation.doublings`` also
the period-doubled branches of the cascade and the side branches met on the way (doubled branches that do not
double again, e.g. a period-2 bubble: :func:`fistage.cycles.cascade`). Every branch is one stored group (role
``cycles``, named after the panel, ``<panel>-pd1`` … for the cascade's doubled ones, ``<panel>-pd1-side1`` … for
side branches). Its identity is the continuation settings, the
system, the fixed values and the solver settings it uses (method, step budget, divergence bound, first
step). What a group holds (P stands for the continued parameter's name, e.g. ``ki``):

* along ``branch_point``: the coordinate ``P``, ``period``, ``amp_<state>`` (amplitude (max − min)/2 of
  eps, deps, eps_b, deps_b), ``min_v`` and ``min_speed``, the Floquet multipliers ``multiplier_real`` /
  ``multiplier_imag`` (dimension ``multiplier``, the trivial one first), ``trivial_error``, ``iterations``,
  and the flags ``stable`` (every nontrivial |m| < 1) and ``sticking`` (past the onset of sticking);
* along ``special``: the located special points in branch order — ``special_kind`` (hopf, sticking,
  period_doubling, fold, torus), the coordinate ``special_P``, ``special_period``, ``special_amplitude``,
  ``special_multiplier_real`` / ``_imag``, ``special_index`` (between branch points index − 1 and index)
  and ``special_unstable_before`` / ``special_unstable_after`` (multipliers outside the unit circle at
  those two points: a period doubling with after > before is where the cycle loses stability, the
  other way round where it regains it); a doubled branch's first special point is the period doubling of
  its parent it starts from;
* along ``stable_interval``: ``stable_from`` and ``stable_to`` (in P's units, in branch order), the
  parameter intervals over which the branch's cycle is stable, bounded by the located special points
  (Hopf or period doubling at the start, period doubling, fold or torus where stability changes; the
  last point's value where the branch ends stable, the midpoint of two points where no special point
  was located between them);
* attributes: ``branch``, ``parameter``, ``level`` (period doublings from the Hopf branch) and
  ``period_multiple`` (2^level), ``cascade`` (1 for the Hopf branch and the levels of the cascade, 0 for a side
  branch), ``origin``, ``end`` (how the branch ended), on a doubled branch
  ``half_closure`` (‖x(T/2) − x0‖ of its first orbit, scaled: it is not its parent traversed twice), and
  ``switches`` (JSON list of [P, outcome] of every attempt to switch from this branch to a doubled one).

So "the period doublings along k_i" are ``special_ki`` where ``special_kind == "period_doubling"`` over
the groups of the panel (those of the cascade: ``cascade == 1``), and "the attracting cycle at k_i has period
multiple 2^level" wherever k_i lies in a ``[stable_from, stable_to]`` interval of a group of that level.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, fields

import numpy as np
import xarray as xr

from fistage import cycles, systems
from fistage.params import LONG_NAMES, UNITS, Params
from fistage.simulation import SolverOptions

from .base import Analysis, Context, OptionError

ROLE = "cycles"
#: The solver settings a continuation uses (its tolerances are its own: continuation.rtol, atol).
SOLVER = ("method", "max_steps", "divergence", "h0")
#: Stored amplitudes: state → long name.
AMPLITUDES = {"eps": "tracking error ε", "deps": "velocity error ε̇", "eps_b": "bearing error ε_b",
              "deps_b": "bearing velocity error ε̇_b"}


@dataclass(frozen=True)
class CyclesOptions:
    panel: str
    key: str                      # where the panel is configured (figure, or figure.panels.NAME)
    system: str
    fixed: tuple                  # ((name, value), …): the panel's fixed parameters
    cycle: cycles.CycleOptions
    solver: SolverOptions


def _options(ctx: Context) -> CyclesOptions:
    pc = ctx.panel
    keys = pc.continuation_keys
    known = {f.name for f in fields(cycles.CycleOptions)}
    for k in pc.continuation:
        if k not in known:
            raise OptionError(keys[k], f"unknown continuation setting {k!r}; known: {', '.join(sorted(known))}")
    if len(pc.systems) != 1:
        raise OptionError(f"{pc.key}.systems" if pc.key != "figure" else "figure.systems",
                          f"a continuation follows one system (got {', '.join(pc.systems)})")
    try:
        opts = cycles.CycleOptions(**pc.continuation)
        opts.check()
    except (TypeError, ValueError) as exc:
        name, _, msg = str(exc).partition(": ")
        raise OptionError(keys.get(name, f"{pc.key}.continuation.{name}"), msg or str(exc)) from None
    if opts.parameter in pc.fixed:
        raise OptionError(keys.get("parameter", f"{pc.key}.continuation.parameter"),
                          f"{opts.parameter} is also fixed in this panel")
    if opts.parameter == "ki" and min(opts.start, opts.stop) <= 0:
        raise OptionError(keys.get("start", f"{pc.key}.continuation.start"),
                          "a continuation in ki stays under PID control: start, stop > 0")
    return CyclesOptions(pc.name, pc.key, pc.systems[0], tuple(sorted(pc.fixed.items())), opts, ctx.solver)


def _identity(o: CyclesOptions) -> dict:
    return {"system": o.system, "fixed": [list(f) for f in o.fixed], "continuation": dataclasses.asdict(o.cycle),
            "solver": {n: getattr(o.solver, n) for n in SOLVER}}


@dataclass(frozen=True)
class Continued:
    """The branches of every panel: stored groups by name, and the branches (for the line printed after)."""

    groups: dict
    branches: tuple


def dataset(br: cycles.Branch, system: systems.System, p: Params, o: CyclesOptions) -> xr.Dataset:
    """One branch as a labelled dataset (see the module docstring)."""
    par = o.cycle.parameter
    pts = br.points
    n_mult = len(pts[0].multipliers) if pts else 0
    mult = np.array([orb.multipliers for orb in pts]).reshape(len(pts), n_mult)
    states = [s for s in AMPLITUDES if s in system.states]
    data = {
        "period": ("branch_point", np.array([orb.period for orb in pts]), {"units": "s", "long_name": "period T"}),
        "min_speed": ("branch_point", np.array([orb.min_speed for orb in pts]),
                      {"units": "m/s", "long_name": "minimum sliding speed |v| over the orbit"}),
        "min_v": ("branch_point", np.array([orb.min_v for orb in pts]),
                  {"units": "m/s", "long_name": "minimum sliding velocity v over the orbit (signed: < 0 past "
                                                "the onset of sticking)"}),
        "multiplier_real": (("branch_point", "multiplier"), mult.real,
                            {"units": "1", "long_name": "Floquet multiplier, real part (the trivial one first)"}),
        "multiplier_imag": (("branch_point", "multiplier"), mult.imag,
                            {"units": "1", "long_name": "Floquet multiplier, imaginary part"}),
        "stable": ("branch_point", np.array([orb.stable for orb in pts], bool),
                   {"units": "1", "long_name": "stable: every nontrivial |multiplier| < 1"}),
        "sticking": ("branch_point", np.array([orb.min_v <= 0 for orb in pts], bool),
                     {"units": "1", "long_name": "past the onset of sticking (the orbit reaches v = 0)"}),
        "trivial_error": ("branch_point", np.array([orb.trivial_error for orb in pts]),
                          {"units": "1", "long_name": "|trivial multiplier − 1|"}),
        "iterations": ("branch_point", np.array([orb.iterations for orb in pts], np.int64),
                       {"units": "1", "long_name": "Newton iterations of the corrector"}),
    }
    for s in states:
        data[f"amp_{s}"] = ("branch_point", np.array([orb.amplitudes[s] for orb in pts]),
                            {"units": system.units[system.index(s)], "long_name": f"amplitude of the {AMPLITUDES[s]} "
                                                                                  "(max − min)/2 over the orbit"})
    sp = br.special
    data.update({
        "special_kind": ("special", np.array([s.kind for s in sp], dtype="U16"), {"long_name": "special point"}),
        "special_period": ("special", np.array([s.period for s in sp]), {"units": "s", "long_name": "period"}),
        "special_amplitude": ("special", np.array([s.amplitude for s in sp]),
                              {"units": "m/s", "long_name": "amplitude of ε̇ there"}),
        "special_multiplier_real": ("special", np.array([s.multiplier.real for s in sp]),
                                    {"units": "1", "long_name": "the critical multiplier (Hopf: the eigenvalue "
                                                               "iω in 1/s), real part"}),
        "special_multiplier_imag": ("special", np.array([s.multiplier.imag for s in sp]),
                                    {"units": "1", "long_name": "the critical multiplier, imaginary part"}),
        "special_index": ("special", np.array([s.index for s in sp], np.int64),
                          {"units": "1", "long_name": "between branch points index − 1 and index"}),
        "special_unstable_before": ("special", np.array([_unstable(pts, s.index - 1) for s in sp], np.int64),
                                    {"units": "1", "long_name": "multipliers outside the unit circle at branch point "
                                                               "index − 1 (−1: none)"}),
        "special_unstable_after": ("special", np.array([_unstable(pts, s.index) for s in sp], np.int64),
                                   {"units": "1", "long_name": "multipliers outside the unit circle at branch point "
                                                              "index (−1: none)"}),
    })
    intervals = np.array(cycles.stable_intervals(br), float).reshape(-1, 2)
    unit = {"units": UNITS[par]}
    data.update({
        "stable_from": ("stable_interval", intervals[:, 0],
                        {**unit, "long_name": f"{LONG_NAMES[par]} where a stable part of the branch begins"}),
        "stable_to": ("stable_interval", intervals[:, 1],
                      {**unit, "long_name": f"{LONG_NAMES[par]} where a stable part of the branch ends"}),
    })
    coords = {par: ("branch_point", np.array([orb.value for orb in pts]),
                    {"units": UNITS[par], "long_name": LONG_NAMES[par], "scale": o.cycle.scale}),
              f"special_{par}": ("special", np.array([s.value for s in sp]),
                                 {"units": UNITS[par], "long_name": f"{LONG_NAMES[par]} at the special point"})}
    return xr.Dataset(data, coords=coords, attrs={
        "role": ROLE, "branch": br.name, "system": br.system, "parameter": par, "origin": br.origin, "end": br.end,
        "level": br.level, "period_multiple": 2 ** br.level, "cascade": int(br.cascade),
        "switches": json.dumps([[float(v), outcome] for v, outcome in br.switches]),
        "fixed": json.dumps(dict(o.fixed)), "params": json.dumps({k: float(v) for k, v in p.as_dict().items()}),
        **({"half_closure": float(br.half_closure)} if br.level else {})})


def _unstable(pts: list, i: int) -> int:
    return cycles.unstable_count(pts[i]) if 0 <= i < len(pts) else -1


def whole(params: Params, o: CyclesOptions) -> Continued:
    system = systems.get(o.system)
    p = params.replace(**dict(o.fixed))
    try:
        found = cycles.branches(system, p, o.cycle, o.solver, name=o.panel)
    except cycles.ContinuationError as exc:
        raise OptionError(f"{o.key}.continuation", str(exc)) from None
    return Continued({br.name: dataset(br, system, p, o) for br in found}, tuple(found))


def after(result: Continued, params: Params, o: CyclesOptions) -> str | None:
    """The special points of every branch, one line each."""
    lines = []
    for br in result.branches:
        pts = ", ".join(f"{s.kind} {br.parameter}={s.value:.6g} (T={1e3 * s.period:.4g} ms"
                        + (f", m={s.multiplier.real:+.4f}{s.multiplier.imag:+.4f}j)" if s.kind != cycles.HOPF
                           and np.isfinite(s.multiplier.real) else ")") for s in br.special)
        lines.append(f"branch {br.name} ({len(br.points)} points, ended: {br.end}): {pts}")
        stable = ", ".join(f"[{a:.6g}, {b:.6g}]" for a, b in cycles.stable_intervals(br))
        lines.append(f"  stable over {br.parameter} in {stable or 'no interval'}")
        lines += [f"  switch at {br.parameter}={v:.6g}: {outcome}" for v, outcome in br.switches]
    return "\n  ".join(lines)


# -- reading the stored branches (plots, claims, the README) ----------------------------------------------

def cycle_branches(panels: dict[str, xr.Dataset]) -> dict[str, list[xr.Dataset]]:
    """The stored limit-cycle branches (role ``cycles``) by panel (``<panel>``, ``<panel>-pd1``, …,
    ``<panel>-pd1-side1``, …), each panel's by level (period 1, 2, 4, …), the cascade's before the side branches
    of the same level (:func:`in_cascade`)."""
    by_panel: dict[str, list[xr.Dataset]] = {}
    for name, ds in panels.items():
        if ds.attrs.get("role") == ROLE:
            by_panel.setdefault(name.split("-pd")[0], []).append(ds)
    for group in by_panel.values():
        group.sort(key=lambda ds: (int(ds.attrs.get("level", 0)), not in_cascade(ds)))
    return by_panel


def in_cascade(ds: xr.Dataset) -> bool:
    """A stored limit-cycle branch is a level of the cascade (the Hopf branch, or a doubled branch that the
    cascade goes on from), not a side branch (a doubled branch that does not double again, e.g. a bubble);
    stores written before the attribute hold the cascade only."""
    return bool(int(ds.attrs.get("cascade", 1)))


CYCLES = Analysis("cycles", _options, identity=_identity, whole=whole, after=after, roles=(ROLE,))
