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
beside this one (the only one that imports matplotlib), while the next figures are computed. No kernel
runs here: on a cold numba cache the first worker that needs a kernel compiles it while any other that
needs it waits and then loads it (:mod:`fistage.compilelock`). The stores are those of the two Hydra
apps, byte for byte in their data (``tests/test_onepass.py``). Multirun sweeps (``-m``) stay
with the apps.

Figures overlap (``--overlap N``, default 3; 1: one after the other): up to N figures' compute stages
run at once, each in a thread of this process submitting to the same cluster, so that while one
figure's last long task holds a worker the next figures' tasks run on the other. The figures whose
analysis is computed whole (a few long tasks that cannot be cut into blocks: Figs. 23, 28) start
first, the grid figures' blocks fill the workers around them; the scheduler hands a worker a task
only when it is free (``worker-saturation`` 1), and the earlier-submitted figure's tasks first. What
each figure prints comes out in the order the figures were named: the first unfinished figure's
lines as they come, a later one's held until every figure before it is done (a progress bar's final
state only). Ctrl-C interrupts every running figure: each keeps what it stored, and a rerun resumes.
``--timeline FILE`` records every task's worker, start and stop (JSON) and prints how busy the
workers were from the cluster's start to the last figure's end.
"""

from __future__ import annotations

import contextvars
import ctypes
import io
import json
import multiprocessing
import queue
import re
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import dask
from distributed.diagnostics.plugin import SchedulerPlugin
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from . import cli, conf, identity, progress, run
from .cluster import Shared
from .spec import Resolved, resolve


def _plot(resolved: Resolved, shipped: dict | None = None) -> int:
    """The plot stage of one figure (in the plotting process): its exit status, having said why. ``shipped``:
    the figure's shipped config as resolved in the computing process (:func:`pipeline.identity.known`), so
    that it is not composed again here."""
    from .plot import plot  # noqa: PLC0415 (here, in the plotting process: this one never imports matplotlib)

    identity.adopt(shipped or {})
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


#: which figure (its index in the order named) the running code computes; None: this process's own lines
_SLOT: contextvars.ContextVar = contextvars.ContextVar("figure_slot", default=None)


class _InOrder:
    """The lines of figures computed side by side, in the order the figures were named: the first
    unfinished figure (the head) writes straight through; a later figure's writes are held until every
    figure before it is done, then written at once, a progress bar's (``\\r``-rewritten) line as its
    final state only."""

    def __init__(self, n: int):
        self.lock = threading.Lock()
        self.head, self.done = 0, [False] * n
        self.held: list[list] = [[] for _ in range(n)]

    def shown(self) -> bool:
        """Whether the calling figure's lines are written as they come (a progress bar started now is drawn)."""
        slot = _SLOT.get()
        with self.lock:
            return slot is None or slot == self.head

    def write(self, stream, text: str) -> None:
        slot = _SLOT.get()
        with self.lock:
            if slot is None or slot == self.head:
                stream.write(text)
            else:
                self.held[slot].append((stream, text))

    def finish(self, slot: int) -> None:
        with self.lock:
            self.done[slot] = True
            while self.head < len(self.done) and self.done[self.head]:
                self.head += 1
                if self.head < len(self.done):
                    self._release(self.head)

    def release_all(self) -> None:
        with self.lock:
            for slot in range(self.head + 1, len(self.done)):
                self._release(slot)
            self.head = len(self.done)

    def _release(self, slot: int) -> None:
        streams = []
        for stream, text in self.held[slot]:
            if streams and streams[-1][0] is stream:
                streams[-1][1].append(text)
            else:
                streams.append((stream, [text]))
        for stream, texts in streams:
            stream.write(_final_states("".join(texts)))
            stream.flush()
        self.held[slot] = []


_ESCAPE = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def _final_states(text: str) -> str:
    """Every line as it was last drawn: the part after its last carriage return (tqdm redraws a bar so),
    terminal escapes and the blank lines of a bar's position left out."""
    lines = (next((p for p in reversed(line.split("\r")) if p), "") for line in _ESCAPE.sub("", text).split("\n"))
    kept = [line for line in lines if line.strip()]
    return "".join(line + "\n" for line in kept)


class _Routed(io.TextIOBase):
    """``sys.stdout`` / ``sys.stderr`` while figures overlap: every write goes through :class:`_InOrder`."""

    def __init__(self, order: _InOrder, real):
        self.order, self.real = order, real

    def write(self, text: str) -> int:
        self.order.write(self.real, text)
        return len(text)

    def flush(self) -> None:
        self.real.flush()

    def isatty(self) -> bool:
        return self.real.isatty()

    def fileno(self) -> int:
        return self.real.fileno()

    @property
    def encoding(self):
        return getattr(self.real, "encoding", "utf-8")


class _Timeline(SchedulerPlugin):
    """Every finished task's worker, start and stop (the workers' clocks: this machine's)."""

    def __init__(self):
        self.tasks: list[tuple[str, float, float]] = []
        self.started = time.time()

    def transition(self, key, start, finish, *args, **kwargs):
        if start == "processing" and finish in ("memory", "erred"):
            for ss in kwargs.get("startstops", ()):
                if ss.get("action") == "compute":
                    self.tasks.append((str(kwargs.get("worker")), float(ss["start"]), float(ss["stop"])))


def busy(tasks: list[tuple[str, float, float]], t0: float, t1: float, workers: list[str]) -> dict[str, float]:
    """Seconds each worker spent computing tasks within [t0, t1] (overlapping intervals counted once)."""
    out = {}
    for w in workers:
        spans = sorted((max(a, t0), min(b, t1)) for x, a, b in tasks if x == w and b > t0 and a < t1)
        total, end = 0.0, -float("inf")
        for a, b in spans:
            if b > end:
                total += b - max(a, end)
                end = b
        out[w] = total
    return out


def _report_timeline(path: Path, timelines: list, windows: dict[str, tuple[float, float]], t_end: float) -> None:
    if not timelines:
        print("timeline: no cluster was started", flush=True)
        return
    plugin, workers = timelines[0]
    t0 = plugin.started
    per = busy(plugin.tasks, t0, t_end, workers)
    span = t_end - t0
    idle = 1 - sum(per.values()) / (len(workers) * span) if span > 0 and workers else 0.0
    figs = {}
    for name, (a, b) in windows.items():
        w = busy(plugin.tasks, a, b, workers)
        figs[name] = {"start": a - t0, "stop": b - t0, "busy": w,
                      "idle_fraction": 1 - sum(w.values()) / (len(workers) * (b - a)) if b > a else 0.0}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"cluster_started": t0, "end": t_end, "workers": workers, "busy": per,
                                "idle_fraction": idle, "figures": figs,
                                "tasks": [(w, a - t0, b - t0) for w, a, b in plugin.tasks]}, indent=1))
    print(f"timeline: {len(plugin.tasks)} tasks; from the cluster's start to the last figure's end, {span:.1f} s: "
          f"workers busy {', '.join(f'{v:.1f} s' for v in per.values())}; idle {100 * idle:.1f} % of worker time; "
          f"{path}", flush=True)


def _raise_in(thread: threading.Thread, exc: type) -> None:
    """Raise ``exc`` in another thread (at its next bytecode: a wait there is in short steps)."""
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread.ident), ctypes.py_object(exc))


def start_order(resolved: list[Resolved]) -> list[int]:
    """The order the figures start in: those computed whole first (their few long tasks cannot be cut into
    blocks, so they start while grid blocks can still fill the other worker), then the rest, each group in
    the order named."""
    whole = [i for i, r in enumerate(resolved) if any(p.kind.whole is not None for p in r.sweep.panels)]
    return whole + [i for i in range(len(resolved)) if i not in whole]


def _compute_one(r: Resolved, clusters) -> None:
    t0 = time.perf_counter()
    run.compute(r, clusters)
    print(f"{r.sweep.figure}: compute {time.perf_counter() - t0:.1f} s", flush=True)


def compute_all(resolved: list[Resolved], clusters, overlap: int, done, windows: dict | None = None) -> None:
    """Every figure's compute stage, up to ``overlap`` at once (1: one after the other, here); ``done(i)``
    is called in this thread as figure ``i`` is done (e.g. to draw it). A failure stops the figures not yet
    started, lets those running end, and is raised in the order named; Ctrl-C (here) interrupts every
    running figure (each keeps what it stored), then is raised."""
    def window(i, a):
        if windows is not None:
            windows[resolved[i].sweep.figure] = (a, time.time())

    if overlap <= 1 or len(resolved) == 1:
        for i, r in enumerate(resolved):
            a = time.time()
            _compute_one(r, clusters)
            window(i, a)
            done(i)
        return
    order = _InOrder(len(resolved))
    finished: queue.Queue = queue.Queue()
    errors: dict[int, BaseException] = {}
    running: dict[int, threading.Thread] = {}

    def work(i):
        _SLOT.set(i)
        progress.SHOWN.set(order.shown)
        a = time.time()
        try:
            _compute_one(resolved[i], clusters)
        except BaseException as exc:             # noqa: BLE001 (raised again in the main thread)
            finished.put((i, exc))
        else:
            finished.put((i, None))
        finally:
            window(i, a)

    todo = start_order(resolved)
    out, err = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Routed(order, out), _Routed(order, err)
    try:
        try:
            while running or (todo and not errors):
                while todo and not errors and len(running) < overlap:
                    i = todo.pop(0)
                    running[i] = threading.Thread(target=contextvars.Context().run, args=(work, i), daemon=True,
                                                  name=f"compute {resolved[i].sweep.figure}")
                    running[i].start()
                try:
                    i, exc = finished.get(timeout=0.2)
                except queue.Empty:
                    continue
                running.pop(i).join()
                order.finish(i)
                if exc is not None:
                    errors[i] = exc
                else:
                    done(i)
        except KeyboardInterrupt:
            for t in running.values():
                _raise_in(t, KeyboardInterrupt)
            for t in running.values():
                t.join()
            while not finished.empty():
                i, exc = finished.get()
                errors[i] = exc if exc is not None else errors.get(i)
            order.release_all()
            raise
        order.release_all()
    finally:
        sys.stdout, sys.stderr = out, err
    if errors:
        first = min(i for i, e in errors.items() if e is not None)
        raise errors[first]


def _flags(argv: list[str]) -> tuple[list[str], int, Path | None]:
    """``--overlap N`` and ``--timeline FILE`` (also ``--flag=value``) out of the arguments."""
    rest, overlap, timeline = [], 3, None
    it = iter(argv)
    for a in it:
        name, eq, value = a.partition("=")
        if name in ("--overlap", "--timeline"):
            if not eq:
                value = next(it, None)
                if value is None:
                    cli.fail(f"{name}: needs a value")
            if name == "--overlap":
                if not value.isdigit() or int(value) < 1:
                    cli.fail(f"--overlap: must be an integer ≥ 1 (got {value!r})")
                overlap = int(value)
            else:
                timeline = Path(value)
        elif a.startswith("--"):
            cli.fail(f"{name}: unknown option (known: --overlap N, --timeline FILE, --help)")
        else:
            rest.append(a)
    return rest, overlap, timeline


def main(argv: list[str] | None = None) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return
    if any(a in ("-m", "--multirun") for a in argv):
        cli.fail("-m: multirun sweeps run through python -m pipeline.compute / pipeline.plot")
    argv, overlap, timeline = _flags(argv)
    overrides = [a for a in argv if "=" in a]
    names = list(dict.fromkeys(a for a in argv if "=" not in a))      # each figure once
    try:
        where = str(conf.conf_dir())
    except conf.ConfDirError as exc:
        cli.fail(str(exc))
    if any(o.lstrip("+~").split("=", 1)[0] in ("figure",) for o in overrides):
        cli.fail("figure: name the figures as arguments (python -m pipeline.figures fig03 fig05), not figure=…")
    t_start = time.perf_counter()
    timelines, windows = [], {}

    def started(c):
        if timeline is not None and getattr(c, "cluster", None) is not None:
            plugin = _Timeline()
            c.cluster.scheduler.add_plugin(plugin)
            timelines.append((plugin, sorted(c.scheduler_info()["workers"])))

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=where, version_base=None):
        try:
            known = conf.figures()
            names = names or known
            for name in names:
                if name not in known:
                    cli.fail(f"figure: unknown figure {name!r}; known: {', '.join(known)}")
            resolved = _resolve_all(names, overrides)
            if not overrides:       # each composed from figure=<name> alone: the shipped config, not composed again
                identity.adopt({}, {r.sweep.figure: r for r in resolved})
            for r in resolved:      # every store's name (the shipped configs composed, the code digested) here, in
                identity.store_path(r)      # this one thread, before the figures run side by side in threads
            # the plots are drawn in one other process (imports once), each as soon as its store is done,
            # while this one goes on computing the next figures
            saturation = {"distributed.scheduler.worker-saturation": 1.0} if overlap > 1 else {}
            with cli.guarded(), ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool, \
                    dask.config.set(saturation), Shared(started) as clusters:
                plots = {}

                def draw(i):
                    plots[i] = pool.submit(_plot, resolved[i], identity.known([resolved[i].sweep.figure]))

                compute_all(resolved, clusters, overlap, draw, windows)
                t_end = time.time()
                if timeline is not None:
                    _report_timeline(timeline, timelines, windows, t_end)
                codes = [plots[i].result() for i in sorted(plots)]
            code = next((c for c in codes if c), 0)
            if code:
                sys.exit(code)
        finally:
            GlobalHydra.instance().clear()
    print(f"figures: {len(resolved)} in {time.perf_counter() - t_start:.1f} s in one process", flush=True)


if __name__ == "__main__":
    main()
