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
from omegaconf import DictConfig

from . import analyses, cli
from .config import config_hash, register, store_path, validate
from .grid import Grid
from .store import Store, template


def compute(cfg: DictConfig, overrides: list[str]) -> Path:
    """Bring the figure's store up to date; return its path."""
    validate(cfg)
    grid = Grid.from_config(cfg)
    variables = analyses.variables(cfg.figure)
    path = store_path(cfg, overrides)
    digest = config_hash(cfg)
    store = Store(path, grid, variables)
    state = store.status(digest)
    if state == "complete":
        print(f"{cfg.figure.name}: cached, {path}", flush=True)
        return path
    if state == "stale":
        print(f"{cfg.figure.name}: {path} was made by another config or is unreadable; recomputing", flush=True)
    if state in ("missing", "stale"):
        store.create(template(grid, variables, cfg, digest))
    todo = store.missing()
    total = len(grid.blocks())
    if state == "partial":
        print(f"{cfg.figure.name}: resuming, {total - len(todo)} of {total} blocks already stored", flush=True)
    n_points = sum(b.stop - b.start for b in todo) * math.prod(grid.shape[2:])
    print(f"{cfg.figure.name}: {n_points} grid points in {len(todo)} blocks → {path}", flush=True)
    _run_blocks(cfg, grid, store, todo)
    store.finalize()
    print(f"{cfg.figure.name}: done, {path}", flush=True)
    return path


def _run_blocks(cfg, grid, store, todo) -> None:
    from distributed import as_completed

    from .cluster import client
    from .progress import bar

    analysis = cfg.figure.analysis
    opts = analyses.options(cfg.figure)
    with client(cfg.cluster) as c:
        futures = {}
        for block in todo:
            fut = c.submit(analyses.run_block, analysis, opts, grid.systems[block.system], grid.base,
                           grid.block_axes(block), pure=False)
            futures[fut] = block
        try:
            with bar(total=len(todo), desc=cfg.figure.name, enabled=cfg.cluster.progress) as progress:
                for fut in as_completed(futures):
                    store.write(futures[fut], fut.result())
                    progress.update(1)
        except KeyboardInterrupt:
            for fut in futures:
                fut.cancel()
            done = len(grid.blocks()) - len(store.missing())
            print(f"\ninterrupted: {done} of {len(grid.blocks())} blocks are kept in {store.path}; "
                  "rerun the same command to resume", file=sys.stderr, flush=True)
            raise SystemExit(130)


register()


@hydra.main(config_path="../conf", config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    compute(cfg, cli.task_overrides())


if __name__ == "__main__":
    cli.run(main)
