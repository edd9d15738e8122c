"""Several figures in one process (``pipeline.figures``, ``make figures``), and workers writing their own
blocks: the same stores, byte for byte, as the per-figure Hydra apps writing every block in the client."""

import concurrent.futures
import dataclasses
import os
import re
import signal
import subprocess
import sys
import threading
import time
import warnings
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
    # the two figures ran side by side (--overlap's default), their lines in the order named
    lines = [x for x in out.splitlines() if x.startswith(("fig03:", "fig12:")) and " plot " not in x
             and ": wrote " not in x]
    assert lines[0].startswith("fig03:") and lines[-1].startswith("fig12:")
    first = next(i for i, x in enumerate(lines) if x.startswith("fig12:"))
    assert all(x.startswith("fig12:") for x in lines[first:]), lines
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


# -- figures side by side (pipeline.figures --overlap) ------------------------------------------------------------

def _fake(names, whole=()):
    """Resolved configs as compute_all reads them: a figure's name, and whether a panel is computed whole."""
    from types import SimpleNamespace as NS
    return [NS(sweep=NS(figure=n, panels=[NS(kind=NS(whole=object() if n in whole else None))])) for n in names]


def test_figures_side_by_side_print_in_the_order_named_start_whole_ones_first_and_never_exceed_the_overlap(
        monkeypatch, capsys):
    import threading
    names = ["f1", "f2", "f3", "f4", "f5"]
    resolved = _fake(names, whole=("f4",))
    started, live, most, lock = [], [0], [0], threading.Lock()
    took = {"f1": 0.6, "f2": 0.05, "f3": 0.3, "f4": 0.4, "f5": 0.05}

    def compute(r, clusters):
        with lock:
            started.append(r.sweep.figure)
            live[0] += 1
            most[0] = max(most[0], live[0])
        for k in range(3):
            print(f"{r.sweep.figure}: line {k}", flush=True)
            time.sleep(took[r.sweep.figure] / 3)
        with lock:
            live[0] -= 1

    monkeypatch.setattr(figures, "_compute_one", compute)
    done = []
    figures.compute_all(resolved, None, 2, done.append)
    out = capsys.readouterr().out.splitlines()
    assert out == [f"{n}: line {k}" for n in names for k in range(3)]     # the order named, whole figures' lines too
    assert started[0] == "f4" and sorted(started) == names                 # the figure computed whole first
    assert most[0] == 2 and sorted(done) == list(range(5))
    assert figures.start_order(resolved) == [3, 0, 1, 2, 4]


def test_a_failing_figure_side_by_side_starts_no_more_lets_the_running_end_and_is_raised(monkeypatch, capsys):
    resolved = _fake(["f1", "f2", "f3", "f4"])
    ended = []

    def compute(r, clusters):
        if r.sweep.figure == "f1":
            time.sleep(0.05)
            raise ValueError("f1 broke")
        time.sleep(0.4)
        ended.append(r.sweep.figure)

    monkeypatch.setattr(figures, "_compute_one", compute)
    done = []
    with pytest.raises(ValueError, match="f1 broke"):
        figures.compute_all(resolved, None, 2, done.append)
    assert ended == ["f2"] and done == [1]                 # f2 (running) ended and was drawn; f3, f4 never started


def test_ctrl_c_while_figures_run_side_by_side_interrupts_every_running_figure(monkeypatch):
    import _thread
    resolved = _fake(["f1", "f2", "f3"])
    seen = []

    def compute(r, clusters):
        try:
            t0, pressed = time.time(), False
            while time.time() - t0 < 30:        # a figure waiting on the cluster, in short steps
                time.sleep(0.01)
                if r.sweep.figure == "f2" and time.time() - t0 > 0.3 and not pressed:
                    _thread.interrupt_main()     # Ctrl-C: the main thread's KeyboardInterrupt
                    pressed = True
        except KeyboardInterrupt:
            seen.append(r.sweep.figure)
            raise

    monkeypatch.setattr(figures, "_compute_one", compute)
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        figures.compute_all(resolved, None, 2, lambda i: None)
    assert sorted(seen) == ["f1", "f2"] and time.time() - t0 < 10      # both running ones, none started after


def test_held_lines_come_out_as_last_drawn_and_busy_time_counts_overlaps_once():
    text = "\r\x1b[Afig05 grid:   0%\rfig05 grid:  50%\rfig05 grid: 100%\n\n\nfig05: done\n"
    assert figures._final_states(text) == "fig05 grid: 100%\nfig05: done\n"
    tasks = [("a", 0.0, 2.0), ("a", 1.0, 3.0), ("a", 5.0, 6.0), ("b", 2.0, 8.0)]
    assert figures.busy(tasks, 0.0, 10.0, ["a", "b"]) == {"a": 4.0, "b": 6.0}
    assert figures.busy(tasks, 2.5, 5.5, ["a", "b", "c"]) == {"a": 1.0, "b": 3.0, "c": 0.0}


def _blocks_of(out: Path, fig: str) -> tuple[int, int]:
    """(blocks marked done, blocks) of the figure's store, (0, 0) while there is none to read. The store is
    being written: zarr warns of the temporary file of a write in flight (``<key>.<uuid>.partial``) that it
    lists, which is no concern of this poll."""
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r"Object at .*\.partial is not recognized")
            (path,) = (out / "data").glob(f"{fig}-*.zarr")
            done = zarr.open_group(str(path), mode="r")["_progress"]
            marks = [np.asarray(done[k][...]) for k in done.array_keys() if k.startswith("completed_")]
        return int(sum(m.sum() for m in marks)), int(sum(m.size for m in marks))
    except Exception:
        return 0, 0


def test_ctrl_c_on_two_figures_side_by_side_keeps_both_and_the_rerun_resumes_to_the_serial_stores(tmp_path):
    serial, out = tmp_path / "serial", tmp_path / "out"
    figs = ["fig03", "fig10"]
    run("pipeline.figures", *figs, "--overlap", "1", f"paths.outputs={serial}", *SERIAL, *LONG)
    args = [sys.executable, "-m", "pipeline.figures", *figs, f"paths.outputs={out}", "cluster=threads", *LONG]
    proc = subprocess.Popen(args, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while (min(_blocks_of(out, f)[0] for f in figs) < 3 and proc.poll() is None and time.time() - t0 < 300):
        time.sleep(0.05)
    assert proc.poll() is None, "the sweeps ended before they could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    kept = {f: _blocks_of(out, f) for f in figs}
    assert all(3 <= k < n for k, n in kept.values()), kept             # both were running, both kept their blocks
    assert err.count("blocks are kept in") == 2, err
    rerun = run("pipeline.figures", *figs, f"paths.outputs={out}", "cluster=threads", *LONG)
    for f in figs:
        assert f"{f}: resuming, {kept[f][0]} of {kept[f][1]} blocks already stored" in rerun
    a, b = stores(out), stores(serial)
    assert list(a) == list(b) and len(a) == 2
    for name in a:
        fa, fb = data_files(a[name]), data_files(b[name])
        assert fa.keys() == fb.keys() and [k for k in fa if fa[k] != fb[k]] == []


def test_the_output_comparison_finds_a_changed_value_a_missing_array_and_an_unfinished_store(tmp_path):
    import shutil

    from pipeline import api, compare
    from pipeline import dataset as D
    from pipeline import run as run_stage

    a, b = tmp_path / "a", tmp_path / "b"
    made = run_stage.compute(api.resolve("fig03", [f"paths.outputs={a}", "cluster=threads", "figure.axes.kp.num=9",
                                                   "figure.axes.kd.num=7", "figure.chunk_points=20"]))
    copy = b / made.relative_to(a)

    def fresh():
        shutil.rmtree(b, ignore_errors=True)
        shutil.copytree(made, copy)
        return zarr.open_group(str(copy), mode="r+", use_consolidated=False)

    name, panel = made.name, D.panel_names(zarr.open_group(str(made), mode="r").attrs)[0]
    group = lambda root: root if D.group_name(panel) is None else root[D.group_name(panel)]   # noqa: E731
    fresh()
    assert compare.compare(a, b) == []
    margin = group(fresh())["margin"]
    values = margin[...]
    first = np.flatnonzero(np.isfinite(values))[0]
    values.flat[first] = np.nextafter(values.flat[first], np.inf)     # one ulp
    margin[...] = values
    where = f"{D.group_name(panel)}/margin" if D.group_name(panel) else "margin"
    assert compare.compare(a, b) == [f"{name}: 1 of {_count(made)} arrays differ: {where}"]
    group(fresh()).create_array("extra", data=np.arange(3))
    assert compare.compare(a, b)[0].startswith(f"{name}: 1 of {_count(made) + 1} arrays differ: ")
    done = fresh()[D.PROGRESS][D.progress_array(panel)]           # one block's completion record cleared
    record = done[...]
    record.flat[0] = False
    done[...] = record
    assert compare.compare(a, b) == [f"{name}: not complete in {copy} (partial)"]
    shutil.rmtree(copy / D.PROGRESS)                               # its bookkeeping gone: not a store
    assert compare.compare(a, b) == [f"{name}: not complete in {copy} (damaged)"]


def _count(store) -> int:
    from pipeline import compare
    return len(compare.arrays(zarr.open_group(str(store), mode="r", use_consolidated=False)))


def test_the_computing_process_never_imports_matplotlib():
    proc = subprocess.run([sys.executable, "-c", "import sys, pipeline.figures; "
                           "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120, env=ENV)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_each_figures_config_is_composed_once_and_its_plot_composes_none(monkeypatch, tmp_path):
    from pipeline import conf, identity
    composed = []
    real = conf.compose

    def counting(overrides):
        composed.append((tuple(overrides), threading.current_thread()))
        return real(overrides)

    def compute_one(r, clusters):            # side by side, in threads: what run.compute asks first, the store's name
        identity.store_path(r)
        kept.append(r)

    class Pool:                                # the plots: none drawn
        def __init__(self, *args, **kwargs):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, fn, *args):
            done = concurrent.futures.Future()
            done.set_result(0)
            return done

    kept = []
    monkeypatch.setattr(identity, "_SHIPPED", {})
    monkeypatch.setattr(conf, "compose", counting)
    monkeypatch.setattr(figures, "_compute_one", compute_one)
    monkeypatch.setattr(figures, "ProcessPoolExecutor", Pool)
    figures.main(["fig03", "fig05"])           # no overrides: each config composed is the shipped one
    assert sorted(c for c, _ in composed) == [("figure=fig03",), ("figure=fig05",)]
    assert {t for _, t in composed} == {threading.main_thread()}      # Hydra's compose never in two threads at once
    composed.clear()
    monkeypatch.setattr(identity, "_SHIPPED", {})
    figures.main(["fig03", "fig05", f"paths.outputs={tmp_path}"])      # with one: the shipped ones are composed too
    assert sorted(c[0] for c, _ in composed) == ["figure=fig03"] * 2 + ["figure=fig05"] * 2
    assert {t for _, t in composed} == {threading.main_thread()}

    # the plotting process is handed the shipped config resolved here: it composes nothing (a missing store
    # ends its plot stage with the one line and a non-zero status, after the store's name is known)
    entries = identity.known(["fig03"])
    assert list(entries) and next(iter(entries))[0] == "fig03"
    monkeypatch.setattr(identity, "_SHIPPED", {})

    def refuse(overrides):
        raise AssertionError(f"composed {overrides} in the plotting process")

    monkeypatch.setattr(conf, "compose", refuse)
    r = next(x for x in kept if x.sweep.figure == "fig03")
    r = dataclasses.replace(r, outputs=tmp_path)
    assert figures._plot(r, entries) != 0


def test_no_kernel_runs_in_the_computing_process_even_on_a_cold_cache(monkeypatch, tmp_path):
    # the workers compile what they need, one process per kernel (fistage.compilelock); nothing is compiled or
    # run here first, whatever record of a warm cache there is (a new source stamp: a cold one)
    from fistage import compilelock
    from pipeline import analyses

    def refuse(*args, **kwargs):
        raise AssertionError("a kernel ran in the computing process")

    monkeypatch.setattr(compilelock, "package_stamp", lambda package: "a stamp no cache was made for")
    monkeypatch.setattr(analyses, "run_block", refuse)
    seen = []
    monkeypatch.setattr(figures, "compute_all", lambda resolved, *a, **k: seen.extend(r.sweep.figure for r in resolved))
    figures.main(["fig03", "fig12", f"paths.outputs={tmp_path}"])
    assert seen == ["fig03", "fig12"]


def test_code_is_parsed_one_thread_at_a_time(monkeypatch):
    # CPython 3.11's ast.parse is not thread-safe (SystemError: AST constructor recursion depth mismatch, seen with
    # figures side by side); figures digest code and resolve derived expressions in threads
    import ast
    import threading

    from pipeline import grid, identity

    inside, most, lock = [0], [0], threading.Lock()
    real = ast.parse

    def slow(*args, **kwargs):
        with lock:
            inside[0] += 1
            most[0] = max(most[0], inside[0])
        time.sleep(0.05)
        try:
            return real(*args, **kwargs)
        finally:
            with lock:
                inside[0] -= 1

    monkeypatch.setattr(ast, "parse", slow)
    jobs = [lambda: identity._module_digest.__wrapped__("pipeline.grid"),
            lambda: identity._imports("pipeline.store"),
            lambda: grid.evaluate("fC * 6.5 / 5.1", {"fC": 2.0})] * 3
    threads = [threading.Thread(target=j) for j in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert most[0] == 1
