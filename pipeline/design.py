"""Design stage: gains (and optionally the FI scalings υk, υc) that stay stable over an uncertainty set.

    make design ARGS="design.system=alpha uncertainty=payload design.objective=bandwidth design.required_margin=5"
    python -m pipeline.design [overrides…]

Reads the ``design`` group (``conf/design/default.yaml``), the ``uncertainty`` group (the box) and the
``params`` group (the nominal point: every parameter not designed, and the centre of relative ranges).
Chooses the design variables within their bounds by differential evolution (scipy, vectorised over a
generation), refines locally, then certifies the result: the worst-case margin by the optimiser's
search, by a far larger search and by 10⁴ dense samples, the largest of the three reported with the
member of the set that attains it. Writes ``outputs/design/design.json`` and a params config
(``conf/params/designed.yaml`` by default), so ``params=designed`` runs every figure at the design.
Bad input: one line naming the key, exit status 2.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from fistage import robust, systems
from fistage.identification import _write_atomically, _yaml_float
from fistage.params import LONG_NAMES, UNITS, Params, names

from . import cli
from .analyses.base import OptionError
from .analyses.robust import resolve_set
from .conf import compose
from .spec import ROOT, ConfigError, resolve

#: A run has settled when the tail amplitude of ε̇ is below this fraction of v_r.
SETTLED = 1e-3
KEYS = ("system", "objective", "required_margin", "bounds", "seed", "maxiter", "popsize", "write_params")
#: The params files that ship with the project and are never overwritten.
SHIPPED = ("default.yaml", "identified.yaml")


@dataclass(frozen=True)
class DesignSpec:
    problem: robust.DesignProblem
    seed: int
    maxiter: int
    popsize: int
    write_params: Path
    outputs: Path
    uncertainty: str


def _bad(key: str, message: str):
    raise ConfigError(f"design.{key}", message)


def _int(raw: dict, key: str, least: int) -> int:
    v = raw[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or float(v) != int(v) or v < least:
        _bad(key, f"must be an integer ≥ {least} (got {v!r})")
    return int(v)


def read(overrides: list[str]) -> DesignSpec:
    """The design problem the overrides select, checked; :class:`ConfigError` naming the key."""
    cfg = compose(list(overrides))
    res = resolve(cfg, check_plot=False)                 # params, paths, … checked as for any stage
    params = res.sweep.params
    raw = OmegaConf.to_container(cfg.design, resolve=True) or {}
    for key in raw:
        if key not in KEYS:
            _bad(key, f"unknown design setting; known: {', '.join(KEYS)}")
    for key in KEYS:
        if key not in raw:
            _bad(key, "is required")
    system = raw["system"]
    if system not in systems.SYSTEMS:
        _bad("system", f"unknown system {system!r}; known: {', '.join(systems.SYSTEMS)}")
    objective = raw["objective"]
    if objective not in ("margin", "bandwidth"):
        _bad("objective", f"must be margin or bandwidth (got {objective!r})")
    m = raw["required_margin"]
    if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0:
        _bad("required_margin", f"must be a number ≥ 0 (1/s) (got {m!r})")
    bounds = raw["bounds"]
    if not isinstance(bounds, dict) or not bounds:
        _bad("bounds", "must map design variables to [min, max]")
    rows = []
    for name in robust.DESIGN_VARIABLES:
        if name not in bounds:
            continue
        b = bounds[name]
        key = f"bounds.{name}"
        if not isinstance(b, list) or len(b) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                             for v in b):
            _bad(key, f"must be [min, max] (got {b!r})")
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0:
            _bad(key, f"must be finite and > 0 (log-uniform search) (got [{lo:g}, {hi:g}])")
        if lo >= hi:
            _bad(key, f"min must be < max (got [{lo:g}, {hi:g}])")
        if name in ("uk", "uc") and system != "beta":
            _bad(key, f"{name} scales the friction isolator: System β only")
        rows.append((name, lo, hi))
    for name in bounds:
        if name not in robust.DESIGN_VARIABLES:
            _bad(f"bounds.{name}", f"not a design variable; known: {', '.join(robust.DESIGN_VARIABLES)}")
    if objective == "bandwidth" and "kp" not in bounds:
        _bad("bounds", "the bandwidth objective needs kp among the design variables")
    try:
        uset, search = resolve_set(OmegaConf.to_container(cfg.uncertainty, resolve=True), params)
    except OptionError as exc:
        raise ConfigError(exc.key, exc.message) from None
    write = Path(str(raw["write_params"]))
    write = write if write.is_absolute() else ROOT / write
    inside_params = write.resolve().parent == (ROOT / "conf" / "params").resolve() and write.name not in SHIPPED
    inside_outputs = write.resolve().is_relative_to(res.outputs.resolve())
    if write.suffix != ".yaml" or not (inside_params or inside_outputs):
        _bad("write_params", f"must be a .yaml file in conf/params/ (not {', '.join(SHIPPED)}) or inside "
                             f"paths.outputs (got {raw['write_params']})")
    problem = robust.DesignProblem(systems.get(system), params, uset, tuple(rows), objective, float(m), search)
    return DesignSpec(problem, _int(raw, "seed", 0), _int(raw, "maxiter", 1), _int(raw, "popsize", 4),
                      write, res.outputs / "design", str(cfg.uncertainty.get("name", "")))


def params_text(p: Params, record: dict) -> str:
    """A ``params`` config at the design (layout of conf/params/default.yaml), its certificate as comments."""
    cert = record["certificate"]
    lines = ["# A robust design written by `make design` (pipeline.design): "
             f"System {record['system']}, objective {record['objective']},",
             f"# uncertainty set {record['uncertainty']!r}: certified worst-case margin {cert['margin']:.6g} 1/s "
             f"(nominal {cert['nominal_margin']:.6g} 1/s),",
             "# attained at " + ", ".join(f"{k}={v:.6g}" for k, v in cert["worst"].items()) + ".",
             "# Every other field as in the params config the design started from.",
             "defaults:", "  - params_schema", "  - _self_", ""]
    for n in names():
        value = float(getattr(p, n))
        mark = "; designed" if n in record["design"] else ""
        lines.append(f"{n + ': ' + _yaml_float(value):<16} # {UNITS[n]}, {LONG_NAMES[n]}{mark}")
    return "\n".join(lines) + "\n"


def run(spec: DesignSpec) -> dict:
    """Optimise, certify, write; returns the record written to design.json."""
    pr = spec.problem
    t0 = time.perf_counter()
    x, cost, evaluations = robust.optimise(pr, seed=spec.seed, maxiter=spec.maxiter, popsize=spec.popsize)
    cert = robust.certify(pr, x)
    x, cert = robust.backoff(pr, x, cert)
    p = pr.at(x)
    design = {n: float(getattr(p, n)) for n in pr.variables}
    # validation by simulation: at the design and at the member attaining its worst case, from rest and a kick
    worst = p.replace(**cert["worst"])
    both = Params(**{n: np.array([float(getattr(p, n)), float(getattr(worst, n))]) for n in names()})
    # long enough for the slowest certified mode to decay by e^-25 (at least 600 t_n, at most 2·10⁴)
    wn = float(np.max(pr.system.omega_n(both)))
    horizon = min(2e4, max(600.0, 25.0 * wn / max(abs(cert["margin"]), 1e-9)))
    runs = robust.settling(pr.system, both, horizon_tn=horizon)
    validation = {start: {member: {"status": int(r["status"][i]), "tail_amp_deps_over_vr": float(r["amp"][i])}
                          for i, member in enumerate(("nominal", "worst"))} for start, r in runs.items()}
    record = {
        "system": pr.system.name, "objective": pr.objective, "required_margin": pr.required_margin,
        "uncertainty": spec.uncertainty, "ranges": [list(r) for r in pr.uset.ranges],
        "bounds": [list(b) for b in pr.bounds], "design": design,
        "bandwidth": float(robust.bandwidth(pr.system, p)), "certificate": cert,
        "feasible": bool(pr.feasible(cert["margin"])), "evaluations": int(evaluations),
        "simulation": validation, "simulation_horizon_tn": horizon,
        "settles": bool(all(v["status"] == 0 and v["tail_amp_deps_over_vr"] < SETTLED
                            for r in validation.values() for v in r.values())),
        "seconds": round(time.perf_counter() - t0, 2),
        "settings": {"seed": spec.seed, "maxiter": spec.maxiter, "popsize": spec.popsize},
        "params": {n: float(getattr(p, n)) for n in names()},
    }
    spec.outputs.mkdir(parents=True, exist_ok=True)
    _write_atomically(spec.outputs / "design.json", json.dumps(record, indent=2) + "\n")
    _write_atomically(spec.write_params, params_text(p, record))
    return record


def describe(record: dict, spec: DesignSpec) -> str:
    d = ", ".join(f"{k}={v:.6g}" for k, v in record["design"].items())
    c = record["certificate"]
    w = ", ".join(f"{k}={v:.4g}" for k, v in c["worst"].items())
    lines = [f"design ({record['system']}, {record['objective']}, set {record['uncertainty']!r}): {d}",
             f"  bandwidth √(kp/mα) = {record['bandwidth']:.4g} rad/s; certified worst-case margin "
             f"{c['margin']:.6g} 1/s (by {c['by']}; search {c['margins']['search']:.6g}, certify "
             f"{c['margins']['certify']:.6g}, dense {c['margins']['dense']:.6g}); "
             f"nominal {c['nominal_margin']:.6g} 1/s",
             f"  worst case at {w}",
             "  simulated at the design and at its worst case, from rest and from a kick: "
             + ("every run settles" if record["settles"] else "NOT every run settles")
             + " (tail amplitude of ε̇/vr ≤ "
             + f"{max(v['tail_amp_deps_over_vr'] for r in record['simulation'].values() for v in r.values()):.2g})",
             f"  {record['evaluations']} design points in {record['seconds']} s; wrote {spec.outputs / 'design.json'} "
             f"and {spec.write_params} (use params={spec.write_params.stem})"]
    if not record["feasible"]:
        lines.append("  not feasible: no design within the bounds has worst-case margin ≤ "
                     f"−{record['required_margin']:g}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    with cli.guarded():
        spec = read(argv)
        record = run(spec)
        print(describe(record, spec), flush=True)
        return 0 if record["feasible"] and record["settles"] else 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
