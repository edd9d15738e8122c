"""Compute stage: the figure's sweep on dask, written block by block to zarr.

    python -m pipeline.compute figure=fig03 [overrides…]
    python -m pipeline.compute -m figure=fig03 params.vr=0.005,0.01,0.02

Reruns with the same config reuse the store; an interrupted run resumes.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import hydra
import numpy as np
import xarray as xr
from omegaconf import DictConfig

from fistage.params import LONG_NAMES, UNITS

from . import analyses, cli
from .config import config_hash, effective_solver, panels, register, store_path, validate
from .grid import Grid
from .store import Store, locked, provenance, template


def compute(cfg: DictConfig, overrides: list[str]) -> Path:
    """Bring the figure's store up to date; return its path."""
    validate(cfg)
    name = cfg.figure.name
    if cfg.figure.analysis == "identification":
        from .identify import compute as identify

        return identify(cfg, store_path(cfg, overrides), config_hash(cfg))
    panel_list = panels(cfg.figure)
    grids = {p.name: Grid.from_panel(cfg, p) for p in panel_list}
    kinds = {p.name: analyses.get(p.analysis) for p in panel_list}
    variables = {name: kind.variables(cfg) for name, kind in kinds.items()}
    path = store_path(cfg, overrides)
    with locked(path, name):
        return _compute(cfg, name, panel_list, grids, kinds, variables, path)


def _compute(cfg, name, panel_list, grids, kinds, variables, path) -> Path:
    digest = config_hash(cfg)
    store = Store(path, grids, variables)
    state = store.status(digest)
    if state == "complete":
        print(f"{name}: cached, {path}", flush=True)
        return path
    if state == "stale":
        print(f"{name}: {path} was made by another config or is unreadable; recomputing", flush=True)
    if state in ("missing", "stale"):
        prov = provenance(cfg, digest)
        store.create({p.name: template(grids[p.name], variables[p.name], prov, p.title, p.marks,
                                       kinds[p.name].coords(cfg), [str(c.get("label", i)) for i, c in
                                                                   enumerate(p.cases)], p.show, _tail_start(cfg))
                      for p in panel_list}, prov)
    todo = store.missing()
    total = store.n_blocks()
    if state == "partial":
        print(f"{name}: resuming, {total - len(todo)} of {total} blocks already stored", flush=True)
    n_points = sum((b.stop - b.start) * math.prod(grids[b.panel].shape[2:]) for b in todo)
    print(f"{name}: {n_points} grid points in {len(todo)} blocks → {path}", flush=True)
    from .cluster import client

    with client(cfg.cluster) as c:
        try:
            _run_blocks(c, cfg, grids, store, todo)
            _derive(c, cfg, grids, store)
        except KeyboardInterrupt:
            done = total - len(store.missing())
            print(f"\ninterrupted: {done} of {total} blocks are kept in {path}; "
                  "rerun the same command to resume", file=sys.stderr, flush=True)
            raise SystemExit(130)
    store.finalize()
    print(f"{name}: done, {path}", flush=True)
    return path


def _tail_start(cfg) -> float:
    sv = effective_solver(cfg)
    return float(sv.horizon_tn) * (1.0 - float(sv.tail))


def _run_blocks(c, cfg, grids, store, todo) -> None:
    from distributed import as_completed

    from .progress import bar

    if not todo:
        return
    opts = {name: analyses.get(g.analysis).options(cfg) for name, g in grids.items()}
    futures = {}
    for block in todo:
        grid = grids[block.panel]
        fut = c.submit(analyses.run_block, grid.analysis, opts[block.panel], grid.systems[block.system], grid.base,
                       grid.block_axes(block), grid.derived, grid.cases, pure=False)
        futures[fut] = block
    try:
        with bar(total=len(todo), desc=f"{cfg.figure.name} grid", enabled=cfg.cluster.progress) as progress:
            for fut in as_completed(futures):
                store.write(futures[fut], fut.result())
                progress.update(1)
    finally:
        for fut in futures:
            fut.cancel()


def _derive(c, cfg, grids, store) -> None:
    """Results that need a panel's whole grid: the refined boundaries (linear maps)."""
    for panel, grid in grids.items():
        if grid.analysis == "linear" and len(grid.axes) >= 2:
            store.add(panel, _boundaries(c, cfg, grid, store.read(panel, "margin")))
        store.finish_panel(panel)


def _boundaries(c, cfg, grid: Grid, margin: np.ndarray) -> xr.Dataset:
    from .progress import bar

    names = list(grid.axes)
    family_names, (xn, yn) = names[:-2], names[-2:]
    family_shape = tuple(len(grid.axes[n]) for n in family_names)
    plane = {xn: grid.axes[xn], yn: grid.axes[yn]}
    log = tuple(grid.scales[n] == "log" for n in (xn, yn))
    jobs = {}
    for s, system in enumerate(grid.systems):
        for idx in np.ndindex(*family_shape):
            family = {n: float(grid.axes[n][i]) for n, i in zip(family_names, idx)}
            fut = c.submit(analyses.boundary_block, system, grid.base, grid.derived, family, plane,
                           margin[(s, *idx)], log, float(cfg.figure.boundary_rtol), pure=False)
            jobs[fut] = (s, *idx)
    results = {}
    from distributed import as_completed

    with bar(total=len(jobs), desc=f"{cfg.figure.name} boundaries", enabled=cfg.cluster.progress) as progress:
        for fut in as_completed(jobs):
            results[jobs[fut]] = fut.result()
            progress.update(1)
    n = max([1] + [len(bx) for bx, _ in results.values()])
    bx = np.full((len(grid.systems), *family_shape, n), np.nan)
    by = np.full_like(bx, np.nan)
    for key, (x, y) in results.items():
        bx[key][: len(x)], by[key][: len(y)] = x, y
    dims = ("system", *family_names, "vertex")
    return xr.Dataset({
        "boundary_x": (dims, bx, {"parameter": xn, "units": UNITS[xn], "long_name": f"boundary: {LONG_NAMES[xn]}",
                                  "description": "vertices of the margin = 0 polylines, NaN between polylines, "
                                                 f"located to relative tolerance {cfg.figure.boundary_rtol:g}"}),
        "boundary_y": (dims, by, {"parameter": yn, "units": UNITS[yn], "long_name": f"boundary: {LONG_NAMES[yn]}",
                                  "description": "as boundary_x"}),
    })


register()


@hydra.main(config_path="../conf", config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    compute(cfg, cli.task_overrides())


if __name__ == "__main__":
    cli.run(main)
