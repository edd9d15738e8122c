"""``make bench``: throughput of the stability engine and of the stiff integrator, each
against a plain baseline.

Every rate is measured in this process, side by side with its baseline, so the
ratios hold on a noisy shared machine where absolute times do not. Results are
printed and written to ``outputs/bench/results.json``.

    python -m pipeline.bench [--points N] [--out PATH]
    python -m pipeline.bench --scaling      # also Fig. 12's task stage on 1 and on 2 worker processes
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from fistage import boundary, hopf, simulation, stability, systems
from fistage.params import Params

from .analyses.hopf import vertex_distance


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


def fig12_points(n_side: int = 48) -> Params:
    """The Fig. 12 grid (default ki), as in conf/figure/fig12.yaml."""
    return Params(kp=np.logspace(np.log10(3e3), np.log10(3e6), n_side)[:, None],
                  kd=np.logspace(1, 4, n_side)[None, :])


def _take(p: Params, index) -> Params:
    return p.take(index)


def run_simulation(points: int, baseline_points: int, horizon_tn: float = 300.0,
                   methods: tuple[str, ...] = ("rodas4", "rodas5")) -> list[dict]:
    """Trajectories per second: the Rosenbrock ensemble kernels against a solve_ivp LSODA loop, same points."""
    grid = fig12_points()
    rng = np.random.default_rng(12)
    chosen = rng.choice(48 * 48, size=points, replace=False)   # random order: the baseline subset is a fair sample
    idx = np.unravel_index(chosen, (48, 48))
    tn = np.linspace(horizon_tn / 2, horizon_tn, 3000)
    results = []
    for system in (systems.ALPHA, systems.BETA):
        p = _take(grid, idx)
        base = _take(p, slice(0, baseline_points))       # the ratio compares integrators on the very same points
        rtol = atol = simulation.SolverOptions().rtol
        t0 = time.perf_counter()
        refs = [simulation.simulate_reference(system, _take(base, i), tn, horizon_tn, method="LSODA",
                                              rtol=rtol, atol=atol) for i in range(baseline_points)]
        base_rate = baseline_points / (time.perf_counter() - t0)
        ref_metrics = [simulation.tail_metrics(system, ref["x"], tn, _take(base, i), stick_velocity=1e-4,
                                               status=ref["status"]) for i, ref in enumerate(refs)]
        for method in methods:
            opts = simulation.SolverOptions(method=method, rtol=rtol, atol=atol)
            simulation.simulate(system, _take(p, slice(0, 1)), tn, horizon_tn, opts)  # compile outside the timing
            rate_all = _best_rate(lambda: simulation.simulate(system, p, tn, horizon_tn, opts), points, repeats=2)
            # best of 5: the kernel's run is short, so one sample is at the mercy of other load
            rate = _best_rate(lambda: simulation.simulate(system, base, tn, horizon_tn, opts), baseline_points,
                              repeats=5)
            ours = simulation.simulate(system, base, tn, horizon_tn, opts)
            m = simulation.tail_metrics(system, ours["x"], tn, base, stick_velocity=1e-4, status=ours["status"])
            agree = []
            for i, (ref, mr) in enumerate(zip(refs, ref_metrics)):
                a, b = float(m["amp_eps"][i]), float(mr["amp_eps"])
                same_status = int(ours["status"][i]) == int(ref["status"])
                close = (np.isnan(a) and np.isnan(b)) or abs(a - b) <= 0.01 * abs(b) + 1e-3 * 1e-5
                agree.append(same_status and close)
            results.append({
                "name": f"{system.name}: {method.upper()} ensemble (Fig. 12 points, t_n = {horizon_tn:g})",
                "unit": "trajectories/s", "rate": rate, "baseline": "scipy solve_ivp LSODA loop, same tolerances",
                "baseline_rate": base_rate, "ratio": rate / base_rate, "agreement": float(np.mean(agree)),
                "agreement_of": "same status and tail amplitude of ε within 1 % (or both below 1e-8 m)",
                "points": baseline_points, "rate_all_points": rate_all, "all_points": points})
    return results


#: samples of the continuation's seed line (:func:`run_hopf`)
SEED_SAMPLES = 61


def run_hopf(n_side: int = 241) -> list[dict]:
    """Hopf curves of Fig. 3's plane (PD, kp–kd): the project's grid + bisection route against a
    bisection seed along kd at kp = 2e4 and pseudo-arclength continuation, same process.

    The seed line has ``SEED_SAMPLES`` samples: enough to bracket every crossing a line of the
    n×n grid does there (checked here against an n-sample line: the same seeds, else agreement 0).

    The baseline is that route in its fastest form: the Routh–Hurwitz flag (stability.is_stable, the
    NumPy fast path) on the n×n grid of conf/figure/fig03.yaml, then boundary.refine at rtol
    1e-6 bisecting on the same flag (bisection reads only the sign of what it is given). Its margin
    forms (margin grid and margin bisection, as linear panels do; flag grid with margin bisection)
    are timed beside it, must give the very same vertices, and are recorded. Every time is the best of
    repeated runs (at least 3, for at least 0.2 s), the route's and the continuation's alike."""
    box = (1e3, 1e7, 1.0, 1e4)
    kp, kd = np.geomspace(box[0], box[1], n_side), np.geomspace(box[2], box[3], n_side)
    base = Params(ki=0.0)
    results = []
    for system in (systems.ALPHA, systems.BETA):
        pl = hopf.plane(system, base, "kp", "kd", box)

        def flag(a, b):
            return np.where(stability.is_stable(system, pl.at(a, b)), -1.0, 1.0)

        def margin(a, b):
            return stability.margin(system, pl.at(a, b))

        def grid_route(grid=flag, bisect=flag):
            m = grid(kp[:, None], kd[None, :])
            return boundary.refine(m, kp, kd, bisect, log_x=True, log_y=True, rtol=1e-6)

        routes = {"Routh flag grid and bisection": (flag, flag), "Routh flag grid, margin bisection": (flag, margin),
                  "margin grid and bisection": (margin, margin)}
        times, vertices = {}, {}
        for name, (g, b) in routes.items():
            times[name] = _best_time(lambda: grid_route(g, b))
            vertices[name] = grid_route(g, b)
        fastest = min(times, key=times.get)
        bx, by = vertices[fastest]
        same = all(np.array_equal(v[0], bx, equal_nan=True) and np.array_equal(v[1], by, equal_nan=True)
                   for v in vertices.values())
        ok = np.isfinite(bx)

        def continuation(l1=True):
            return hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES), l1=l1)

        seeds = np.array(hopf.seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES))
        seeds_grid = np.array(hopf.seeds_by_bisection(pl, "kd", 2e4, num=n_side))
        same &= seeds.shape == seeds_grid.shape and np.allclose(seeds, seeds_grid, rtol=1e-2)

        continuation()                                # compile (or load the cache) outside the timing
        for l1 in (False, True):
            ours = _best_time(lambda: continuation(l1))
            d = vertex_distance(continuation(l1), bx, by, kp)
            what = "curve (x, y, ω) and special points, no l1" if not l1 else "curve with l1 and every special point"
            results.append({
                "name": f"{system.name}: Hopf {what} by continuation (Fig. 3 plane, PD)", "unit": "curves/s",
                "rate": 1.0 / ours,
                "baseline": f"{n_side}×{n_side} grid + boundary.refine (rtol 1e-6), fastest form: {fastest}",
                "baseline_rate": 1.0 / times[fastest], "ratio": times[fastest] / ours,
                "baseline_forms_s": times, "ratio_by_form": {k: v / ours for k, v in times.items()},
                "agreement": float(np.mean(d[ok] <= 1e-6)) if same else 0.0,
                "agreement_of": "refined grid-boundary vertices within 1e-6 relative of the continued curve "
                                "(and every form of the route giving the same vertices, and the seed line "
                                f"the same seeds as one of {n_side} samples)",
                "points": int(ok.sum())})
    return results


def _best_time(fn, min_runs: int = 3, budget: float = 0.2) -> float:
    """The fastest of repeated runs of ``fn`` (s): at least ``min_runs``, and more until ``budget`` seconds."""
    best, spent, runs = np.inf, 0.0, 0
    while runs < min_runs or spent < budget:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best, spent, runs = min(best, dt), spent + dt, runs + 1
    return best


def _task_stage(figure: str, outputs: Path, n_workers: int, workers_write: bool, overrides=()) -> tuple[float, Path]:
    """Seconds of a figure's task stage — every block of every panel computed and written into a fresh
    store, as ``pipeline.run`` does — on a LocalCluster of ``n_workers`` single-threaded processes
    (started, and its workers' imports and compiled kernels loaded, before the clock starts)."""
    from . import run as R  # noqa: PLC0415 (the pipeline's runner; the other benches need none of it)
    from .cluster import client  # noqa: PLC0415
    from .conf import compose  # noqa: PLC0415
    from .spec import resolve  # noqa: PLC0415

    resolved = resolve(compose([f"figure={figure}", f"paths.outputs={outputs}", f"cluster.n_workers={n_workers}",
                                "cluster.progress=false", *overrides]))
    sweep = resolved.sweep
    gs = R.grids(sweep)
    path = outputs / "data" / f"{figure}.zarr"
    store = R.Store(path, gs, {p.name: p.kind.variables(p.options) for p in sweep.panels})
    store.create({p.name: R._panel_template(p, gs[p.name]) for p in sweep.panels},
                 R.root_attrs(resolved, "bench"))
    todo = store.missing()
    with client(resolved.cluster) as c:
        for worker in c.scheduler_info()["workers"]:      # imports and compiled kernels loaded on every worker
            for p in sweep.panels:
                grid, block = gs[p.name], gs[p.name].blocks()[0]
                c.submit(R.analyses.run_block, p.kind.kernel, p.options, grid.systems[block.system], grid.base,
                         {k: v[:1] for k, v in grid.block_axes(block).items()}, grid.derived, grid.cases,
                         workers=[worker], pure=False).result()
        t0 = time.perf_counter()
        R._run_blocks(c, sweep, gs, store, todo, False, workers_write)
        return time.perf_counter() - t0, path


def _same_bytes(a: Path, b: Path) -> bool:
    """Two stores hold the same data: every chunk and array metadata file byte for byte (the attributes,
    which hold creation times, aside)."""
    def files(root: Path) -> dict[str, bytes]:
        return {str(f.relative_to(root)): f.read_bytes() for f in sorted(root.rglob("*"))
                if f.is_file() and f.name not in (".zattrs", ".zmetadata")}
    return files(a) == files(b)


def run_scaling(figure: str = "fig12", repeats: int = 1, overrides: tuple = ()) -> list[dict]:
    """Fig. 12's task stage on 1 and on 2 worker processes, alternating, each run into a fresh store:
    workers writing their own regions (the pipeline's way on a local cluster) and, beside it, every block
    travelling back to be written here. Agreement: every store byte for byte that of the first."""
    import tempfile  # noqa: PLC0415

    times: dict[tuple[int, bool], float] = {}
    with tempfile.TemporaryDirectory(prefix="fistage-bench-") as tmp:
        first, same = None, True
        for r in range(repeats):
            for write in (True, False):
                for n in (1, 2):
                    out = Path(tmp) / f"{n}-{write}-{r}"
                    dt, path = _task_stage(figure, out, n, write, overrides)
                    times[n, write] = min(times.get((n, write), np.inf), dt)
                    first = first or path
                    same &= _same_bytes(first, path)
    results = []
    for write, how in ((True, "workers write their regions"), (False, "blocks written by the client")):
        results.append({
            "name": f"{figure}: task stage on 2 workers against 1 ({how})", "unit": "task stages/s",
            "rate": 1.0 / times[2, write], "baseline": "the same on 1 worker", "baseline_rate": 1.0 / times[1, write],
            "ratio": times[1, write] / times[2, write], "agreement": float(same),
            "agreement_of": "every store byte for byte the same (chunks and array metadata)",
            "seconds": {"1 worker": times[1, write], "2 workers": times[2, write]}, "points": figure,
            "repeats": repeats})
    return results


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000, help="grid points for the fast path")
    ap.add_argument("--baseline-points", type=int, default=10_000, help="grid points for the per-point loop")
    ap.add_argument("--sim-points", type=int, default=96, help="Fig. 12 points for the integrator")
    ap.add_argument("--sim-baseline-points", type=int, default=16,
                    help="of those, points for the scipy loop (and the ratio)")
    ap.add_argument("--hopf-side", type=int, default=241, help="grid side of the Hopf baseline (0: skip)")
    ap.add_argument("--scaling", action="store_true",
                    help="also Fig. 12's task stage on 1 and 2 worker processes (a few minutes)")
    ap.add_argument("--scaling-repeats", type=int, default=1, help="runs of each, alternating (the fastest kept)")
    ap.add_argument("--only-scaling", action="store_true", help="only the scaling rows")
    ap.add_argument("--out", type=Path, default=Path("outputs/bench/results.json"))
    args = ap.parse_args(argv)
    results = [] if args.only_scaling else run(args.points, args.baseline_points)
    if args.sim_points > 0 and not args.only_scaling:
        results += run_simulation(args.sim_points, min(args.sim_baseline_points, args.sim_points))
    if args.hopf_side > 0 and not args.only_scaling:
        results += run_hopf(args.hopf_side)
    scaling = run_scaling(repeats=args.scaling_repeats) if args.scaling or args.only_scaling else []
    width = max((len(r["name"]) for r in results), default=10)
    print(f"{'benchmark':<{width}}  {'rate/s':>12}  {'baseline/s':>11}  {'ratio':>8}  agreement")
    for r in results:
        print(f"{r['name']:<{width}}  {r['rate']:>12.3e}  {r['baseline_rate']:>11.3e}  {r['ratio']:>7.0f}×  "
              f"{100 * r['agreement']:.2f}%")
        for form, ratio in r.get("ratio_by_form", {}).items():
            print(f"{'    against ' + form:<{width}}  {'':>12}  {1 / r['baseline_forms_s'][form]:>11.3e}  "
                  f"{ratio:>7.0f}×")
    for r in scaling:
        print(f"{r['name']}: {r['seconds']['1 worker']:.2f} s on 1 worker, {r['seconds']['2 workers']:.2f} s on 2: "
              f"{r['ratio']:.2f}× (stores byte for byte the same: {'yes' if r['agreement'] == 1 else 'NO'})")
    results += scaling
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"when": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": platform.node(),
              "python": platform.python_version(), "single_process": True, "results": results}
    args.out.write_text(json.dumps(record, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
