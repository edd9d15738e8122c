"""Two output folders' stores, array by array: ``python -m pipeline.compare OUTPUTS_A OUTPUTS_B``.

Every ``*.zarr`` store under ``A/data`` and ``B/data`` (the same names on both sides), every array in it
(groups walked), compared in dtype, shape and value (NaN equal to NaN, nothing else tolerated); attributes
(creation times, provenance) are not compared; a store that is not complete on either side, as
:func:`pipeline.store.inspect` judges it (every panel's blocks done and its metadata readable), is a difference.
One line per store; exit status 1 when anything differs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import zarr

from .store import inspect


def arrays(group, prefix: str = "") -> dict:
    """Every array of a zarr group, by its path inside the store."""
    out = {}
    for name, a in group.arrays():
        out[f"{prefix}{name}"] = a
    for name, g in group.groups():
        out.update(arrays(g, f"{prefix}{name}/"))
    return out


def same(a, b) -> bool:
    x, y = np.asarray(a[...]), np.asarray(b[...])
    if x.dtype != y.dtype or x.shape != y.shape:
        return False
    if x.dtype.kind in "fc":
        return bool(np.array_equal(x, y, equal_nan=True))
    return bool(np.array_equal(x, y))


def compare(a: Path, b: Path) -> list[str]:
    """What differs between the stores of two output folders (empty: every array equal)."""
    sa = {p.name: p for p in sorted((a / "data").glob("*.zarr"))}
    sb = {p.name: p for p in sorted((b / "data").glob("*.zarr"))}
    problems = [f"{n}: only in {a}" for n in sa.keys() - sb.keys()] + \
               [f"{n}: only in {b}" for n in sb.keys() - sa.keys()]
    for name in sorted(sa.keys() & sb.keys()):
        states = {p: inspect(p).status for p in (sa[name], sb[name])}
        unfinished = [f"{p} ({s})" for p, s in states.items() if s != "complete"]
        if unfinished:
            problems.append(f"{name}: not complete in {', '.join(unfinished)}")
            continue
        ga, gb = (zarr.open_group(str(p), mode="r", use_consolidated=False) for p in (sa[name], sb[name]))
        xa, xb = arrays(ga), arrays(gb)
        bad = sorted(set(xa) ^ set(xb)) + [k for k in sorted(set(xa) & set(xb)) if not same(xa[k], xb[k])]
        if bad:
            problems.append(f"{name}: {len(bad)} of {len(set(xa) | set(xb))} arrays differ: {', '.join(bad[:8])}")
        else:
            print(f"{name}: {len(xa)} arrays equal", flush=True)
    return sorted(problems)


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 2:
        raise SystemExit("usage: python -m pipeline.compare OUTPUTS_A OUTPUTS_B")
    a, b = map(Path, argv)
    for p in (a, b):
        if not (p / "data").is_dir():
            raise SystemExit(f"error: {p}: no data/ folder of stores")
    problems = compare(a, b)
    for line in problems:
        print(line, flush=True)
    n = len(list((a / "data").glob("*.zarr")))
    print(f"{n} store(s): {'every array equal' if not problems else f'{len(problems)} differ'}", flush=True)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
