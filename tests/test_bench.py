"""make bench: it measures, compares against its baseline, records, and writes the README's tables."""

import contextlib
import copy
import ctypes
import io
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fistage import kernels, systems
from fistage.params import Params
from pipeline import bench

ROOT = Path(__file__).resolve().parent.parent
UNTOUCHED = "(not run: this text stays)"


def marked(names, body=UNTOUCHED) -> str:
    return "# a README\n\n" + "\n\nprose\n\n".join(f"<!-- bench: {n} -->\n{body}\n<!-- /bench: {n} -->"
                                                 for n in names) + "\n"


def block(text: str, name: str) -> str:
    m = re.search(rf"<!-- bench: {name} -->(.*?)<!-- /bench: {name} -->", text, re.S)
    assert m, name
    return m.group(1)


def table_rows(text: str) -> dict[str, list[str]]:
    """A block's table rows by their first cell (every table of the block)."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    return rows


def number(cell: str) -> float:
    """A table cell's leading number: '2.03e7', '6 219×', '2.11× (not met)'."""
    return float(re.match(r"[0-9][0-9 .e+-]*", cell).group(0).replace(" ", ""))


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """One small bench run, its README blocks written: (record, the README after, what it printed)."""
    tmp = tmp_path_factory.mktemp("bench")
    out, readme = tmp / "results.json", tmp / "README.md"
    readme.write_text(marked(bench.README_BLOCKS))
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        bench.main(["--points", "10000", "--baseline-points", "400", "--sim-points", "4",
                    "--sim-baseline-points", "2", "--sim-horizon", "40", "--hopf-side", "61", "--hopf-repeats", "3",
                    "--out", str(out), "--readme", str(readme)])
    return json.loads(out.read_text()), readme.read_text(), printed.getvalue()


def test_bench_records_rate_baseline_ratio_and_agreement_per_benchmark(measured):
    record, _, printed = measured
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
    hopf = [r for r in record["results"] if "Hopf" in r["name"]]
    assert [r["repeats"] for r in hopf] == [3] * 4   # --hopf-repeats
    # the continuation timed in batches of calls about one run of the route's fastest form long (per call);
    # the same batch for a system's two rows, named in the table's text
    assert all(isinstance(r["batch"], int) and r["batch"] >= 1 for r in hopf)
    assert hopf[0]["batch"] == hopf[1]["batch"] and hopf[2]["batch"] == hopf[3]["batch"]
    assert f"{hopf[0]['batch']} for α, {hopf[2]['batch']} for β, per call" in bench.hopf_block(record)
    assert "ratio" in printed


def test_bench_can_run_the_simulation_rows_alone_and_writes_only_their_block(tmp_path):
    out, readme = tmp_path / "results.json", tmp_path / "README.md"
    readme.write_text(marked(bench.README_BLOCKS))
    bench.main(["--points", "0", "--hopf-side", "0", "--sim-points", "1", "--sim-baseline-points", "1",
                "--sim-horizon", "40", "--out", str(out), "--readme", str(readme)])
    record = json.loads(out.read_text())
    names = [r["name"] for r in record["results"]]
    assert names and all("Fig. 12 points" in n for n in names) and list(record["groups"]) == ["simulation"]
    text = readme.read_text()
    assert UNTOUCHED not in block(text, "simulation")
    for name in set(bench.README_BLOCKS) - {"simulation"}:      # not run: left exactly as they were
        assert block(text, name) == f"\n{UNTOUCHED}\n"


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


def test_make_bench_writes_every_block_whose_rows_it_ran_with_its_command_commit_and_load(measured):
    record, text, printed = measured
    assert set(record["groups"]) == {"grid", "simulation", "hopf"}
    assert block(text, "scaling") == f"\n{UNTOUCHED}\n"          # not run (no --scaling): as it was
    assert "left scaling as they were" in printed
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        head = None
    assert record["commit"] == head
    for name, (group, _) in bench.README_BLOCKS.items():
        if group not in record["groups"]:
            continue
        body, g = block(text, name), record["groups"][group]
        assert UNTOUCHED not in body
        stamp = body.strip().splitlines()[0]
        assert "`python -m pipeline.bench --points 10000" in stamp and "--readme" in stamp
        assert f"commit {head}" in stamp and g["started"] in stamp
        for avg in (g["load_start"], g["load_end"]):
            assert " / ".join(f"{x:.2f}" for x in avg) in stamp
    # one table row per measured row (and one baseline row per system and for the atlas sample)
    grid_rows = [r for r in record["results"] if r["group"] == "grid"]
    assert len(table_rows(block(text, "grid"))) == 1 + len(grid_rows) + 3
    assert len(table_rows(block(text, "routh"))) == 1 + 3
    assert len(table_rows(block(text, "hopf"))) == 1 + 4
    kernels_rows = [r for r in record["results"] if "ns_per_step" in r]
    assert len(table_rows(block(text, "simulation"))) == 2 + len(kernels_rows) + (5 if bench.numbalsoda else 4)


def label(r: dict) -> str:
    """A row's first cell in its block."""
    system, what = bench._system(r["name"])
    return f"{system}: {bench._SIM_SUFFIX.sub('', what).replace(' by continuation (Fig. 3 plane, PD)', '')}"


def test_the_tables_numbers_are_the_records_and_follow_a_changed_rate(measured):
    record, text, _ = measured
    grid = table_rows(block(text, "grid"))
    for r in (r for r in record["results"] if r["group"] == "grid"):
        cells = grid[label(r)]
        assert cells[0] == f"{r['points']:,}".replace(",", " ") and cells[5] == "100 %"   # every point agrees
        assert number(cells[1]) == pytest.approx(r["rate"], rel=5e-3)
        assert number(cells[3]) == pytest.approx(r["ratio"], rel=5e-3, abs=0.5)
        if "rate_per_cpu_second" in r:
            assert number(cells[2]) == pytest.approx(r["rate_per_cpu_second"], rel=5e-3)
            assert number(cells[4]) == pytest.approx(r["ratio_to_numpy"], rel=5e-3)
    hopf = table_rows(block(text, "hopf"))
    for r in (r for r in record["results"] if r["group"] == "hopf"):
        cells = hopf[label(r)]
        assert number(cells[0]) == pytest.approx(r["rate"], rel=5e-3)
        assert [number(c) for c in cells[2:5]] == pytest.approx(list(r["ratio_by_form"].values()), rel=5e-3, abs=0.5)
        # the goal is judged with the result's curves read (ratio_built), the call's own ratio named beside a "no"
        built, call = r["ratio_built"] >= bench.GOAL_HOPF, r["ratio"] >= bench.GOAL_HOPF
        assert cells[5] == ("yes" if built else "no (yes without reading the curves)" if call else "no")
        rate_built, ratio_built = re.fullmatch(r"(.+?) \((.+)×\)", cells[6]).groups()
        assert number(rate_built) == pytest.approx(r["rate_built"], rel=5e-3)
        assert number(ratio_built) == pytest.approx(r["ratio_built"], rel=5e-3, abs=0.5)
    sim = table_rows(block(text, "simulation"))
    for r in (r for r in record["results"] if "ns_per_step" in r):
        cells = sim[label(r)]
        assert number(cells[0]) == pytest.approx(r["ns_per_step"], rel=5e-3)
        assert number(cells[2]) == pytest.approx(r["ratio_to_one_by_one"], rel=5e-3)
        assert number(cells[3]) == r["steps"] and number(cells[4]) == r["steps_longest"]
        # the longest trajectory alone bounds the points' run: its steps (accepted and rejected) are at most all
        # the points' steps, and the rate it allows is the points' over its time alone
        assert r["steps"] / r["points"] <= r["steps_longest"] <= r["steps"]      # at least the mean, at most all
        assert r["ratio_bound"] == pytest.approx(r["points"] / r["longest_alone_s"] / r["baseline_rate"], rel=1e-12)
        alone, bound = re.fullmatch(r"(.+?): ≤ (.+)×", cells[5]).groups()
        assert number(alone) == pytest.approx(1e3 * r["longest_alone_s"], rel=5e-3)
        assert number(bound) == pytest.approx(r["ratio_bound"], rel=5e-3, abs=0.5)
        goal = "(met)" if r["ratio"] >= bench.GOAL_SCIPY else "(not met)"
        assert number(cells[6]) == pytest.approx(r["ratio"], rel=5e-3, abs=0.5) and cells[6].endswith(goal)
        if bench.numbalsoda is not None:
            goal = "(met)" if r["ratio_to_numbalsoda"] >= bench.GOAL_NUMBALSODA else "(not met)"
            assert number(cells[8]) == pytest.approx(r["ratio_to_numbalsoda"], rel=5e-3) and cells[8].endswith(goal)

    before = bench.render_blocks(record)
    changed = copy.deepcopy(record)
    row = next(r for r in changed["results"] if "atlas" in r["name"])
    row["rate"] *= 1.37
    row["rate_per_cpu_second"] *= 1.37
    after = bench.render_blocks(changed)
    assert after["grid"] != before["grid"] and after["routh"] != before["routh"]
    assert after["hopf"] == before["hopf"] and after["simulation"] == before["simulation"]
    cells = table_rows(after["routh"])[label(row)]
    assert number(cells[0]) == pytest.approx(row["rate"], rel=5e-3)
    core_seconds = float(re.search(r"take ([0-9.e+-]+) core-seconds", after["routh"]).group(1))
    assert core_seconds == pytest.approx(bench.ATLAS_ESTIMATE_POINTS / row["rate_per_cpu_second"], rel=5e-3)


def test_only_scaling_writes_the_scaling_block_alone(tmp_path, monkeypatch):
    """The --only-scaling path from the run to the README (the task stages themselves take minutes: stood in for
    by rows of given times, built as run_scaling builds them)."""
    times = {(1, True): 30.0, (2, True): 16.0, (1, False): 31.0, (2, False): 20.0}
    monkeypatch.setattr(bench, "run_scaling", lambda repeats, resolution: bench.scaling_rows(
        "fig12", times, True, repeats, resolution))
    out, readme = tmp_path / "results.json", tmp_path / "README.md"
    readme.write_text(marked(bench.README_BLOCKS))
    bench.main(["--only-scaling", "--scaling-repeats", "2", "--scaling-resolution", "48", "--out", str(out),
                "--readme", str(readme)])
    record, text = json.loads(out.read_text()), readme.read_text()
    assert list(record["groups"]) == ["scaling"] and all(r["group"] == "scaling" for r in record["results"])
    assert "--only-scaling --scaling-repeats 2" in block(text, "scaling") and "fastest of 2 run(s)" in text
    assert "`figure.resolution=48`" in block(text, "scaling") and record["results"][0]["resolution"] == 48
    assert table_rows(block(text, "scaling"))["workers write their regions"] == ["30 s", "16 s", "1.88×", "met", "yes"]
    for name in set(bench.README_BLOCKS) - {"scaling"}:
        assert block(text, name) == f"\n{UNTOUCHED}\n"


def test_the_scaling_block_says_whether_the_goal_is_met():
    rows = bench.scaling_rows("fig12", {(1, True): 100.0, (2, True): 52.0, (1, False): 90.0, (2, False): 75.0},
                              True, 2)
    record = {"command": "python -m pipeline.bench --only-scaling", "machine": "m", "cpus": 2, "commit": "abc1234",
              "groups": {"scaling": {"started": "2026-12-17 16:00 UTC", "load_start": [0.1, 0.2, 0.3],
                                     "load_end": None}},
              "results": [{**r, "group": "scaling"} for r in rows]}
    text = bench.render_blocks(record)
    assert text["grid"] is None and text["hopf"] is None and text["simulation"] is None
    cells = table_rows(text["scaling"])
    assert cells["workers write their regions"] == ["100 s", "52 s", "1.92×", "met", "yes"]
    assert cells["blocks written by the client"] == ["90 s", "75 s", "1.2×", "not met", "yes"]
    assert "0.10 / 0.20 / 0.30 when these rows began, unknown when they ended" in text["scaling"]
    assert "on m (2 cores);" in text["scaling"]
    record["cpu"] = bench._cpu("processor\t: 0\nmodel name\t: AMD EPYC \nflags\t\t: fpu avx2 fma avx512f\n\n"
                               "processor\t: 1\nmodel name\t: AMD EPYC\nflags\t\t: fpu avx2 fma avx512f\n")
    assert "on m (2 cores, AMD EPYC, AVX-512);" in bench.render_blocks(record)["scaling"]
    assert bench._cpu("flags : fpu avx2 fma\n") == "AVX2" and bench._cpu("") is None
    assert bench._cpu("model name\t:\nflags\t\t: fpu avx2\n", "znver3") == "znver3, AVX2"   # no model name
    assert bench._cpu("model name\t: AMD EPYC\nflags\t\t: fpu avx512f\n", "znver5") == "AMD EPYC, znver5, AVX-512"
    rows = bench.scaling_rows("fig12", {(1, True): 100.0, (2, True): 80.0, (1, False): 90.0, (2, False): 75.0},
                              False, 2)
    record["results"] = [{**r, "group": "scaling"} for r in rows]
    cells = table_rows(bench.render_blocks(record)["scaling"])
    assert cells["workers write their regions"] == ["100 s", "80 s", "1.25×", "not met", "NO"]


def test_a_bench_block_without_a_writer_is_refused_before_anything_is_measured(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(marked(["grid", "speed_of_light", "hopf"]))
    with pytest.raises(ValueError, match="speed_of_light"):
        bench.update_readme(readme, {"results": [], "groups": {}})
    with pytest.raises(SystemExit):
        bench.main(["--out", str(tmp_path / "r.json"), "--readme", str(readme)])   # the full default sizes
    assert "speed_of_light" in capsys.readouterr().err and not (tmp_path / "r.json").exists()
    assert readme.read_text() == marked(["grid", "speed_of_light", "hopf"])


def test_the_readme_marks_every_bench_block_once_and_each_has_a_writer():
    names = bench.readme_blocks(ROOT / "README.md")
    assert sorted(names) == sorted(bench.README_BLOCKS)


def test_the_interleaved_timer_runs_each_function_the_same_count_in_alternating_order():
    calls = []
    best = bench._best_times({"a": lambda: calls.append("a"), "b": lambda: calls.append("b"),
                              "c": lambda: calls.append("c")}, 4)
    assert calls == list("abccbaabccba") and set(best) == {"a", "b", "c"}
    assert all(0 <= t < 1 for t in best.values())
    with pytest.raises(ValueError, match="at least 1"):
        bench._best_times({"a": lambda: None}, 0)


def test_a_scaling_resolution_below_two_is_refused_before_anything_is_measured(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--only-scaling", "--scaling-resolution", "1", "--out", str(tmp_path / "r.json")])
    assert "--scaling-resolution must be at least 2, not 1" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


def test_the_lyapunov_row_times_the_tangent_lanes_against_the_per_row_loop_on_the_same_points():
    """--lyap-points (off by default): the lanes and the loop they replaced on the same Fig. 21 points, every
    output equal to the bit (agreement 1), the ratio that of the two rates."""
    (row,) = bench.run_lyapunov(3, repeats=1, horizon_tn=30.0)
    assert row["points"] == 3 and row["agreement"] == 1.0 and row["steps"] > 0
    assert row["ratio"] == pytest.approx(row["rate"] / row["baseline_rate"])
    p = bench.fig21_points(64 * 64)
    assert np.unique(np.stack([p.kp, p.ki]), axis=1).shape[1] == 64 * 64        # every grid point once


def test_the_hopf_goal_is_judged_with_the_results_curves_read():
    assert bench._goal_hopf({"ratio": 150.0, "ratio_built": 101.0}) == "yes"
    assert bench._goal_hopf({"ratio": 150.0, "ratio_built": 90.0}) == "no (yes without reading the curves)"
    assert bench._goal_hopf({"ratio": 95.0, "ratio_built": 60.0}) == "no"
    assert bench._goal_hopf({"ratio": 101.0}) == "yes"          # a record from before the curves-read rate
