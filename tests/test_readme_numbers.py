"""The measured numbers README.md quotes are written by ``make report`` from the stores (pipeline/readme.py)."""

import re
from pathlib import Path

import pytest

from pipeline import readme

README = Path(__file__).resolve().parent.parent / "README.md"
MARK = re.compile(r"<!-- report: ([a-z0-9_]+) -->")


def test_every_marked_block_of_the_readme_has_a_writer_and_every_writer_a_block():
    assert sorted(MARK.findall(README.read_text(encoding="utf-8"))) == sorted(readme.BLOCKS)


def test_the_blocks_are_rewritten_from_the_stores_and_left_alone_without_them(figure, tmp_path):
    stores = {"fig20": figure("fig20"), "fig29": figure("fig29")}
    text = "a\n<!-- report: lyapunov -->stale 8.8 1/s<!-- /report: lyapunov -->.\nb <!-- report: eq35 -->old" \
           "<!-- /report: eq35 -->\n"
    path = tmp_path / "README.md"
    path.write_text(text, encoding="utf-8")
    new = readme.update(path, stores)
    out = path.read_text(encoding="utf-8")
    assert "stale" not in out and "old" not in out
    lam = float(stores["fig20"]["lyapunov"].sel(system="beta").isel(case=0).lyapunov)
    assert f"λ_max = {lam:.3g} ±" in new["lyapunov"] and f"{lam:.3g}" in out
    assert f"{float(stores['fig29']['eq35'].kd_limit.sel(system='alpha')):.6g}" in out
    readme.update(path, stores)
    assert path.read_text(encoding="utf-8") == out                     # regenerating again changes nothing
    path.write_text(text, encoding="utf-8")
    assert readme.update(path, {"fig29": stores["fig29"]})["lyapunov"] is None
    assert "stale 8.8 1/s" in path.read_text(encoding="utf-8")           # its store missing: left as it was


def test_a_marked_block_without_a_writer_is_refused(tmp_path):
    path = tmp_path / "README.md"
    path.write_text("<!-- report: moon -->1<!-- /report: moon -->", encoding="utf-8")
    with pytest.raises(ValueError, match="moon"):
        readme.update(path, {})
