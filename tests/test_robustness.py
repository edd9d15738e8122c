"""Runs that survive: kill and resume, Ctrl-C, concurrent runs, a real dask scheduler, a lost worker."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr

ROOT = Path(__file__).resolve().parent.parent
#: A linear sweep long enough to interrupt (several seconds), cut in many blocks.
LONG = ["figure=fig03", "figure.resolution=900", "figure.chunk_points=9000"]
ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}


def start(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "pipeline.compute", *args], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def store_of(out: Path) -> Path:
    (path,) = (out / "data").glob("fig03-*.zarr")
    return path


def blocks_done(out: Path) -> int:
    try:
        return int(np.asarray(progress(store_of(out))[...]).sum())
    except Exception:
        return 0


def progress(path: Path):
    """The store's completion record of its one panel (bookkeeping, outside the science group)."""
    return zarr.open_group(str(path), mode="r")["_progress"]["completed_main"]


def wait_for_blocks(out: Path, proc, n: int, timeout: float = 120.0) -> int:
    t0 = time.time()
    while time.time() - t0 < timeout and proc.poll() is None:
        done = blocks_done(out)
        if done >= n:
            return done
        time.sleep(0.05)
    raise AssertionError(f"the sweep did not reach {n} blocks (exit {proc.poll()})")


def load(path: Path) -> xr.Dataset:
    return xr.open_zarr(str(path)).load()


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    proc = start(*LONG, f"paths.outputs={out}", "cluster=threads")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    return load(store_of(out))


def test_sigkill_then_rerun_computes_only_what_was_missing_and_matches_bit_for_bit(tmp_path, uninterrupted):
    args = [*LONG, f"paths.outputs={tmp_path}", "cluster=threads"]
    proc = start(*args)
    done = wait_for_blocks(tmp_path, proc, 10)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    total = progress(store_of(tmp_path)).size
    kept = blocks_done(tmp_path)
    assert done <= kept < total
    rerun = start(*args)
    out, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    assert f"resuming, {kept} of {total} blocks already stored" in out
    result = load(store_of(tmp_path))
    for name in ("margin", "stable", "boundary_x", "boundary_y"):
        np.testing.assert_array_equal(result[name].values, uninterrupted[name].values)


def _signal_state(pid: int) -> dict:
    """The blocked, ignored and caught signal masks of a process (Linux /proc), for failure messages."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return {}
    return dict(ln.split(":\t", 1) for ln in lines if ln.startswith(("SigBlk", "SigIgn", "SigCgt")))


def test_ctrl_c_stops_cleanly_keeps_a_readable_store_and_says_how_to_resume(tmp_path):
    args = [*LONG, f"paths.outputs={tmp_path}"]          # the default LocalCluster: worker processes
    proc = start(*args, start_new_session=True)
    wait_for_blocks(tmp_path, proc, 5)
    signals = _signal_state(proc.pid)               # if Ctrl-C is ever lost, say what the process had set
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (signals, out[-2000:], err[-2000:])
    assert "interrupted" in err and "rerun the same command to resume" in err
    group = zarr.open_group(str(store_of(tmp_path)), mode="r")
    record = progress(store_of(tmp_path))
    assert 5 <= int(np.asarray(record[...]).sum()) < record.size
    assert group.attrs["complete"] == 0


def test_two_runs_of_the_same_figure_at_once_wait_for_each_other_and_agree(tmp_path, uninterrupted):
    args = [*LONG, f"paths.outputs={tmp_path}", "cluster=threads"]
    first = start(*args)
    wait_for_blocks(tmp_path, first, 1)
    second = start(*args)
    out2, err2 = second.communicate(timeout=300)
    out1, err1 = first.communicate(timeout=300)
    assert first.returncode == 0 and second.returncode == 0, (err1, err2)
    assert "waiting for it" in out2 and "cached" in out2       # the second waited, then reused
    result = load(store_of(tmp_path))
    np.testing.assert_array_equal(result["stable"].values, uninterrupted["stable"].values)


@pytest.fixture
def dask_cluster(tmp_path):
    """A real `dask scheduler` and two `dask worker` processes on 127.0.0.1."""
    bindir = Path(sys.executable).parent
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)], cwd=ROOT, env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for _ in range(100):
        if sched_file.exists() and sched_file.stat().st_size > 0:
            break
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]
    for _ in range(2):
        procs.append(subprocess.Popen([str(bindir / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard", "--host", "127.0.0.1"], cwd=ROOT, env=ENV,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield address, procs
    for p in procs:
        p.kill()
        p.wait(timeout=30)


def test_a_running_scheduler_with_two_workers_gives_the_local_result_even_when_a_worker_dies(
        tmp_path, dask_cluster, uninterrupted):
    address, procs = dask_cluster
    proc = start(*LONG, f"paths.outputs={tmp_path}", f"cluster.address={address}")
    wait_for_blocks(tmp_path, proc, 5)
    procs[1].kill()                                # one worker lost mid-sweep: its tasks are rescheduled
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert f"joined scheduler {address}" in out
    result = load(store_of(tmp_path))
    for name in ("margin", "stable"):
        np.testing.assert_array_equal(result[name].values, uninterrupted[name].values)
