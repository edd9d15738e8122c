"""Temporary: the old code path, for writing the golden datasets before the restructuring."""
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from . import cli
from .compute import compute
from .config import register
from .store import open_complete


def run(figure, overrides):
    overrides = [f"figure={figure}", *overrides]
    register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=cli.CONF_DIR, version_base=None):
        cfg = compose(config_name="config", overrides=overrides)
    return open_complete(compute(cfg, overrides[1:]))


def panels(result):
    return result
