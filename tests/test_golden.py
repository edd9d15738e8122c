"""The restructured pipeline stores exactly the numbers the code before it stored.

The golden files (tests/golden/*.npz) were written by tests/golden/make_golden.py
from the code before the restructuring of issue 9 (commit 28f60be): tiny sweeps of
every kind of analysis. Each is recomputed here and every stored variable and
coordinate compared, same shape, NaN where NaN, integers and flags exactly. Left out:
bookkeeping and case labels (make_golden.BOOKKEEPING), which are not results.

Floats are held to round-off, not to the last bit: the goldens were written on a machine
whose NumPy and OpenBLAS dispatch to other SIMD kernels than some machines the suite runs
on, and there log-spaced grid values and eigenvalues differ in their last bits (measured on
an AMD EPYC without AVX-512: grid values by 1 ulp, margins by ≤ 5e-14 of their largest
value). So |got − want| ≤ ROUND_OFF. Simulated variables of the Fig. 12 map amplify a
last-bit change of kp through the adaptive step control (different steps, the same
solution to the solver's tolerance, 1e-6 scaled): they are held to SIMULATED. A
restructuring that changes a result moves it by far more than either.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import make_golden  # noqa: E402

GOLDEN = Path(__file__).parent / "golden"

#: (relative, of the variable's largest |value|) for every float
ROUND_OFF = (1e-10, 1e-12)
#: the map's integrator outputs, per variable (relative, of the largest |value|, absolute); measured moves
#: on the machine above: amplitudes and means ≤ 1.2e-5 relative (≤ 1e-5 of the largest), steps 0.2 %,
#: the stuck share one sample in 3000 (3.3e-4)
SIMULATED = {"steps": (0.01, 0.0, 0.0), "stuck": (0.0, 0.0, 2e-3)}
SIMULATED_DEFAULT = (1e-4, 1e-4, 0.0)
SIMULATION_CASES = {"map"}


def _tolerance(case: str, key: str) -> tuple[float, float, float]:
    panel, name = key.split("/")
    if case in SIMULATION_CASES and panel == "map" and name not in ("kp", "kd", "system", "linear_stable", "status"):
        return SIMULATED.get(name, SIMULATED_DEFAULT)
    return (*ROUND_OFF, 0.0)


def _assert_close(got, want, tol, key):
    rtol, stol, atol = tol
    assert np.array_equal(np.isnan(got), np.isnan(want)), f"{key}: NaN elsewhere"
    fin = ~np.isnan(want)
    if not fin.any():
        return
    g, w = got[fin].astype(float), want[fin].astype(float)
    scale = np.abs(w).max()
    err = np.abs(g - w)
    bound = rtol * np.abs(w) + stol * scale + atol
    worst = int(np.argmax(err - bound))
    assert np.all(err <= bound), (f"{key}: {int((err > bound).sum())} of {err.size} off by more than round-off, "
                                  f"worst {g[worst]!r} against {w[worst]!r}")


@pytest.mark.parametrize("name", list(make_golden.CASES))
def test_every_stored_number_equals_the_golden_dataset_from_before_the_restructuring(name, tmp_path):
    stored = make_golden.science(make_golden.compute_case(name, tmp_path))
    with np.load(GOLDEN / f"{name}.npz") as f:
        golden = {k.replace("__", "/"): f[k] for k in f.files if k.split("__")[-1] not in make_golden.BOOKKEEPING}
    missing = sorted(set(golden) - set(stored))
    assert not missing, f"no longer stored: {missing}"
    for key, want in golden.items():
        got = stored[key]
        assert got.shape == want.shape, (key, got.shape, want.shape)
        tol = _tolerance(name, key)
        counted = want.dtype.kind in "iu" and key.split("/")[-1] in SIMULATED and tol in SIMULATED.values()
        if want.dtype.kind == "f" or counted:          # a count of steps moves with them; flags never
            _assert_close(got, want, tol, key)
        elif want.dtype.kind == "c":
            _assert_close(got.real, want.real, tol, key + ".real")
            _assert_close(got.imag, want.imag, tol, key + ".imag")
        else:
            assert np.array_equal(got.astype(want.dtype), want), key


def test_round_off_tolerance_rejects_a_real_change():
    """The tolerances pass the measured cross-machine moves and nothing the size of a real change."""
    with np.load(GOLDEN / "linear.npz") as f:
        margin = f["main__margin"]
    moved = margin.copy()
    i = np.flatnonzero(np.isfinite(moved))[3]
    moved.flat[i] += 1e-8 * np.nanmax(np.abs(margin))
    with pytest.raises(AssertionError, match="off by more than round-off"):
        _assert_close(moved, margin, _tolerance("linear", "main/margin"), "main/margin")
    nudged = margin * (1 + 4e-14)                                       # the size of what another CPU moves
    _assert_close(nudged, margin, _tolerance("linear", "main/margin"), "main/margin")
    with np.load(GOLDEN / "map.npz") as f:
        amp, steps = f["map__amp_eps"], f["map__steps"]
    with pytest.raises(AssertionError):
        _assert_close(amp * 1.01, amp, _tolerance("map", "map/amp_eps"), "map/amp_eps")
    with pytest.raises(AssertionError):
        _assert_close(steps * 2, steps, _tolerance("map", "map/steps"), "map/steps")
