"""Where the configs live, and composing one from overrides (Hydra's compose API).

The configs are ``conf/`` of the project; ``FISTAGE_CONF`` points elsewhere
(an installed package run outside its checkout). Composing works both inside
a running Hydra app (whose config directory is this one) and outside it.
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


def conf_dir() -> Path:
    path = Path(os.environ.get(ENV) or Path(__file__).resolve().parent.parent / "conf")
    if not (path / "config.yaml").is_file():
        raise ConfDirError(f"no configs at {path} (config.yaml missing); set {ENV}=/path/to/fistage/conf")
    return path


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
