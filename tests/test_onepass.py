"""Several figures in one process (``pipeline.figures``, ``make figures``), and workers writing their own
blocks: the same stores, byte for byte, as the per-figure Hydra apps writing every block in the client."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zarr

from pipeline import figures

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}
#: a linear sweep long enough to interrupt, cut in many blocks (90)
LONG = ["figure.resolution=600", "figure.chunk_points=4000"]
SERIAL = ["cluster=threads", "cluster.n_workers=1", "cluster.threads_per_worker=1", "cluster.workers_write=false"]


def run(*args):
    proc = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env=ENV)
    assert proc.returncode == 0, f"{args} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def data_files(store: Path) -> dict[str, bytes]:
    """Every chunk and array-metadata file of a store (the attribute files hold creation times)."""
    return {str(f.relative_to(store)): f.read_bytes() for f in sorted(store.rglob("*"))
            if f.is_file() and f.name not in (".zattrs", ".zmetadata")}


def stores(out: Path) -> dict[str, Path]:
    return {p.name: p for p in sorted((out / "data").glob("*.zarr"))}


def test_one_process_gives_the_stores_of_per_figure_runs_that_write_every_block_in_the_client(tmp_path):
    one, apart = tmp_path / "one", tmp_path / "apart"
    common = ["figure.resolution=6", "+figure.solver.max_horizon_tn=3000"]     # Fig. 12's runs kept short
    # one process, one LocalCluster of two worker processes, the workers writing their own blocks
    out = run("pipeline.figures", "fig03", "fig12", f"paths.outputs={one}", "cluster.progress=false", *common)
    assert out.count("dask: LocalCluster") == 1, out            # one cluster for both figures
    for fig in ("fig03", "fig12"):                              # the Hydra apps, one block at a time, here
        run("pipeline.compute", f"figure={fig}", f"paths.outputs={apart}", *SERIAL, *common)
    a, b = stores(one), stores(apart)
    assert list(a) == list(b) and len(a) == 2                   # the same names: the same identity hashes
    for name in a:
        assert zarr.open_group(str(a[name])).attrs["config_hash"] == zarr.open_group(str(b[name])).attrs["config_hash"]
        assert zarr.open_group(str(a[name])).attrs["complete"] == 1
        fa, fb = data_files(a[name]), data_files(b[name])
        assert fa.keys() == fb.keys()
        assert [k for k in fa if fa[k] != fb[k]] == []
    for fig in ("fig03", "fig12"):
        (png,) = (one / "figures").glob(f"{fig}*.png")
        assert png.stat().st_size > 0
    again = run("pipeline.figures", "fig03", "fig12", f"paths.outputs={one}", *common)
    assert "fig03: cached" in again and "fig12: cached" in again and "dask:" not in again   # no cluster at all


def _blocks_done(out: Path) -> int:
    try:
        (path,) = (out / "data").glob("fig03-*.zarr")
        return int(np.asarray(zarr.open_group(str(path), mode="r")["_progress"]["completed_main"][...]).sum())
    except Exception:
        return 0


def test_a_one_process_run_killed_resumes_and_matches_an_uninterrupted_serial_run_bit_for_bit(tmp_path):
    whole, out = tmp_path / "whole", tmp_path / "out"
    run("pipeline.compute", "figure=fig03", f"paths.outputs={whole}", *SERIAL, *LONG)
    args = [sys.executable, "-m", "pipeline.figures", "fig03", f"paths.outputs={out}", "cluster=threads", *LONG]
    proc = subprocess.Popen(args, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while _blocks_done(out) < 10 and proc.poll() is None and time.time() - t0 < 300:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    kept = _blocks_done(out)
    (path,) = (out / "data").glob("fig03-*.zarr")
    total = zarr.open_group(str(path), mode="r")["_progress"]["completed_main"].size
    assert 10 <= kept < total
    rerun = run("pipeline.figures", "fig03", f"paths.outputs={out}", "cluster=threads", *LONG)
    assert f"resuming, {kept} of {total} blocks already stored" in rerun
    (ref,) = (whole / "data").glob("fig03-*.zarr")
    assert ref.name == path.name
    fa, fb = data_files(path), data_files(ref)
    assert fa.keys() == fb.keys() and [k for k in fa if fa[k] != fb[k]] == []


@pytest.mark.parametrize("argv, key", [(["fig99"], "figure"), (["fig03", "params.mt=-1"], "params.mt"),
                                       (["fig03", "figure=fig04"], "figure"), (["-m", "fig03"], "-m")])
def test_bad_input_to_the_one_process_runner_is_one_line_naming_the_key_with_exit_2(argv, key, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        figures.main([*argv, f"paths.outputs={tmp_path}"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {key}")
    assert not (tmp_path / "data").exists()


def test_make_figures_builds_only_the_out_of_date_figures_in_one_process(tmp_path):
    """``make figures`` asks every figure's file target and hands the out-of-date ones to one process;
    with all of them up to date it starts no Python (``make -n``: only the collecting sub-make runs)."""
    made = subprocess.run(["make", "-n", "--no-print-directory", "figures"], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, env=ENV)
    assert made.returncode == 0, made.stderr
    pending = re.findall(r"echo (fig\d+) >>", made.stdout)
    listed = re.search(r"^FIGURES := (.*)$", (ROOT / "Makefile").read_text(), re.M).group(1).split()
    assert set(listed) <= set(figures.conf.figures())
    stale = [f for f in listed
             if subprocess.run(["make", "-q", f"outputs/figures/{f}.png"], cwd=ROOT, env=ENV).returncode != 0]
    assert pending == stale
    assert "pipeline.compute" not in made.stdout and "pipeline.plot" not in made.stdout


def test_fig23s_two_branches_side_by_side_on_worker_processes_equal_the_in_process_ones(tmp_path):
    from conftest import QUICK

    quick = [*QUICK["fig23"], "figure.continuation.max_points=12", "cluster.progress=false"]
    run("pipeline.compute", "figure=fig23", f"paths.outputs={tmp_path / 'procs'}", *quick)
    run("pipeline.compute", "figure=fig23", f"paths.outputs={tmp_path / 'here'}", *SERIAL, *quick)
    a, b = stores(tmp_path / "procs"), stores(tmp_path / "here")
    assert list(a) == list(b) and len(a) == 1
    (name,) = a
    fa, fb = data_files(a[name]), data_files(b[name])
    assert fa.keys() == fb.keys() and [k for k in fa if fa[k] != fb[k]] == []
