"""The reproduction report: verdicts follow the stored data; the page renders in a real browser."""

import shutil
import subprocess
import tempfile

import numpy as np
import pytest
import xarray as xr

from pipeline import claims, report


def pd_store(alpha_share: float, beta_share: float, n: int = 100) -> dict:
    """A fig03-like dataset: stable flags with given shares for α and β."""
    flags = np.zeros((2, n), bool)
    flags[0, : int(alpha_share * n)] = True
    flags[1, : int(beta_share * n)] = True
    ds = xr.Dataset({"stable": (("system", "kp"), flags)},
                    coords={"system": ["alpha", "beta"], "kp": np.logspace(3, 7, n)},
                    attrs={"config": "figure: {name: fig03}"})
    return {"fig03": {"main": ds}}


def mass_store(amplitudes) -> dict:
    """A fig14-like panel: the four mass scalings of the caption, cases indexed by υt and υb."""
    ds = xr.Dataset({"amp_deps": (("system", "case"), np.array([amplitudes]))},
                    coords={"system": ["beta"], "case": np.arange(4), "ub": ("case", [2.0, 1.0, 0.5, 1.0]),
                            "ut": ("case", [1.0, 2.0, 1.0, 0.5])},
                    attrs={"case_varies": "ub ut"})
    return {"fig14": {"masses": ds}}


def test_the_fi_shrinks_pd_verdict_follows_the_data():
    holds = claims.fi_shrinks_pd(pd_store(0.6, 0.1))
    assert holds.holds and holds.evidence == pytest.approx(0.1 / 0.6)
    flipped = claims.fi_shrinks_pd(pd_store(0.1, 0.6))
    assert not flipped.holds and flipped.evidence == pytest.approx(6.0)


def test_the_only_ut_half_verdict_follows_the_data():
    assert claims.fig14_only_ut_half(mass_store([4e-3, 5e-3, 2e-3, 1e-7])).holds
    assert not claims.fig14_only_ut_half(mass_store([4e-3, 1e-7, 2e-3, 1e-7])).holds   # two settle
    assert not claims.fig14_only_ut_half(mass_store([4e-3, 5e-3, 2e-3, 3e-3])).holds   # none settles


def test_the_page_lists_every_claim_with_its_verdict_and_marks_missing_data(tmp_path):
    page = report.render(pd_store(0.6, 0.1), tmp_path)
    assert page.count("class='pass verdict'") == 1
    assert page.count("n/a") == len(claims.CLAIMS) - 1
    assert "Region of stable PD gain" in page                 # the caption, from fig03's config
    assert "not evaluated: no dataset for fig05" in page
    assert f"1 of {len(claims.CLAIMS)} claims hold" in page
    assert "<td class='num threshold'>&lt; 1</td>" in page    # the evidence with the threshold it is held to
    flipped = report.render(pd_store(0.1, 0.6), tmp_path)
    assert flipped.count("class='fail verdict'") == 1 and f"0 of {len(claims.CLAIMS)} claims hold" in flipped


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def test_the_report_renders_in_headless_chromium(tmp_path):
    assert CHROMIUM is not None, "no headless browser: apt-get install chromium (.ci/run installs it)"
    out = tmp_path / "report"
    out.mkdir()
    page = out / "index.html"
    page.write_text(report.render(pd_store(0.6, 0.1), tmp_path), encoding="utf-8")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tempfile.mkdtemp()}"]
    dom = subprocess.run([CHROMIUM, *flags, "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120).stdout
    assert '<table id="claims">' in dom and dom.count("<tr>") == len(claims.CLAIMS) + 1
    assert f"1 of {len(claims.CLAIMS)} claims hold" in dom
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, *flags, f"--screenshot={shot}", "--window-size=1200,900", page.as_uri()],
                   capture_output=True, timeout=120)
    assert shot.exists() and shot.stat().st_size > 10_000


def test_a_store_made_by_another_config_is_left_out_of_the_report(tmp_path):
    from pipeline import dataset
    from pipeline.store import write_whole

    ds = pd_store(0.6, 0.1)["fig03"]["main"]
    write_whole(tmp_path / "data" / "fig03.zarr", {"main": ds}, {dataset.HASH: "not-the-current-one"})
    stores, left_out = report.load_stores(tmp_path)
    assert stores == {} and left_out == {"fig03": "made by another config or code version"}


def test_a_continued_period_doubling_must_sit_where_the_orbit_diagram_splits():
    ki = np.geomspace(1e6, 1e7, 401)
    counts = np.where(ki < 5.57e6, 1, np.where(ki < 6.40e6, 2, 4))
    lam = np.where(ki < 6.6e6, 0.0, 0.05)
    worst, judged = claims.doublings_off_splits([5.575e6, 6.405e6], ki, counts, lam)
    assert judged == [5.575e6, 6.405e6] and worst <= 1.0
    shifted, _ = claims.doublings_off_splits([5.575e6 * 1.03, 6.405e6], ki, counts, lam)   # ≈ 5 grid steps off
    assert shifted > 4
    # a doubling past the onset of chaos, or closer than a grid step to another, is not judged
    _, judged = claims.doublings_off_splits([1.8027e6, 1.8044e6, 7e6], ki, counts, lam)
    assert judged == []


def test_coexistence_beside_a_supercritical_boundary_fails_the_subcritical_claim():
    curve = np.geomspace(6e4, 1.2e5, 50)
    crit = np.where((curve > 7.0e4) & (curve < 8.8e4), 1, -1)
    share, n = claims.coexistence_on_subcritical([7.5e4, 8.0e4], curve, crit)
    assert (share, n) == (1.0, 2)
    share, _ = claims.coexistence_on_subcritical([7.5e4, 1.1e5], curve, crit)     # one beside the blue stretch
    assert share == 0.5
