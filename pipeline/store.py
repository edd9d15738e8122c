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

Every block records a checksum of what it wrote, every derived result and every
array written whole (coordinates; the stores of :func:`write_whole`) one of its
own, all in ``_progress``. Whoever opens a store — the compute stage for a cache
hit or a resume, the plot stage, the report, the API — reads its data back
through zarr and checks them (:func:`verify`): a deleted chunk reads as its fill
value, a zeroed or truncated one fails to decompress or reads other bytes, and
either is a damaged block, recomputed alone by the compute stage and refused by
every reader (:class:`DamagedStore`). A store that cannot be read as a whole is
moved aside, never deleted (:func:`move_aside`).
"""

from __future__ import annotations

import asyncio
import datetime as _dt
import errno
import fcntl
import json
import os
import re
import shutil
import subprocess
import zlib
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
import zarr.api.asynchronous
from zarr.core.sync import sync as zarr_sync

import fistage
from fistage.params import DEFAULTS, LONG_NAMES, UNITS

from . import dataset as D
from .dataset import Variable
from .grid import CASE, Block, Grid

ZARR_FORMAT = 2


class StoreError(RuntimeError):
    """A store is missing, incomplete, or was made by another config."""


class DamagedStore(StoreError):
    """A store whose data do not read back as written, or that cannot be read at all: never a number
    from it. ``damage`` lists what was found damaged (empty: the store is unreadable as a whole)."""

    def __init__(self, message: str, damage: list[Damage] | tuple = ()):
        super().__init__(message)
        self.damage = list(damage)


@dataclass(frozen=True)
class Damage:
    """One part of a store that does not read back as written: a block (``block`` = (system, row
    block) in its panel's completion record), a derived result (``derived``), or an array written
    whole (a coordinate; every array of a store written whole)."""

    panel: str
    where: str                 # e.g. "block main[alpha, rows 20:40 of kp]", "boundary_x of main"
    reason: str                # e.g. "checksum mismatch", "unreadable (…)", "no checksum recorded"
    block: tuple[int, int] | None = None
    derived: bool = False

    def __str__(self) -> str:
        return f"{self.where} ({self.reason})"


def describe(damage: list[Damage], shown: int = 3) -> str:
    """One phrase for what was found damaged: ``block main[alpha, rows 2:4 of kp] is damaged
    (checksum mismatch)``, or ``3 parts are damaged: …``."""
    if len(damage) == 1:
        return f"{damage[0].where} is damaged ({damage[0].reason})"
    listed = ", ".join(str(d) for d in damage[:shown])
    more = f" and {len(damage) - shown} more" if len(damage) > shown else ""
    return f"{len(damage)} parts are damaged: {listed}{more}"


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
    (interrupted) or ``complete``; the root attributes when readable (also of a damaged store whose
    root is readable, so that another config's store can be told from an unreadable one)."""

    status: str
    attrs: dict


def _exists(path: Path) -> bool:
    return path.exists() or path.is_symlink()          # a dangling symlink is there, not missing


def inspect(path: Path) -> State:
    """The state of a store, from its own metadata: every panel's arrays, completion records,
    checksum records and block layout read (not its data: :func:`verify` reads those)."""
    path = Path(path)
    if not _exists(path):
        return State("missing", {})
    try:
        root = _open(path)
        attrs = dict(root.attrs)
        panels, _ = D.panel_names(attrs), attrs[D.HASH]
        progress = root[D.PROGRESS]
    except Exception:  # not a store made here, or its root metadata is unreadable
        return State("damaged", {})
    try:
        bookkeeping = dict(progress.attrs)
        whole = bool(attrs.get(D.COMPLETE))
        for panel in panels:
            name = D.group_name(panel)
            group = root if name is None else root[name]
            for array in group.array_keys():           # every array's own metadata must be readable
                group[array].metadata
            done = np.asarray(progress[D.progress_array(panel)][...])   # missing: damaged
            if progress[D.checksum_array(panel)].shape != done.shape:
                raise ValueError("checksum record does not match the completion record")
            layout = bookkeeping[D.layout_attr(panel)]
            int(layout["rows"]), [(str(v), str(per)) for v, per in layout["variables"]]
            whole &= bool(bookkeeping.get(D.whole_attr(panel))) and bool(done.all())
    except Exception:  # unreadable or half-written metadata
        return State("damaged", attrs)
    return State("complete" if whole else "partial", attrs)


# -- checksums -----------------------------------------------------------------------------------

def checksum(values, crc: int = 0) -> int:
    """CRC-32 of an array's values (continuing ``crc``), as zarr reads them back: C order,
    little-endian, every NaN as NumPy's NaN (zarr does not write a chunk of fill values), strings by
    their UTF-8 text."""
    a = np.asarray(values)
    if a.dtype.kind in "OTU":
        return zlib.crc32("\x1f".join(str(x) for x in a.ravel()).encode(), crc)
    if a.dtype.kind in "fc":
        a = np.where(np.isnan(a), np.nan, a)
    a = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<"))
    return zlib.crc32(a.reshape(-1).view(np.uint8), crc)


def whole_checksum(array) -> int:
    """CRC-32 of a zarr array written whole: its shape, then its values read back."""
    return checksum(array[...], zlib.crc32(json.dumps(list(array.shape)).encode()))


def _reason(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return f"unreadable ({exc.__class__.__name__}{': ' + text[0][:120] if text else ''})"


def _labels(group, name: str, n: int) -> list[str]:
    """The ``n`` labels of a coordinate (its indices where it cannot be read)."""
    try:
        labels = [str(x) for x in np.asarray(group[name][...]).ravel()]
    except Exception:
        labels = []
    return labels[:n] + [str(i) for i in range(len(labels), n)]


#: A variable larger than this is checked block by block, never read whole into memory.
WHOLE_READ_BYTES = 1 << 26


def _verify_blocks(panel: str, group, progress, layout: dict) -> list[Damage]:
    """Every completed block of a panel read back and checked; each variable is read whole once
    (only one that fails to read, or is larger than :data:`WHOLE_READ_BYTES`, is read block by block)."""
    done = np.asarray(progress[D.progress_array(panel)][...]).astype(bool)
    sums = np.asarray(progress[D.checksum_array(panel)][...])
    rows = int(layout["rows"])
    variables = [(str(name), str(per)) for name, per in layout["variables"]]
    present = set(group.array_keys())
    lost = [name for name, _ in variables if name not in present]
    if lost:
        return [Damage(panel, f"{name} of {panel}", "missing array") for name in lost]
    data, n_rows, axis = {}, done.shape[1] * rows, "the first axis"
    for name, per in variables:
        array = group[name]
        if per == D.BLOCK:
            n_rows = array.shape[1]
            axis = (array.attrs.get("_ARRAY_DIMENSIONS") or [None, axis])[1]
        if array.nbytes > WHOLE_READ_BYTES:
            data[name] = array                  # large (a design atlas): read block by block below
            continue
        try:
            data[name] = np.asarray(array[...])
        except Exception:
            data[name] = array                  # read block by block below
    systems = _labels(group, D.SYSTEM, done.shape[0])
    out = []
    for s, b in zip(*np.nonzero(done)):
        rows_of = slice(b * rows, min((b + 1) * rows, n_rows))
        crc, reason = 0, None
        for name, per in variables:
            region = (s, rows_of) if per == D.BLOCK else (s,)
            try:
                crc = checksum(data[name][region], crc)
            except Exception as exc:
                reason = _reason(exc)
                break
        if reason is None and sums[s, b] == D.NO_CHECKSUM:
            reason = "no checksum recorded"
        elif reason is None and crc != sums[s, b]:
            reason = "checksum mismatch"
        if reason is not None:
            where = f"block {panel}[{systems[s]}, rows {rows_of.start}:{rows_of.stop} of {axis}]"
            out.append(Damage(panel, where, reason, (int(s), int(b))))
    return out


def _verify_arrays(panel: str, group, recorded: dict, derived: bool) -> list[Damage]:
    out = []
    for name, want in recorded.items():
        try:
            reason = None if whole_checksum(group[name]) == int(want) else "checksum mismatch"
        except KeyError:
            reason = "missing array"
        except Exception as exc:
            reason = _reason(exc)
        if reason is not None:
            out.append(Damage(panel, f"{name} of {panel}", reason, derived=derived))
    return out


def verify(path: Path) -> list[Damage]:
    """What of a store does not read back as written: every completed block, and of every whole
    panel its derived results and the arrays written whole, read back through zarr and checked
    against the checksums in ``_progress`` (each array read once). Empty: all of it is as written.
    A store whose metadata cannot be read is :func:`inspect`'s to report, not this."""
    path = Path(path)
    out = []
    try:
        root = _open(path)
        progress = root[D.PROGRESS]
        bookkeeping = dict(progress.attrs)
        for panel in D.panel_names(root.attrs):
            name = D.group_name(panel)
            group = root if name is None else root[name]
            layout = bookkeeping[D.layout_attr(panel)]
            out += _verify_blocks(panel, group, progress, layout)
            if not bookkeeping.get(D.whole_attr(panel)):
                continue                        # derived results are (re)made once the grid is whole
            whole = dict(bookkeeping.get(D.checksums_attr(panel), {}))
            derived = dict(bookkeeping.get(D.derived_checksums_attr(panel), {}))
            out += _verify_arrays(panel, group, whole, derived=False)
            out += _verify_arrays(panel, group, derived, derived=True)
            covered = {str(v) for v, _ in layout["variables"]} | set(whole) | set(derived)
            out += [Damage(panel, f"{a} of {panel}", "no checksum recorded")
                    for a in sorted(set(group.array_keys()) - covered)]
    except Exception as exc:       # bookkeeping unreadable after all: nothing of it can be trusted
        out.append(Damage("", "its bookkeeping", _reason(exc)))
    return out


#: what zarr's local store writes a chunk to before it renames it into place (``<key>.<uuid hex>.partial``)
UNFINISHED_WRITE = re.compile(r"\.[0-9a-f]{32}\.partial$")


def remove_unfinished_writes(path: Path) -> int:
    """Delete the temporary files of chunk writes a killed run left in the store (zarr writes each chunk to
    ``<key>.<uuid>.partial`` and renames it; a run killed in between leaves the file, which nothing reads).
    Called under the store's lock, so no live writer owns them. Returns how many were removed."""
    found = [f for f in Path(path).rglob("*.partial")
             if UNFINISHED_WRITE.search(f.name) and f.is_file() and not f.is_symlink()]
    for f in found:
        f.unlink()
    return len(found)


def move_aside(path: Path) -> Path:
    """Rename what is at ``path`` (a damaged store, a file, a symlink …) to
    ``<name>.damaged-<UTC time>`` beside it; return the new path. Nothing is deleted."""
    path = Path(path)
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    aside, n = path.with_name(f"{path.name}.damaged-{stamp}"), 1
    while _exists(aside):
        aside, n = path.with_name(f"{path.name}.damaged-{stamp}-{n}"), n + 1
    os.rename(path, aside)
    return aside


def _clear(path: Path) -> Path | None:
    """Make room for a new store at ``path``. A readable store made here (another config's, or one to
    be rebuilt) is deleted; anything else — unreadable, not a store, a file, a symlink — is moved
    aside (:func:`move_aside`) and its new path returned."""
    if not _exists(path):
        return None
    if path.is_dir() and not path.is_symlink() and inspect(path).status in ("partial", "complete"):
        shutil.rmtree(path)
        return None
    return move_aside(path)


@dataclass(frozen=True)
class BlockTarget:
    """A panel's block variables in a store on disk, as a worker needs them to write a block: the
    store's path, the panel's group and (name, dtype, per grid point) of each variable in order."""

    path: str
    group: str | None
    variables: tuple[tuple[str, str, bool], ...]

    def write(self, block: Block, values: dict[str, np.ndarray]) -> int:
        """Write one block's arrays into its region (whole chunks: blocks are cut along the chunks);
        return the CRC-32 of what was written, in variable order. Marking it complete is the client's.
        Every array is opened and written concurrently, in one call into zarr's event loop (one round
        trip, not two per variable)."""
        async def write_all() -> int:
            root = await zarr.api.asynchronous.open_group(self.path, mode="r+", use_consolidated=False)
            group = root if self.group is None else await root.getitem(self.group)
            arrays = await asyncio.gather(*(group.getitem(name) for name, _, _ in self.variables))
            crc, writes = 0, []
            for (name, dtype, grid_dims), array in zip(self.variables, arrays):
                if grid_dims:
                    region = (block.system, slice(block.start, block.stop))
                    shape = (block.stop - block.start, *array.shape[2:])
                else:
                    region, shape = (block.system,), array.shape[1:]
                data = np.broadcast_to(np.asarray(values[name], dtype=dtype), shape)
                writes.append(array.setitem(region, data))
                crc = checksum(data, crc)
            await asyncio.gather(*writes)
            return crc

        return zarr_sync(write_all())


class Store:
    """A figure's zarr store on disk: one group per panel, and the ``_progress`` group."""

    def __init__(self, path: Path, grids: dict[str, Grid], variables: dict[str, list[Variable]]):
        self.path = Path(path)
        self.grids = grids
        self.variables = variables
        #: what :meth:`status` found damaged (and, if it said 'partial', marked to be recomputed)
        self.damaged: list[Damage] = []

    def _group(self, panel: str, mode: str = "r"):
        root = _open(self.path, mode)
        name = D.group_name(panel)
        return root if name is None else root[name]

    def _progress(self, mode: str = "r"):
        return _open(self.path, mode)[D.PROGRESS]

    def _layout(self, panel: str) -> dict:
        return {"rows": self.grids[panel].rows,
                "variables": [[v.name, D.BLOCK if v.grid_dims else D.SYSTEM_ROW] for v in self.variables[panel]]}

    # -- state of what is on disk -----------------------------------------------------
    def status(self, config_hash: str) -> str:
        """'missing'; 'unreadable' (not a store made here, or its metadata is damaged: :meth:`create`
        moves it aside); 'stale' (another config, or a partial one cut into other blocks);
        'damaged' (an array written whole is damaged, or the damaged blocks are cut differently: the
        store is rebuilt); 'partial'; or 'complete'. The data of every completed block are read back
        and checked (:func:`verify`): the damaged ones (:attr:`damaged`) are marked not completed
        and their panels not whole, and the status is 'partial', so that only they are recomputed
        and then the panels' derived results."""
        self.damaged = []
        state = inspect(self.path)
        if state.status == "missing":
            return "missing"
        if state.status == "damaged":
            return "unreadable"
        if state.attrs.get(D.HASH) != config_hash or set(D.panel_names(state.attrs)) != set(self.grids):
            return "stale"
        resumable = self._resumable()
        if state.status == "partial" and not resumable:
            return "stale"                          # whatever blocks a complete one was cut into: the same numbers
        if state.status == "partial":
            remove_unfinished_writes(self.path)
        damage = verify(self.path)
        if not damage:
            return state.status
        self.damaged = damage
        if not resumable or any(d.block is None and not d.derived for d in damage):
            return "damaged"
        self._reopen(damage)
        return "partial"

    def _resumable(self) -> bool:
        """Computing its missing blocks needs the same variables and blocks."""
        try:
            progress = self._progress()
            for panel, grid in self.grids.items():
                names = {v.name for v in self.variables[panel]}
                if not names <= set(self._group(panel).array_keys()):
                    return False
                if progress[D.progress_array(panel)].shape != (len(grid.systems), grid.n_row_blocks):
                    return False
                if progress.attrs[D.layout_attr(panel)] != self._layout(panel):
                    return False
        except Exception:
            return False
        return True

    def _reopen(self, damage: list[Damage]) -> None:
        """Mark damaged blocks not completed, and their panels and the store not whole."""
        _open(self.path, "r+").attrs[D.COMPLETE] = 0
        progress = self._progress("r+")
        for d in damage:
            if d.block is not None:
                progress[D.progress_array(d.panel)][d.block] = 0
                progress[D.checksum_array(d.panel)][d.block] = D.NO_CHECKSUM
        progress.attrs.update({D.whole_attr(p): 0 for p in {d.panel for d in damage}})

    def create(self, datasets: dict[str, xr.Dataset], root_attrs: dict) -> Path | None:
        """A new store: every variable's metadata, the coordinates (with their checksums), the
        bookkeeping. What was at the path is deleted if it is a readable store made here, moved
        aside otherwise (:func:`_clear`); returns where it was moved to, or None."""
        aside = _clear(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        zarr.open_group(str(self.path), mode="w", zarr_format=ZARR_FORMAT)
        for panel, ds in datasets.items():
            encoding = {name: {"chunks": ds[name].data.chunksize} for name in ds.data_vars}
            ds.to_zarr(str(self.path), group=D.group_name(panel), mode="a" if D.group_name(panel) is None else "w",
                       compute=False, encoding=encoding, zarr_format=ZARR_FORMAT, consolidated=False)
        root = zarr.open_group(str(self.path), mode="r+")
        progress = root.create_group(D.PROGRESS)
        attrs = {}
        for panel, grid in self.grids.items():
            shape = (len(grid.systems), grid.n_row_blocks)
            progress.create_array(D.progress_array(panel), shape=shape, dtype="int8", fill_value=0)
            progress.create_array(D.checksum_array(panel), shape=shape, dtype="int64", fill_value=D.NO_CHECKSUM)
            group = self._group(panel)
            blocks = {v.name for v in self.variables[panel]}
            attrs[D.whole_attr(panel)] = 0
            attrs[D.layout_attr(panel)] = self._layout(panel)
            attrs[D.checksums_attr(panel)] = {a: whole_checksum(group[a]) for a in sorted(group.array_keys())
                                              if a not in blocks}
        attrs["description"] = (
            "bookkeeping for resuming and checking: completed_<panel>[system, block] is 1 once that block is "
            "written, checksum_<panel>[system, block] the CRC-32 of what it wrote (the variables of "
            "blocks_<panel>, in that order); checksums_<panel> and checksums_derived_<panel> hold the CRC-32 "
            "of the arrays written whole (coordinates) and of the derived results; blocks are runs of points "
            "along the first axis")
        progress.attrs.update(attrs)
        # last, so that the root's own attributes win over those of a panel stored at the root
        root.attrs.update({**root_attrs, D.COMPLETE: 0, D.PANELS: D.encode_panels(list(datasets))})
        return aside

    def missing(self) -> list[Block]:
        progress = self._progress()
        out = []
        for panel, grid in self.grids.items():
            done = np.asarray(progress[D.progress_array(panel)][...])
            out += [b for b in grid.blocks() if not done[grid.block_index(b)]]
        return out

    def n_blocks(self) -> int:
        return sum(len(g.blocks()) for g in self.grids.values())

    def is_whole(self, panel: str) -> bool:
        """The panel's grid and derived results are written (and were not found damaged since)."""
        return bool(self._progress().attrs.get(D.whole_attr(panel)))

    # -- writing ------------------------------------------------------------------------
    def target(self, panel: str) -> BlockTarget:
        """Where a panel's blocks go, picklable: a worker that sees this path writes its blocks itself."""
        return BlockTarget(str(self.path), D.group_name(panel),
                           tuple((v.name, v.dtype, v.grid_dims) for v in self.variables[panel]))

    def worker_writable(self, panel: str) -> bool:
        """Its blocks own disjoint chunks (a variable per system row, written by every block of that
        system, would have several writers at once unless there is one block per system)."""
        return all(v.grid_dims for v in self.variables[panel]) or self.grids[panel].n_row_blocks == 1

    def write(self, block: Block, values: dict[str, np.ndarray]) -> None:
        """Write one block's arrays into its region, record their checksum, then mark it complete."""
        self.mark([(block, self.target(block.panel).write(block, values))])

    def mark(self, written: list[tuple[Block, int]]) -> None:
        """Record blocks already written into their regions (their data on disk): first every checksum,
        then every completion mark, each record read and written once per panel."""
        if not written:
            return
        progress = self._progress("r+")
        by_panel: dict[str, list[tuple[Block, int]]] = {}
        for block, crc in written:
            by_panel.setdefault(block.panel, []).append((block, crc))
        for record, value in ((D.checksum_array, None), (D.progress_array, 1)):
            for panel, items in by_panel.items():
                array = progress[record(panel)]
                data = np.asarray(array[...]).copy()
                for block, crc in items:
                    data[self.grids[panel].block_index(block)] = crc if value is None else value
                array[...] = data

    def read(self, panel: str, name: str) -> np.ndarray:
        return np.asarray(self._group(panel)[name][...])

    def add(self, panel: str, ds: xr.Dataset) -> None:
        """Add derived variables to a panel whose grid is whole (its attributes are kept), with their checksums."""
        ds = ds.assign_attrs(dict(self._group(panel).attrs))
        ds.to_zarr(str(self.path), group=D.group_name(panel), mode="a", zarr_format=ZARR_FORMAT, consolidated=False)
        group = self._group(panel)
        sums = {str(name): whole_checksum(group[str(name)]) for name in ds.variables if str(name) in group}
        progress = self._progress("r+")
        progress.attrs[D.derived_checksums_attr(panel)] = {**progress.attrs.get(D.derived_checksums_attr(panel), {}),
                                                           **sums}

    def finish_panel(self, panel: str) -> None:
        self._progress("r+").attrs[D.whole_attr(panel)] = 1

    def finalize(self) -> None:
        """Mark the store complete, once every panel is whole and all of it reads back as written."""
        progress = self._progress()
        for panel in self.grids:
            if (not np.asarray(progress[D.progress_array(panel)][...]).all()
                    or not progress.attrs.get(D.whole_attr(panel))):
                raise StoreError(f"{self.path}: panel {panel} is not whole")
        damage = verify(self.path)
        if damage:
            raise DamagedStore(f"{self.path}: {describe(damage)} right after it was written, so it cannot be "
                               "repaired here (is the disk or another process changing it?); not marked complete",
                               damage)
        root = zarr.open_group(str(self.path), mode="r+")
        root.attrs[D.COMPLETE] = 1
        root.attrs["finished"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        zarr.consolidate_metadata(str(self.path))


def open_complete(path: Path) -> dict[str, xr.Dataset]:
    """Open a finished store for reading, a dataset per panel (decoded by :mod:`pipeline.dataset`, the
    root's attributes under the panel's own); refuse one missing or incomplete (:class:`StoreError`),
    or unreadable or not reading back as written (:class:`DamagedStore`: all its data are checked)."""
    path = Path(path)
    state = inspect(path)
    if state.status == "missing":
        raise StoreError(f"{path}: no such dataset; run the compute stage first")
    if state.status == "damaged":
        raise DamagedStore(f"{path}: unreadable dataset (not a store, or its metadata is damaged); "
                           "rerun the compute stage to rebuild it")
    if state.status != "complete":
        raise StoreError(f"{path}: dataset is incomplete; rerun the compute stage to finish it")
    damage = verify(path)
    if damage:
        raise DamagedStore(f"{path}: {describe(damage)}; rerun the compute stage to repair it", damage)
    try:
        out = {}
        for p in D.panel_names(state.attrs):      # the metadata just checked, not a consolidated copy
            ds = xr.open_zarr(str(path), group=D.group_name(p), consolidated=False)
            out[p] = D.decode(ds.assign_attrs({**state.attrs, **ds.attrs}))
    except Exception as exc:
        raise DamagedStore(f"{path}: unreadable dataset ({exc.__class__.__name__}: {exc})") from None
    return out


def write_whole(path: Path, groups: dict[str, xr.Dataset], root_attrs: dict) -> Path | None:
    """Write small, whole datasets (no blocks) as a complete store, readable by :func:`open_complete`,
    every array with its checksum. What was at the path is deleted or moved aside as by
    :meth:`Store.create`; returns where it was moved to, or None."""
    path = Path(path)
    aside = _clear(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    zarr.open_group(str(path), mode="w", zarr_format=ZARR_FORMAT)
    for name, ds in groups.items():
        ds.to_zarr(str(path), group=D.group_name(name), mode="a" if D.group_name(name) is None else "w",
                   zarr_format=ZARR_FORMAT, consolidated=False)
    root = zarr.open_group(str(path), mode="r+")
    progress = root.create_group(D.PROGRESS)
    attrs = {}
    for name in groups:                  # one block each, written; it writes no variable (crc of nothing: 0)
        group = root if D.group_name(name) is None else root[D.group_name(name)]
        progress.create_array(D.progress_array(name), shape=(1, 1), dtype="int8", fill_value=1)
        progress[D.progress_array(name)][...] = 1
        progress.create_array(D.checksum_array(name), shape=(1, 1), dtype="int64", fill_value=0)
        progress[D.checksum_array(name)][...] = checksum(np.zeros(0))
        attrs[D.whole_attr(name)] = 1
        attrs[D.layout_attr(name)] = {"rows": 1, "variables": []}
        attrs[D.checksums_attr(name)] = {a: whole_checksum(group[a]) for a in sorted(group.array_keys())}
    progress.attrs.update(attrs)
    root.attrs.update({**root_attrs, D.COMPLETE: 1, D.PANELS: D.encode_panels(list(groups))})
    zarr.consolidate_metadata(str(path))
    return aside
