"""The batch-system path: ``cluster=slurm`` through dask-jobqueue, on this machine.

Stand-ins for ``sbatch``, ``squeue`` and ``scancel``, first on PATH, do what SLURM does with a job
script, here: sbatch copies the script (dask-jobqueue deletes it as soon as sbatch returns), runs it in
the background in its own session and prints "Submitted batch job ID"; scancel ends that session;
squeue lists the jobs still running. Scheduler and workers listen on loopback (interface lo).
"""

import logging
import os
import signal
import subprocess
import sys
import time

import pytest
import xarray as xr

from pipeline import api
from pipeline.cluster import ClusterError, client
from pipeline.config import ClusterConfig

SBATCH = r"""#!/usr/bin/env bash
# sbatch stand-in: run the job script here, in the background, in a session of its own
set -eu
jobs="$FAKE_SLURM_JOBS"
if [ -n "${FAKE_SLURM_REFUSE:-}" ]; then echo "sbatch: error: $FAKE_SLURM_REFUSE" >&2; exit 1; fi
tag="$(date +%s%N)-$$"
cp "$1" "$jobs/$tag.sh"
setsid bash "$jobs/$tag.sh" >"$jobs/$tag.log" 2>&1 </dev/null &
echo "$!" >"$jobs/$tag.id"
echo "Submitted batch job $!"
"""
SCANCEL = r"""#!/usr/bin/env bash
# scancel stand-in: end each job's session (the job id is its session leader's pid)
status=0
for id in "$@"; do
    echo "$id" >>"$FAKE_SLURM_JOBS/scancel.calls"
    kill -TERM -- "-$id" 2>/dev/null || { echo "scancel: error: Invalid job id specified" >&2; status=1; }
done
exit $status
"""
SQUEUE = r"""#!/usr/bin/env bash
# squeue stand-in: the submitted jobs whose process group (the session sbatch started) is not empty
echo "JOBID PARTITION NAME ST"
for f in "$FAKE_SLURM_JOBS"/*.id; do
    [ -e "$f" ] || continue
    id="$(cat "$f")"
    if kill -0 -- "-$id" 2>/dev/null; then echo "$id local dask-worker R"; fi
done
"""

#: One job of one single-threaded worker, scheduler and worker on loopback, no fixed dashboard port.
ONE_JOB = ["cluster=slurm", "cluster.jobqueue.jobs=1", "cluster.jobqueue.cores=1", "cluster.jobqueue.processes=1",
           "cluster.jobqueue.memory=2GB", "cluster.jobqueue.interface=lo", "cluster.progress=false",
           "+cluster.jobqueue.scheduler_options={dashboard_address:'127.0.0.1:0'}"]


@pytest.fixture
def slurm(tmp_path, monkeypatch):
    """The stand-ins first on PATH; yields the directory of the jobs' copies, ids and logs."""
    bin_, jobs = tmp_path / "bin", tmp_path / "jobs"
    bin_.mkdir()
    jobs.mkdir()
    for name, text in (("sbatch", SBATCH), ("scancel", SCANCEL), ("squeue", SQUEUE)):
        (bin_ / name).write_text(text)
        (bin_ / name).chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("FAKE_SLURM_JOBS", str(jobs))
    yield jobs
    for f in jobs.glob("*.id"):            # a job a failed test left running: end it by its id
        try:
            os.killpg(int(f.read_text()), signal.SIGKILL)
        except ProcessLookupError:
            pass


def _within(seconds, fn, *args):
    """``fn(*args)``, or a failure after ``seconds`` (a job whose worker never joins would wait forever).
    An alarm, not a thread: the cluster must start in the main thread, where signal handlers are set."""
    def expire(*_):
        raise TimeoutError(f"no result within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        return fn(*args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _squeue():
    return subprocess.run(["squeue"], capture_output=True, text=True, check=True).stdout.splitlines()[1:]


def _untimed(ds):
    """The stored dataset without the times it was created and finished at."""
    return ds.load().drop_attrs(deep=False).assign_attrs({k: v for k, v in ds.attrs.items()
                                                          if k not in ("created", "finished")})


def test_a_sweep_through_slurm_jobs_equals_the_local_run_and_its_job_is_cancelled(slurm, tmp_path):
    small = ["figure.resolution=9"]
    local = api.run("fig03", [*small, f"paths.outputs={tmp_path / 'local'}", "cluster=threads"])
    batch = _within(120, api.run, "fig03", [*small, f"paths.outputs={tmp_path / 'slurm'}",
                                            f"cluster.jobqueue.local_directory={tmp_path}", *ONE_JOB])
    xr.testing.assert_identical(_untimed(batch), _untimed(local))
    assert batch.stable.any() and not batch.stable.all()      # a map with both regions, not an empty one

    # the work was done by the job: one script, run by this venv's python, its worker joined on loopback
    (script,) = slurm.glob("*.sh")
    lines = script.read_text().splitlines()
    assert "#SBATCH -n 1" in lines and "#SBATCH --cpus-per-task=1" in lines
    (command,) = [line for line in lines if "distributed.cli.dask_worker" in line]
    assert command.startswith(f"{sys.executable} -m distributed.cli.dask_worker tcp://127.0.0.1:"), command
    assert "--interface lo" in command
    log = script.with_suffix(".log").read_text()
    assert "Registered to:      tcp://127.0.0.1:" in log, log

    # closing the cluster called scancel on that job id; squeue lists it no more once its processes end
    job = script.with_suffix(".id").read_text().strip()
    assert (slurm / "scancel.calls").read_text().split() == [job]
    deadline = time.monotonic() + 30
    while _squeue() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _squeue() == []


def _one_job_config(tmp_path):
    return ClusterConfig(progress=False, jobqueue={
        "kind": "slurm", "jobs": 1, "cores": 1, "processes": 1, "memory": "1GB", "interface": "lo",
        "local_directory": str(tmp_path), "scheduler_options": {"dashboard_address": "127.0.0.1:0"}})


def _start(cfg):
    with client(cfg):
        pass


def test_a_refused_submission_ends_in_one_line_not_a_wait(slurm, tmp_path, monkeypatch, caplog):
    reason = "Batch job submission failed: Invalid account or account/partition combination specified"
    monkeypatch.setenv("FAKE_SLURM_REFUSE", reason)
    with pytest.raises(ClusterError) as err:
        _within(60, _start, _one_job_config(tmp_path))
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []   # nor a logged traceback
    assert str(err.value) == f"cluster.jobqueue: sbatch did not submit the job: sbatch: error: {reason}"
    assert not list(slurm.glob("*.id"))


def test_without_sbatch_on_path_the_cluster_ends_in_one_line_and_ctrl_c_is_left_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    for name in [m for m in sys.modules if m.split(".")[0] == "dask_jobqueue"]:
        monkeypatch.delitem(sys.modules, name)          # imported afresh: its import-time effects happen here

    def ctrl_c(*_):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, ctrl_c)
    try:
        with pytest.raises(ClusterError) as err:
            _start(_one_job_config(tmp_path))
        # dask_jobqueue's import sets SIGINT to sys.exit(); a stage interrupted then would end with status 0
        assert signal.getsignal(signal.SIGINT) is ctrl_c
    finally:
        signal.signal(signal.SIGINT, previous)
    assert "dask_jobqueue" in sys.modules
    assert str(err.value) == ("cluster.jobqueue: sbatch not found on PATH (kind slurm submits its jobs with it); "
                              "run on the batch system's login node")
