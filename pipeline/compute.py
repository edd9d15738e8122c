"""Compute stage: the figure's sweep on dask, written block by block to zarr.

    python -m pipeline.compute figure=fig03 [overrides…]
    python -m pipeline.compute -m figure=fig03 params.vr=0.005,0.01,0.02

Reruns with the same content reuse the store; an interrupted run resumes.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from . import cli, run
from .config import register
from .spec import resolve
from .store import DamagedStore

register()


@hydra.main(config_path=None, config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    try:
        run.compute(resolve(cfg))
    except DamagedStore as exc:       # written, but it does not read back as written
        cli.fail(str(exc), cli.EXIT_DAMAGED_STORE)


def entry() -> None:
    """``fistage-compute``: the console script."""
    cli.run(main)


if __name__ == "__main__":
    entry()
