"""The layout holds: imports point down only, no function-level import of project code, workers stay lean."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"pipeline": ROOT / "pipeline", "fistage": ROOT / "src" / "fistage"}


def modules() -> dict[str, Path]:
    out = {}
    for pkg, where in PACKAGES.items():
        for path in where.rglob("*.py"):
            rel = path.relative_to(where).with_suffix("")
            parts = [pkg, *rel.parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _target(name: str, node: ast.ImportFrom | ast.Import, alias: str | None, mods: dict, is_pkg: bool) -> list[str]:
    """Project modules an import statement in module ``name`` loads."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] in PACKAGES]
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    if node.level:
        base = base[: len(base) - (node.level - 1)]
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module or ""
    if prefix.split(".")[0] not in PACKAGES:
        return []
    out = []
    for a in node.names:
        full = f"{prefix}.{a.name}"
        out.append(full if full in mods else prefix)
    return out


def graph(top_level_only: bool = True):
    mods = modules()
    edges, inner = {}, []
    for name, path in mods.items():
        tree = ast.parse(path.read_text())
        is_pkg = path.name == "__init__.py"
        deps = set()
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            targets = _target(name, node, None, mods, is_pkg)
            if node.col_offset > 0:
                inner += [(name, t, node.lineno) for t in targets]
            deps.update(t for t in targets if t != name)
        edges[name] = deps
    return edges, inner


def test_no_module_imports_in_a_circle():
    edges, _ = graph()
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(edges.get(m, ())):
            if d not in edges:
                continue
            if state.get(d) == "open":
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = "done"

    for m in sorted(edges):
        if m not in state:
            visit(m)
    assert not cycles, " | ".join(" → ".join(c) for c in cycles)


#: the one function-level import kept on purpose: the plotting process's entry imports the plot stage (and
#: matplotlib with it) there, so that the computing process never does (tests/test_onepass.py checks that)
DEFERRED = {("pipeline.figures", "pipeline.plot")}


def test_no_function_level_import_of_project_code():
    _, inner = graph()
    assert not [i for i in inner if i[:2] not in DEFERRED], inner
    assert {i[:2] for i in inner} == DEFERRED          # the exception still exists where it is named


def test_the_physics_imports_nothing_from_the_pipeline():
    edges, _ = graph()
    assert not [(m, d) for m, ds in edges.items() if m.startswith("fistage") for d in ds if d.startswith("pipeline")]


def test_the_graph_reader_sees_the_imports_it_should():
    edges, _ = graph()          # guards the two tests above against reading nothing
    assert "pipeline.spec" in edges["pipeline.identity"] and "pipeline.grid" in edges["pipeline.analyses.base"]
    assert "fistage.params" in edges["pipeline.dataset"]


def test_what_a_worker_imports_is_the_physics_and_the_kernels_not_hydra_or_matplotlib():
    code = ("import sys, pipeline.analyses, pipeline.grid; "
            "bad = [m for m in ('hydra', 'omegaconf', 'matplotlib', 'pipeline.spec') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
