"""A panel's sweep as a labelled grid, cut into blocks for the workers.

The grid's dimensions are ``system`` followed by the panel's axes. A block is
one system and a run of consecutive indices along the first axis; it is the
unit of work of a dask task and of writing to the store.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from fistage.params import Params

from .config import Panel, axis_values, evaluate


@dataclass(frozen=True)
class Block:
    panel: str
    system: int      # index into Grid.systems
    start: int       # first index along the first axis
    stop: int        # one past the last


@dataclass
class Grid:
    panel: str
    systems: list[str]
    axes: dict[str, np.ndarray]
    base: dict[str, float]      # every parameter not on an axis
    derived: dict[str, str]     # parameters tied to others by an expression
    rows: int                   # first-axis indices per block
    configured: dict[str, float]  # every parameter as configured, before the axes replace some
    scales: dict[str, str]        # 'lin' or 'log' per axis (how it is spaced and drawn)
    analysis: str = "linear"
    cases: list[dict] | None = None   # parameter sets along a leading ``case`` axis

    @classmethod
    def from_panel(cls, cfg: DictConfig, panel: Panel) -> "Grid":
        axes = {name: axis_values(ax) for name, ax in panel.axes.items()}
        cases = [{k: v for k, v in c.items() if k != "label"} for c in panel.cases] or None
        if cases:
            axes = {"case": np.arange(len(cases), dtype=float), **axes}
        configured = OmegaConf.to_container(cfg.params, resolve=True)
        configured.update(panel.fixed)
        base = {k: v for k, v in configured.items() if k not in axes}
        inner = int(np.prod([len(v) for v in list(axes.values())[1:]], dtype=np.int64))
        rows = max(1, int(panel.chunk_points) // max(inner, 1))
        from .analyses import get   # noqa: PLC0415 (analyses builds on this module)

        if get(panel.analysis).whole_first_axis:
            rows = len(next(iter(axes.values())))   # a locus is tracked along its whole axis at once
        scales = {name: ax.scale for name, ax in panel.axes.items()}
        if cases:
            scales["case"] = "lin"
        return cls(panel.name, list(panel.systems), axes, base, dict(panel.derived), rows, configured, scales,
                   panel.analysis, cases)

    @property
    def dims(self) -> tuple[str, ...]:
        return ("system", *self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.systems), *(len(v) for v in self.axes.values()))

    @property
    def chunks(self) -> tuple[int, ...]:
        return (1, min(self.rows, self.shape[1]), *self.shape[2:])

    @property
    def n_row_blocks(self) -> int:
        return -(-self.shape[1] // self.rows)

    def blocks(self) -> list[Block]:
        return [Block(self.panel, s, i, min(i + self.rows, self.shape[1]))
                for s in range(len(self.systems)) for i in range(0, self.shape[1], self.rows)]

    def block_index(self, block: Block) -> tuple[int, int]:
        """(system, row-block) position of a block in the completion record."""
        return block.system, block.start // self.rows

    def block_axes(self, block: Block) -> dict[str, np.ndarray]:
        first = next(iter(self.axes))
        return {k: (v[block.start:block.stop] if k == first else v) for k, v in self.axes.items()}


def grid_params(base: dict, axes: dict[str, np.ndarray], derived: dict[str, str] | None = None,
                cases: list[dict] | None = None) -> Params:
    """Parameters broadcast over the outer product of the axes (axis i on dimension i),
    the ``case`` axis selecting parameter sets, then the tied ones evaluated from the others
    (e.g. v_r = v_s)."""
    n = len(axes)
    fields = dict(base)
    for i, (name, values) in enumerate(axes.items()):
        shape = [1] * n
        shape[i] = len(values)
        if name == "case":
            chosen = [cases[int(c)] for c in values]
            for key in {k for c in chosen for k in c}:
                fields[key] = np.array([c.get(key, base[key]) for c in chosen], float).reshape(shape)
        else:
            fields[name] = np.asarray(values, float).reshape(shape)
    return point_params(fields, derived)


def point_params(fields: dict, derived: dict[str, str] | None = None) -> Params:
    """Parameters from (broadcastable) field values, the tied ones evaluated from the others."""
    fields = dict(fields)
    for name, text in (derived or {}).items():
        fields[name] = evaluate(text, fields)
    return Params(**fields)
