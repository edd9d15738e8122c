"""New sweeps as a user runs them: content naming, presentation edits, added axes, the catalog, the API."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr

from pipeline import api, dataset, identity, stores

ROOT = Path(__file__).resolve().parent.parent
TINY = ["figure.axes.kp.num=9", "figure.axes.kd.num=7", "cluster=threads"]


def stage(name, *args, env=None):
    proc = subprocess.run([sys.executable, "-m", f"pipeline.{name}", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONWARNINGS": "ignore", **(env or {})})
    assert proc.returncode == 0, f"{name} {args} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


def test_an_override_equal_to_a_default_is_cached_against_the_plain_store(tmp_path):
    out = f"paths.outputs={tmp_path}"
    first = stage("compute", "figure=fig03", out, "figure.resolution=5", "cluster=threads")
    (store,) = (tmp_path / "data").glob("*.zarr")
    again = stage("compute", "figure=fig03", out, "figure.resolution=5", "cluster=threads", "params.sigma0=2.2e6",
                  "params.vr=0.010", "figure.fixed.ki=0")
    assert "cached" in again.stdout and str(store) in again.stdout, (first.stdout, again.stdout)
    assert len(list((tmp_path / "data").glob("*.zarr"))) == 1


def test_the_shipped_config_gets_the_plain_name_whatever_was_typed():
    assert identity.store_path(api.resolve("fig03", ["params.sigma0=2.2e6", "cluster=threads"])).name == "fig03.zarr"
    assert identity.store_path(api.resolve("fig03", ["params.sigma0=2.3e6"])).name.startswith("fig03-")


def test_a_caption_edit_in_the_config_file_redraws_without_computing(tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(ROOT / "conf", conf)
    env = {"FISTAGE_CONF": str(conf)}
    args = ["figure=fig03", f"paths.outputs={tmp_path / 'out'}", *TINY]
    stage("compute", *args, env=env)
    stage("plot", *args, env=env)
    png = next((tmp_path / "out" / "figures").glob("fig03*.png"))
    before = png.stat().st_mtime_ns
    fig03 = conf / "figure" / "fig03.yaml"
    text = fig03.read_text()
    fig03.write_text(text.replace("title: Stable PD gains", "title: Edited title").replace(
        "the red\n  contour", "the edited red\n  contour"))
    assert fig03.read_text() != text
    again = stage("compute", *args, env=env)
    assert "cached" in again.stdout and "grid points" not in again.stdout
    stage("plot", *args, env=env)
    assert png.stat().st_mtime_ns > before
    assert len(list((tmp_path / "out" / "data").glob("*.zarr"))) == 1


def test_the_readme_new_axis_example_draws_a_family_in_the_kp_kd_plane(tmp_path):
    args = ["figure=fig03", f"paths.outputs={tmp_path}", *TINY,
            "+figure.axes.vr={scale: lin, start: 0.005, stop: 0.02, num: 2}"]
    stage("compute", *args)
    stage("plot", *args)
    ds = api.open("fig03", args[1:])
    assert ds.stable.dims == ("system", "vr", "kp", "kd") and dataset.plane(ds) == ("kp", "kd")
    assert dataset.families(ds) == ["vr"] and ds.boundary_x.dims == ("system", "vr", "vertex")
    assert ds.boundary_x.attrs["parameter"] == "kp"
    # the two family members differ (the region depends on v_r) and each has its own boundary
    assert not np.array_equal(ds.stable.isel(vr=0).values, ds.stable.isel(vr=1).values)
    assert np.isfinite(ds.boundary_x.isel(vr=1).values).sum() > 4
    assert next((tmp_path / "figures").glob("fig03-*.png")).stat().st_size > 20_000


def test_the_catalog_lists_what_a_multirun_made_with_its_overrides_and_prunes_stale_stores(tmp_path, capsys):
    stage("compute", "-m", "figure=fig03", f"paths.outputs={tmp_path}", *TINY, "params.vr=0.005,0.02")
    entries = stores.catalog(tmp_path)
    by_vr = {float(xr.open_zarr(e.path).vr): e for e in entries}
    assert set(by_vr) == {0.005, 0.02} and all(e.status == "complete" for e in entries)
    for vr, e in by_vr.items():
        assert f"params.vr={vr!r}" in e.overrides and "figure.axes.kp.num=9" in e.overrides
        assert not any(o.startswith(("cluster", "paths", "hydra")) for o in e.overrides)
        # the recorded overrides recompose to the store's own identity
        assert identity.digest(api.resolve("fig03", list(e.overrides)).sweep) == \
            zarr.open_group(str(e.path), mode="r").attrs[dataset.HASH]
    stale = by_vr[0.02].path
    zarr.open_group(str(stale), mode="r+").attrs[dataset.HASH] = "0123456789abcdef"
    (tmp_path / "data" / "junk.zarr").write_text("not a store")
    assert stores.main(["--outputs", str(tmp_path)]) == 0
    listing = capsys.readouterr().out
    assert "stale" in listing and "complete" in listing and "damaged" in listing and "params.vr=0.005" in listing
    assert stores.main(["--outputs", str(tmp_path), "--prune"]) == 0
    assert "pruned 1 stale store(s)" in capsys.readouterr().out
    assert not stale.exists() and by_vr[0.005].path.exists() and (tmp_path / "data" / "junk.zarr").exists()


def test_make_stores_runs_the_catalog(tmp_path):
    proc = subprocess.run(["make", "-s", "stores", f"ARGS=--outputs {tmp_path}"], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0 and "no stores under" in proc.stdout, proc.stderr


def test_api_run_returns_the_stored_dataset_and_caches_like_the_cli(tmp_path, capsys):
    overrides = [f"paths.outputs={tmp_path}", *TINY]
    ds = api.run("fig03", overrides)
    assert "grid points" in capsys.readouterr().out
    stored = xr.open_zarr(identity.store_path(api.resolve("fig03", overrides)))
    xr.testing.assert_identical(ds.drop_attrs().load(), stored.drop_attrs().load())
    again = api.run("fig03", overrides)
    assert "cached" in capsys.readouterr().out
    xr.testing.assert_identical(again.load(), ds.load())
    tree = api.run("fig05", [f"paths.outputs={tmp_path}", "figure.resolution=5", "cluster=threads"])
    assert isinstance(tree, xr.DataTree) and set(tree.children) == {"kp_ki", "kd_ki"}
    assert set(api.panels(tree)) == {"kp_ki", "kd_ki"}


def test_api_open_refuses_a_store_that_was_never_computed(tmp_path):
    from pipeline.store import StoreError

    with pytest.raises(StoreError, match="run the compute stage first"):
        api.open("fig03", [f"paths.outputs={tmp_path}"])


def test_an_installed_package_finds_its_configs_outside_the_checkout_or_says_where_to_point_them(tmp_path):
    wheels, target, source = tmp_path / "wheels", tmp_path / "site", tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(".venv", "outputs", "build", ".git", "*.egg-info",
                                                               "__pycache__", ".pytest_cache", ".hypothesis"))
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(source), "-w", str(wheels)],
                           check=True, capture_output=True, text=True, timeout=300)   # from a copy: the checkout clean
    # every config travels in the wheel, and setuptools finds no config folder missing from the packages
    # (a new group's folder must be listed in pyproject.toml: it warns that it would be ignored)
    assert "is absent from the `packages` configuration" not in built.stderr + built.stdout
    (wheel,) = wheels.glob("*.whl")
    with zipfile.ZipFile(wheel) as z:
        shipped = {n.removeprefix("pipeline/shipped_conf/") for n in z.namelist()
                   if n.startswith("pipeline/shipped_conf/") and n.endswith(".yaml")}
    assert shipped == {str(f.relative_to(ROOT / "conf")) for f in (ROOT / "conf").rglob("*.yaml")}
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target),
                    *map(str, wheels.glob("*.whl"))], check=True, capture_output=True, timeout=300)
    elsewhere = tmp_path / "work"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target), "PYTHONWARNINGS": "ignore"}
    args = ["-m", "pipeline.compute", "figure=fig03", "figure.resolution=5", "cluster=threads",
            f"paths.outputs={elsewhere / 'out'}"]
    proc = subprocess.run([sys.executable, *args], cwd=elsewhere, capture_output=True, text=True, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert str(target) in subprocess.run([sys.executable, "-c", "import pipeline; print(pipeline.__file__)"],
                                         cwd=elsewhere, capture_output=True, text=True, env=env).stdout
    assert list((elsewhere / "out" / "data").glob("fig03-*.zarr"))
    script = target / "bin" / "fistage-compute"
    assert script.exists()
    bad = subprocess.run([sys.executable, *args], cwd=elsewhere, capture_output=True, text=True,
                         env={**env, "FISTAGE_CONF": str(tmp_path / "nowhere")}, timeout=300)
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        f"error: no configs at {tmp_path / 'nowhere'} (config.yaml missing); set FISTAGE_CONF=/path/to/fistage/conf"]


def test_another_chunking_reuses_a_complete_store_and_is_no_override(tmp_path, capsys):
    overrides = [f"paths.outputs={tmp_path}", *TINY]
    api.run("fig03", overrides)
    capsys.readouterr()
    api.run("fig03", [*overrides, "figure.chunk_points=7"])
    assert "cached" in capsys.readouterr().out
    (entry,) = stores.catalog(tmp_path)
    assert entry.status == "complete" and not any("chunk_points" in o for o in entry.overrides)


def test_a_changed_case_is_recorded_element_by_element_and_recomposes_to_its_store(tmp_path):
    overrides = [f"paths.outputs={tmp_path}", "cluster=threads", "figure.solver.samples=101",
                 "figure.solver.horizon_tn=20", "figure.panels.main.cases.1.ki=5e6"]
    ds = api.run("fig13", overrides)
    (entry,) = stores.catalog(tmp_path)
    assert "figure.panels.main.cases.1.ki=5000000.0" in entry.overrides and entry.status == "complete"
    assert float(ds.sel(ki=5e6).squeeze("kd").omega_n.isel(system=0)) > 0


def test_the_catalog_never_prunes_what_it_cannot_judge(tmp_path):
    out = tmp_path / "out"
    api.run("fig03", [f"paths.outputs={out}", *TINY])
    (store,) = (out / "data").glob("*.zarr")
    proc = subprocess.run([sys.executable, "-m", "pipeline.stores", "--outputs", str(out), "--prune"], cwd=ROOT,
                          capture_output=True, text=True, env={**os.environ, "FISTAGE_CONF": str(tmp_path / "none")})
    assert proc.returncode == 2 and proc.stderr.startswith("error: no configs at") and store.exists()
    attrs = zarr.open_group(str(store), mode="r+").attrs
    attrs[dataset.OVERRIDES] = '["params.no_such_parameter=1"]'      # no longer a valid config here
    (entry,) = stores.catalog(out)
    assert entry.status == "unknown"
    assert stores.main(["--outputs", str(out), "--prune"]) == 0 and store.exists()
