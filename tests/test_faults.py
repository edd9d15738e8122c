"""Faults a user or a careless script can cause: each ends in one line and a defined exit code, or is
handled, never a wrong answer, a hang, a traceback or a write outside outputs/."""

import errno
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline import api, cli, identity, spec
from pipeline.cluster import client
from pipeline.config import ClusterConfig

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}


def compute(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "pipeline.compute", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=ENV)


def test_unsorted_points_are_sorted_so_the_figure_is_the_sorted_sweeps(tmp_path):
    common = [f"paths.outputs={tmp_path}", "cluster=threads", "figure.axes.kd.num=9"]
    shuffled = api.run("fig03", [*common, "+figure.axes.kp.points=[1e5,1e3,1e4,1e6,3e3]"])
    ordered = api.run("fig03", [*common, "+figure.axes.kp.points=[1e3,3e3,1e4,1e5,1e6]"])
    assert list(shuffled.kp.values) == [1e3, 3e3, 1e4, 1e5, 1e6]
    xr.testing.assert_identical(shuffled.drop_attrs().load(), ordered.drop_attrs().load())


def test_a_symlinked_lock_is_refused_in_one_line_and_its_target_is_untouched(tmp_path):
    victim = tmp_path / "precious.txt"
    victim.write_text("keep me")
    args = ["figure=fig03", f"paths.outputs={tmp_path / 'out'}", "cluster=threads", "figure.resolution=5"]
    path = identity.store_path(api.resolve("fig03", args[1:]))
    path.parent.mkdir(parents=True)
    path.with_name(path.name + ".lock").symlink_to(victim)
    proc = compute(*args)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "symbolic link" in proc.stderr and victim.read_text() == "keep me"


def test_joining_a_listener_that_accepts_and_never_answers_ends_in_one_line_within_the_timeout(tmp_path):
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []
    threading.Thread(target=lambda: [held.append(server.accept()) for _ in range(8)], daemon=True).start()
    t0 = time.monotonic()
    proc = compute("figure=fig03", f"cluster.address=tcp://127.0.0.1:{server.getsockname()[1]}",
                   "cluster.connect_timeout=2", f"paths.outputs={tmp_path}", "figure.resolution=5")
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: cluster.address: could not join") and "within 2 s" in line
    assert time.monotonic() - t0 < 60
    server.close()


def _listening(processes):
    found = []
    for p in processes:
        found += [(c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    return found


@pytest.mark.parametrize("kind", ["threads", "local"])
def test_a_local_cluster_listens_on_loopback_only(kind):
    cfg = ClusterConfig(n_workers=1, threads_per_worker=1, processes=kind == "local", progress=False)
    me = psutil.Process()
    with client(cfg):
        ports = _listening([me, *me.children(recursive=True)])
    assert ports and all(ip == "127.0.0.1" for ip, _ in ports), ports


def _worker_environ():
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}


@pytest.mark.parametrize("trim", [None, "1048576"])
def test_local_workers_keep_glibcs_adaptive_malloc_unless_the_environment_sets_it(monkeypatch, trim):
    """distributed's MALLOC_TRIM_THRESHOLD_=65536 (which made every large array fresh pages, a map block up to
    2.6× slower) is not given to local workers (the None case fails without pipeline.cluster.WORKER_ENVIRON);
    one set in the environment is kept, as promised (distributed's own precedence); the BLAS thread limits stay."""
    if trim is None:
        monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    else:
        monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", trim)
    with client(ClusterConfig(n_workers=1, threads_per_worker=1, processes=True, progress=False)) as c:
        env = c.submit(_worker_environ, pure=False).result()
    assert env == {"MALLOC_TRIM_THRESHOLD_": trim, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def test_disk_full_and_read_only_outputs_end_in_one_line_with_exit_4(capsys):
    for code in (errno.ENOSPC, errno.EROFS):
        with pytest.raises(SystemExit) as exit_:
            with cli.guarded():
                raise OSError(code, os.strerror(code), "/tmp/outputs/data/fig03.zarr")
        assert exit_.value.code == cli.EXIT_OUTPUTS
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert line == f"error: /tmp/outputs/data/fig03.zarr: {os.strerror(code)}"


def test_ctrl_c_anywhere_in_a_stage_exits_130_with_one_line(capsys):
    with pytest.raises(SystemExit) as exit_:
        with cli.guarded():
            raise KeyboardInterrupt
    assert exit_.value.code == 130 and "rerun the same command" in capsys.readouterr().err


def test_a_sweep_larger_than_the_free_disk_is_refused_before_any_work(monkeypatch, tmp_path):
    class Tiny:
        free = 10_000
    monkeypatch.setattr(spec.shutil, "disk_usage", lambda where: Tiny)
    with pytest.raises(spec.ConfigError, match="figure.max_points: the store needs up to"):
        api.resolve("fig03", [f"paths.outputs={tmp_path}"])
    assert not any(tmp_path.iterdir())


def test_the_estimated_size_bounds_the_store_written(tmp_path):
    args = [f"paths.outputs={tmp_path}", "cluster=threads", "figure.resolution=9"]
    resolved = api.resolve("fig13", ["figure.solver.samples=301", *args])
    estimate = sum(spec.stored_bytes(p) for p in resolved.sweep.panels)
    api.run("fig13", ["figure.solver.samples=301", *args])
    ds = xr.open_zarr(identity.store_path(resolved))
    stored = sum(v.nbytes for name, v in ds.data_vars.items())
    assert stored <= estimate < 1.2 * stored


# -- random override strings: a correct store, or exit 2 with one line --------------------------------

KEYS = ["params.kp", "params.kd", "params.vr", "params.sigma0", "params.mt", "figure.axes.kp.num",
        "figure.axes.kd.start", "figure.axes.kd.stop", "figure.axes.kp.scale", "figure.fixed.ki",
        "figure.chunk_points", "figure.boundary_rtol", "figure.systems", "figure.name", "figure.plane",
        "solver.rtol", "figure.max_points", "params.fS"]
VALUES = st.one_of(
    st.integers(-10, 40).map(str), st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
    st.sampled_from(["abc", "", "[alpha]", "[beta,alpha]", "[kd,kp]", "[kp]", "null", "true", "lin", "log",
                     "../x", "${params.kp}", "1e400", "-0.0", "[1,2", "{a: 1}"]))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=3, unique_by=lambda kv: kv[0]))
def test_random_overrides_give_a_correct_store_or_one_line_and_exit_2(tmp_path, overrides):
    out = tmp_path / f"run{abs(hash(tuple(overrides))) % 10**8}"
    argv = [f"{k}={v}" for k, v in overrides] + [f"paths.outputs={out}", "cluster=threads",
                                                 "figure.axes.kp.num=5", "figure.axes.kd.num=4"]
    argv = [a for i, a in enumerate(argv) if a.split("=")[0] not in {x.split("=")[0] for x in argv[i + 1:]}]
    try:
        cli.preflight(argv)
    except SystemExit as exc:
        assert exc.code == 2
        return
    before = {p for p in ROOT.iterdir()}
    ds = api.run("fig03", argv)
    assert {p for p in ROOT.iterdir()} == before                     # nothing written beside outputs
    assert np.isfinite(ds.margin.values).all() and ds.stable.dtype == bool
    resolved = api.resolve("fig03", argv)
    assert identity.store_path(resolved).resolve().is_relative_to(out.resolve())
