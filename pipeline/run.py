"""Bring a figure's store up to date: cut the sweep into blocks, run them on a dask client,
write each as it finishes, resume what an interrupted run left, derive whole-grid results.

Everything here takes the typed spec (:mod:`pipeline.spec`); which analysis runs is asked of
the registry (:mod:`pipeline.analyses`), never decided by name.
"""

from __future__ import annotations

import contextvars
import math
import queue
import sys
import threading
from pathlib import Path

import yaml
from distributed import as_completed

from . import analyses, identity
from . import dataset as D
from .analyses.parts import Parts
from .cluster import client, workers_write
from .grid import Grid
from .progress import bar
from .spec import PanelSpec, Resolved, Sweep
from .store import (
    BlockTarget,
    DamagedStore,
    Store,
    StoreError,
    describe,
    locked,
    open_complete,
    provenance,
    template,
    write_whole,
)


def grids(sweep: Sweep) -> dict[str, Grid]:
    return {p.name: Grid.from_panel(sweep.params, p, p.kind.whole_first_axis) for p in sweep.panels}


def _panel_template(p: PanelSpec, grid: Grid):
    kind = p.kind
    family = grid.family_defaults(p.plane) if p.plane else {}
    attrs = D.panel_attrs(p.name, kind.name, p.analysis, p.plane, family, p.derived, kind.tail_start(p.options))
    return template(grid, kind.variables(p.options), attrs, kind.coords(p.options))


def root_attrs(resolved: Resolved, config_hash: str) -> dict:
    return D.root_attrs(resolved.sweep.figure, config_hash, identity.distinguishing_overrides(resolved),
                        yaml.safe_dump(resolved.science, sort_keys=False, allow_unicode=True), provenance())


def compute(resolved: Resolved, clients=client) -> Path:
    """Bring the figure's store up to date; return its path. ``clients(cluster config)`` gives the
    context in which a dask client is used: by default a cluster started for this figure and closed
    after it, or one shared by several figures (:class:`pipeline.cluster.Shared`)."""
    path = identity.store_path(resolved)
    with locked(path, resolved.sweep.figure):
        whole = [p for p in resolved.sweep.panels if p.kind.whole is not None]
        if whole:
            return _compute_whole(resolved, whole, path, clients)
        return _compute_grid(resolved, path, clients)


def _compute_whole(resolved: Resolved, panels: list[PanelSpec], path: Path, clients=client) -> Path:
    """Analyses computed at once, no grid. Each panel is one task, or one per part when its analysis
    declares independent parts (:class:`pipeline.analyses.parts.Parts`: Fig. 28's fronts), joined here.
    A single task runs in this process (identification: no cluster); several run side by side on the
    cluster (Fig. 23's two branches, Fig. 28's fronts). Nothing is written until all are done."""
    name = resolved.sweep.figure
    digest = identity.digest(resolved.sweep)
    try:
        if next(iter(open_complete(path).values())).attrs.get(D.HASH) == digest:   # every array checked
            print(f"{name}: cached, {path}", flush=True)
            return path
    except DamagedStore as exc:
        if exc.damage:
            print(f"{name}: {path}: {describe(exc.damage)}; recomputing it", flush=True)
    except StoreError:
        pass
    params = resolved.sweep.params
    tasks = [(i, *task) for i, p in enumerate(panels) for task in _whole_tasks(p, params)]
    if len(tasks) > 1:
        with clients(resolved.cluster) as c:
            done = _side_by_side(c, [(fn, args) for _, fn, args, _ in tasks],
                                 sorted(range(len(tasks)), key=lambda t: -tasks[t][3]))
    else:
        done = [fn(*args) for _, fn, args, _ in tasks]
    results = []
    for i, p in enumerate(panels):
        mine = [r for (j, *_), r in zip(tasks, done) if j == i]
        results.append(p.kind.whole.join(params, p.options, mine) if isinstance(p.kind.whole, Parts) else mine[0])
    groups, after = {}, []
    for p, result in zip(panels, results):
        for group, ds in result.groups.items():
            role = str(ds.attrs.get(D.ROLE, group))
            groups[group] = ds.assign_attrs(D.panel_attrs(group, role, p.analysis, (), {}, {}))
        if p.kind.after is not None:
            after.append((p, result))
    _moved_aside(name, path, write_whole(path, groups, root_attrs(resolved, digest)))
    for p, result in after:
        line = p.kind.after(result, resolved.sweep.params, p.options)
        if line:
            print(f"{name}: {line}", flush=True)
    print(f"{name}: done, {path}", flush=True)
    return path


def _whole_tasks(p: PanelSpec, params) -> list[tuple]:
    """A whole panel's tasks ``(fn, args, cost)``: one per part of an analysis in parts, in key order,
    with the part's rough relative cost; else one, of cost 1."""
    whole = p.kind.whole
    if isinstance(whole, Parts):
        return [(whole.part, (params, p.options, key), whole.cost(p.options, key) if whole.cost else 1.0)
                for key in whole.keys(p.options)]
    return [(whole, (params, p.options), 1.0)]


def _side_by_side(c, tasks: list[tuple], order: list[int]) -> list:
    """``fn(*args)`` of every task on the cluster, started in ``order`` (the dearest first), results in
    task order. No more tasks are in flight than the cluster has threads (at least two), so that each
    starts on the first worker that is free rather than queued behind another on a busy one."""
    slots = max(2, sum(c.nthreads().values()))
    todo, results, running = list(order), [None] * len(tasks), {}
    try:
        pending = as_completed()
        while todo or running:
            while todo and len(running) < slots:
                i = todo.pop(0)
                fn, args = tasks[i]
                fut = c.submit(fn, *args, pure=False)
                running[fut] = i
                pending.add(fut)
            fut = next(pending)
            results[running.pop(fut)] = fut.result()
    finally:
        for fut in running:
            fut.cancel()
    return results


def _compute_grid(resolved: Resolved, path: Path, clients=client) -> Path:
    sweep = resolved.sweep
    name = sweep.figure
    digest = identity.digest(sweep)
    gs = grids(sweep)
    variables = {p.name: p.kind.variables(p.options) for p in sweep.panels}
    store = Store(path, gs, variables)
    state = store.status(digest)              # the data of every completed block are checked
    if state == "complete":
        print(f"{name}: cached, {path}", flush=True)
        return path
    if state == "stale":
        print(f"{name}: {path} was made by another config or code version; recomputing", flush=True)
    elif state == "damaged":
        print(f"{name}: {path}: {describe(store.damaged)}; recomputing the whole store", flush=True)
    elif store.damaged:                       # partial: the damaged blocks are marked to be recomputed
        print(f"{name}: {path}: {describe(store.damaged)}; recomputing "
              f"{'it' if len(store.damaged) == 1 else 'them'}", flush=True)
    if state in ("missing", "stale", "unreadable", "damaged"):
        templates = {p.name: _panel_template(p, gs[p.name]) for p in sweep.panels}
        _moved_aside(name, path, store.create(templates, root_attrs(resolved, digest)))
    todo = store.missing()
    total = store.n_blocks()
    if state == "partial" and not store.damaged:
        print(f"{name}: resuming, {total - len(todo)} of {total} blocks already stored", flush=True)
    n_points = sum((b.stop - b.start) * math.prod(gs[b.panel].shape[2:]) for b in todo)
    print(f"{name}: {n_points} grid points in {len(todo)} blocks → {path}", flush=True)
    progress = resolved.cluster.progress
    with clients(resolved.cluster) as c:
        try:
            derived = _Derived(c, sweep, gs, store, progress)
            _run_blocks(c, sweep, gs, store, todo, progress, workers_write(resolved.cluster), derived)
            derived.write(wait=True)
        except KeyboardInterrupt:
            done = total - len(store.missing())
            print(f"\ninterrupted: {done} of {total} blocks are kept in {path}; "
                  "rerun the same command to resume", file=sys.stderr, flush=True)
            raise SystemExit(130)
    store.finalize()
    print(f"{name}: done, {path}", flush=True)
    return path


def _moved_aside(name: str, path: Path, aside: Path | None) -> None:
    if aside is not None:
        print(f"{name}: {path} is not a readable store made here (unreadable, not a store, or a link); "
              f"moved it aside to {aside}; recomputing", flush=True)


def _write_block(target: BlockTarget, block, kernel, options, system, base, axes, derived, cases) -> int:
    """One dask task that writes its own result: a block computed, then written into its region of the
    store (its own chunks) where it ran; only its checksum travels back."""
    return target.write(block, analyses.run_block(kernel, options, system, base, axes, derived, cases))


def _run_blocks(c, sweep: Sweep, gs: dict[str, Grid], store: Store, todo, progress: bool,
                workers_write: bool = False, derived: "_Derived | None" = None) -> None:
    """Every block on the cluster. With ``workers_write`` each block is written by the worker that
    computed it (its region is its own chunks), otherwise here; either way it is marked complete here,
    once written, a batch of finished blocks at a time (an interrupted run keeps every block marked).
    A panel whose blocks are all marked has its derived results started (``derived``) at once."""
    left = {p.name: 0 for p in sweep.panels}
    for block in todo:
        left[block.panel] += 1
    lock = derived.lock if derived is not None else threading.Lock()
    for p in sweep.panels:
        if derived is not None and not left[p.name]:
            derived.start(p)
    if not todo:
        return
    panels = {p.name: p for p in sweep.panels}
    futures, writes = {}, set()
    for block in todo:
        grid, p = gs[block.panel], panels[block.panel]
        args = (p.kind.kernel, p.options, grid.systems[block.system], grid.base, grid.block_axes(block),
                grid.derived, grid.cases)
        if workers_write and store.worker_writable(block.panel):
            fut = c.submit(_write_block, store.target(block.panel), block, *args, pure=False)
            writes.add(fut)
        else:
            fut = c.submit(analyses.run_block, *args, pure=False)
        futures[fut] = block
    try:
        with bar(total=len(todo), desc=f"{sweep.figure} grid", enabled=progress) as pbar:
            for batch in as_completed(futures).batches():
                written = []
                try:
                    for fut in batch:
                        block = futures[fut]
                        result = fut.result()
                        with lock:
                            written.append((block, result if fut in writes
                                            else store.target(block.panel).write(block, result)))
                finally:
                    with lock:
                        store.mark(written)
                pbar.update(len(written))
                if derived is not None:
                    for block, _ in written:
                        left[block.panel] -= 1
                        if not left[block.panel]:
                            derived.start(panels[block.panel])
                    derived.write()
    finally:
        for fut in futures:
            fut.cancel()


class _Derived:
    """Results that need a panel's whole grid (e.g. refined boundaries), then the panel is whole; a panel
    already whole (none of its blocks recomputed, its derived results not damaged) is left as it is.

    Each panel's derive starts as soon as its grid is whole (:meth:`start`), in a thread of its own here,
    its tasks on the cluster, while the other panels' blocks and derives still run (Fig. 27's four panels
    each refine their boundaries in one task); what it derived is written, and the panel marked whole, here
    (:meth:`write`), as soon as it is done (an interrupted run keeps it)."""

    def __init__(self, c, sweep: Sweep, gs: dict[str, Grid], store: Store, progress: bool):
        self.c, self.sweep, self.gs, self.store, self.progress = c, sweep, gs, store, progress
        self.lock = threading.Lock()             # the store: read by the derives, written here
        self.done: queue.Queue = queue.Queue()
        self.running = 0

    def start(self, p: PanelSpec) -> None:
        with self.lock:
            if self.store.is_whole(p.name):
                return
        self.running += 1
        if p.kind.derive is None or not p.plane:
            self.done.put((p, None, None))
        else:   # a daemon thread: an interrupted run is not held by a derive waiting on the cluster; it runs
            # in this thread's context (pipeline.figures tells by it which figure its output belongs to)
            threading.Thread(target=contextvars.copy_context().run, args=(self._derive, p), daemon=True).start()

    def _derive(self, p: PanelSpec) -> None:
        def run(fn, tasks, desc):
            return _map(self.c, fn, tasks, f"{self.sweep.figure} {desc}", self.progress)

        def read(var, panel=p.name):
            with self.lock:
                return self.store.read(panel, var)

        try:
            self.done.put((p, p.kind.derive(run, self.gs[p.name], p.plane, p.options, read), None))
        except BaseException as exc:             # noqa: BLE001 (raised again in the thread that writes)
            self.done.put((p, None, exc))

    def write(self, wait: bool = False) -> None:
        """Write what the derives finished (with ``wait``: every derive started, as each finishes)."""
        while self.running:
            try:   # a wait in short steps: an interrupt raised in this thread (not the main one) gets through
                p, ds, exc = self.done.get(timeout=0.1) if wait else self.done.get(block=False)
            except queue.Empty:
                if wait:
                    continue
                return
            self.running -= 1
            if exc is not None:
                raise exc
            with self.lock:
                if ds is not None:
                    self.store.add(p.name, ds)
                self.store.finish_panel(p.name)


def _map(c, fn, tasks: list[tuple], desc: str, progress: bool) -> list:
    """``fn(*args)`` for every task on the cluster, results in task order, with a progress bar."""
    futures = {c.submit(fn, *args, pure=False): i for i, args in enumerate(tasks)}
    results = [None] * len(tasks)
    with bar(total=len(tasks), desc=desc, enabled=progress) as pbar:
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            pbar.update(1)
    return results

