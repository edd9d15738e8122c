"""A panel's sweep as a labelled grid, cut into blocks for the workers; the derived-parameter expressions.

The grid's dimensions are ``system`` followed by the panel's axes in grid
order: family axes first, then the two axes of the plane. A block is one
system and a run of consecutive indices along the first axis; it is the unit
of work of a dask task and of writing to the store.

This module runs on the workers: it imports NumPy, the physics and the dataset's names.
"""

from __future__ import annotations

import ast
import threading
from dataclasses import dataclass

import numpy as np

from fistage.params import Params, names

from .dataset import CASE

#: ``ast.parse`` is not safe in threads on CPython 3.11: its AST constructor keeps one recursion-depth count per
#: interpreter, and two threads parsing at once can end one of them in ``SystemError: AST constructor recursion
#: depth mismatch``. Figures computed side by side (``pipeline.figures``) resolve configs and digest code in threads.
_PARSING = threading.Lock()


def parse(source: str, mode: str = "exec") -> ast.AST:
    """``ast.parse``, one thread at a time (:data:`_PARSING`; also held to compile an AST object)."""
    with _PARSING:
        return ast.parse(source, mode=mode)

PARAM_NAMES = names()

# -- tied parameters (e.g. v_r = v_s, Fig. 7) ------------------------------------------------------

_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Name, ast.Load, ast.Constant, ast.Add, ast.Sub,
            ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)
#: Largest |exponent| a derived expression may raise to: ``9**9**9`` would take forever.
MAX_EXPONENT = 64


class ExpressionError(ValueError):
    """A derived-parameter expression that is not plain arithmetic on parameter names and numbers."""


def parse_expression(text: str) -> ast.Expression:
    """Arithmetic on parameter names and numbers only, e.g. ``fC * 6.5 / 5.1``; exponents are
    numeric constants of modest size."""
    try:
        tree = parse(str(text), mode="eval")
    except SyntaxError:
        raise ExpressionError(f"not an arithmetic expression: {text!r}") from None
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED):
            raise ExpressionError(f"only + - * / ** on parameter names and numbers are allowed: {text!r}")
        if isinstance(node, ast.Name) and node.id not in PARAM_NAMES:
            raise ExpressionError(f"unknown parameter {node.id!r} in {text!r}")
        if isinstance(node, ast.Constant) and (isinstance(node.value, bool)
                                               or not isinstance(node.value, (int, float))):
            raise ExpressionError(f"only numbers and parameter names are allowed: {text!r}")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            exp = node.right
            if isinstance(exp, ast.UnaryOp) and isinstance(exp.operand, ast.Constant):
                exp = exp.operand
            if not (isinstance(exp, ast.Constant) and abs(exp.value) <= MAX_EXPONENT):
                raise ExpressionError(f"an exponent must be a number of size ≤ {MAX_EXPONENT}: {text!r}")
    return tree


def evaluate(text: str, values: dict):
    """The value of a derived expression, broadcasting over array-valued parameters."""
    tree = parse_expression(text)
    with _PARSING:                            # compiling an AST object converts it back: the same count
        code = compile(tree, "<derived>", "eval")
    return eval(code, {"__builtins__": {}}, dict(values))  # noqa: S307 (checked AST)


def point_params(fields: dict, derived: dict[str, str] | None = None) -> Params:
    """Parameters from (broadcastable) field values, the tied ones evaluated from the others."""
    fields = dict(fields)
    for name, text in (derived or {}).items():
        fields[name] = evaluate(text, fields)
    return Params(**fields)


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
        if name == CASE:
            chosen = [cases[int(c)] for c in values]
            for key in {k for c in chosen for k in c}:
                fields[key] = np.array([c.get(key, base[key]) for c in chosen], float).reshape(shape)
        else:
            fields[name] = np.asarray(values, float).reshape(shape)
    return point_params(fields, derived)


# -- the grid and its blocks --------------------------------------------------------------------------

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
    axes: dict[str, np.ndarray]       # grid order; a leading ``case`` axis indexes ``cases``
    base: dict[str, float]            # every parameter not on an axis
    derived: dict[str, str]           # parameters tied to others by an expression
    rows: int                         # first-axis indices per block
    configured: dict[str, float]      # every parameter as configured, before the axes replace some
    scales: dict[str, str]            # 'lin' or 'log' per axis (how it is spaced and drawn)
    analysis: str                     # the analysis kind (a name in pipeline.analyses.REGISTRY)
    cases: list[dict] | None = None   # parameter sets along a leading ``case`` axis

    @classmethod
    def from_panel(cls, params: Params, panel, whole_first_axis: bool = False) -> "Grid":
        """The grid of a :class:`pipeline.spec.PanelSpec` (built above this module; only its fields are read)."""
        axes = {ax.name: np.asarray(ax.values, float) for ax in panel.axes}
        cases = [dict(c.values) for c in panel.cases] or None
        if cases:
            axes = {CASE: np.arange(len(cases), dtype=float), **axes}
        configured = {**params.as_dict(), **panel.fixed}
        base = {k: v for k, v in configured.items() if k not in axes}
        inner = int(np.prod([len(v) for v in list(axes.values())[1:]], dtype=np.int64))
        rows = max(1, int(panel.chunk_points) // max(inner, 1))
        if whole_first_axis:
            rows = len(next(iter(axes.values())))   # e.g. a root locus is tracked along its whole axis at once
        scales = {ax.name: ax.scale for ax in panel.axes}
        if cases:
            scales[CASE] = "lin"
        return cls(panel.name, list(panel.systems), axes, base, dict(panel.derived), rows, configured, scales,
                   panel.analysis, cases)

    @property
    def dims(self) -> tuple[str, ...]:
        return ("system", *self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return (len(self.systems), *(len(v) for v in self.axes.values()))

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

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

    def family_defaults(self, plane: tuple[str, ...]) -> dict[str, float]:
        """The configured value of each family parameter (its line is drawn red)."""
        return {n: float(self.configured[n]) for n in self.axes if n not in plane and n in self.configured}
