"""Every command of the README's "New sweeps" section runs, on tiny grids, as a user would type it."""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline import api

ROOT = Path(__file__).resolve().parent.parent
TINY = ["figure.resolution=5", "cluster=threads"]


def section(title: str) -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", section("New sweeps"), flags=re.S)


def commands() -> list[str]:
    lines = [ln.strip() for b in blocks("sh") for ln in b.splitlines()]
    return [ln for ln in lines if ln and not ln.startswith("#")]


def tiny(argv: list[str], outputs: Path) -> list[str]:
    """The same command on a tiny grid, in a temporary outputs folder, on in-process threads."""
    extra = [*TINY, f"paths.outputs={outputs}"]
    if argv[0] == "make":
        target = argv[1]
        if target == "stores":
            return ["make", "-s", "stores", f"ARGS=--outputs {outputs}"]
        args = next((a.split("=", 1)[1] for a in argv[2:] if a.startswith("ARGS=")), "")
        return ["make", "-s", target, f"ARGS={args} {' '.join(extra)}"]
    assert argv[0] == ".venv/bin/python", argv
    return [sys.executable, *argv[1:], *extra]


def test_the_section_has_the_commands_it_promises():
    cmds = commands()
    assert len(cmds) >= 7 and any("make stores" == c for c in cmds) and any(" -m " in c for c in cmds)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """One outputs folder for the whole section: a plot command draws what the command before it computed."""
    return tmp_path_factory.mktemp("readme")


@pytest.mark.parametrize("command", commands())
def test_every_new_sweeps_command_runs_in_order(command, outputs):
    tmp_path = outputs
    argv = tiny(shlex.split(command), tmp_path)
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert proc.returncode == 0, f"{command}\n{proc.stdout}\n{proc.stderr}"
    if "pipeline.compute" in command or command.startswith("make fig"):
        assert list((tmp_path / "data").glob("fig03*.zarr")), proc.stdout
    if "pipeline.plot" in command or command.startswith("make fig"):
        assert list((tmp_path / "figures").glob("fig03*.png")), proc.stdout


def test_the_python_example_runs(tmp_path, monkeypatch):
    (code,) = blocks("python")
    real_run, real_open = api.run, api.open
    extra = [*TINY, f"paths.outputs={tmp_path}"]
    monkeypatch.setattr(api, "run", lambda figure, overrides=(): real_run(figure, [*overrides, *extra]))
    monkeypatch.setattr(api, "open", lambda figure, overrides=(): real_open(figure, [*overrides, *extra]))
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)    # noqa: S102 (the README's own example)
    assert float(scope["tree"]["kp_ki"].ki.max()) > 0 and scope["ds"].stable.dims == ("system", "kp", "kd")
