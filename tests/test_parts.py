"""A whole analysis in parts (Fig. 28's fronts), each part a task of its own on the cluster, gives what the serial
path gives, bit for bit; a single part stays in this process; panels derive side by side (Fig. 27) as they did one
after the other."""

import threading
import time
import types
from contextlib import contextmanager

import numpy as np
import xarray as xr
from conftest import QUICK

from pipeline import api, cluster, run
from pipeline.analyses import pareto
from pipeline.analyses.parts import Parts
from pipeline.store import open_complete

FIG28 = [*QUICK["fig28"], "figure.options.pareto.points=2"]


def _same(stored: xr.Dataset, serial: xr.Dataset) -> None:
    """Every variable and coordinate of ``serial`` in ``stored``, equal in dtype and bit for bit (NaN where NaN)."""
    assert set(serial.variables) <= set(stored.variables)
    for name, var in serial.variables.items():
        got = stored[name].values
        assert got.dtype == var.values.dtype and got.shape == var.values.shape, name
        if got.dtype.kind == "f":
            assert np.array_equal(got.view(np.int64), var.values.view(np.int64)), name
        else:
            assert np.array_equal(got, var.values), name


@contextmanager
def _counting(submitted: list, cfg):
    """The cluster ``cluster.client`` starts, its submissions recorded by function."""
    with cluster.client(cfg) as c:
        submit = c.submit

        def record(fn, *args, **kwargs):
            submitted.append(fn)
            return submit(fn, *args, **kwargs)

        c.submit = record
        try:
            yield c
        finally:
            c.submit = submit


def test_the_fronts_run_as_one_task_each_on_worker_processes_and_equal_the_serial_path(tmp_path):
    resolved = api.resolve("fig28", [f"paths.outputs={tmp_path}", "cluster=local", "cluster.progress=false",
                                     *FIG28])
    submitted = []
    path = run.compute(resolved, lambda cfg: _counting(submitted, cfg))
    panel = resolved.sweep.panels[0]
    assert isinstance(panel.kind.whole, Parts)
    assert submitted == [pareto.front] * 3            # α, β, β with υk, υc free: each a task of its own
    serial = panel.kind.whole(resolved.sweep.params, panel.options).groups["pareto"]   # every front here
    stored = open_complete(path)["pareto"]
    assert list(stored.front.values) == ["alpha", "beta", "beta_fi"]
    _same(stored, serial)
    # the dearest front starts first; the join still takes them in key order
    keys = pareto.fronts(panel.options)
    assert max(keys, key=lambda k: pareto.cost(panel.options, k))[0] == "beta_fi"
    # a second run reuses the store, without a cluster
    assert run.compute(resolved, _refuse) == path


@contextmanager
def _refuse(cfg):
    raise AssertionError("no cluster was to be started")
    yield


def test_a_single_front_runs_in_this_process_without_a_cluster(tmp_path):
    resolved = api.resolve("fig28", [f"paths.outputs={tmp_path}", "figure.systems=[alpha]", *FIG28])
    path = run.compute(resolved, _refuse)
    panel = resolved.sweep.panels[0]
    _same(open_complete(path)["pareto"], panel.kind.whole(resolved.sweep.params, panel.options).groups["pareto"])


def test_the_parts_path_joins_in_key_order_whatever_order_they_finish_in(tmp_path):
    """Started dearest first on two workers, finished in another order: results in task order."""
    def slow(x, wait):
        time.sleep(wait)
        return x

    tasks = [(slow, (i, w)) for i, w in enumerate([0.3, 0.0, 0.6, 0.1])]
    with cluster.client(api.resolve("fig03", ["cluster=threads"]).cluster) as c:
        assert run._side_by_side(c, tasks, [2, 0, 3, 1]) == [0, 1, 2, 3]


class _Inline:
    """A thread that runs its target at once, in the caller's thread: each panel's derive alone, one after another."""

    def __init__(self, target, args=(), daemon=None):
        self.target, self.args = target, args

    def start(self):
        self.target(*self.args)


def test_panels_derived_side_by_side_equal_those_derived_one_after_the_other(tmp_path, monkeypatch):
    over = ["cluster=threads", "figure.resolution=6", *QUICK["fig27"]]
    started = []
    real = run._Derived.start
    monkeypatch.setattr(run._Derived, "start", lambda self, p: (started.append(p.name), real(self, p))[1])
    parallel = open_complete(run.compute(api.resolve("fig27", [f"paths.outputs={tmp_path / 'par'}", *over])))
    assert sorted(started) == ["pd_alpha", "pd_beta", "pid_alpha", "pid_beta"]
    monkeypatch.setattr(run, "threading", types.SimpleNamespace(Thread=_Inline, Lock=threading.Lock))
    serial = open_complete(run.compute(api.resolve("fig27", [f"paths.outputs={tmp_path / 'ser'}", *over])))
    assert list(parallel) == list(serial) == ["pd_alpha", "pd_beta", "pid_alpha", "pid_beta"]
    for name in serial:
        assert "boundary_x" in serial[name] and "nominal_boundary_x" in serial[name]
        _same(parallel[name], serial[name])
