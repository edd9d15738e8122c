"""Zarr stores of sweep results: creation, block writes, completeness, cache checks.

One store per figure; one zarr group per panel (the root group for a figure's
single panel ``main``). A store is created up front with every variable's
metadata, coordinates and provenance, its data unwritten (fill values). Each
finished block is written into its region right away, then marked in its
panel's ``completed`` record (system × block), so an interrupted run keeps
what it finished and a rerun computes only the blocks still missing. Derived
results (refined boundaries) are added once a panel's grid is whole, and the
root attribute ``complete`` is set last; readers refuse a store without it.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import shutil
import subprocess
from contextlib import contextmanager
from pathlib import Path

import dask.array as da
import numpy as np
import xarray as xr
import zarr
from omegaconf import DictConfig, OmegaConf

from fistage.params import LONG_NAMES, UNITS, Params

from .analyses import Variable
from .config import MAIN
from .grid import Block, Grid

ZARR_FORMAT = 2


class StoreError(RuntimeError):
    """A store is missing, incomplete, or was made by another config."""


@contextmanager
def locked(path: Path, label: str = ""):
    """Hold an exclusive lock on a store while it is computed; a second run waits for the first.

    The lock is a ``flock`` on a sibling file, released by the kernel if its holder dies.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"{label}: another run is computing {path}; waiting for it", flush=True)
            fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def versions() -> dict[str, str]:
    import dask, distributed, numpy, scipy  # noqa: E401
    import fistage

    mods = {"fistage": fistage, "numpy": numpy, "scipy": scipy, "dask": dask, "distributed": distributed,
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


def group_name(panel: str) -> str | None:
    return None if panel == MAIN else panel


def provenance(cfg: DictConfig, config_hash: str) -> dict:
    return {
        "title": str(cfg.figure.title),
        "figure": str(cfg.figure.name),
        "caption": str(cfg.figure.caption),
        "analysis": str(cfg.figure.analysis),
        "config_hash": config_hash,
        "config": OmegaConf.to_yaml(cfg, resolve=True),
        "versions": json.dumps(versions()),
        "git_commit": git_commit(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "source": "fistage: friction-isolator stage stability and simulation pipeline",
    }


def template(grid: Grid, variables: list[Variable], attrs: dict, panel_title: str = "",
             marks: dict | None = None, extra_coords: dict | None = None,
             case_labels: list[str] | None = None, show: list[str] | None = None,
             tail_start_tn: float | None = None) -> xr.Dataset:
    """A panel's skeleton: coordinates, lazy fill-valued variables, provenance."""
    coords: dict = {"system": ("system", np.array(grid.systems, dtype="U8"),
                               {"long_name": "stage: alpha = rigid, beta = with friction isolator"})}
    for name, values in grid.axes.items():
        if name == "case":
            coords[name] = (name, values.astype(int), {"long_name": "parameter set (see case_label, case_params)"})
            coords["case_label"] = ("case", np.array(case_labels or [str(int(v)) for v in values], dtype="U200"),
                                    {"long_name": "label of the parameter set"})
            continue
        coords[name] = (name, values, {"units": UNITS[name], "long_name": LONG_NAMES[name],
                                       "scale": grid.scales[name]})
    for name, (values, cattrs) in (extra_coords or {}).items():
        coords[name] = (name, np.asarray(values), dict(cattrs))
    defaults = Params().as_dict()
    for name, value in grid.base.items():   # where the grid sits: parameters away from Table 1 / Eq. 17
        if name not in grid.derived and not np.isclose(value, defaults[name], rtol=1e-12, atol=0):
            coords[name] = ((), float(value), {"units": UNITS[name], "long_name": LONG_NAMES[name]})
    data = {}
    for v in variables:
        dims = v.dims(grid)
        sizes = {**dict(zip(grid.dims, grid.shape)),
                 **{k: len(v[0]) for k, v in (extra_coords or {}).items()}}
        shape = tuple(sizes[d] for d in dims)
        chunks = tuple(1 if d == "system" else (grid.chunks[1] if d == grid.dims[1] else sizes[d]) for d in dims)
        arr = da.full(shape, v.fill, dtype=v.dtype, chunks=chunks)
        data[v.name] = (dims, arr, {"units": v.units, "long_name": v.long_name, "description": v.description,
                                    **v.attrs})
    data["completed"] = (("system", "block"), da.zeros((len(grid.systems), grid.n_row_blocks), dtype="int8",
                                                        chunks=-1),
                         {"long_name": "block written (1) or not (0)",
                          "description": f"blocks are runs of {grid.rows} points along {grid.dims[1]}"})
    for name, text in grid.derived.items():
        attrs = {**attrs, f"derived_{name}": text}
    if grid.cases:
        attrs = {**attrs, "case_params": json.dumps(grid.cases)}
    if tail_start_tn is not None:
        attrs = {**attrs, "tail_start_tn": float(tail_start_tn)}
    attrs = {**attrs, "panel": grid.panel, "panel_title": panel_title, "panel_complete": 0,
             "panel_analysis": grid.analysis, "show": json.dumps(list(show or [])),
             "family_defaults": json.dumps({k: float(v) for k, v in _family_defaults(grid).items()}),
             "marks": json.dumps(dict(marks or {}))}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _family_defaults(grid: Grid) -> dict:
    """The configured value of each family parameter (its line is drawn red)."""
    return {name: grid.configured[name] for name in list(grid.axes)[:-2] if name in grid.configured}


class Store:
    """A figure's zarr store on disk: one group per panel."""

    def __init__(self, path: Path, grids: dict[str, Grid], variables: dict[str, list[Variable]]):
        self.path = Path(path)
        self.grids = grids
        self.variables = variables

    def _group(self, panel: str, mode: str = "r"):
        # never the consolidated copy: the state of the store is what its own metadata says
        root = zarr.open_group(str(self.path), mode=mode, use_consolidated=False)
        name = group_name(panel)
        return root if name is None else root[name]

    # -- state of what is on disk -----------------------------------------------------
    def status(self, config_hash: str) -> str:
        """'missing', 'stale' (another config or unreadable), 'partial' or 'complete'."""
        if not self.path.exists():
            return "missing"
        try:
            root = zarr.open_group(str(self.path), mode="r", use_consolidated=False)
            if dict(root.attrs).get("config_hash") != config_hash:
                return "stale"
            whole = True
            for panel, grid in self.grids.items():
                group = self._group(panel)
                names = {v.name for v in self.variables[panel]} | {"completed"}
                if not names <= set(group.array_keys()):
                    return "stale"
                for name in names:                  # every array's own metadata must be readable
                    group[name].metadata
                done = np.asarray(group["completed"][...])
                if done.shape != (len(grid.systems), grid.n_row_blocks):
                    return "stale"
                whole &= bool(done.all()) and bool(group.attrs.get("panel_complete"))
        except Exception:  # unreadable or half-written metadata: rebuild, never reuse
            return "stale"
        return "complete" if (whole and root.attrs.get("complete")) else "partial"

    def create(self, datasets: dict[str, xr.Dataset], root_attrs: dict) -> None:
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        zarr.open_group(str(self.path), mode="w", zarr_format=ZARR_FORMAT)
        for panel, ds in datasets.items():
            encoding = {name: {"chunks": ds[name].data.chunksize} for name in ds.data_vars}
            ds.to_zarr(str(self.path), group=group_name(panel), mode="a" if group_name(panel) is None else "w",
                       compute=False, encoding=encoding, zarr_format=ZARR_FORMAT, consolidated=False)
            group = self._group(panel, "r+")
            group["completed"][...] = np.zeros(group["completed"].shape, dtype="int8")
        # last, so that the root's own attributes win over those of a panel stored at the root
        zarr.open_group(str(self.path), mode="r+").attrs.update(
            {**root_attrs, "complete": 0, "panels": json.dumps(list(datasets))})

    def missing(self) -> list[Block]:
        out = []
        for panel, grid in self.grids.items():
            done = np.asarray(self._group(panel)["completed"][...])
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
        group["completed"][grid.block_index(block)] = 1

    def read(self, panel: str, name: str) -> np.ndarray:
        return np.asarray(self._group(panel)[name][...])

    def add(self, panel: str, ds: xr.Dataset) -> None:
        """Add derived variables to a panel whose grid is whole (its attributes are kept)."""
        ds = ds.assign_attrs(dict(self._group(panel).attrs))
        ds.to_zarr(str(self.path), group=group_name(panel), mode="a", zarr_format=ZARR_FORMAT, consolidated=False)

    def finish_panel(self, panel: str) -> None:
        self._group(panel, "r+").attrs["panel_complete"] = 1

    def finalize(self) -> None:
        for panel in self.grids:
            group = self._group(panel)
            if not np.asarray(group["completed"][...]).all() or not group.attrs.get("panel_complete"):
                raise StoreError(f"{self.path}: panel {panel} is not whole")
        root = zarr.open_group(str(self.path), mode="r+")
        root.attrs["complete"] = 1
        root.attrs["finished"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        zarr.consolidate_metadata(str(self.path))


def open_complete(path: Path) -> dict[str, xr.Dataset]:
    """Open a finished store for reading, a dataset per panel; refuse one missing or incomplete."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such dataset; run the compute stage first")
    try:
        root = zarr.open_group(str(path), mode="r")
        panel_names = json.loads(root.attrs["panels"])
        complete = root.attrs.get("complete")
        out = {p: xr.open_zarr(str(path), group=group_name(p)) for p in panel_names}
    except Exception as exc:
        raise StoreError(f"{path}: unreadable dataset ({exc.__class__.__name__}: {exc})") from None
    if not complete or any(not ds.attrs.get("panel_complete") or not bool(ds["completed"].all())
                           for ds in out.values()):
        raise StoreError(f"{path}: dataset is incomplete; rerun the compute stage to finish it")
    return out


def write_complete(path: Path, panels: dict[str, xr.Dataset], root_attrs: dict) -> None:
    """Write small, whole datasets (no blocks) as a complete store, readable by :func:`open_complete`."""
    path = Path(path)
    if path.exists():
        shutil.rmtree(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    zarr.open_group(str(path), mode="w", zarr_format=ZARR_FORMAT)
    for name, ds in panels.items():
        ds = ds.assign(completed=(("system", "block"), np.ones((1, 1), "int8")))
        ds = ds.assign_attrs({**root_attrs, **ds.attrs, "panel": name, "panel_complete": 1})
        ds.to_zarr(str(path), group=group_name(name), mode="a" if group_name(name) is None else "w",
                   zarr_format=ZARR_FORMAT, consolidated=False)
    zarr.open_group(str(path), mode="r+").attrs.update({**root_attrs, "complete": 1, "panels": json.dumps(list(panels))})
    zarr.consolidate_metadata(str(path))
