"""Friction identification (Appendix, Eq. 37 and 40): CSV reading, the two fits, their
error estimates, the synthetic data and the params config they produce."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from fistage import identification as ident
from fistage.friction import steady_state_force
from fistage.params import Params, names
from pipeline import synthesize

ROOT = Path(__file__).resolve().parent.parent
STEADY_CSV = ROOT / "data" / "measurements" / "steady_state_friction.csv"
FRF_CSV = ROOT / "data" / "measurements" / "frf.csv"
TABLE1 = Params()
STAGE1_TRUTH = {"fC": TABLE1.fC, "fS": TABLE1.fS, "vs": TABLE1.vs, "sigma2": TABLE1.sigma2}
STAGE2_TRUTH = {"sigma0": TABLE1.sigma0, "sigma1": TABLE1.sigma1}


def fit_both(steady, frf, sigma2=None, **options):
    """Stage 1, then stage 2 with m_α of Table 1 and σ2 from stage 1 (or the one given)."""
    stage1 = ident.fit_steady_state(steady["velocity_m_s"], steady["force_N"], **options)
    sigma2 = stage1.as_dict()["sigma2"] if sigma2 is None else sigma2
    stage2 = ident.fit_frf(frf["frequency_Hz"], frf["magnitude_m_per_N"], TABLE1.m_alpha, sigma2)
    return stage1, stage2


def relative_errors(fit, truth):
    return {n: v / truth[n] - 1 for n, v in fit.as_dict().items()}


def inside(fit, truth):
    return {n: bool(lo <= truth[n] <= hi) for n, lo, hi in zip(fit.names, fit.ci_low, fit.ci_high)}


@pytest.fixture(scope="module")
def shipped_fits():
    v, f = ident.read_steady_state(STEADY_CSV)
    freq, mag = ident.read_frf(FRF_CSV)
    return fit_both({"velocity_m_s": v, "force_N": f}, {"frequency_Hz": freq, "magnitude_m_per_N": mag})


# -- the shipped synthetic measurements ----------------------------------------------
def test_shipped_csvs_fit_back_to_every_table1_parameter_inside_its_95pc_interval_within_5pc(shipped_fits):
    for fit, truth in zip(shipped_fits, (STAGE1_TRUTH, STAGE2_TRUTH)):
        assert fit.names == tuple(truth) and fit.n_points == 40 and fit.confidence == 0.95
        assert all(inside(fit, truth).values()), (inside(fit, truth), str(fit))
        errors = relative_errors(fit, truth)
        assert max(abs(e) for e in errors.values()) < 0.05, errors
        # the intervals are informative: none wider than ±8 % of its value
        assert np.all((fit.ci_high - fit.ci_low) / 2 < 0.08 * np.abs(fit.values)), str(fit)
    stage1, stage2 = shipped_fits
    # the residuals are the generating noise: 0.03 N on the force, 2 % on the magnitude
    assert 0.02 < stage1.residual_rms < 0.04
    assert 0.013 < stage2.residual_rms < 0.027


def test_shipped_csvs_are_what_the_script_writes_for_the_seed_they_state(tmp_path):
    header = STEADY_CSV.read_text().splitlines()[:2]
    assert header[0].startswith("# SYNTHETIC DATA") and "Table 1" in header[0]
    seed = int(re.search(r"seed (\d+)", header[1]).group(1))
    assert synthesize.main(["--out", str(tmp_path), "--seed", str(seed)]) == 0
    for shipped in (STEADY_CSV, FRF_CSV):
        # the comment lines to the byte; the numbers to round-off: the log-spaced velocities and frequencies come
        # from NumPy's SIMD-dispatched power, whose last bit differs between CPUs (measured: 1 ulp on an AMD EPYC
        # without AVX-512 against the machine that wrote the files)
        mine, theirs = (tmp_path / shipped.name).read_text().splitlines(), shipped.read_text().splitlines()
        assert [x for x in mine if x.startswith("#")] == [x for x in theirs if x.startswith("#")]
        a, b = (np.genfromtxt(path, delimiter=",", comments="#", names=True)
                for path in (tmp_path / shipped.name, shipped))
        assert a.dtype.names == b.dtype.names and a.shape == b.shape
        for name in a.dtype.names:
            np.testing.assert_allclose(a[name], b[name], rtol=1e-14, atol=0)
    steady, frf = ident.synthetic_measurements(seed)
    v, f = ident.read_steady_state(STEADY_CSV)
    np.testing.assert_allclose(v, steady["velocity_m_s"], rtol=1e-14, atol=0)
    np.testing.assert_allclose(f, steady["force_N"], rtol=1e-14, atol=0)


def test_synthetic_data_spans_the_stribeck_velocity_and_the_resonance():
    steady, frf = ident.synthetic_measurements(7)
    v, freq = steady["velocity_m_s"], frf["frequency_Hz"]
    assert v.size == freq.size == 40
    assert v.min() == pytest.approx(5e-4) and v.max() == pytest.approx(0.1)
    assert v.min() < TABLE1.vs / 10 and v.max() > 5 * TABLE1.vs
    f_res = np.sqrt(TABLE1.sigma0 / TABLE1.m_alpha) / (2 * np.pi)
    assert f_res == pytest.approx(193.0, abs=0.5)
    assert freq.min() == pytest.approx(20.0) and freq.max() == pytest.approx(2000.0)
    # noise at the stated levels: 0.03 N additive, 2 % log-normal
    clean = steady_state_force(v, TABLE1.fS, TABLE1.fC, TABLE1.vs, TABLE1.sigma2)
    assert 0.02 < np.std(steady["force_N"] - clean) < 0.04
    ratio = frf["magnitude_m_per_N"] / ident.frf_magnitude(freq, TABLE1.m_alpha, TABLE1.sigma0,
                                                           TABLE1.sigma1, TABLE1.sigma2)
    assert 0.013 < np.std(np.log(ratio)) < 0.027
    # seeded: the same seed repeats, another differs
    assert np.array_equal(ident.synthetic_measurements(7)[0]["force_N"], steady["force_N"])
    assert not np.array_equal(ident.synthetic_measurements(8)[0]["force_N"], steady["force_N"])


# -- the error estimates ----------------------------------------------------------
def test_standard_errors_match_the_scatter_of_the_estimates_over_200_noise_realisations():
    truth = STAGE1_TRUTH | STAGE2_TRUTH
    estimates, stderrs, covered = [], [], []
    for seed in range(1000, 1200):
        fits = fit_both(*ident.synthetic_measurements(seed), sigma2=TABLE1.sigma2)
        estimates.append(np.concatenate([f.values for f in fits]))
        stderrs.append(np.concatenate([f.stderr for f in fits]))
        covered.append([c for f, t in zip(fits, (STAGE1_TRUTH, STAGE2_TRUTH)) for c in inside(f, t).values()])
    estimates, stderrs, covered = np.array(estimates), np.array(stderrs), np.array(covered)
    ratio = estimates.std(axis=0) / stderrs.mean(axis=0)
    assert np.all((0.8 < ratio) & (ratio < 1.25)), dict(zip(truth, ratio))
    coverage = covered.mean(axis=0)                      # 95 % intervals; binomial sd ≈ 1.5 %
    assert np.all((0.90 < coverage) & (coverage < 0.99)), dict(zip(truth, coverage))
    bias = (estimates.mean(axis=0) - list(truth.values())) / estimates.std(axis=0)
    assert np.all(np.abs(bias) < 0.3), dict(zip(truth, bias))


# -- robustness --------------------------------------------------------------------
@pytest.fixture(scope="module")
def steady_with_outliers():
    steady, _ = ident.synthetic_measurements(2024)
    f = steady["force_N"].copy()
    f[[5, 17, 26, 33]] += [1.5, -1.5, 2.0, -2.0]         # four gross outliers, 50–70 × the noise
    return steady["velocity_m_s"], f


def test_linear_loss_is_pulled_off_by_four_gross_outliers(steady_with_outliers):
    errors = relative_errors(ident.fit_steady_state(*steady_with_outliers), STAGE1_TRUTH)
    assert max(abs(errors["vs"]), abs(errors["sigma2"])) > 0.25, errors


@pytest.mark.parametrize("loss", ["soft_l1", "huber", "cauchy", "arctan"])
def test_robust_loss_recovers_the_friction_parameters_despite_the_outliers(steady_with_outliers, loss):
    fit = ident.fit_steady_state(*steady_with_outliers, loss=loss, f_scale=0.1)
    errors = relative_errors(fit, STAGE1_TRUTH)
    assert max(abs(e) for e in errors.values()) < 0.05, errors
    assert all(inside(fit, STAGE1_TRUTH).values()), str(fit)
    assert fit.loss == loss and fit.f_scale == 0.1


@pytest.mark.parametrize("loss", ["soft_l1", "huber", "cauchy"])
def test_robust_frf_fit_resists_outliers_around_the_resonance_that_pull_the_linear_fit(loss):
    _, frf = ident.synthetic_measurements(2024)
    freq, mag = frf["frequency_Hz"], frf["magnitude_m_per_N"].copy()
    k = int(np.argmin(np.abs(freq - 193.0)))
    mag[[k - 6, k + 1, k + 8]] *= [2.0, 0.5, 2.0]
    linear = relative_errors(ident.fit_frf(freq, mag, TABLE1.m_alpha, TABLE1.sigma2), STAGE2_TRUTH)
    assert abs(linear["sigma1"]) > 0.2, linear
    fit = ident.fit_frf(freq, mag, TABLE1.m_alpha, TABLE1.sigma2, loss=loss, f_scale=0.05)
    errors = relative_errors(fit, STAGE2_TRUTH)
    assert abs(errors["sigma0"]) < 0.01 and abs(errors["sigma1"]) < 0.06, errors
    assert abs(errors["sigma1"]) < abs(linear["sigma1"]) / 4, (errors, linear)
    # No interval check here: soft_l1 and huber leave each outlier a bounded but
    # non-zero pull (up to f_scale), which next to the resonance biases σ0 by
    # about two of its standard errors (−0.9 % against ±0.35 %).


# -- the models and the optimiser ------------------------------------------------------
def test_frf_magnitude_peaks_at_the_resonance_sqrt_sigma0_over_m_alpha():
    p = TABLE1
    freq = np.linspace(100.0, 300.0, 200_001)
    mag = ident.frf_magnitude(freq, p.m_alpha, p.sigma0, p.sigma1, p.sigma2)
    f_n = np.sqrt(p.sigma0 / p.m_alpha) / (2 * np.pi)
    f_peak = freq[np.argmax(mag)]
    assert f_peak == pytest.approx(f_n, rel=0.01)
    zeta = (p.sigma1 + p.sigma2) / (2 * np.sqrt(p.sigma0 * p.m_alpha))
    assert f_peak == pytest.approx(f_n * np.sqrt(1 - 2 * zeta**2), abs=2e-3)   # damped peak, 0.5 % below f_n
    # the two asymptotes of Eq. 40: 1/σ0 at f → 0, 1/((σ1 + σ2)·ω_n) at ω_n
    assert ident.frf_magnitude(1e-3, p.m_alpha, p.sigma0, p.sigma1, p.sigma2) == pytest.approx(1 / p.sigma0)
    w_n = 2 * np.pi * f_n
    assert ident.frf_magnitude(f_n, p.m_alpha, p.sigma0, p.sigma1, p.sigma2) == pytest.approx(
        1 / ((p.sigma1 + p.sigma2) * w_n))


@settings(max_examples=60, deadline=None)
@given(fC=st.floats(0.5, 10.0), ratio=st.floats(1.05, 2.0), vs=st.floats(3e-3, 3e-2), sigma2=st.floats(1.0, 30.0),
       f_n=st.floats(40.0, 1000.0), zeta=st.floats(0.01, 1.0), m_alpha=st.floats(0.2, 5.0))
def test_noise_free_data_fit_back_to_the_generating_parameters(fC, ratio, vs, sigma2, f_n, zeta, m_alpha):
    """Over the design envelope of the measurements: v_s inside the measured speeds, the
    resonance f_n = √(σ0/m_α)/2π inside the measured band and damping ζ ≥ 1 % (below
    that the peak falls between the 40 frequencies and σ1 is barely observable)."""
    v = np.geomspace(5e-4, 0.1, 40)
    stage1 = ident.fit_steady_state(v, steady_state_force(v, fC * ratio, fC, vs, sigma2))
    np.testing.assert_allclose(stage1.values, [fC, fC * ratio, vs, sigma2], rtol=1e-6)
    sigma0 = m_alpha * (2 * np.pi * f_n) ** 2
    sigma1 = 2 * zeta * np.sqrt(sigma0 * m_alpha) - sigma2     # ζ = (σ1 + σ2)/(2√(σ0·m_α))
    assume(sigma1 > 0.5)
    freq = np.geomspace(20.0, 2000.0, 40)
    stage2 = ident.fit_frf(freq, ident.frf_magnitude(freq, m_alpha, sigma0, sigma1, sigma2), m_alpha, sigma2)
    np.testing.assert_allclose(stage2.values, [sigma0, sigma1], rtol=1e-6)
    assert stage2.fixed == {"m_alpha": m_alpha, "sigma2": sigma2}


def test_fit_with_velocities_of_both_signs_uses_the_odd_symmetry_of_eq37():
    steady, _ = ident.synthetic_measurements(3)
    v, f = steady["velocity_m_s"], steady["force_N"]
    flip = np.arange(v.size) % 2 == 1
    mixed = ident.fit_steady_state(np.where(flip, -v, v), np.where(flip, -f, f))
    np.testing.assert_allclose(mixed.values, ident.fit_steady_state(v, f).values, rtol=1e-7)


def test_fit_result_is_read_only_and_exports_plain_floats(shipped_fits):
    stage1, _ = shipped_fits
    d = stage1.as_dict()
    assert list(d) == ["fC", "fS", "vs", "sigma2"] and all(type(x) is float for x in d.values())
    assert d["fS"] == stage1.values[1]
    with pytest.raises(ValueError):
        stage1.values[0] = 0.0
    with pytest.raises(AttributeError):
        stage1.loss = "cauchy"
    assert np.all(stage1.ci_low < stage1.values) and np.all(stage1.values < stage1.ci_high)


@pytest.mark.parametrize("kwargs, message", [
    ({"loss": "l2"}, "loss must be one of"),
    ({"f_scale": 0.0}, "f_scale must be > 0"),
    ({"confidence": 1.0}, "confidence must lie in"),
])
def test_fit_options_are_checked(kwargs, message):
    v = np.geomspace(5e-4, 0.1, 10)
    with pytest.raises(ValueError, match=message):
        ident.fit_steady_state(v, steady_state_force(v, 6.5, 5.1, 0.0167, 14.2), **kwargs)


def test_fits_reject_zero_velocity_and_too_few_points():
    with pytest.raises(ValueError, match="non-zero velocities"):
        ident.fit_steady_state([0.0, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3], [0, 6, 6, 6, 6, 6])
    with pytest.raises(ValueError, match="4 points cannot determine 4 parameters"):
        ident.fit_steady_state([1e-3, 2e-3, 3e-3, 4e-3], [6.0, 6.0, 5.9, 5.8])
    with pytest.raises(ValueError, match="must be > 0"):
        ident.fit_frf([0.0, 10.0, 20.0], [1e-6, 1e-6, 1e-6], 1.5, 14.2)


# -- the CSV files -------------------------------------------------------------------
GOOD_STEADY = "".join(f"{v},{6.0 - v}\n" for v in (0.001, 0.002, 0.004, 0.008, 0.016, 0.032))
GOOD_FRF = "".join(f"{f},{1e-6 / f}\n" for f in (20, 50, 100, 200, 500, 1000))

MALFORMED = [
    # (id, reader, content, line, message)
    ("missing column", ident.read_steady_state, "velocity_m_s,f\n" + GOOD_STEADY, None,
     "missing column(s) force_N (header has: velocity_m_s, f)"),
    ("non-numeric value", ident.read_steady_state,
     "# stage 1\n# by hand\nvelocity_m_s,force_N\n0.001,6\n0.002,6\n0.004,6\n0.006,abc\n0.008,6\n0.016,6\n", 7,
     "line 7: 'abc' in column force_N is not a number"),
    ("empty cell", ident.read_steady_state, "velocity_m_s,force_N\n" + GOOD_STEADY + "0.05,\n", 8,
     "line 8: '' in column force_N is not a number"),
    ("too few points", ident.read_steady_state, "velocity_m_s,force_N\n0.001,6\n0.002,6\n0.004,6\n", None,
     "3 data points; at least 6 are needed"),
    ("header only", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n", None,
     "0 data points; at least 6 are needed"),
    ("negative frequency", ident.read_frf,
     "# FRF\nfrequency_Hz,magnitude_m_per_N\n20,1e-6\n30,1e-6\n-2,1e-6\n" + GOOD_FRF, 5,
     "line 5: frequency_Hz must be > 0 (got -2)"),
    ("zero frequency", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n" + GOOD_FRF + "0,1e-6\n", 8,
     "line 8: frequency_Hz must be > 0 (got 0)"),
    ("non-positive magnitude", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n" + GOOD_FRF + "40,-1e-7\n", 8,
     "line 8: magnitude_m_per_N must be > 0 (got -1e-7)"),
    ("zero velocity", ident.read_steady_state, "velocity_m_s,force_N\n0.0,6.5\n" + GOOD_STEADY, 2,
     "line 2: velocity_m_s must be non-zero (got 0.0)"),
    ("nan", ident.read_steady_state, "velocity_m_s,force_N\n" + GOOD_STEADY + "0.05,nan\n", 8,
     "line 8: 'nan' in column force_N is not finite"),
    ("infinity", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n" + GOOD_FRF + "inf,1e-9\n", 8,
     "line 8: 'inf' in column frequency_Hz is not finite"),
    ("wrong field count", ident.read_steady_state, "velocity_m_s,force_N\n" + GOOD_STEADY + "0.05,6.0,1\n", 8,
     "line 8: 3 field(s), but the header on line 1 names 2"),
    ("duplicated column", ident.read_steady_state, "# x\nvelocity_m_s,force_N,force_N\n", 2,
     "line 2: column(s) force_N appear more than once"),
    ("empty file", ident.read_steady_state, "", None,
     "empty file: no header line (expected columns: velocity_m_s, force_N)"),
    ("comments only", ident.read_frf, "# nothing measured yet\n\n#\n", None,
     "empty file: no header line (expected columns: frequency_Hz, magnitude_m_per_N)"),
    # non-physical, or unable to identify the parameters
    ("force against its velocity", ident.read_steady_state, "velocity_m_s,force_N\n" + GOOD_STEADY + "-0.05,6.0\n", 8,
     "line 8: force_N = 6.0 has not the sign of velocity_m_s = -0.05: steady sliding friction "
     "f_ss(v) = sgn(v)·(f_C + …) + σ2·v with f_C > 0, σ2 ≥ 0 has the sign of v (Eq. 37)"),
    ("zero force", ident.read_steady_state, "velocity_m_s,force_N\n0.01,0\n" + GOOD_STEADY, 2,
     "line 2: force_N = 0.0 has not the sign of velocity_m_s = 0.01: steady sliding friction "
     "f_ss(v) = sgn(v)·(f_C + …) + σ2·v with f_C > 0, σ2 ≥ 0 has the sign of v (Eq. 37)"),
    ("absurd force", ident.read_steady_state, "velocity_m_s,force_N\n" + GOOD_STEADY + "0.05,1e300\n", 8,
     "line 8: force_N = 1e300 is absurd: a measured value is 0 or of magnitude 1e-100 … 1e+100 "
     "(beyond, its square over- or underflows in the fit)"),
    ("absurdly low frequency", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n" + GOOD_FRF + "1e-300,1e-6\n", 8,
     "line 8: frequency_Hz = 1e-300 is absurd: a measured value is 0 or of magnitude 1e-100 … 1e+100 "
     "(beyond, its square over- or underflows in the fit)"),
    ("one velocity repeated", ident.read_steady_state, "velocity_m_s,force_N\n" + "0.01,6.0\n" * 40, None,
     "|velocity_m_s| takes 1 distinct value(s); the 4 parameters fC, fS, vs, sigma2 need at least 4"),
    ("three speeds in both directions", ident.read_steady_state,
     "velocity_m_s,force_N\n" + "".join(f"{s * v},{s * 6}\n" for v in (1e-3, 2e-3, 4e-3) for s in (1, -1)), None,
     "|velocity_m_s| takes 3 distinct value(s); the 4 parameters fC, fS, vs, sigma2 need at least 4"),
    ("one frequency repeated", ident.read_frf, "frequency_Hz,magnitude_m_per_N\n" + "100,1e-6\n" * 10, None,
     "frequency_Hz takes 1 distinct value(s); the 2 parameters sigma0, sigma1 need at least 2"),
]


@pytest.mark.parametrize("reader, content, line, message", [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED])
def test_malformed_csv_raises_a_one_line_measurement_error_naming_file_and_line(tmp_path, reader, content, line,
                                                                                 message):
    path = tmp_path / "data" / "x.csv"
    path.parent.mkdir()
    path.write_text(content)
    with pytest.raises(ident.MeasurementError) as err:
        reader(path)
    text = str(err.value)
    assert isinstance(err.value, ValueError)
    assert "\n" not in text
    expected = f"{path}: {message}"
    assert text == expected
    if line is not None:
        assert text.startswith(f"{path}: line {line}: ")


def test_read_steady_state_takes_runs_in_both_directions_each_force_of_its_velocity_sign(tmp_path):
    steady, _ = ident.synthetic_measurements(3)
    v, f = steady["velocity_m_s"], steady["force_N"]
    flip = np.where(np.arange(v.size) % 3 == 0, -1.0, 1.0)
    ident.write_csv(tmp_path / "both.csv", {"velocity_m_s": flip * v, "force_N": flip * f})
    ident.write_csv(tmp_path / "negative.csv", {"velocity_m_s": -v, "force_N": -f})
    np.testing.assert_array_equal(ident.read_steady_state(tmp_path / "both.csv")[0], flip * v)
    mirrored = ident.fit_steady_state(*ident.read_steady_state(tmp_path / "negative.csv"))
    np.testing.assert_allclose(mirrored.values, ident.fit_steady_state(v, f).values, rtol=1e-7)


def test_unreadable_file_raises_measurement_error_naming_it(tmp_path):
    missing = tmp_path / "nope.csv"
    with pytest.raises(ident.MeasurementError, match=re.escape(f"{missing}: cannot be read")):
        ident.read_frf(missing)


def test_read_csv_takes_named_columns_in_any_order_and_skips_comments_blanks_and_extra_columns(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("\ufeff# measured 2024-05-02\n\n force_N , run, velocity_m_s\n"
                    + "".join(f"{6 - i / 10},{i},{(i + 1) / 1000}\n# after row {i}\n" for i in range(6)))
    d = ident.read_csv(path, ident.STEADY_STATE_COLUMNS)
    assert list(d) == ["velocity_m_s", "force_N"]
    np.testing.assert_array_equal(d["velocity_m_s"], [0.001, 0.002, 0.003, 0.004, 0.005, 0.006])
    np.testing.assert_array_equal(d["force_N"], [6.0, 5.9, 5.8, 5.7, 5.6, 5.5])


def test_write_csv_round_trips_bit_exactly(tmp_path):
    rng = np.random.default_rng(0)
    data = {"frequency_Hz": rng.uniform(1, 1e4, 9), "magnitude_m_per_N": rng.lognormal(-14, 1, 9)}
    ident.write_csv(tmp_path / "r.csv", data, ["two", "comment lines"])
    assert (tmp_path / "r.csv").read_text().startswith("# two\n# comment lines\nfrequency_Hz,magnitude_m_per_N\n")
    back = ident.read_frf(tmp_path / "r.csv")
    np.testing.assert_array_equal(back[0], data["frequency_Hz"])
    np.testing.assert_array_equal(back[1], data["magnitude_m_per_N"])


# -- the params config ---------------------------------------------------------------
def test_write_params_yaml_writes_the_identified_values_and_keeps_every_other_field(tmp_path, shipped_fits):
    stage1, stage2 = shipped_fits
    base = Params(kp=12345.678, vr=0.02)
    out = tmp_path / "identified.yaml"
    written = ident.write_params_yaml(out, {"data/measurements/steady_state_friction.csv": stage1,
                                            "data/measurements/frf.csv": stage2}, base=base)
    text = out.read_text()
    doc = yaml.safe_load(text)
    assert list(doc) == ["defaults", *names()]                    # the layout of conf/params/default.yaml
    assert list(doc) == list(yaml.safe_load((ROOT / "conf" / "params" / "default.yaml").read_text()))
    assert doc["defaults"] == ["params_schema", "_self_"]
    identified = stage1.as_dict() | stage2.as_dict()
    for name in names():
        assert type(doc[name]) is float, name
        expected = identified.get(name, getattr(base, name))
        assert doc[name] == expected, name                          # repr precision: bit-exact
    assert doc["fS"] != TABLE1.fS and doc["kp"] == 12345.678 and doc["vr"] == 0.02
    assert written.as_dict() == {n: doc[n] for n in names()}
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert any("data/measurements/steady_state_friction.csv" in line for line in header)
    assert any("data/measurements/frf.csv" in line for line in header)
    assert any("Eq. 37" in line for line in header) and any("Eq. 40" in line for line in header)
    assert any("loss=linear" in line for line in header)
    # every field line is `name: value  # comment`, as in default.yaml
    body = [line for line in text.splitlines() if re.match(r"^\w+: ", line) and not line.startswith("defaults")]
    assert [line.split(":")[0] for line in body] == list(names())
    assert all(re.match(r"^\w+: \S+ +# \S", line) for line in body)
    # and it merges into the Params schema of the params config group
    cfg = OmegaConf.merge(OmegaConf.structured(Params), {k: v for k, v in doc.items() if k != "defaults"})
    assert OmegaConf.to_object(cfg) == written


def test_write_params_yaml_spells_every_float_so_yaml_reads_a_float(tmp_path):
    base = Params(cfi=1e-05, kfi=1e22, kd=2.5e-300, ki=0.0)
    ident.write_params_yaml(tmp_path / "p.yaml", {}, base=base)
    doc = yaml.safe_load((tmp_path / "p.yaml").read_text())
    assert (doc["cfi"], doc["kfi"], doc["kd"], doc["ki"]) == (1e-05, 1e22, 2.5e-300, 0.0)
    assert all(type(doc[n]) is float for n in names())


def test_write_params_yaml_refuses_an_frf_fit_made_with_another_sigma2(tmp_path, shipped_fits):
    stage1, _ = shipped_fits
    freq, mag = ident.read_frf(FRF_CSV)
    stage2 = ident.fit_frf(freq, mag, TABLE1.m_alpha, TABLE1.sigma2)   # Table-1 σ2, not stage 1's
    with pytest.raises(ValueError, match=r"sigma2: sigma0, sigma1 were fitted with sigma2 = 14\.2"):
        ident.write_params_yaml(tmp_path / "p.yaml", {"a.csv": stage1, "b.csv": stage2})
    with pytest.raises(ValueError, match="m_alpha"):
        ident.write_params_yaml(tmp_path / "p.yaml", {"b.csv": stage2}, base=Params(mb=1.0))
    assert not (tmp_path / "p.yaml").exists()


def test_write_params_yaml_refuses_a_parameter_identified_twice(tmp_path, shipped_fits):
    stage1, _ = shipped_fits
    with pytest.raises(ValueError, match="identified by more than one fit"):
        ident.write_params_yaml(tmp_path / "p.yaml", {"a.csv": stage1, "again.csv": stage1})


# -- data that cannot identify a parameter -------------------------------------------------
V40 = np.geomspace(5e-4, 0.1, 40)
F40 = steady_state_force(V40, TABLE1.fS, TABLE1.fC, TABLE1.vs, TABLE1.sigma2) + 0.03 * np.sin(np.arange(40))
FAST = np.geomspace(1.0, 2.0, 40)                                 # every run ≫ v_s: no Stribeck drop seen

UNIDENTIFIABLE_STEADY = [
    # (id, v, f, the parameter named, a fragment of the reason)
    ("one velocity 40 times", np.full(40, 0.01), F40, None, "the speeds |v| span a single value"),
    ("one speed, both signs", np.where(np.arange(40) % 2, 0.01, -0.01), np.where(np.arange(40) % 2, F40, -F40),
     None, "the speeds |v| span a single value"),
    ("two velocities", np.where(np.arange(40) % 2, 1e-3, 0.05), F40, None, "only 2 distinct values for 4 parameters"),
    ("three velocities", np.resize([1e-3, 0.01, 0.05], 40), F40, None, "only 3 distinct values for 4 parameters"),
    ("all far above vs", FAST, 5.1 + 14.2 * FAST + 0.03 * np.sin(np.arange(40)), "fS",
     "no run is slow enough to show the Stribeck drop"),
    ("forces against the velocities", -V40, F40, "vs", "Jacobian rank"),
    ("forces 1e300", V40, np.where(np.arange(40) == 9, 1e300, F40), "fC, fS, vs, sigma2",
     "non-finite cost at the start: the residuals overflow"),
    ("zero forces", V40, np.zeros(40), "fC", "standard error nan"),
]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("loss", ["linear", "soft_l1"])
@pytest.mark.parametrize("v, f, parameter, reason", [c[1:] for c in UNIDENTIFIABLE_STEADY],
                         ids=[c[0] for c in UNIDENTIFIABLE_STEADY])
def test_steady_state_fit_refuses_data_that_cannot_identify_a_parameter(v, f, parameter, reason, loss):
    with np.errstate(over="raise", divide="raise", invalid="raise"):   # no overflow leaks out as a warning
        with pytest.raises(ident.IdentificationError) as err:
            ident.fit_steady_state(v, f, loss=loss, f_scale=0.1)
    exc, text = err.value, str(err.value)
    assert isinstance(exc, ValueError) and "\n" not in text
    assert text == f"{exc.parameter}: {exc.reason}"
    assert set(exc.parameter.split(", ")) <= set(ident.STEADY_STATE_NAMES)
    if parameter is not None:
        assert exc.parameter == parameter, text
    assert reason in text, text
    if "Jacobian rank" in text:
        assert text.startswith(f"{exc.parameter}: not identifiable from these data (Jacobian rank ")


def test_a_single_velocity_leaves_three_of_four_parameters_undetermined():
    with pytest.raises(ident.IdentificationError, match=r"Jacobian rank 1 of 4 .*are undetermined with it\)$"):
        ident.fit_steady_state(np.full(40, 0.01), F40)


UNIDENTIFIABLE_FRF = [
    ("one frequency 40 times", np.full(40, 193.0), None, "sigma0", "the frequencies span a single value"),
    ("magnitudes 1e300", None, np.full(40, 1e300), "sigma1", "Jacobian rank 1 of 2"),
    ("magnitudes 1e-300", None, np.full(40, 1e-300), "sigma0", "Jacobian rank 0 of 2"),
]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("freq, mag, parameter, reason", [c[1:] for c in UNIDENTIFIABLE_FRF],
                         ids=[c[0] for c in UNIDENTIFIABLE_FRF])
def test_frf_fit_refuses_data_that_cannot_identify_a_parameter(freq, mag, parameter, reason):
    _, frf = ident.synthetic_measurements(2024)
    freq = frf["frequency_Hz"] if freq is None else freq
    mag = frf["magnitude_m_per_N"] if mag is None else mag
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        with pytest.raises(ident.IdentificationError) as err:
            ident.fit_frf(freq, mag, TABLE1.m_alpha, TABLE1.sigma2)
    assert err.value.parameter == parameter and reason in str(err.value), str(err.value)
    assert "\n" not in str(err.value)


def test_four_distinct_velocities_are_enough_and_give_finite_intervals():
    fit = ident.fit_steady_state(np.resize([1e-3, 0.01, 0.03, 0.1], 40), np.resize(
        steady_state_force(np.array([1e-3, 0.01, 0.03, 0.1]), 6.5, 5.1, 0.0167, 14.2), 40)
        + 0.03 * np.sin(np.arange(40)))
    assert np.all(np.isfinite(fit.stderr)) and np.all(fit.stderr > 0)
    assert np.all(fit.ci_low < fit.values) and np.all(fit.values < fit.ci_high)


def test_noise_free_data_fitted_exactly_keep_an_interval_that_holds_the_value():
    """Σr² = 0 exactly (nice numbers): standard error 0 is the right estimate, and the
    interval, rounded outwards, still holds the value and has a width."""
    m_alpha, sigma0 = 0.5, 0.5 * (2 * np.pi * 40.0) ** 2
    sigma1 = 2 * 0.125 * np.sqrt(sigma0 * m_alpha) - 1.0
    freq = np.geomspace(20.0, 2000.0, 40)
    fit = ident.fit_frf(freq, ident.frf_magnitude(freq, m_alpha, sigma0, sigma1, 1.0), m_alpha, 1.0)
    assert fit.residual_rms == 0.0 and np.all(fit.stderr == 0)
    assert np.all(fit.ci_low < fit.values) and np.all(fit.values < fit.ci_high)


def test_too_few_points_is_an_identification_error_naming_the_parameters():
    with pytest.raises(ident.IdentificationError, match=r"^sigma0, sigma1: 2 points cannot determine 2 parameters"):
        ident.fit_frf([10.0, 20.0], [1e-6, 1e-6], 1.5, 14.2)


def test_write_params_yaml_replaces_the_file_at_once_and_a_failed_write_leaves_the_old_one(tmp_path, shipped_fits,
                                                                                           monkeypatch):
    out = tmp_path / "identified.yaml"
    out.write_text("# the previous identification\n")
    ident.write_params_yaml(out, list(shipped_fits))
    assert yaml.safe_load(out.read_text())["fS"] == shipped_fits[0].as_dict()["fS"]
    assert [p.name for p in tmp_path.iterdir()] == ["identified.yaml"]       # no temporary file left
    before = out.read_text()

    def fail(src, dst):
        assert Path(src).parent == out.parent and Path(src).read_text().startswith("# Identified")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(ident.os, "replace", fail)
    with pytest.raises(OSError, match="No space left"):
        ident.write_params_yaml(out, list(shipped_fits), base=Params(kp=1.0))
    assert out.read_text() == before                                       # not half-written, not changed
    assert [p.name for p in tmp_path.iterdir()] == ["identified.yaml"]


def test_same_to_rounding_asks_the_same_text_numbers_and_spellings():
    same = ident.same_to_rounding
    assert same("vs: 0.016163558817785664 # m/s, 95 % interval", "vs: 0.01616355881778566 # m/s, 95 % interval", 1e-12)
    assert same("a: 1.5              # x", "a: 1.5000000000000002 # x", 1e-12)       # the padding moved
    assert not same("vs: 0.0161635588 # m/s", "vs: 0.0161635589 # m/s", 1e-12)         # 6e-10 relative
    assert not same("vs: 1e-05 # m/s", "vs: 1.0e-05 # m/s", 1e-12)                    # YAML reads 1e-05 as a string
    assert not same("kp: 2 # N/m", "kp: 2.0 # N/m", 1e-12)
    assert not same("kp: -2.0 # N/m", "kp: 2.0 # N/m", 1e-12)
    assert not same("vs: 0.0161 # m/s", "vs: 0.0161 # m/s, fitted", 1e-12)             # the text differs
    assert not same("vs: 0.0161 # m/s", "vs: 0.0161 # m/s 2", 1e-12)                   # a number more
