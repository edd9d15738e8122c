"""The restructured pipeline stores exactly the numbers the code before it stored.

The golden files (tests/golden/*.npz) were written by tests/golden/make_golden.py
from the code before the restructuring of issue 9 (commit 28f60be): tiny sweeps of
every kind of analysis. Each is recomputed here and every stored variable and
coordinate compared: equal to the last bit (NaN where NaN), same shape. Left out:
bookkeeping and case labels (make_golden.BOOKKEEPING), which are not results.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import make_golden  # noqa: E402

GOLDEN = Path(__file__).parent / "golden"


@pytest.mark.parametrize("name", list(make_golden.CASES))
def test_every_stored_number_equals_the_golden_dataset_from_before_the_restructuring(name, tmp_path):
    stored = make_golden.science(make_golden.compute_case(name, tmp_path))
    with np.load(GOLDEN / f"{name}.npz") as f:
        golden = {k.replace("__", "/"): f[k] for k in f.files if k.split("__")[-1] not in make_golden.BOOKKEEPING}
    missing = sorted(set(golden) - set(stored))
    assert not missing, f"no longer stored: {missing}"
    for key, want in golden.items():
        got = stored[key]
        assert got.shape == want.shape, (key, got.shape, want.shape)
        if want.dtype.kind in "fc":
            np.testing.assert_array_equal(got, want, err_msg=key)     # NaN-equal, bit for bit otherwise
        else:
            assert np.array_equal(got.astype(want.dtype), want), key
