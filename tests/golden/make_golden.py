"""Write the golden datasets: tiny sweeps of every kind of analysis, as computed by the code at hand.

    .venv/bin/python tests/golden/make_golden.py

The restructuring of the pipeline (issue 9) was held to the files this wrote
from the code before it (commit 28f60be); ``tests/test_golden.py`` recomputes
the same sweeps and asserts every stored number is equal. Rerun this only for
a deliberate change of results, and say so in the commit.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

#: name → (figure, overrides): one tiny sweep per kind of analysis.
CASES = {
    "linear": ("fig03", ["figure.axes.kp.num=9", "figure.axes.kd.num=7", "figure.chunk_points=20"]),
    "linear_isolated": ("fig05", ["figure.resolution=7"]),
    "family": ("fig04", ["figure.resolution=9"]),
    "locus": ("fig08", ["figure.resolution=21"]),
    "map": ("fig12", ["figure.resolution=4"]),
    "trajectories": ("fig13", ["figure.solver.samples=301"]),
    "lyapunov": ("fig21", ["figure.resolution=3", "figure.solver.horizon_tn=300",
                           "+figure.solver.lyapunov_transient_tn=100"]),
    "poincare": ("fig20", ["figure.solver.horizon_tn=800", "figure.solver.samples=80001",
                           "+figure.solver.poincare_points=50"]),
    "identification": ("fig18", []),
    # added later (2026-12-25): written by the code of 2f53556, and equal to the bit to what 9527b65 (before
    # the Hopf kernels lost their reference counting) computes for it
    "hopf": ("fig22", ["figure.resolution=21"]),
}

#: Not results, left out of the comparison: bookkeeping (now in the ``_progress`` group) and the
#: labels of trajectory cases (presentation: they moved to the config's view, issue 9 item 2).
BOOKKEEPING = {"completed", "case_label"}


def science(panels) -> dict[str, np.ndarray]:
    """Every data variable and coordinate of every panel, as plain arrays keyed ``panel/name``."""
    out = {}
    for pname, ds in panels.items():
        for name in list(ds.data_vars) + list(ds.coords):
            if name in BOOKKEEPING:
                continue
            out[f"{pname}/{name}"] = np.asarray(ds[name].values)
    return out


def compute_case(name: str, outputs: Path) -> dict:
    """The case's stored panels as written (panel name → dataset, read with xarray alone)."""
    import xarray as xr
    import zarr

    from pipeline import api
    from pipeline import dataset as D

    figure, overrides = CASES[name]
    overrides = [*overrides, f"paths.outputs={outputs}", "cluster=threads",
                 f"identification.write_params={outputs / 'identified.yaml'}"]
    api.run(figure, overrides)
    path = api.path(figure, overrides)
    names = D.panel_names(zarr.open_group(str(path), mode="r").attrs)
    return {p: xr.open_zarr(str(path), group=D.group_name(p)) for p in names}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in CASES:
            panels = compute_case(name, Path(tmp))
            arrays = science(panels)
            np.savez_compressed(HERE / f"{name}.npz", **{k.replace("/", "__"): v for k, v in arrays.items()})
            print(name, len(arrays), "arrays")
    (HERE / "cases.json").write_text(json.dumps(CASES, indent=1) + "\n")


if __name__ == "__main__":
    main()
