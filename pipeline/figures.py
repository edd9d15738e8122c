"""Several figures in one process: ``make figures`` (and ``make figNN``) without a fixed cost each.

    python -m pipeline.figures fig03 fig12 fig24 [overrides…]
    python -m pipeline.figures                      # every shipped figure

Each figure's config is composed by Hydra (its compose API, once initialised), with the
overrides given applied to every figure, exactly as ``pipeline.compute figure=figNN
[overrides…]`` would compose it; every config is resolved and checked before any work (a
bad one ends in one line and exit status 2). Then, figure after figure, the compute stage
(:func:`pipeline.run.compute`: a current store is reused, an interrupted one resumed) and the
plot stage (:func:`pipeline.plot.plot`) run, sharing one interpreter, its imports, and one
dask cluster, started when the first figure needs one (:class:`pipeline.cluster.Shared`) and
closed at the end; each figure is drawn, as soon as its store is done, in one plotting process
beside this one, while the next figures are computed. The stores are those of the two Hydra
apps, byte for byte in their data (``tests/test_onepass.py``). Multirun sweeps (``-m``) stay
with the apps.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numba
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

import fistage
from fistage import compilelock

from . import analyses, cli, conf, identity, run
from . import dataset as D
from .cluster import Shared
from .plot import plot
from .spec import Resolved, resolve
from .store import inspect


def _kernel_sources() -> str:
    """What the compiled cache depends on: numba's version and the digest of every source file of
    :mod:`fistage` that stamps each of its cached kernels (:func:`fistage.compilelock.package_stamp`)."""
    return hashlib.sha256((numba.__version__ + compilelock.package_stamp("fistage")).encode()).hexdigest()


def warm_kernels(resolved: list[Resolved]) -> None:
    """Compile, here and once, the kernels the figures' grid panels run on the workers, before any worker
    starts (else every worker compiles them at once): each analysis kind's kernel over one grid point,
    for the figures whose store is not current. Which kinds were warmed for which kernel sources is kept
    beside numba's cache (``fistage/__pycache__/warm.json``), so a warm cache costs nothing here."""
    cache = Path(fistage.__file__).parent / "__pycache__"
    record = cache / "warm.json"
    sources = _kernel_sources()
    try:
        seen = json.loads(record.read_text())
        warmed = set(seen["kinds"]) if seen.get("sources") == sources else set()
    except (OSError, ValueError, KeyError, TypeError):
        warmed = set()
    t0, done = time.perf_counter(), []
    for r in resolved:
        state = inspect(identity.store_path(r))
        if state.status == "complete" and state.attrs.get(D.HASH) == identity.digest(r.sweep):
            continue
        for name, grid in run.grids(r.sweep).items():
            panel = next(q for q in r.sweep.panels if q.name == name)
            key = f"{panel.kind.name}:{repr(panel.options)}"
            if panel.kind.kernel is None or panel.kind.whole is not None or key in warmed:
                continue
            one = {k: v[:1] for k, v in grid.block_axes(grid.blocks()[0]).items()}
            analyses.run_block(panel.kind.kernel, panel.options, grid.systems[0], grid.base, one, grid.derived,
                               grid.cases)
            warmed.add(key)
            done.append(panel.kind.name)
    if done:
        try:
            cache.mkdir(exist_ok=True)
            record.write_text(json.dumps({"sources": sources, "kinds": sorted(warmed)}))
        except OSError:
            pass                                   # a read-only install: warmed again next time
        print(f"numba: kernels of {', '.join(sorted(set(done)))} compiled or loaded once here, before the workers, "
              f"in {time.perf_counter() - t0:.1f} s", flush=True)


def _plot(resolved: Resolved) -> int:
    """The plot stage of one figure (in the plotting process): its exit status, having said why."""
    t0 = time.perf_counter()
    try:
        plot(resolved)
    except SystemExit as exc:                 # cli.fail: the one line is already on stderr
        return int(exc.code or 0)
    print(f"{resolved.sweep.figure}: plot {time.perf_counter() - t0:.1f} s", flush=True)
    return 0


def _resolve_all(names: list[str], overrides: list[str]) -> list[Resolved]:
    out = []
    for name in names:
        combo = [f"figure={name}", *overrides]
        try:
            out.append(resolve(conf.compose(combo)))
        except conf.ConfDirError as exc:
            cli.fail(str(exc))
        except Exception as exc:
            cli.fail(cli._config_message(exc, combo))
    return out


def main(argv: list[str] | None = None) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    if any(a in ("-m", "--multirun") for a in argv):
        cli.fail("-m: multirun sweeps run through python -m pipeline.compute / pipeline.plot")
    overrides = [a for a in argv if "=" in a]
    names = list(dict.fromkeys(a for a in argv if "=" not in a))      # each figure once
    try:
        where = str(conf.conf_dir())
    except conf.ConfDirError as exc:
        cli.fail(str(exc))
    if any(o.lstrip("+~").split("=", 1)[0] in ("figure",) for o in overrides):
        cli.fail("figure: name the figures as arguments (python -m pipeline.figures fig03 fig05), not figure=…")
    t_start = time.perf_counter()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=where, version_base=None):
        try:
            known = conf.figures()
            names = names or known
            for name in names:
                if name not in known:
                    cli.fail(f"figure: unknown figure {name!r}; known: {', '.join(known)}")
            resolved = _resolve_all(names, overrides)
            # the plots are drawn in one other process (imports once), each as soon as its store is done,
            # while this one goes on computing the next figures
            with cli.guarded(), ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool, \
                    Shared() as clusters:
                warm_kernels(resolved)
                plots = []
                for r in resolved:
                    t0 = time.perf_counter()
                    run.compute(r, clusters)
                    print(f"{r.sweep.figure}: compute {time.perf_counter() - t0:.1f} s", flush=True)
                    plots.append(pool.submit(_plot, r))
                codes = [f.result() for f in plots]
            code = next((c for c in codes if c), 0)
            if code:
                sys.exit(code)
        finally:
            GlobalHydra.instance().clear()
    print(f"figures: {len(resolved)} in {time.perf_counter() - t_start:.1f} s in one process", flush=True)


if __name__ == "__main__":
    main()
