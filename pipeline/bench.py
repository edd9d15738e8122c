"""``make bench``: throughput of the stability engine against a per-point baseline.

Every rate is measured in this process, side by side with its baseline, so the
ratios hold on a noisy shared machine where absolute times do not. Results are
printed and written to ``outputs/bench/results.json``.

    python -m pipeline.bench [--points N] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from fistage import stability, systems
from fistage.params import Params


def _best_rate(fn, n_points: int, repeats: int = 3) -> float:
    """Points per second of the fastest of ``repeats`` runs (the least disturbed by other load)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n_points / best


def gain_grid(n: int, ki: float = 1e6) -> Params:
    """An n×n kp–kd grid spanning both sides of the boundary (PID, default ki)."""
    return Params(kp=np.logspace(3, 7, n)[:, None], kd=np.logspace(0, 4, n)[None, :], ki=ki)


def per_point_margin(system, p: Params) -> np.ndarray:
    """The baseline: a plain loop, one Jacobian and one ``numpy.linalg.eigvals`` per point."""
    b = p.broadcast()
    flat = {k: v.ravel() for k, v in b.as_dict().items()}
    out = np.empty(b.kp.size)
    for i in range(out.size):
        q = Params(**{k: float(v[i]) for k, v in flat.items()})
        out[i] = np.linalg.eigvals(system.jacobian(q)).real.max()
    return out.reshape(b.shape)


def run(points: int, baseline_points: int) -> list[dict]:
    results = []
    n = int(np.sqrt(points))
    nb = int(np.sqrt(baseline_points))
    for system in (systems.ALPHA, systems.BETA):
        big, small = gain_grid(n), gain_grid(nb)
        base_margin = per_point_margin(system, small)
        base_rate = _best_rate(lambda: per_point_margin(system, small), nb * nb, repeats=1)
        eig_rate = _best_rate(lambda: stability.margin(system, small), nb * nb)
        fast_rate = _best_rate(lambda: stability.is_stable(system, big), n * n)
        batched = stability.margin(system, small)
        fast_small = stability.is_stable(system, small)
        results += [
            {"name": f"{system.name}: batched eigenvalues (margin)", "unit": "grid points/s", "rate": eig_rate,
             "baseline": "per-point numpy.linalg.eigvals loop", "baseline_rate": base_rate,
             "ratio": eig_rate / base_rate,
             "agreement": float(np.mean(np.isclose(batched, base_margin, rtol=1e-9, atol=1e-9))),
             "agreement_of": "margin equal to the per-point loop's", "points": nb * nb},
            {"name": f"{system.name}: Routh–Hurwitz fast path (stable)", "unit": "grid points/s", "rate": fast_rate,
             "baseline": "per-point numpy.linalg.eigvals loop", "baseline_rate": base_rate,
             "ratio": fast_rate / base_rate,
             "agreement": float(np.mean(fast_small == (base_margin < 0))),
             "agreement_of": "stable flag equal to margin < 0 of the per-point loop", "points": n * n},
        ]
    return results


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000, help="grid points for the fast path")
    ap.add_argument("--baseline-points", type=int, default=10_000, help="grid points for the per-point loop")
    ap.add_argument("--out", type=Path, default=Path("outputs/bench/results.json"))
    args = ap.parse_args(argv)
    results = run(args.points, args.baseline_points)
    width = max(len(r["name"]) for r in results)
    print(f"{'benchmark':<{width}}  {'points/s':>12}  {'baseline/s':>11}  {'ratio':>8}  agreement")
    for r in results:
        print(f"{r['name']:<{width}}  {r['rate']:>12.3e}  {r['baseline_rate']:>11.3e}  {r['ratio']:>7.0f}×  "
              f"{100 * r['agreement']:.2f}%")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"when": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": platform.node(),
              "python": platform.python_version(), "single_process": True, "results": results}
    args.out.write_text(json.dumps(record, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
