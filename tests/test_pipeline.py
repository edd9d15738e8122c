"""The pipeline end to end: Hydra config → dask → zarr → figure, caching and bad input."""

import inspect
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr

from fistage import stability, systems
from fistage.params import Params
from pipeline import cli, identity
from pipeline import run as run_stage
from pipeline.conf import compose
from pipeline.spec import resolve
from pipeline.store import StoreError, open_complete

ROOT = Path(__file__).resolve().parent.parent
TINY = ["figure.axes.kp.num=9", "figure.axes.kd.num=7", "figure.chunk_points=20"]


def run(*args, check=True):
    proc = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})
    if check and proc.returncode != 0:
        raise AssertionError(f"{args} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
    return proc


def config(overrides):
    return resolve(compose(overrides))


def compute(resolved):
    return run_stage.compute(resolved)


def progress(path):
    return zarr.open_group(str(path), mode="r+")["_progress"]


def direct_stability(ds, system):
    p = Params(kp=ds.kp.values[:, None], kd=ds.kd.values[None, :], ki=0.0)
    return stability.is_stable(systems.get(system), p), stability.margin(systems.get(system), p)


def test_fig03_end_to_end_on_a_local_cluster_matches_a_direct_computation(tmp_path):
    out = f"paths.outputs={tmp_path}"
    first = run("-m", "pipeline.compute", "figure=fig03", out, *TINY)
    assert "dashboard: http" in first.stdout
    run("-m", "pipeline.plot", "figure=fig03", out, *TINY)
    stores = list((tmp_path / "data").glob("fig03-*.zarr"))
    assert len(stores) == 1
    ds = xr.open_zarr(stores[0])
    assert ds.attrs["complete"] == 1 and np.asarray(progress(stores[0])["completed_main"][...]).all()
    assert "completed" not in ds.variables                                 # bookkeeping is not science
    assert ds.boundary_x.attrs["parameter"] == "kp" and np.isfinite(ds.boundary_x.values).sum() > 4
    assert ds.stable.dims == ("system", "kp", "kd") and ds.stable.shape == (2, 9, 7)
    assert float(ds.ki) == 0.0 and ds.ki.attrs["units"] == "N/(m·s)"       # fixed away from default
    assert ds.margin.attrs["units"] == "1/s" and ds.kp.attrs["units"] == "N/m"
    assert "vr" not in ds.coords                                            # left at its default
    for name in ("alpha", "beta"):
        stable, margin = direct_stability(ds, name)
        np.testing.assert_array_equal(ds.stable.sel(system=name).values, stable)
        np.testing.assert_allclose(ds.margin.sel(system=name).values, margin, rtol=1e-10)
    # the paper's Fig. 3 claim holds even on this coarse grid
    assert ds.stable.sel(system="beta").sum() < ds.stable.sel(system="alpha").sum()
    png = next((tmp_path / "figures").glob("fig03-*.png"))
    assert png.stat().st_size > 20_000 and png.with_suffix(".pdf").exists()

    before = {p: p.stat().st_mtime_ns for p in stores[0].rglob("*") if p.is_file()}
    second = run("-m", "pipeline.compute", "figure=fig03", out, *TINY)
    assert "cached" in second.stdout and "dashboard" not in second.stdout
    assert before == {p: p.stat().st_mtime_ns for p in stores[0].rglob("*") if p.is_file()}


def test_a_store_is_named_by_its_content_not_by_what_was_typed(tmp_path):
    out = f"paths.outputs={tmp_path}"
    plain = config([out])
    assert identity.store_path(plain).name == "fig03.zarr"
    for same in (["cluster.n_workers=1"], ["params.sigma0=2.2e6"], ["figure.axes.kp.num=241"],
                 ["figure.caption=another caption", "figure.title=T", "figure.chunk_points=7"]):
        assert identity.store_path(config([out, *same])).name == "fig03.zarr", same
    other = config([out, "params.sigma0=1e7"])
    assert identity.store_path(other).name == f"fig03-{identity.digest(other.sweep)}.zarr"
    assert identity.digest(other.sweep) != identity.digest(plain.sweep)
    assert identity.distinguishing_overrides(other) == ["params.sigma0=10000000.0"]


def test_multirun_gives_each_run_its_own_store(tmp_path):
    run("-m", "pipeline.compute", "-m", "figure=fig03", f"paths.outputs={tmp_path}", "cluster=threads",
        "params.vr=0.005,0.02", *TINY)
    stores = sorted((tmp_path / "data").glob("fig03-*.zarr"))
    assert len(stores) == 2
    vrs = sorted(float(xr.open_zarr(s).vr) for s in stores)
    assert vrs == [0.005, 0.02]


def test_a_store_from_another_config_is_recomputed_not_reused(tmp_path, capsys):
    overrides = [f"paths.outputs={tmp_path}", "cluster=threads", *TINY]
    cfg = config(overrides)
    path = compute(cfg)
    group = zarr.open_group(str(path), mode="r+")
    group.attrs["config_hash"] = "something-else"
    group["stable"][0, 0, 0] = not group["stable"][0, 0, 0]
    compute(cfg)
    assert "another config" in capsys.readouterr().out
    ds = open_complete(path)["main"]
    assert ds.attrs["config_hash"] == identity.digest(cfg.sweep)
    np.testing.assert_array_equal(ds.stable.sel(system="alpha").values, direct_stability(ds, "alpha")[0])


def test_an_interrupted_store_resumes_only_the_missing_blocks(tmp_path, capsys):
    overrides = [f"paths.outputs={tmp_path}", "cluster=threads", *TINY]
    cfg = config(overrides)
    path = compute(cfg)
    whole = open_complete(path)["main"].load()
    group = zarr.open_group(str(path), mode="r+")
    done = progress(path)
    done["completed_main"][1, 1:] = 0       # as if killed: these blocks never landed
    group["margin"][1, 2:] = np.nan        # 20 points per block = 2 rows of 7
    group.attrs["complete"] = 0
    done.attrs["whole_main"] = 0
    with pytest.raises(StoreError, match="incomplete"):
        open_complete(path)
    capsys.readouterr()
    compute(cfg)
    out = capsys.readouterr().out
    n_blocks = done["completed_main"].size
    assert f"{n_blocks // 2 + 1} of {n_blocks} blocks already stored" in out
    xr.testing.assert_identical(open_complete(path)["main"].load().drop_attrs(), whole.drop_attrs())


BAD_INPUTS = [
    (["figure=fig99"], "figure"),
    (["params.foo=1"], "foo"),
    (["params.mt=heavy"], "params.mt"),
    (["params.mt=-1"], "params.mt"),
    (["params.mb=0"], "params.mb"),
    (["params.kfi=-4e4"], "params.kfi"),
    (["params.sigma0=0"], "params.sigma0"),
    (["params.kp=-5"], "params.kp"),
    (["params.vr=0"], "params.vr"),
    (["params.fS=1.0"], "params.fS"),
    (["figure.axes.kp.num=0"], "figure.axes.kp.num"),
    (["figure.axes.kp.num=-3"], "figure.axes.kp.num"),
    (["figure.axes.kp.num=2.5"], "figure.axes.kp.num"),
    (["figure.axes.kp.start=-1"], "figure.axes.kp"),
    (["figure.axes.kp.scale=cubic"], "figure.axes.kp.scale"),
    (["+figure.axes.mass={start: 1, stop: 2, num: 3}"], "figure.axes.mass"),
    (["+figure.axes.vr={start: 1, stop: 2, num: many}"], "figure.axes.vr.num"),
    (["+figure.axes.vr={start: 1, stop: 2, nun: 3}"], "figure.axes.vr.nun"),
    (["figure.systems=[alpha,gamma]"], "figure.systems"),
    (["figure.analysis=quantum"], "figure.analysis"),
    (["figure.chunk_points=0"], "figure.chunk_points"),
    (["cluster.n_workers=0"], "cluster.n_workers"),
    (["cluster.address=localhost:8786"], "cluster.address"),
    (["-m", "params.vr=0.01,-0.0,0.02"], "params.vr"),
    (["figure.axes.kp.stop=inf"], "figure.axes.kp.stop"),
    (["+figure.axes.fC={scale: lin, start: 1, stop: 40, num: 40}"], "figure.axes.fC"),   # array-valued error
    (["+figure.axes.kp.points=[1e3,1e4,1e4]"], "figure.axes.kp.points"),
    (["+figure.axes.kd.points=[0,1,10]"], "figure.axes.kd"),                          # log plane axis with 0
    (["figure.plot=bogus"], "figure.plot"),
    (["figure.plot=families"], "figure.plot"),                                    # fig03 has no family
    (["figure.plot=classes"], "figure.plot"),                                     # needs figure.isolated
    (["figure=fig12", "+figure.axes.vr={points: [0.01, 0.02]}"], "figure.plot"),  # simmap draws no family
    (["figure=fig13", "figure.plot=section"], "figure.plot"),                     # no Poincaré panel
    (["figure=fig12", "+figure.panels.id={analysis: identification}"], "figure.panels"),
    (["figure.plane=[kp,ki]"], "figure.plane"),
    (["figure.plane=[kp,kp]"], "figure.plane"),
    (["figure.plane=null", "+figure.axes.vr={points: [0.01, 0.02]}"], "figure.plane"),  # 3 axes, none named
    (["figure.fixed.ki=-1"], "figure.fixed.ki"),
    (["figure.colour=red"], "figure.colour"),
    (["figure.name=../../../x"], "figure.name"),                                   # a path escape
    (["figure=fig05", "+figure.panels._progress={}"], "figure.panels._progress"),    # a reserved group
    (["paths.outputs="], "paths.outputs"),
    (["hydra.run.dir=/tmp/elsewhere"], "hydra.run.dir"),
    (["params.vr=0.005,0.02"], "params.vr"),                                       # a sweep needs -m
    (["params.kp=${nope}"], "params.kp"),                                          # interpolation error
    (["figure.axes.kp.num=100000000"], "figure.axes.kp.num"),                      # size limits
    (["figure.axes.kp.num=10000000000"], "figure.axes.kp.num"),
    (["figure.axes.kp.num=4000", "figure.axes.kd.num=4000"], "figure.max_points"),
    (["figure.axes.kp.start=10", "figure.axes.kp.stop=10"], "figure.axes.kp"),     # a plane axis of one value
    (["figure.axes.kp.num=1"], "figure.axes.kp"),
    (["figure.max_points=0"], "figure.max_points"),
    (["cluster.connect_timeout=0"], "cluster.connect_timeout"),
    (["figure=fig07", "figure.panels.vs.derived.vr=9**9**9"], "figure.panels.vs.derived.vr"),
    (["solver.rtol=2"], "solver.rtol"),
    (["figure=fig13", "figure.solver.horizon_tn=inf"], "solver.horizon_tn"),
    (["solver.horizon_tn=inf"], "solver.horizon_tn"),
    (["figure=fig13", "figure.solver.tail=0"], "solver.tail"),
    (["figure=fig13", "solver.max_steps=many"], "solver.max_steps"),
    (["figure=fig21", "+figure.solver.lyapunov_transient_tn=5000"], "solver.lyapunov_transient_tn"),
    (["figure=fig13", "figure.panels.main.cases.1.ki=-1"], "figure.panels.main.cases.1"),
    (["figure=fig07", "+figure.panels.vs.cases=[{vr: 0.02}]"], "figure.panels.vs.cases.0.vr"),
    (["figure=fig18", "identification.loss=l3"], "identification.loss"),
    (["figure=fig18", "identification.frf_csv=/nonexistent.csv"], "identification.frf_csv"),
    (["figure=fig18", "identification.write_params=conf/params/default.yaml"], "identification.write_params"),
    (["figure=fig18", "identification.write_params=/etc/fistage.yaml"], "identification.write_params"),
    (["figure=fig18", "identification.write_params=conf/figure/fig03.yaml"], "identification.write_params"),
]


@pytest.mark.parametrize("argv, key", BAD_INPUTS, ids=[" ".join(a) for a, _ in BAD_INPUTS])
def test_bad_input_is_one_line_naming_the_key_with_exit_2(argv, key, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_:
        cli.preflight([f"paths.outputs={tmp_path}", *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: ") and key in err, err
    assert not any(tmp_path.iterdir())


def test_bad_input_from_the_command_line_exits_2_and_writes_nothing(tmp_path):
    proc = run("-m", "pipeline.compute", "figure=fig03", f"paths.outputs={tmp_path}", "params.mt=-1", check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: params.mt: must be > 0 kg (got -1.0)"]
    assert not (tmp_path / "data").exists()


def test_plotting_a_missing_store_fails_clearly(tmp_path):
    proc = run("-m", "pipeline.plot", "figure=fig03", f"paths.outputs={tmp_path}", check=False)
    assert proc.returncode == 2 and "run the compute stage first" in proc.stderr


@pytest.mark.parametrize("damage", ["completion record removed", "metadata truncated", "from another version"])
def test_a_damaged_store_is_detected_and_recomputed_never_reused(tmp_path, capsys, damage):
    overrides = [f"paths.outputs={tmp_path}", "cluster=threads", *TINY]
    cfg = config(overrides)
    path = compute(cfg)
    whole = open_complete(path)["main"].load()
    if damage == "completion record removed":
        import shutil
        shutil.rmtree(path / "_progress" / "completed_main")
    elif damage == "metadata truncated":
        meta = path / "margin" / ".zarray"
        meta.write_text(meta.read_text()[:20])
    else:
        zarr.open_group(str(path), mode="r+").attrs["config_hash"] = "0000000000000000"
    capsys.readouterr()
    compute(cfg)
    assert "recomputing" in capsys.readouterr().out
    xr.testing.assert_identical(open_complete(path)["main"].load().drop_attrs(), whole.drop_attrs())


def test_plotting_a_store_made_by_another_config_is_refused(tmp_path):
    out = f"paths.outputs={tmp_path}"
    run("-m", "pipeline.compute", "figure=fig03", out, "cluster=threads", *TINY)
    (store,) = (tmp_path / "data").glob("fig03-*.zarr")
    zarr.open_group(str(store), mode="r+").attrs["config_hash"] = "0123456789abcdef"
    zarr.consolidate_metadata(str(store))
    proc = run("-m", "pipeline.plot", "figure=fig03", out, *TINY, check=False)
    assert proc.returncode == 2 and "made by another config or code version" in proc.stderr


REAL_GETSOURCE = inspect.getsource


def _with_source(monkeypatch, module, suffix):
    """As if ``suffix`` were appended to the source of ``module``."""
    monkeypatch.setattr(identity.inspect, "getsource",
                        lambda mod: REAL_GETSOURCE(mod) + (suffix if mod is module else ""))
    identity._module_digest.cache_clear()


def test_the_store_identity_covers_the_code_that_fills_it_but_not_its_comments(monkeypatch):
    from pipeline.analyses import linear

    sweep = config([]).sweep
    before = identity.digest(sweep)
    _with_source(monkeypatch, linear, '\n# a comment\ndef f():\n    """a docstring"""\n')
    with_comment = identity.digest(sweep)
    _with_source(monkeypatch, linear, '\n# a comment\ndef f():\n    """a docstring"""\n    return 1\n')
    with_code = identity.digest(sweep)
    _with_source(monkeypatch, linear, '\n# a comment\ndef f():\n    """another docstring"""\n')
    other_docstring = identity.digest(sweep)
    identity._module_digest.cache_clear()
    assert with_comment == other_docstring != with_code
    _with_source(monkeypatch, linear, "\n# only a comment\n")
    assert identity.digest(sweep) == before
    identity._module_digest.cache_clear()


def test_presentation_is_not_part_of_the_identity():
    base = identity.digest(config([]).sweep)
    for change in ("figure.caption=x", "figure.title=y", "figure.chunk_points=7"):
        assert identity.digest(config([change]).sweep) == base, change
    assert identity.digest(config(["params.vr=0.02"]).sweep) != base
