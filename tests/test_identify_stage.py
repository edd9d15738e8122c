"""Figs. 18–19 through the pipeline: measurements → fits → store → identified params config."""

import os
import subprocess
import sys
from pathlib import Path

import yaml

from fistage.params import Params

ROOT = Path(__file__).resolve().parent.parent


def run(*args):
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


def test_fig18_and_fig19_recover_table_1_from_the_shipped_measurements(tmp_path):
    params_out = tmp_path / "identified.yaml"
    common = [f"paths.outputs={tmp_path}", f"identification.write_params={params_out}"]
    first = run("pipeline.compute", "figure=fig18", *common)
    assert first.returncode == 0, first.stderr
    assert run("pipeline.plot", "figure=fig18", *common).returncode == 0
    import xarray as xr

    (store,) = (tmp_path / "data").glob("fig18*.zarr")
    truth = Params()
    for group in ("steady_state", "frf"):
        ds = xr.open_zarr(store, group=group)
        for i, name in enumerate(ds.parameter.values):
            lo, hi = float(ds.ci_low[i]), float(ds.ci_high[i])
            assert lo <= getattr(truth, str(name)) <= hi, (name, lo, hi)
            assert abs(float(ds.estimate[i]) / getattr(truth, str(name)) - 1) < 0.05
    written = yaml.safe_load(params_out.read_text())
    ss = xr.open_zarr(store, group="steady_state")
    assert written["fS"] == float(ss.estimate.sel(parameter="fS"))
    assert set(Params().as_dict()) <= set(written)
    assert next((tmp_path / "figures").glob("fig18*.png")).stat().st_size > 20_000
    again = run("pipeline.compute", "figure=fig18", *common)
    assert "cached" in again.stdout


def test_a_malformed_measurement_file_stops_with_one_line_naming_file_and_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("velocity_m_s,force_N\n" + "\n".join(f"{0.001 * (i + 1)},{6.0}" for i in range(10))
                   + "\n0.02,lots\n")
    proc = run("pipeline.compute", "figure=fig18", f"paths.outputs={tmp_path}",
               f"identification.steady_state_csv={bad}", f"identification.write_params={tmp_path / 'p.yaml'}")
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert "identification.steady_state_csv" in line and "bad.csv" in line and "line 12" in line, line
    assert not (tmp_path / "data").exists() and not (tmp_path / "p.yaml").exists()
