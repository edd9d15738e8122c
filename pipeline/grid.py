"""A figure's sweep as a labelled grid, cut into blocks for the workers.

The grid's dimensions are ``system`` followed by the figure's axes, in config
order. A block is one system and a run of consecutive indices along the first
axis; it is the unit of work for a dask task and of writing to the store.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from fistage.params import Params

from .config import axis_values


@dataclass(frozen=True)
class Block:
    system: int      # index into Grid.systems
    start: int       # first index along the first axis
    stop: int        # one past the last

    @property
    def key(self) -> tuple[int, int]:
        return (self.system, self.start)


@dataclass
class Grid:
    systems: list[str]
    axes: dict[str, np.ndarray]
    base: dict[str, float]   # every parameter not on an axis
    rows: int                # first-axis indices per block

    @classmethod
    def from_config(cls, cfg: DictConfig) -> "Grid":
        fig = cfg.figure
        axes = {name: axis_values(ax) for name, ax in fig.axes.items()}
        base = OmegaConf.to_container(cfg.params, resolve=True)
        base.update(OmegaConf.to_container(fig.fixed, resolve=True))
        for name in axes:
            base.pop(name)
        inner = int(np.prod([len(v) for v in list(axes.values())[1:]], dtype=np.int64))
        rows = max(1, int(fig.chunk_points) // max(inner, 1))
        return cls(list(fig.systems), axes, base, rows)

    @property
    def dims(self) -> tuple[str, ...]:
        return ("system", *self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.systems), *(len(v) for v in self.axes.values()))

    @property
    def chunks(self) -> tuple[int, ...]:
        return (1, min(self.rows, self.shape[1]), *self.shape[2:])

    def blocks(self) -> list[Block]:
        n_first = self.shape[1]
        return [Block(s, i, min(i + self.rows, n_first))
                for s in range(len(self.systems)) for i in range(0, n_first, self.rows)]

    def block_index(self, block: Block) -> tuple[int, int]:
        """(system, row-block) position of a block in the completion record."""
        return block.system, block.start // self.rows

    @property
    def n_row_blocks(self) -> int:
        return -(-self.shape[1] // self.rows)

    def block_axes(self, block: Block) -> dict[str, np.ndarray]:
        first = next(iter(self.axes))
        return {k: (v[block.start:block.stop] if k == first else v) for k, v in self.axes.items()}


def grid_params(base: dict, axes: dict[str, np.ndarray]) -> Params:
    """Parameters broadcast over the outer product of the axes (axis i on dimension i)."""
    n = len(axes)
    fields = dict(base)
    for i, (name, values) in enumerate(axes.items()):
        shape = [1] * n
        shape[i] = len(values)
        fields[name] = np.asarray(values, float).reshape(shape)
    return Params(**fields)
