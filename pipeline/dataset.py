"""The dataset contract: every variable, coordinate and attribute name of a store, how it is
written (encode) and how it is read back (decode), in one place.

A store is one zarr group per panel (the root group for a figure whose only
panel is ``main``) holding science only — variables, coordinates and what
they mean — and one bookkeeping group, ``_progress``, with what resuming
needs (which blocks are written, which panels are whole) and what checking
needs (a checksum of every block, of every derived result and of every array
written whole, and which variables a block writes). Plots, claims, the
report and the catalog read through this module and parse nothing themselves.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
import yaml

from fistage.params import LONG_NAMES, UNITS, Params

#: Bumped when the layout of a stored dataset changes; part of every store's identity.
DATASET_VERSION = 5         # 5: checksums of blocks, derived results and whole arrays in _progress
MAIN = "main"
PROGRESS = "_progress"
SYSTEM = "system"
CASE = "case"
TIME = "t"                     # physical time of a trajectory sample (s), beside the non-dimensional tn
TN = "tn"

# -- root attributes -------------------------------------------------------------------------------
FIGURE = "figure"
HASH = "config_hash"
OVERRIDES = "overrides"        # the overrides, in Hydra syntax, that distinguish it from the shipped config
CONFIG = "config"              # the resolved science config (YAML)
PANELS = "panels"
COMPLETE = "complete"
CREATED = "created"
SOURCE = "fistage: friction-isolator stage stability and simulation pipeline"

# -- panel attributes --------------------------------------------------------------------------------
PANEL = "panel"
ROLE = "role"                  # what a plot finds the panel by: its analysis, or an identification stage
ANALYSIS = "analysis"
PLANE = "plane"                # "x y" for a panel with a plane; "" otherwise
FAMILY_DEFAULTS = "family_defaults"
TAIL_START = "tail_start_tn"
CASE_VARIES = "case_varies"    # the parameters the cases set, which index the ``case`` dimension
DERIVED_PREFIX = "derived_"


@dataclass(frozen=True)
class Variable:
    """One stored variable: name, type, units, meaning, and its dimensions."""

    name: str
    dtype: str
    units: str
    long_name: str
    description: str = ""
    #: dims after ``system`` and the grid's axes (or, with ``grid_dims=False``, after ``system`` alone).
    extra: tuple[str, ...] = ()
    grid_dims: bool = True
    attrs: dict = field(default_factory=dict)

    @property
    def fill(self):
        return {"f": np.nan, "b": False, "i": -1}[np.dtype(self.dtype).kind]

    def dims(self, grid_dims: tuple[str, ...]) -> tuple[str, ...]:
        return (grid_dims[0], *(grid_dims[1:] if self.grid_dims else ()), *self.extra)

    def encode_attrs(self) -> dict:
        return {"units": self.units, "long_name": self.long_name, "description": self.description, **self.attrs}


def group_name(panel: str) -> str | None:
    """The zarr group of a panel: the root for a figure's only panel ``main``."""
    return None if panel == MAIN else panel


def progress_array(panel: str) -> str:
    """The completion record of a panel's blocks, in the ``_progress`` group."""
    return f"completed_{panel}"


def whole_attr(panel: str) -> str:
    """The ``_progress`` attribute set once a panel is whole (derived results included)."""
    return f"whole_{panel}"


# -- checksums (bookkeeping, in the ``_progress`` group) -------------------------------------------

#: How every checksum is made: CRC-32 over the bytes of the arrays as zarr reads them back
#: (C order, little-endian, every NaN as NumPy's NaN).
CHECKSUM = "crc32"
#: A block of a checksum array with nothing recorded (a CRC-32 is never negative).
NO_CHECKSUM = -1
#: A block writes its region of a variable along the first axis (``BLOCK``) or, for a variable
#: without the grid's axes, the system's whole row (``SYSTEM_ROW``).
BLOCK, SYSTEM_ROW = "block", "system"


def checksum_array(panel: str) -> str:
    """The CRC-32 of what each block of a panel wrote (system × block; :data:`NO_CHECKSUM` if none),
    over every variable of :func:`layout_attr` in its order, in the ``_progress`` group."""
    return f"checksum_{panel}"


def layout_attr(panel: str) -> str:
    """The ``_progress`` attribute saying what a block of a panel writes:
    ``{"rows": first-axis indices per block, "variables": [[name, BLOCK | SYSTEM_ROW], …]}``."""
    return f"blocks_{panel}"


def checksums_attr(panel: str) -> str:
    """The ``_progress`` attribute ``{array: CRC-32}`` of a panel's arrays written whole, once
    (coordinates; every array of a store written whole)."""
    return f"checksums_{panel}"


def derived_checksums_attr(panel: str) -> str:
    """The ``_progress`` attribute ``{array: CRC-32}`` of a panel's derived results (e.g. refined
    boundaries), written once its grid is whole."""
    return f"checksums_derived_{panel}"


# -- encode --------------------------------------------------------------------------------------------

def panel_attrs(panel: str, role: str, analysis: str, plane: tuple[str, ...], family_defaults: dict,
                derived: dict, tail_start_tn: float | None = None) -> dict:
    attrs = {PANEL: panel, ROLE: role, ANALYSIS: analysis, PLANE: " ".join(plane),
             FAMILY_DEFAULTS: json.dumps({k: float(v) for k, v in family_defaults.items()})}
    attrs.update({f"{DERIVED_PREFIX}{k}": str(v) for k, v in derived.items()})
    if tail_start_tn is not None:
        attrs[TAIL_START] = float(tail_start_tn)
    return attrs


def root_attrs(figure: str, config_hash: str, overrides: list[str], config_yaml: str, provenance: dict) -> dict:
    return {FIGURE: figure, HASH: config_hash, OVERRIDES: json.dumps(list(overrides)), CONFIG: config_yaml,
            "source": SOURCE, **provenance}


def encode_panels(names: list[str]) -> str:
    return json.dumps(list(names))


# -- decode ---------------------------------------------------------------------------------------------

def panel_names(attrs) -> list[str]:
    return list(json.loads(attrs[PANELS]))


def overrides(attrs) -> list[str]:
    return list(json.loads(attrs.get(OVERRIDES, "[]")))


def science(attrs) -> dict:
    """The resolved science config the store was made from (params, figure, solver, …)."""
    return yaml.safe_load(attrs.get(CONFIG, "{}")) or {}


def solver(attrs) -> dict:
    """The solver settings the store was made with: the solver config, with the figure's own on top
    (as ``spec._solver`` merges them)."""
    cfg = science(attrs)
    return {**(cfg.get("solver") or {}), **((cfg.get("figure") or {}).get("solver") or {})}


def params(ds: xr.Dataset) -> Params:
    """The parameters the panel sits at: the params config, with the figure's fixed values
    (the scalar coordinates) on top."""
    values = dict(science(ds.attrs).get("params", {}))
    values.update({k: float(ds[k]) for k in ds.coords if ds[k].ndim == 0 and k in values})
    return Params(**values)


def plane(ds: xr.Dataset) -> tuple[str, str]:
    """The panel's plane (x, y)."""
    names = str(ds.attrs.get(PLANE, "")).split()
    if len(names) != 2:
        raise ValueError(f"panel {ds.attrs.get(PANEL)!r} has no plane")
    return names[0], names[1]


def families(ds: xr.Dataset) -> list[str]:
    """The panel's family dimensions: grid axes outside the plane, in grid order."""
    x, y = plane(ds)
    var = next(v for v in ds.data_vars if SYSTEM in ds[v].dims and x in ds[v].dims)
    return [d for d in ds[var].dims if d not in (SYSTEM, x, y)]


def family_default(ds: xr.Dataset, name: str) -> float | None:
    return json.loads(ds.attrs.get(FAMILY_DEFAULTS, "{}")).get(name)


def derived(ds: xr.Dataset) -> dict[str, str]:
    n = len(DERIVED_PREFIX)
    return {k[n:]: v for k, v in ds.attrs.items() if k.startswith(DERIVED_PREFIX)}


def tail_start(ds: xr.Dataset) -> float:
    tn = ds[TN].values
    return float(ds.attrs.get(TAIL_START, tn[len(tn) // 2]))


def role(panels: dict[str, xr.Dataset], name: str) -> xr.Dataset:
    """The one panel of a figure with this role (its analysis, e.g. ``map``, or an identification stage)."""
    found = [ds for ds in panels.values() if ds.attrs.get(ROLE) == name]
    if len(found) != 1:
        raise ValueError(f"expected one panel with role {name!r}, found {len(found)}")
    return found[0]


def case_varies(ds: xr.Dataset) -> list[str]:
    """The parameters the cases set (each a coordinate along ``case``)."""
    return str(ds.attrs.get(CASE_VARIES, "")).split()


def case_params(ds: xr.Dataset, c: int) -> dict[str, float]:
    """The parameters case ``c`` sets, at this case's values."""
    return {k: float(ds[k].values[c]) for k in case_varies(ds)}


def case_coords(cases: list[dict], base: dict) -> tuple[dict, dict]:
    """Coordinates along ``case`` (each parameter any case sets, at every case's value) and the
    panel attribute that names them."""
    varied = sorted({k for c in cases for k in c})
    coords = {k: (CASE, np.array([float(c.get(k, base[k])) for c in cases]),
                  {"units": UNITS[k], "long_name": LONG_NAMES[k]}) for k in varied}
    return coords, {CASE_VARIES: " ".join(varied)}


def decode(ds: xr.Dataset) -> xr.Dataset:
    """A stored panel as an analysis wants it: cases indexed by the parameters they vary
    (``ds.sel(ki=4.5e6)``), trajectory time in seconds as a coordinate."""
    if TIME in ds.data_vars:
        ds = ds.set_coords(TIME)
    if CASE in ds.dims and case_varies(ds):      # cases indexed by what they set, e.g. ds.sel(ki=4.5e6)
        ds = ds.drop_vars(CASE).set_xindex(case_varies(ds))
    return ds
