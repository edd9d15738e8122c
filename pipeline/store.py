"""Zarr stores of sweep results: creation, block writes, completeness, cache checks, the lock.

One store per figure: one zarr group per panel (the root group for a figure's
single panel ``main``) holding science only, and the bookkeeping group
``_progress`` (:mod:`pipeline.dataset`). A store is created up front with every
variable's metadata, coordinates and provenance, its data unwritten (fill
values). Each finished block is written into its region right away, then
marked in its panel's completion record, so an interrupted run keeps what it
finished and a rerun computes only the blocks still missing. Derived results
(refined boundaries) are added once a panel's grid is whole, and the root
attribute ``complete`` is set last; readers refuse a store without it.
"""

from __future__ import annotations

import datetime as _dt
import errno
import fcntl
import json
import os
import shutil
import subprocess
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import dask
import dask.array as da
import distributed
import numpy as np
import scipy
import xarray as xr
import zarr

import fistage
from fistage.params import DEFAULTS, LONG_NAMES, UNITS

from . import dataset as D
from .dataset import Variable
from .grid import CASE, Block, Grid

ZARR_FORMAT = 2


class StoreError(RuntimeError):
    """A store is missing, incomplete, or was made by another config."""


@contextmanager
def locked(path: Path, label: str = ""):
    """Hold an exclusive lock on a store while it is computed; a second run waits for the first.

    The lock is a ``flock`` on a sibling file, released by the kernel if its holder dies. The file is
    opened without following a symbolic link and never truncated, so a lock path that points
    elsewhere is refused instead of clobbering what it points to.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = path.with_name(path.name + ".lock")
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise StoreError(f"{lock}: is a symbolic link; remove it (a lock file is never followed)") from None
        raise
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"{label}: another run is computing {path}; waiting for it", flush=True)
            fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def versions() -> dict[str, str]:
    mods = {"fistage": fistage, "numpy": np, "scipy": scipy, "dask": dask, "distributed": distributed,
            "xarray": xr, "zarr": zarr}
    return {k: getattr(m, "__version__", "unknown") for k, m in mods.items()}


def git_commit() -> str:
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                                cwd=here).stdout.strip() or "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, timeout=5, cwd=here).stdout.strip()
        return commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance() -> dict:
    return {"versions": json.dumps(versions()), "git_commit": git_commit(),
            D.CREATED: _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}


def template(grid: Grid, variables: list[Variable], attrs: dict, extra_coords: dict | None = None) -> xr.Dataset:
    """A panel's skeleton: coordinates, lazy fill-valued variables, the panel's attributes."""
    coords: dict = {D.SYSTEM: (D.SYSTEM, np.array(grid.systems, dtype="U8"),
                               {"long_name": "stage: alpha = rigid, beta = with friction isolator"})}
    attrs = dict(attrs)
    case_coords = {}
    for name, values in grid.axes.items():
        if name == CASE:
            coords[name] = (name, values.astype(int), {"long_name": "parameter set (the coordinates along case "
                                                                    "give the parameters each sets)"})
            case_coords, case_attrs = D.case_coords(grid.cases, grid.base)
            coords.update(case_coords)
            attrs.update(case_attrs)
            continue
        coords[name] = (name, values, {"units": UNITS[name], "long_name": LONG_NAMES[name],
                                       "scale": grid.scales[name]})
    for name, (values, cattrs) in (extra_coords or {}).items():
        coords[name] = (name, np.asarray(values), dict(cattrs))
    defaults = DEFAULTS.as_dict()
    for name, value in grid.base.items():   # where the grid sits: parameters away from Table 1 / Eq. 17
        if name in grid.derived or name in case_coords:
            continue
        if not np.isclose(value, defaults[name], rtol=1e-12, atol=0):
            coords[name] = ((), float(value), {"units": UNITS[name], "long_name": LONG_NAMES[name]})
    sizes = {**dict(zip(grid.dims, grid.shape)), **{k: len(v[0]) for k, v in (extra_coords or {}).items()}}
    data = {}
    for v in variables:
        dims = v.dims(grid.dims)
        shape = tuple(sizes[d] for d in dims)
        chunks = tuple(1 if d == D.SYSTEM else (grid.chunks[1] if d == grid.dims[1] else sizes[d]) for d in dims)
        data[v.name] = (dims, da.full(shape, v.fill, dtype=v.dtype, chunks=chunks), v.encode_attrs())
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _open(path: Path, mode: str = "r"):
    # never the consolidated copy: the state of the store is what its own metadata says
    return zarr.open_group(str(path), mode=mode, use_consolidated=False)


@dataclass(frozen=True)
class State:
    """What is on disk: ``missing``, ``damaged`` (unreadable metadata, not a store), ``partial``
    (interrupted) or ``complete``; the root attributes when readable."""

    status: str
    attrs: dict


def inspect(path: Path) -> State:
    """The state of a store, from its own metadata: every panel's arrays and completion records read."""
    path = Path(path)
    if not path.exists():
        return State("missing", {})
    try:
        root = _open(path)
        attrs = dict(root.attrs)
        progress = root[D.PROGRESS]
        whole = bool(attrs.get(D.COMPLETE))
        for panel in D.panel_names(attrs):
            name = D.group_name(panel)
            group = root if name is None else root[name]
            for array in group.array_keys():           # every array's own metadata must be readable
                group[array].metadata
            whole &= bool(progress.attrs.get(D.whole_attr(panel)))
            whole &= bool(np.asarray(progress[D.progress_array(panel)][...]).all())   # missing: damaged
    except Exception:  # unreadable or half-written metadata
        return State("damaged", {})
    return State("complete" if whole else "partial", attrs)


class Store:
    """A figure's zarr store on disk: one group per panel, and the ``_progress`` group."""

    def __init__(self, path: Path, grids: dict[str, Grid], variables: dict[str, list[Variable]]):
        self.path = Path(path)
        self.grids = grids
        self.variables = variables

    def _group(self, panel: str, mode: str = "r"):
        root = _open(self.path, mode)
        name = D.group_name(panel)
        return root if name is None else root[name]

    def _progress(self, mode: str = "r"):
        return _open(self.path, mode)[D.PROGRESS]

    # -- state of what is on disk -----------------------------------------------------
    def status(self, config_hash: str) -> str:
        """'missing', 'stale' (another config, unreadable, or a partial one cut into other blocks),
        'partial' or 'complete'."""
        state = inspect(self.path)
        if state.status == "missing":
            return "missing"
        if state.status == "damaged" or state.attrs.get(D.HASH) != config_hash:
            return "stale"
        if set(D.panel_names(state.attrs)) != set(self.grids):
            return "stale"
        if state.status == "complete":
            return "complete"                       # whatever blocks it was cut into: the numbers are the same
        try:                                        # resuming needs the same variables and blocks
            progress = self._progress()
            for panel, grid in self.grids.items():
                names = {v.name for v in self.variables[panel]}
                if not names <= set(self._group(panel).array_keys()):
                    return "stale"
                if progress[D.progress_array(panel)].shape != (len(grid.systems), grid.n_row_blocks):
                    return "stale"
        except Exception:
            return "stale"
        return "partial"

    def create(self, datasets: dict[str, xr.Dataset], root_attrs: dict) -> None:
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        zarr.open_group(str(self.path), mode="w", zarr_format=ZARR_FORMAT)
        for panel, ds in datasets.items():
            encoding = {name: {"chunks": ds[name].data.chunksize} for name in ds.data_vars}
            ds.to_zarr(str(self.path), group=D.group_name(panel), mode="a" if D.group_name(panel) is None else "w",
                       compute=False, encoding=encoding, zarr_format=ZARR_FORMAT, consolidated=False)
        root = zarr.open_group(str(self.path), mode="r+")
        progress = root.create_group(D.PROGRESS)
        for panel, grid in self.grids.items():
            progress.create_array(D.progress_array(panel), shape=(len(grid.systems), grid.n_row_blocks),
                                  dtype="int8", fill_value=0)
            progress.attrs[D.whole_attr(panel)] = 0
        progress.attrs["description"] = ("bookkeeping for resuming: completed_<panel>[system, block] is 1 once "
                                         "that block is written; blocks are runs of points along the first axis")
        # last, so that the root's own attributes win over those of a panel stored at the root
        root.attrs.update({**root_attrs, D.COMPLETE: 0, D.PANELS: D.encode_panels(list(datasets))})

    def missing(self) -> list[Block]:
        progress = self._progress()
        out = []
        for panel, grid in self.grids.items():
            done = np.asarray(progress[D.progress_array(panel)][...])
            out += [b for b in grid.blocks() if not done[grid.block_index(b)]]
        return out

    def n_blocks(self) -> int:
        return sum(len(g.blocks()) for g in self.grids.values())

    # -- writing ------------------------------------------------------------------------
    def write(self, block: Block, values: dict[str, np.ndarray]) -> None:
        """Write one block's arrays into its region, then mark it complete."""
        grid = self.grids[block.panel]
        group = self._group(block.panel, "r+")
        for v in self.variables[block.panel]:
            region = (block.system, slice(block.start, block.stop)) if v.grid_dims else (block.system,)
            group[v.name][region] = np.asarray(values[v.name], dtype=v.dtype)
        self._progress("r+")[D.progress_array(block.panel)][grid.block_index(block)] = 1

    def read(self, panel: str, name: str) -> np.ndarray:
        return np.asarray(self._group(panel)[name][...])

    def add(self, panel: str, ds: xr.Dataset) -> None:
        """Add derived variables to a panel whose grid is whole (its attributes are kept)."""
        ds = ds.assign_attrs(dict(self._group(panel).attrs))
        ds.to_zarr(str(self.path), group=D.group_name(panel), mode="a", zarr_format=ZARR_FORMAT, consolidated=False)

    def finish_panel(self, panel: str) -> None:
        self._progress("r+").attrs[D.whole_attr(panel)] = 1

    def finalize(self) -> None:
        progress = self._progress()
        for panel in self.grids:
            if (not np.asarray(progress[D.progress_array(panel)][...]).all()
                    or not progress.attrs.get(D.whole_attr(panel))):
                raise StoreError(f"{self.path}: panel {panel} is not whole")
        root = zarr.open_group(str(self.path), mode="r+")
        root.attrs[D.COMPLETE] = 1
        root.attrs["finished"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        zarr.consolidate_metadata(str(self.path))


def open_complete(path: Path) -> dict[str, xr.Dataset]:
    """Open a finished store for reading, a dataset per panel (decoded by :mod:`pipeline.dataset`, the
    root's attributes under the panel's own); refuse one missing, damaged or incomplete."""
    path = Path(path)
    state = inspect(path)
    if state.status == "missing":
        raise StoreError(f"{path}: no such dataset; run the compute stage first")
    if state.status == "damaged":
        raise StoreError(f"{path}: unreadable dataset; rerun the compute stage to rebuild it")
    if state.status != "complete":
        raise StoreError(f"{path}: dataset is incomplete; rerun the compute stage to finish it")
    try:
        out = {}
        for p in D.panel_names(state.attrs):
            ds = xr.open_zarr(str(path), group=D.group_name(p))
            out[p] = D.decode(ds.assign_attrs({**state.attrs, **ds.attrs}))
    except Exception as exc:
        raise StoreError(f"{path}: unreadable dataset ({exc.__class__.__name__}: {exc})") from None
    return out


def write_whole(path: Path, groups: dict[str, xr.Dataset], root_attrs: dict) -> None:
    """Write small, whole datasets (no blocks) as a complete store, readable by :func:`open_complete`."""
    path = Path(path)
    if path.exists():
        shutil.rmtree(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    zarr.open_group(str(path), mode="w", zarr_format=ZARR_FORMAT)
    for name, ds in groups.items():
        ds.to_zarr(str(path), group=D.group_name(name), mode="a" if D.group_name(name) is None else "w",
                   zarr_format=ZARR_FORMAT, consolidated=False)
    root = zarr.open_group(str(path), mode="r+")
    progress = root.create_group(D.PROGRESS)
    for name in groups:                  # one block each, written
        progress.create_array(D.progress_array(name), shape=(1, 1), dtype="int8", fill_value=1)
        progress[D.progress_array(name)][...] = 1
    progress.attrs.update({D.whole_attr(name): 1 for name in groups})
    root.attrs.update({**root_attrs, D.COMPLETE: 1, D.PANELS: D.encode_panels(list(groups))})
    zarr.consolidate_metadata(str(path))


def cached_whole(path: Path, config_hash: str) -> bool:
    """A complete store of whole datasets with this identity."""
    try:
        panels = open_complete(path)
    except StoreError:
        return False
    return next(iter(panels.values())).attrs.get(D.HASH) == config_hash
