"""The measured numbers README.md quotes are written by ``make report`` from the stores (pipeline/readme.py)."""

import re
from pathlib import Path

import pytest

from pipeline import dataset as D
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


def test_the_figure_blocks_quote_the_stores_and_follow_a_changed_value(figure):
    """Figs. 22, 23 and 25's blocks are written from the stores: each quotes a stored number, and a changed
    stored value changes the text (the blocks hold nothing typed)."""
    stores = {"fig22": figure("fig22"), "fig23": figure("fig23"), "fig25": figure("fig25")}
    text = readme.render(stores)
    assert all(text[name] for name in ("hopf", "cascade", "coexistence"))

    a = stores["fig23"]["a"]
    hopf_ki = float(a.special_ki.values[0])
    assert str(a.special_kind.values[0]) == "hopf" and f"hopf {hopf_ki:.4g}" in text["cascade"]
    moved = {**stores, "fig23": {**stores["fig23"], "a": a.assign(special_ki=a.special_ki * 1.5)}}
    assert f"hopf {1.5 * hopf_ki:.4g}" in readme.render(moved)["cascade"]

    co = {k: v.copy(deep=True).load() for k, v in stores["fig25"].items()}
    name = next(k for k, v in co.items() if v.attrs.get(D.ROLE) == "coexistence")
    n = int((co[name].coexist & co[name].linear_stable).sum())
    assert f"{n} linearly stable grid points" in text["coexistence"]
    stable = co[name].linear_stable.values
    co[name]["coexist"].values[...] = stable                      # every stable point now keeps another end state
    assert f"{int(stable.sum())} linearly stable grid points" in readme.render({**stores, "fig25": co})["coexistence"]

    kp_kd = stores["fig22"]["kp_kd"].copy(deep=True).load()
    on = kp_kd.hopf_on_boundary.values & (kp_kd.hopf_criticality.values != 0)
    assert f"of the {int(on.sum()) + _on_boundary(stores['fig22']['kp_ki'])} Hopf points" in text["hopf"]
    kp_kd["hopf_criticality"].values[on] = 1                      # the boundary made subcritical
    flipped = readme.render({**stores, "fig22": {**stores["fig22"], "kp_kd": kp_kd}})["hopf"]
    assert flipped != text["hopf"]
    # the edits were made on copies: the session's stores, which later tests read, are as computed
    assert readme.render({"fig22": figure("fig22"), "fig23": figure("fig23"), "fig25": figure("fig25")}) == text


def _on_boundary(ds) -> int:
    return int((ds.hopf_on_boundary.values & (ds.hopf_criticality.values != 0)).sum())
