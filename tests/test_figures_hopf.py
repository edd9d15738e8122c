"""Fig. 22 (beyond the paper): Hopf curves by continuation over the linear region, computed from its own
config on a coarse grid, and the numbers its claims read."""

import numpy as np
import pytest

from fistage import hopf
from pipeline import api, claims
from pipeline.spec import ConfigError


def test_fig22_curves_pass_through_the_boundary_and_their_criticality_is_as_its_claims_say(figure):
    panels = figure("fig22")
    assert set(panels) == {"kp_kd", "kp_ki", "vr5", "vr20"}
    for name, ds in panels.items():
        d = ds.boundary_hopf_distance.values
        assert np.isfinite(d).sum() > 20 and np.nanmax(d) <= 1e-6, (name, np.nanmax(d))
        for system in ds.system.values:
            sub = ds.sel(system=system)
            onb = sub.hopf_on_boundary.values
            assert onb.sum() > 10 and np.all(sub.hopf_omega.values[onb] > 0)
            ends = sub.hopf_curve_end.values
            assert np.all(ends[ends >= 0] == hopf.ENDS.index("left_box"))
            crit = sub.hopf_criticality.values[onb]
            if name in ("kp_kd", "kp_ki"):
                assert np.all(crit == -1)                     # supercritical (l1 < 0) at v_r = 10 mm/s
            else:                                             # β, PD, v_r = 5 and 20 mm/s: both kinds
                assert (crit == 1).sum() >= 2 and (crit == -1).sum() > 10
                assert (sub.special_kind.values == hopf.KINDS.index("generalized_hopf")).sum() >= 1
    # β has a double Hopf point on both planes (the corner of its stable region), α none
    kinds = panels["kp_kd"].special_kind
    assert (kinds.sel(system="beta") == hopf.KINDS.index("double_hopf")).sum() == 1
    assert (kinds.sel(system="alpha") >= 0).sum() == 0
    stores = {"fig22": panels}
    for claim in claims.CLAIMS:
        if claim.figures == ("fig22",):
            assert claim.evaluate(stores).holds, claim.text


def test_fig22_continuation_settings_are_checked_by_name():
    with pytest.raises(ConfigError, match="figure.continuation.h_max"):
        api.resolve("fig22", ["+figure.continuation.h_max=0.9"])
    with pytest.raises(ConfigError, match="figure.continuation.step"):
        api.resolve("fig22", ["+figure.continuation.step=0.1"])
