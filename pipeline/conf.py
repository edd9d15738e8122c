"""Where the configs live, and composing one from overrides (Hydra's compose API).

The configs are ``conf/`` of the checkout; an installed package carries a copy
(``pipeline/shipped_conf``, package data); ``FISTAGE_CONF`` points anywhere
else. Composing works both inside a running Hydra app (whose config directory
is this one) and outside it.
"""

from __future__ import annotations

import os
from pathlib import Path

from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

from .config import register

ENV = "FISTAGE_CONF"


class ConfDirError(RuntimeError):
    """The config directory is missing; ``str()`` says where to point it."""


HERE = Path(__file__).resolve().parent


def conf_dir() -> Path:
    """``$FISTAGE_CONF``, else the checkout's ``conf/``, else the configs installed with the package."""
    if os.environ.get(ENV):
        candidates = [Path(os.environ[ENV])]
    else:
        candidates = [HERE.parent / "conf", HERE / "shipped_conf"]
    for path in candidates:
        if (path / "config.yaml").is_file():
            return path
    raise ConfDirError(f"no configs at {candidates[0]} (config.yaml missing); set {ENV}=/path/to/fistage/conf")


def figures() -> list[str]:
    """The shipped figure configs, by name."""
    return sorted(p.stem for p in (conf_dir() / "figure").glob("*.yaml"))


def compose(overrides: list[str]) -> DictConfig:
    """The config the overrides select, as the compute and plot stages would see it."""
    register()
    if GlobalHydra.instance().is_initialized():
        return hydra_compose(config_name="config", overrides=list(overrides))
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        try:
            return hydra_compose(config_name="config", overrides=list(overrides))
        finally:
            GlobalHydra.instance().clear()
