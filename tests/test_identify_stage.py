"""Figs. 18–19 through the pipeline: measurements → fits → store → identified params config."""

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from fistage import identification
from fistage.params import Params
from pipeline.analyses.base import OptionError
from pipeline.analyses.identification import IdentificationOptions, after, whole

ROOT = Path(__file__).resolve().parent.parent


def run(*args):
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


def test_fig18_and_fig19_recover_table_1_from_the_shipped_measurements(tmp_path):
    params_out = tmp_path / "identified.yaml"
    common = [f"paths.outputs={tmp_path}", f"identification.write_params={params_out}"]
    first = run("pipeline.compute", "figure=fig18", *common)     # its plot: test_plots.py; its cache: test_sweeps
    assert first.returncode == 0, first.stderr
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


# -- data the identification cannot use: one line, exit 2, nothing written --------------------
SHIPPED_V, SHIPPED_F = identification.read_steady_state(ROOT / "data" / "measurements" / "steady_state_friction.csv")
SHIPPED_HZ, SHIPPED_MAG = identification.read_frf(ROOT / "data" / "measurements" / "frf.csv")
N = SHIPPED_V.size
FAST = np.geomspace(1.0, 2.0, N)                         # every run far above v_s


def steady(v=SHIPPED_V, f=SHIPPED_F):
    return "steady_state_csv", {"velocity_m_s": v, "force_N": f}


def frf(hz=SHIPPED_HZ, mag=SHIPPED_MAG):
    return "frf_csv", {"frequency_Hz": hz, "magnitude_m_per_N": mag}


def nan_at(x, i):
    x = x.copy()
    x[i] = np.nan
    return x


# (id, the bad file, what the line must also say). write_csv writes the header on line 1, so row i is line i + 2.
EDGE_CASES = [
    ("one velocity 40 times", steady(v=np.full(N, 0.01)),
     ["|velocity_m_s| takes 1 distinct value(s)", "fC, fS, vs, sigma2 need at least 4"]),
    ("all-negative velocities", steady(v=-SHIPPED_V), ["line 2: force_N = ", "has not the sign of velocity_m_s"]),
    ("forces 1e300", steady(f=np.where(np.arange(N) == 9, 1e300, SHIPPED_F)), ["line 11: force_N = 1e+300 is absurd"]),
    ("a NaN", steady(f=nan_at(SHIPPED_F, 20)), ["line 22: 'nan' in column force_N is not finite"]),
    ("a magnitude of 0", frf(mag=np.where(np.arange(N) == 5, 0.0, SHIPPED_MAG)),
     ["line 7: magnitude_m_per_N must be > 0 (got 0.0)"]),
    ("two distinct velocities", steady(v=np.where(np.arange(N) % 2, 1e-3, 0.05)),
     ["|velocity_m_s| takes 2 distinct value(s)"]),
    ("one frequency repeated", frf(hz=np.full(N, 193.0)),
     ["frequency_Hz takes 1 distinct value(s); the 2 parameters sigma0, sigma1 need at least 2"]),
    # passes the readers, refused by the fit (in the compute stage, after validation)
    ("every velocity far above vs", steady(v=FAST, f=5.1 + 14.2 * FAST + 0.03 * np.sin(np.arange(N))),
     ["fS: not identifiable from these data (Jacobian rank 3 of 4", "no run is slow enough"]),
]


def _edge_case(tmp_path, bad):
    """The bad file written, a previous params config beside it; the stage's arguments."""
    key, columns = bad
    csv = tmp_path / "bad.csv"
    identification.write_csv(csv, columns)
    params_out = tmp_path / "out" / "identified.yaml"       # inside paths.outputs, as written params must be
    params_out.parent.mkdir()
    params_out.write_text("# the previous identification\n")
    return key, csv, params_out, ["figure=fig18", f"paths.outputs={tmp_path / 'out'}", f"identification.{key}={csv}",
                                  f"identification.write_params={params_out}", "cluster=threads"]


def _refused(tmp_path, key, csv, params_out, stderr, says):
    (line,) = stderr.strip().splitlines()
    assert line.startswith(f"error: identification.{key}: {csv}: "), line
    for fragment in says:
        assert fragment in line, line
    assert not list((tmp_path / "out").rglob("*.zarr")), "a store was written"
    assert params_out.read_text() == "# the previous identification\n", "the params config was written"


#: refused by the readers, while the command line is checked: in this process, through the check every stage
#: runs first (pipeline.cli.preflight); the last case goes through a real compute stage below
READER_CASES = [c for c in EDGE_CASES if c[0] != "every velocity far above vs"]


@pytest.mark.parametrize("bad, says", [c[1:] for c in READER_CASES], ids=[c[0] for c in READER_CASES])
def test_data_that_cannot_be_read_stop_with_one_line_and_write_nothing(tmp_path, bad, says, capsys):
    from pipeline import cli

    key, csv, params_out, args = _edge_case(tmp_path, bad)
    with warnings.catch_warnings(record=True) as caught, pytest.raises(SystemExit) as exc:
        warnings.simplefilter("always")
        cli.preflight(args)
    assert exc.value.code == 2
    assert not caught, [str(w.message) for w in caught]                    # no warning leaks beside the line
    _refused(tmp_path, key, csv, params_out, capsys.readouterr().err, says)


def test_data_the_fit_cannot_identify_stop_the_compute_stage_with_one_line_and_write_nothing(tmp_path):
    (_, bad, says), = [c for c in EDGE_CASES if c[0] == "every velocity far above vs"]
    key, csv, params_out, args = _edge_case(tmp_path, bad)
    proc = subprocess.run([sys.executable, "-m", "pipeline.compute", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)                                       # warnings not silenced: none may leak
    assert proc.returncode == 2, proc.stderr
    _refused(tmp_path, key, csv, params_out, proc.stderr, says)


# -- the analysis itself ----------------------------------------------------------------------
def options(tmp_path, steady_csv, write_params=None):
    frf_csv = ROOT / "data" / "measurements" / "frf.csv"
    return IdentificationOptions(str(steady_csv), str(frf_csv), Path(steady_csv), frf_csv, "soft_l1", 0.1, 0.1,
                                 0.95, ("", ""), write_params)


def test_velocities_all_negative_with_forces_of_their_sign_identify_like_their_mirror_image(tmp_path):
    shipped = ROOT / "data" / "measurements" / "steady_state_friction.csv"
    mirrored = tmp_path / "mirrored.csv"
    identification.write_csv(mirrored, {"velocity_m_s": -SHIPPED_V, "force_N": -SHIPPED_F})
    a, b = whole(Params(), options(tmp_path, shipped)), whole(Params(), options(tmp_path, mirrored))
    np.testing.assert_allclose(b.groups["steady_state"].estimate, a.groups["steady_state"].estimate, rtol=1e-6)
    curve = b.groups["steady_state"].velocity_curve.values
    assert curve.min() > 0 and curve.max() > SHIPPED_V.max()              # the v > 0 side, over the speeds measured
    np.testing.assert_allclose(b.groups["steady_state"].force_model, a.groups["steady_state"].force_model, rtol=1e-6)


def test_a_fit_that_cannot_identify_is_an_option_error_on_the_file_key(tmp_path):
    bad = tmp_path / "fast.csv"
    identification.write_csv(bad, {"velocity_m_s": FAST, "force_N": 5.1 + 14.2 * FAST + 0.03 * np.sin(np.arange(N))})
    with pytest.raises(OptionError) as err:
        whole(Params(), options(tmp_path, bad))
    assert err.value.key == "identification.steady_state_csv"
    assert err.value.message.startswith(f"{bad}: fS: not identifiable from these data")


def test_a_params_config_that_cannot_be_written_is_an_option_error_and_leaves_no_file(tmp_path):
    shipped = ROOT / "data" / "measurements" / "steady_state_friction.csv"
    result = whole(Params(), options(tmp_path, shipped))
    target = tmp_path / "taken"
    target.mkdir()                                                       # a directory: the rename fails
    with pytest.raises(OptionError) as err:
        after(result, Params(), options(tmp_path, shipped, write_params=target))
    assert err.value.key == "identification.write_params" and str(target) in err.value.message
    assert list(tmp_path.iterdir()) == [target] and not list(target.iterdir())


def test_a_params_config_in_a_missing_directory_is_refused_before_any_work(tmp_path):
    proc = run("pipeline.compute", "figure=fig18", f"paths.outputs={tmp_path}",
               f"identification.write_params={tmp_path / 'no' / 'such' / 'p.yaml'}")
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert line == f"error: identification.write_params: no such directory: {tmp_path / 'no' / 'such'}", line
    assert not (tmp_path / "data").exists()


def test_a_params_config_that_holds_the_fit_to_rounding_is_left_as_it_is_and_any_other_is_rewritten(tmp_path):
    """Another host's NumPy (its SIMD exp) moves the fits' last digits: a file within 1e-12 of the fit is kept, so the
    checkout stays clean and the stores made with it keep their identity; a real change, or an edit, is rewritten."""
    shipped = ROOT / "data" / "measurements" / "steady_state_friction.csv"
    result = whole(Params(), options(tmp_path, shipped))
    target = tmp_path / "identified.yaml"
    assert after(result, Params(), options(tmp_path, shipped, write_params=target)).startswith(
        f"identified parameters written to {target}")
    text = target.read_text()
    fs = float(yaml.safe_load(text)["fS"])
    line = next(ln for ln in text.splitlines() if ln.startswith("fS: "))

    def with_fs(value):
        return text.replace(line, line.replace(repr(fs), repr(value), 1))

    for value, kept in ((float(np.nextafter(fs, np.inf)), True), (fs * (1 + 1e-13), True),
                        (fs * (1 + 1e-11), False), (fs * (1 + 1e-9), False)):
        target.write_text(with_fs(value))
        assert with_fs(value) != text
        said = after(result, Params(), options(tmp_path, shipped, write_params=target))
        assert ("left as it is" in said) is kept, (value, said)
        assert target.read_text() == (with_fs(value) if kept else text)
    target.write_text(text.replace("# N, static friction", "# N, static friktion"))
    assert after(result, Params(), options(tmp_path, shipped, write_params=target)).startswith("identified parameters "
                                                                                               "written")
    assert target.read_text() == text
