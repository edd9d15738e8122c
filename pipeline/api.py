"""The Python API: a figure's dataset from a notebook, cached exactly like the command line.

    from pipeline import api
    ds = api.run("fig03", ["params.sigma0=1e7"])     # computes (or reuses) the store, returns it
    ds = api.open("fig03")                           # a stored one; never computes
    tree = api.run("fig12", ["figure.resolution=12", "cluster=threads"])   # several panels: a DataTree

Overrides are those of the command line (Hydra syntax). A figure with one panel
gives an ``xarray.Dataset``; one with several gives an ``xarray.DataTree`` with
a child per panel (:func:`panels` turns either into ``{panel: Dataset}``).
"""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from . import dataset as D
from . import identity
from . import run as run_stage
from .conf import compose
from .spec import Resolved
from .spec import resolve as resolve_config
from .store import StoreError, open_complete


def resolve(figure: str, overrides: list[str] | tuple[str, ...] = ()) -> Resolved:
    """The typed spec of ``figure`` with ``overrides`` (raises :class:`pipeline.spec.ConfigError`)."""
    return resolve_config(compose([f"figure={figure}", *overrides]))


def path(figure: str, overrides: list[str] | tuple[str, ...] = ()) -> Path:
    """Where the store of this config is (or would be)."""
    return identity.store_path(resolve(figure, overrides))


def run(figure: str, overrides: list[str] | tuple[str, ...] = ()) -> xr.Dataset | xr.DataTree:
    """Compute (or reuse) the figure's store and return its data."""
    return _as_result(open_complete(run_stage.compute(resolve(figure, overrides))))


def open(figure: str, overrides: list[str] | tuple[str, ...] = ()) -> xr.Dataset | xr.DataTree:  # noqa: A001
    """The stored data of this config; :class:`pipeline.store.StoreError` if it is not computed, or
    was computed by other code, :class:`pipeline.store.DamagedStore` if it does not read back as
    written (the same refusals as the plot stage's)."""
    resolved = resolve(figure, overrides)
    where = identity.store_path(resolved)
    stored = open_complete(where)
    found, expected = next(iter(stored.values())).attrs.get(D.HASH), identity.digest(resolved.sweep)
    if found != expected:
        raise StoreError(f"{where}: made by another config or code version (hash {found}, expected {expected}); "
                         "run the compute stage first")
    return _as_result(stored)


def panels(result: xr.Dataset | xr.DataTree) -> dict[str, xr.Dataset]:
    """``{panel: Dataset}`` of what :func:`run` or :func:`open` returned."""
    if isinstance(result, xr.Dataset):
        return {str(result.attrs.get(D.PANEL, D.MAIN)): result}
    return {name: node.to_dataset() for name, node in result.children.items()}


def _as_result(stored: dict[str, xr.Dataset]) -> xr.Dataset | xr.DataTree:
    if len(stored) == 1:
        return next(iter(stored.values()))
    tree = xr.DataTree.from_dict({f"/{name}": ds for name, ds in stored.items()})
    tree.attrs.update(next(iter(stored.values())).attrs)
    return tree
