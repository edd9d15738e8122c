import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

# Under pytest-xdist both workers, and every process they start, share numba's cache beside the sources:
# fistage.compilelock has each kernel compiled by one process while any other that needs it waits and loads it.
from fistage.params import Params  # noqa: E402


@pytest.fixture
def defaults():
    return Params()


RESOLUTION = {"fig08": 161, "fig12": 12, "fig21": 6, "fig24": 8, "fig25": 4, "fig26": 5, "fig27": 8}
#: A lighter worst-case search over the uncertainty set (fewer samples, corners, velocities and steps) for the
#: coarse robust-design figures; the searches the tests hold to dense sampling are in tests/test_robust.py
SEARCH = ("+uncertainty.search.samples=16", "+uncertainty.search.max_corners=16", "+uncertainty.search.vr_grid=3",
          "+uncertainty.search.vr_scan=9", "+uncertainty.search.iterations=6", "+uncertainty.search.starts=2")
#: Extra overrides that keep a figure's test computation short.
QUICK = {"fig12": ("+figure.solver.max_horizon_tn=3000",),    # runs to their end state, within t_n 300–3000
         "fig20": ("figure.solver.horizon_tn=3000", "figure.solver.samples=300001"),
         # branch (a) just past the onset of sticking and its first period doubling, (b) a short way from its Hopf point
         "fig23": ("figure.panels.a.continuation.stop=1.81e6", "figure.panels.a.continuation.doublings=0",
                   "figure.panels.b.continuation.stop=120", "figure.continuation.max_points=30",
                   "figure.continuation.samples=400"),
         "fig24": ("figure.solver.horizon_tn=800", "figure.solver.samples=40001",
                   "figure.solver.lyapunov_transient_tn=300"),
         "fig25": ("figure.solver.horizon_tn=2000", "figure.solver.tail_samples=1000"),
         "fig27": SEARCH,
         "fig28": (*SEARCH, "figure.options.pareto.points=3", "+figure.options.pareto.samples=6",
                   "+figure.options.pareto.iterations=2", "+figure.options.pareto.maxiter=3",
                   "+figure.options.pareto.popsize=4")}


@pytest.fixture(scope="session")
def figure(tmp_path_factory):
    """A figure's stored panels, computed from its own config on a coarse grid (cached per session, handed out as
    copies)."""
    from pipeline import api

    # under pytest-xdist (make test: two workers) the workers share one outputs folder: a figure one worker
    # computed is a cached store for the other, and one being computed is waited for (the store lock)
    shared = tmp_path_factory.getbasetemp()
    out = shared.parent / "figures" if os.environ.get("PYTEST_XDIST_WORKER") else shared / "figures"
    out.mkdir(exist_ok=True)
    cache = {}

    def get(name, *extra):
        key = (name, extra)
        if key not in cache:
            overrides = [f"paths.outputs={out}", "cluster=threads", f"figure.resolution={RESOLUTION.get(name, 41)}",
                         f"identification.write_params={out / 'identified.yaml'}", *QUICK.get(name, ()), *extra]
            cache[key] = api.panels(api.run(name, overrides))
        # a copy per call: a test that edits a store in memory (``ds.load()`` returns the cached object itself)
        # must not change what the next test of this process reads
        return {panel: ds.copy(deep=True) for panel, ds in cache[key].items()}

    return get


@pytest.fixture(scope="session")
def view():
    """A figure's view (titles, marks, plot kind) from its shipped config."""
    from pipeline import api

    return lambda name: api.resolve(name).view
