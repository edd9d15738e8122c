import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from fistage.params import Params  # noqa: E402


@pytest.fixture
def defaults():
    return Params()


RESOLUTION = {"fig08": 161, "fig12": 12, "fig21": 6}
#: Extra overrides that keep a figure's test computation short.
QUICK = {"fig20": ("figure.solver.horizon_tn=3000", "figure.solver.samples=300001")}


@pytest.fixture(scope="session")
def figure(tmp_path_factory):
    """A figure's stored panels, computed from its own config on a coarse grid (cached per session)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline import cli
    from pipeline.compute import compute
    from pipeline.config import register
    from pipeline.store import open_complete

    out = tmp_path_factory.mktemp("outputs")
    cache = {}

    def get(name, *extra):
        key = (name, extra)
        if key not in cache:
            overrides = [f"figure={name}", f"paths.outputs={out}", "cluster=threads",
                         f"figure.resolution={RESOLUTION.get(name, 41)}",
                         f"identification.write_params={out / 'identified.yaml'}", *QUICK.get(name, ()), *extra]
            register()
            GlobalHydra.instance().clear()
            with initialize_config_dir(config_dir=cli.CONF_DIR, version_base=None):
                cfg = compose(config_name="config", overrides=overrides)
            cache[key] = open_complete(compute(cfg, overrides[1:]))
        return cache[key]

    return get
