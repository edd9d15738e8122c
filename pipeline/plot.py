"""Plot stage: draw a figure from its stored dataset — never computes.

    python -m pipeline.plot figure=fig03 [overrides…]

The overrides select the same store the compute stage wrote; titles, captions,
colours and marks come from the config as it is now, so editing them redraws
without recomputing. A store whose data do not read back as written is refused
in one line naming it and what is damaged, with exit status 3 (the compute
stage repairs it).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from . import cli, identity, plots
from . import dataset as D
from .config import register
from .spec import Resolved, resolve
from .store import DamagedStore, StoreError, open_complete


def plot(resolved: Resolved) -> Path:
    path = identity.store_path(resolved)
    try:
        panels = open_complete(path)        # every block, derived result and coordinate checked
    except DamagedStore as exc:
        cli.fail(str(exc), cli.EXIT_DAMAGED_STORE)
    except StoreError as exc:
        cli.fail(str(exc))
    expected = identity.digest(resolved.sweep)
    found = next(iter(panels.values())).attrs.get(D.HASH)
    if found != expected:
        cli.fail(f"{path}: made by another config or code version (hash {found}, expected {expected}); "
                 "run the compute stage first")
    out = identity.figure_path(resolved)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plots.draw(resolved.view, panels)
    plots.save(fig, out)
    print(f"{resolved.sweep.figure}: wrote {out} and {out.with_suffix('.pdf')}", flush=True)
    return out


register()


@hydra.main(config_path=None, config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    with cli.guarded():
        plot(resolve(cfg))


def entry() -> None:
    """``fistage-plot``: the console script."""
    cli.run(main)


if __name__ == "__main__":
    entry()
