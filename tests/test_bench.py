"""make bench: it measures, compares against its baseline and records."""

import json

from pipeline import bench


def test_bench_records_rate_baseline_ratio_and_agreement_per_benchmark(tmp_path, capsys):
    out = tmp_path / "results.json"
    bench.main(["--points", "10000", "--baseline-points", "400", "--sim-points", "4", "--sim-baseline-points", "2",
                "--hopf-side", "61", "--out", str(out)])
    record = json.loads(out.read_text())
    names = [r["name"] for r in record["results"]]
    assert len(names) == 15 and any("beta: Routh" in n for n in names) and any("RODAS5" in n for n in names)
    compiled = [r for r in record["results"] if "compiled" in r["name"]]
    assert len(compiled) == 3 and any("atlas" in r["name"] for r in compiled)
    for r in compiled:      # beside the NumPy path, on the same points
        assert r["numpy_rate"] > 0 and abs(r["ratio_to_numpy"] - r["rate"] / r["numpy_rate"]) < 1e-9 * r["rate"]
    assert sum("Hopf" in n for n in names) == 4
    for r in record["results"]:
        assert r["rate"] > 0 and r["baseline_rate"] > 0
        assert abs(r["ratio"] - r["rate"] / r["baseline_rate"]) < 1e-9 * r["ratio"]
        if "RODAS" in r["name"]:
            # two integrators at the figure's tolerance on sensitive (stick-slip, chaotic) points:
            # reported, not required to be perfect; tests/test_simulation.py checks at 1e-10
            assert 0.0 <= r["agreement"] <= 1.0 and r["points"] == 2
        else:
            assert r["agreement"] == 1.0      # both paths classify every point as the loop does
    assert "ratio" in capsys.readouterr().out
