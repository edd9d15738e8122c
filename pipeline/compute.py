"""Compute stage: the figure's sweep on dask, written block by block to zarr.

    python -m pipeline.compute figure=fig03 [overrides…]
    python -m pipeline.compute -m figure=fig03 params.vr=0.005,0.01,0.02

Reruns with the same content reuse the store; an interrupted run resumes.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from . import cli, run
from .analyses.base import OptionError
from .config import register
from .spec import ConfigError, resolve

register()


@hydra.main(config_path=None, config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    try:
        run.compute(resolve(cfg))
    except (ConfigError, OptionError) as exc:       # e.g. data the identification cannot fit: one line, exit 2
        cli.fail(str(exc))


def entry() -> None:
    """``fistage-compute``: the console script."""
    cli.run(main)


if __name__ == "__main__":
    entry()
