"""Plot stage: draw a figure from its stored dataset — never computes.

    python -m pipeline.plot figure=fig03 [overrides…]

The overrides select the same store the compute stage wrote.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from . import cli, plots
from .config import config_hash, figure_path, register, store_path
from .store import StoreError, open_complete


def plot(cfg: DictConfig, overrides: list[str]) -> Path:
    path = store_path(cfg, overrides)
    try:
        panels = open_complete(path)
    except StoreError as exc:
        cli.fail(str(exc))
    expected = _expected_hash(cfg)
    found = next(iter(panels.values())).attrs.get("config_hash")
    if found != expected:
        cli.fail(f"{path}: made by another config or code version (hash {found}, expected {expected}); "
                 "run the compute stage first")
    out = figure_path(cfg, overrides)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plots.draw(cfg.figure.plot, panels)
    plots.save(fig, out)
    print(f"{cfg.figure.name}: wrote {out} and {out.with_suffix('.pdf')}", flush=True)
    return out


def _expected_hash(cfg: DictConfig) -> str:
    if cfg.figure.analysis == "identification":
        from .identify import digest

        return digest(cfg, config_hash(cfg))
    return config_hash(cfg)


register()


@hydra.main(config_path="../conf", config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    plot(cfg, cli.task_overrides())


if __name__ == "__main__":
    cli.run(main)
