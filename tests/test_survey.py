"""``pipeline.survey`` and the override that runs a paper figure as a Hopf continuation: a family figure
(Fig. 4, two v_r members, Fig. 22's zoomed box) computed, drawn one subplot per member and surveyed."""

import json

import numpy as np
import pytest
from PIL import Image

from fistage import hopf, stability, systems
from pipeline import api, plot, plots, survey
from pipeline import dataset as D
from pipeline.grid import point_params
from pipeline.spec import ConfigError

VRS = (0.005, 0.02)
#: Fig. 4 at two reference velocities, in the zoomed box of Fig. 22's bottom row, on a tiny seed grid
SMALL = [f"figure.axes.vr.points=[{VRS[0]},{VRS[1]}]", "figure.axes.kp.start=1e4", "figure.axes.kp.stop=2e5",
         "figure.axes.kd.start=20", "figure.axes.kd.stop=2e3", "cluster=threads"]


@pytest.fixture(scope="module")
def surveyed(tmp_path_factory):
    out = tmp_path_factory.mktemp("survey")
    extra = [f"paths.outputs={out}", *SMALL]
    code = survey.main(["fig04", "--resolution", "21", *extra])
    overrides = survey.overrides("fig04", 21, extra)
    return code, out, overrides


def test_a_family_figure_runs_as_a_hopf_continuation_and_draws_a_subplot_per_member(surveyed):
    code, out, overrides = surveyed
    assert code == 0
    assert overrides[:3] == ["figure.analysis=hopf", "figure.plot=hopf", "figure.isolated=false"]
    resolved = api.resolve("fig04", overrides)
    ds = api.panels(api.open("fig04", overrides))["main"]          # the survey's store, reused
    assert D.families(ds) == ["vr"] and ds.sizes["vr"] == len(VRS)
    png = plot.plot(resolved)
    assert png.exists() and png.parent == out / "figures"
    with Image.open(png) as im:                         # two rows (members) of two systems: about square
        assert 0.7 < im.size[1] / im.size[0] < 1.6


def test_the_plot_has_one_titled_subplot_per_system_and_member(surveyed):
    _, _, overrides = surveyed
    resolved = api.resolve("fig04", overrides)
    panels = api.panels(api.open("fig04", overrides))
    fig = plots.draw(resolved.view, panels)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert len(titles) == 2 * len(VRS)
    for vr in VRS:
        assert sum(f"= {1e3 * vr:.3g} mm/s" in t for t in titles) == 2
    assert "$v_r$ =" not in fig.get_suptitle()          # v_r is a family here: no single value in the title


def test_the_survey_finds_the_generalized_hopf_points_of_the_subcritical_stretch(surveyed):
    _, out, overrides = surveyed
    data = json.loads((out / "survey" / "hopf.json").read_text())
    assert data["failed"] == [] and len(data["planes"]) == 2 * len(VRS)
    ds = api.panels(api.open("fig04", overrides))["main"]
    s = survey.table("fig04", {"main": ds})
    assert [survey.asdict(p) for p in s.special] == data["special"]
    gh = [p for p in s.special if p.kind == "generalized_hopf" and p.on_boundary and p.member == {"vr": VRS[1]}]
    assert gh, s.special
    beta = systems.get("beta")
    for p in gh:
        i = VRS.index(p.member["vr"])
        sub = ds.sel(system="beta").isel(vr=i)
        q = point_params({**D.params(ds).as_dict(), "vr": p.member["vr"], p.x_name: p.x, p.y_name: p.y})
        lam = stability.eigenvalues(beta, q, pid=False)
        pair = lam[np.argmin(np.abs(lam - 1j * p.omega))]
        assert abs(pair.real) < 1e-6 * p.omega and abs(pair.imag - p.omega) < 1e-6 * p.omega
        # every other eigenvalue in the open left half-plane: on the stability boundary
        assert np.sort(lam.real)[-3] < 0
        # l1 vanishes there (the normal-form formula, not the continuation's compiled one) and changes sign
        l1 = float(hopf.first_lyapunov(beta, q, p.omega, pid=False))
        hx, hl = sub.hopf_x.values, sub.hopf_l1.values
        onb = sub.hopf_on_boundary.values & np.isfinite(hl)
        scale = np.nanmax(np.abs(hl[onb]))
        assert abs(l1) < 1e-6 * scale
        left = hl[onb & (hx < p.x)][np.argmax(hx[onb & (hx < p.x)])]
        right = hl[onb & (hx > p.x)][np.argmin(hx[onb & (hx > p.x)])]
        assert left * right < 0
    # the subcritical stretch of the v_r = 20 mm/s boundary ends at one of them
    stretches = [t for t in s.stretches if t.member == {"vr": VRS[1]}]
    assert any("generalized_hopf" in t.ends and any(np.isclose(p.x, (t.x_min, t.x_max)).any() for p in gh)
               for t in stretches)
    assert all(t.l1_max > 0 for t in s.stretches)


def test_an_isolated_figure_is_refused_by_name_and_the_survey_turns_it_off():
    with pytest.raises(ConfigError, match=r"^figure\.isolated: .*figure\.isolated=false"):
        api.resolve("fig05", ["figure.analysis=hopf", "figure.plot=hopf"])
    assert api.resolve("fig05", survey.overrides("fig05", 21)).sweep.panels[0].analysis == "hopf"


def test_an_unknown_figure_is_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        survey.main(["fig99"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "fig99" in err and "fig04" in err
