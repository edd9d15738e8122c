"""What a result depends on → its hash → its store's name.

The identity of a store is its content: the resolved parameters, every
panel's analysis, systems, axis values and scales, plane, fixed and derived
parameters, case values, the options its analysis declares as determining its
numbers, and the source of the code that computes it (with comments and
docstrings removed, so that a comment edit recomputes nothing). Titles,
captions, plot kinds, colours, marks, labels and where it ran are not part of
it. A store is named ``figNN.zarr`` when its identity equals that of the
shipped config of figure NN, ``figNN-<hash>.zarr`` otherwise — whatever was
typed to get there.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import inspect
import json
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

from . import conf, dataset
from .analyses import base
from .grid import parse
from .spec import PanelSpec, Resolved, Sweep, resolve

PROJECT = ("fistage", "pipeline")


@functools.lru_cache(maxsize=None)
def _module_digest(name: str) -> str:
    """sha256 of a module's code without its comments and docstrings."""
    tree = parse(inspect.getsource(sys.modules[name]))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return hashlib.sha256(ast.unparse(tree).encode()).hexdigest()


def _imports(name: str) -> set[str]:
    """The project modules that module ``name`` imports at its top level."""
    module = sys.modules[name]
    is_pkg = hasattr(module, "__path__")
    out = set()
    for node in parse(inspect.getsource(module)).body:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] in PROJECT}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            if prefix.split(".")[0] not in PROJECT:
                continue
            parent = importlib.import_module(prefix)
            for a in node.names:
                is_module = isinstance(getattr(parent, a.name, None), ModuleType)
                out.add(f"{prefix}.{a.name}" if is_module else prefix)
    return out - {name}


@functools.lru_cache(maxsize=None)
def closure(name: str) -> tuple[str, ...]:
    """Module ``name`` and every project module it imports, directly or not: the code its results
    can depend on."""
    seen, todo = set(), [name]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        importlib.import_module(m)
        todo += sorted(_imports(m) - seen)
    return tuple(sorted(seen))


def code_digest(names) -> str:
    h = hashlib.sha256()
    for name in sorted(set(names)):
        h.update(name.encode())
        h.update(_module_digest(name).encode())
    return h.hexdigest()[:16]


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, Path):
        return str(value)
    return value


def panel_modules(panel: PanelSpec) -> tuple[str, ...]:
    """The code a panel's numbers depend on: its analysis module and all it imports, and the
    registry's block runner."""
    return tuple(sorted({*closure(panel.kind.options.__module__), *closure(base.__name__)}))


def panel_content(panel: PanelSpec) -> dict:
    kind = panel.kind
    return {
        "analysis": panel.analysis,
        "systems": list(panel.systems),
        "axes": [{"name": a.name, "scale": a.scale, "values": list(a.values)} for a in panel.axes],
        "plane": list(panel.plane),
        "fixed": dict(sorted(panel.fixed.items())),
        "derived": dict(sorted(panel.derived.items())),
        "cases": [dict(sorted(c.values.items())) for c in panel.cases],
        "options": kind.identity(panel.options),
        "code": code_digest(panel_modules(panel)),
    }


def content(sweep: Sweep) -> dict:
    """Everything that determines the numbers of a sweep's store, as plain data."""
    return _plain({
        "dataset_version": dataset.DATASET_VERSION,
        "figure": sweep.figure,
        "params": sweep.params.as_dict(),
        "panels": {p.name: panel_content(p) for p in sweep.panels},
    })


def digest(sweep: Sweep) -> str:
    text = json.dumps(content(sweep), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: the shipped configs resolved so far: (figure, stamp of the config files) → Resolved or None; filled by
#: :func:`shipped`, or handed over by :func:`adopt` (``pipeline.figures`` gives its plotting process those it
#: resolved, so that no process composes one twice)
_SHIPPED: dict = {}
_UNSEEN = object()


def _stamp() -> tuple:
    return tuple((str(p), p.stat().st_mtime_ns) for p in sorted(conf.conf_dir().rglob("*.yaml")))


def shipped(figure: str) -> Resolved | None:
    """The shipped config of a figure, resolved (None if there is no such figure config); kept until a
    config file changes."""
    key = (figure, _stamp())
    found = _SHIPPED.get(key, _UNSEEN)        # one look-up: another thread may clear the dict meanwhile
    if found is not _UNSEEN:
        return found
    found = resolve(conf.compose([f"figure={figure}"])) if figure in conf.figures() else None
    if len(_SHIPPED) >= 64:
        _SHIPPED.clear()
    _SHIPPED[key] = found
    return found


def known(figures) -> dict:
    """What :func:`shipped` holds for these figures at the config files as they are (for :func:`adopt`)."""
    stamp = _stamp()
    found = {(f, stamp): _SHIPPED.get((f, stamp), _UNSEEN) for f in figures}
    return {k: v for k, v in found.items() if v is not _UNSEEN}


def adopt(entries: dict, composed: dict | None = None) -> None:
    """Take shipped configs resolved elsewhere (:func:`known`), and ``composed`` — figure → the config resolved
    from ``figure=<name>`` and no other override, which is the shipped one — at the config files as they are."""
    _SHIPPED.update(entries)
    if composed:
        stamp = _stamp()
        _SHIPPED.update({(f, stamp): r for f, r in composed.items()})


def store_stem(resolved: Resolved) -> str:
    """``figNN`` for the content of the figure's shipped config, ``figNN-<hash>`` for anything else."""
    sweep = resolved.sweep
    base = shipped(sweep.figure)
    own = digest(sweep)
    if base is not None and digest(base.sweep) == own:
        return sweep.figure
    return f"{sweep.figure}-{own}"


def store_path(resolved: Resolved) -> Path:
    return resolved.outputs / "data" / f"{store_stem(resolved)}.zarr"


def figure_path(resolved: Resolved) -> Path:
    return resolved.outputs / "figures" / f"{store_stem(resolved)}.png"


def distinguishing_overrides(resolved: Resolved) -> list[str]:
    """The overrides, in Hydra syntax, that take the shipped config of this figure to this one's
    science (presentation, cluster and paths left out): what tells a store apart."""
    base = shipped(resolved.sweep.figure)
    return diff(base.science if base else {}, resolved.science)


def diff(base: dict, other: dict, prefix: str = "") -> list[str]:
    out = []
    for key in sorted(set(base) | set(other)):
        name = f"{prefix}{key}"
        if key not in other:
            out.append(f"~{name}")
        elif key not in base:
            out.append(f"+{name}={_override_value(other[key])}")
        elif isinstance(base[key], dict) and isinstance(other[key], dict):
            out += diff(base[key], other[key], f"{name}.")
        elif (isinstance(base[key], list) and isinstance(other[key], list) and len(base[key]) == len(other[key])
              and all(isinstance(x, dict) for x in base[key] + other[key])):    # e.g. cases: element by element
            out += diff(dict(enumerate(base[key])), dict(enumerate(other[key])), f"{name}.")
        elif base[key] != other[key]:
            out.append(f"{name}={_override_value(other[key])}")
    return out


def _override_value(v) -> str:
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_override_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ",".join(_override_value(x) for x in v) + "]"
    if v is None:
        return "null"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str) and not v.replace("_", "").replace(".", "").isalnum():
        return "'" + v.replace("\\", "\\\\").replace("'", "\\'") + "'"    # Hydra's quoted string
    return repr(v) if isinstance(v, float) else str(v)
