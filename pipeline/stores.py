"""``make stores``: the catalog of stored datasets.

    python -m pipeline.stores [--outputs outputs] [--prune]

One line per store under ``outputs/data``: figure, store name, status, size,
when it was created, and the overrides (Hydra syntax, as recorded in the store)
that distinguish it from its figure's shipped config. Status:

* ``complete`` — finished, and what the current configs and code would compute for those overrides;
* ``partial`` — interrupted; the same command resumes it;
* ``stale`` — made by another version of the configs or code: rerunning its overrides would recompute;
* ``damaged`` — unreadable (truncated metadata, not a store), or its data do not read back as
  written (a block's, a derived result's or a coordinate's checksum fails); the compute stage
  repairs it;
* ``moved aside`` — ``<store>.damaged-<UTC time>``: what the compute stage found at a store's path
  and could not read as a store, renamed rather than deleted; look at it, then delete it yourself;
* ``unknown`` — its overrides no longer make a valid config here (e.g. a measurement file that
  is gone, a figure config that was removed), so whether it is current cannot be told.

``--prune`` deletes the stale stores, after listing them. Nothing else is ever deleted.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from . import dataset as D
from . import identity
from .cli import fail
from .conf import ConfDirError, compose, conf_dir
from .spec import resolve
from .store import inspect, verify


@dataclass(frozen=True)
class Entry:
    figure: str
    path: Path
    status: str
    size: int
    created: str
    overrides: tuple[str, ...]


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.lstat().st_size                      # a file, or a symlink (dangling or not)


def _current_hash(figure: str, overrides: list[str]) -> str | None:
    """The hash the current configs and code give the store's figure with its recorded overrides;
    None if they do not make a valid config here any more."""
    try:
        return identity.digest(resolve(compose([f"figure={figure}", *overrides]), check_plot=False).sweep)
    except ConfDirError:
        raise
    except Exception:
        return None


def _figure_of(path: Path) -> str:
    return path.name.split(".zarr")[0].split("-")[0]


def entry(path: Path) -> Entry:
    if ".zarr.damaged-" in path.name:
        return Entry(_figure_of(path), path, "moved aside", _size(path), "", ())
    state = inspect(path)
    if state.status == "damaged" or D.HASH not in state.attrs:
        return Entry(_figure_of(path), path, "damaged", _size(path), "", ())
    attrs = state.attrs
    figure, overrides = str(attrs[D.FIGURE]), D.overrides(attrs)
    current = _current_hash(figure, overrides)
    if current is None:
        status = "unknown"
    elif current != attrs[D.HASH]:
        status = "stale"
    else:
        status = "damaged" if verify(path) else state.status
    return Entry(figure, path, status, _size(path), str(attrs.get(D.CREATED, "")), tuple(overrides))


def catalog(outputs: Path) -> list[Entry]:
    data = Path(outputs) / "data"
    return [entry(p) for p in sorted([*data.glob("*.zarr"), *data.glob("*.zarr.damaged-*")])]


def _human(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} TB"


def render(entries: list[Entry]) -> str:
    rows = [("figure", "store", "status", "size", "created", "overrides")]
    rows += [(e.figure, e.path.name, e.status, _human(e.size), e.created, " ".join(e.overrides) or "(shipped config)")
             for e in entries]
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:5], widths)) + "  " + r[5] for r in rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="List the stored datasets; --prune deletes the stale ones.")
    ap.add_argument("--outputs", type=Path, default=Path("outputs"))
    ap.add_argument("--prune", action="store_true", help="delete stale stores (after listing them)")
    args = ap.parse_args(argv)
    try:
        conf_dir()
    except ConfDirError as exc:     # without the configs no store can be judged: list nothing, prune nothing
        fail(str(exc))
    entries = catalog(args.outputs)
    if not entries:
        print(f"no stores under {args.outputs / 'data'}")
        return 0
    print(render(entries))
    if args.prune:
        stale = [e for e in entries if e.status == "stale"]
        for e in stale:
            shutil.rmtree(e.path)
            lock = e.path.with_name(e.path.name + ".lock")
            if lock.exists():
                lock.unlink()
        print(f"pruned {len(stale)} stale store(s)" + (": " + ", ".join(e.path.name for e in stale) if stale else ""))
    return 0


def entry_point() -> None:
    """``fistage-stores``: the console script."""
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
