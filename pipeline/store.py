"""Zarr stores of sweep results: creation, block writes, completeness, cache checks.

A store is created up front with every variable's metadata, coordinates and
provenance, its data unwritten (fill values). Each finished block is written
into its region right away, then marked in the ``completed`` record (system ×
block), so an interrupted run keeps what it finished and a rerun computes only
the blocks still missing. The dataset attribute ``complete`` is set once every
block is in; readers refuse a store without it.
"""

from __future__ import annotations

import datetime as _dt
import json
import shutil
import subprocess
from pathlib import Path

import dask.array as da
import numpy as np
import xarray as xr
import zarr
from omegaconf import DictConfig, OmegaConf

from fistage.params import LONG_NAMES, UNITS, Params

from .analyses import Variable
from .grid import Block, Grid

ZARR_FORMAT = 2


class StoreError(RuntimeError):
    """A store is missing, incomplete, or was made by another config."""


def versions() -> dict[str, str]:
    import dask, distributed, numpy, scipy  # noqa: E401
    import fistage

    mods = {"fistage": fistage, "numpy": numpy, "scipy": scipy, "dask": dask, "distributed": distributed,
            "xarray": xr, "zarr": zarr}
    return {k: getattr(m, "__version__", "unknown") for k, m in mods.items()}


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        commit = out.stdout.strip() or "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, timeout=5, cwd=Path(__file__).resolve().parent).stdout.strip()
        return commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def template(grid: Grid, variables: list[Variable], cfg: DictConfig, config_hash: str) -> xr.Dataset:
    """The dataset's skeleton: coordinates, lazy fill-valued variables, provenance."""
    coords: dict = {"system": ("system", np.array(grid.systems, dtype="U8"),
                               {"long_name": "stage: alpha = rigid, beta = with friction isolator"})}
    for name, values in grid.axes.items():
        coords[name] = (name, values, {"units": UNITS[name], "long_name": LONG_NAMES[name]})
    defaults = Params().as_dict()
    for name, value in grid.base.items():   # where the grid sits: parameters away from Table 1 / Eq. 17
        if not np.isclose(value, defaults[name], rtol=1e-12, atol=0):
            coords[name] = ((), float(value), {"units": UNITS[name], "long_name": LONG_NAMES[name]})
    data = {}
    for v in variables:
        arr = da.full(grid.shape, v.fill, dtype=v.dtype, chunks=grid.chunks)
        data[v.name] = (grid.dims, arr, {"units": v.units, "long_name": v.long_name, "description": v.description})
    data["completed"] = (("system", "block"), da.zeros((len(grid.systems), grid.n_row_blocks), dtype="int8",
                                                        chunks=-1),
                         {"long_name": "block written (1) or not (0)",
                          "description": f"blocks are runs of {grid.rows} points along {grid.dims[1]}"})
    attrs = {
        "title": str(cfg.figure.title),
        "figure": str(cfg.figure.name),
        "analysis": str(cfg.figure.analysis),
        "config_hash": config_hash,
        "config": OmegaConf.to_yaml(cfg, resolve=True),
        "versions": json.dumps(versions()),
        "git_commit": git_commit(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "complete": 0,
        "source": "fistage: friction-isolator stage stability and simulation pipeline",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


class Store:
    """A sweep's zarr store on disk."""

    def __init__(self, path: Path, grid: Grid, variables: list[Variable]):
        self.path = Path(path)
        self.grid = grid
        self.variables = variables

    # -- state of what is on disk -----------------------------------------------------
    def status(self, config_hash: str) -> str:
        """'missing', 'stale' (another config or unreadable), 'partial' or 'complete'."""
        if not self.path.exists():
            return "missing"
        try:
            group = zarr.open_group(str(self.path), mode="r")
            attrs = dict(group.attrs)
            if attrs.get("config_hash") != config_hash:
                return "stale"
            names = {v.name for v in self.variables} | {"completed"}
            if not names <= set(group.array_keys()):
                return "stale"
            done = np.asarray(group["completed"][...])
            if done.shape != (len(self.grid.systems), self.grid.n_row_blocks):
                return "stale"
        except Exception:  # unreadable or half-written metadata: rebuild, never reuse
            return "stale"
        return "complete" if (done.all() and attrs.get("complete")) else "partial"

    def create(self, ds: xr.Dataset) -> None:
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        encoding = {v.name: {"chunks": self.grid.chunks} for v in self.variables}
        ds.to_zarr(str(self.path), mode="w", compute=False, encoding=encoding, zarr_format=ZARR_FORMAT,
                   consolidated=True)
        # the completion record is small: write its zeros now, so it always exists
        group = zarr.open_group(str(self.path), mode="r+")
        group["completed"][...] = np.zeros(group["completed"].shape, dtype="int8")

    def missing(self) -> list[Block]:
        group = zarr.open_group(str(self.path), mode="r")
        done = np.asarray(group["completed"][...])
        return [b for b in self.grid.blocks() if not done[self.grid.block_index(b)]]

    # -- writing ------------------------------------------------------------------------
    def write(self, block: Block, values: dict[str, np.ndarray]) -> None:
        """Write one block's arrays into its region, then mark it complete."""
        group = zarr.open_group(str(self.path), mode="r+")
        region = (block.system, slice(block.start, block.stop))
        for v in self.variables:
            group[v.name][region] = np.asarray(values[v.name], dtype=v.dtype)
        done = group["completed"]
        done[self.grid.block_index(block)] = 1

    def finalize(self) -> None:
        group = zarr.open_group(str(self.path), mode="r+")
        if not np.asarray(group["completed"][...]).all():
            raise StoreError(f"{self.path}: not every block is written")
        group.attrs["complete"] = 1
        group.attrs["finished"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        zarr.consolidate_metadata(str(self.path))


def open_complete(path: Path) -> xr.Dataset:
    """Open a finished store for reading; refuse one that is missing or incomplete."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such dataset; run the compute stage first")
    try:
        ds = xr.open_zarr(str(path))
    except Exception as exc:
        raise StoreError(f"{path}: unreadable dataset ({exc.__class__.__name__}: {exc})") from None
    if not ds.attrs.get("complete") or "completed" not in ds or not bool(ds["completed"].all()):
        raise StoreError(f"{path}: dataset is incomplete; rerun the compute stage to finish it")
    return ds
