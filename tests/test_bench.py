"""make bench: it measures, compares against its baseline and records."""

import ctypes
import json

import numpy as np
import pytest

from fistage import kernels, systems
from fistage.params import Params
from pipeline import bench


def test_bench_records_rate_baseline_ratio_and_agreement_per_benchmark(tmp_path, capsys):
    out = tmp_path / "results.json"
    bench.main(["--points", "10000", "--baseline-points", "400", "--sim-points", "4", "--sim-baseline-points", "2",
                "--sim-horizon", "40", "--hopf-side", "61", "--out", str(out)])
    record = json.loads(out.read_text())
    names = [r["name"] for r in record["results"]]
    compiled = [r for r in record["results"] if "compiled" in r["name"]]
    assert len(compiled) == 3 and any("atlas" in r["name"] for r in compiled)
    for r in compiled:      # beside the NumPy path, on the same points
        assert r["numpy_rate"] > 0 and abs(r["ratio_to_numpy"] - r["rate"] / r["numpy_rate"]) < 1e-9 * r["rate"]
    per_system = 5 if bench.numbalsoda is not None else 4     # baseline, former baseline, [numbalsoda,] RODAS4, RODAS5
    assert len(names) == 4 + 3 + 2 * per_system + 4 and any("beta: Routh" in n for n in names)
    assert sum("RODAS5" in n for n in names) == 2 and sum("numbalsoda" in n for n in names) == 2 * (per_system - 4)
    assert sum("Hopf" in n for n in names) == 4
    for r in record["results"]:
        assert r["rate"] > 0 and r["baseline_rate"] > 0
        assert abs(r["ratio"] - r["rate"] / r["baseline_rate"]) < 1e-9 * r["ratio"]
        if "Fig. 12 points" in r["name"]:
            # every integrator at the figure's tolerance against LSODA at 1e-10, on sensitive (stick-slip,
            # chaotic) points: reported, not required to be perfect; tests/test_simulation.py checks at 1e-10
            assert 0.0 <= r["agreement"] <= 1.0 and r["points"] == 2 and "1e-10" in r["agreement_of"]
            assert "t_n = 40" in r["name"]
            if "RODAS" in r["name"]:
                assert r["ns_per_step"] > 0 and r["steps"] > 0
        else:
            assert r["agreement"] == 1.0      # both paths classify every point as the loop does
    assert "ratio" in capsys.readouterr().out


def test_bench_can_run_the_simulation_rows_alone(tmp_path):
    out = tmp_path / "results.json"
    bench.main(["--points", "0", "--hopf-side", "0", "--sim-points", "1", "--sim-baseline-points", "1",
                "--sim-horizon", "40", "--out", str(out)])
    names = [r["name"] for r in json.loads(out.read_text())["results"]]
    assert names and all("Fig. 12 points" in n for n in names)


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA], ids=["alpha", "beta"])
def test_the_plain_baselines_right_hand_sides_and_jacobians_are_the_model(system):
    rng = np.random.default_rng(3)
    p = Params(kp=2e4 * np.exp(rng.normal()), kd=300.0 * np.exp(rng.normal()))
    fun, jac = bench.plain_model(system, p)
    scales = np.asarray(systems.state_scales(system, p), float)
    for _ in range(20):
        x = rng.normal(size=system.n) * scales * 3
        want = system.rhs(x, p)
        np.testing.assert_allclose(fun(0.0, x), want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
        np.testing.assert_allclose(np.array(jac(0.0, x)), system.jacobian_at(x, p), rtol=1e-12, atol=1e-9)
        if bench.numbalsoda is not None:      # the cfunc numbalsoda calls, in states scaled by their sizes
            f = bench._numbalsoda_rhs(kernels.SYSTEM_ID[system.name])
            data = np.concatenate([kernels.pack(p), scales])
            u, du = x / scales, np.empty(system.n)
            ptr = ctypes.POINTER(ctypes.c_double)
            f.ctypes(0.0, u.ctypes.data_as(ptr), du.ctypes.data_as(ptr), data.ctypes.data_as(ptr))
            np.testing.assert_allclose(du * scales, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
