"""The measured numbers README.md quotes are written by ``make report`` from the stores (pipeline/readme.py)."""

import re
from pathlib import Path

import numpy as np
import pytest

from pipeline import claims, readme
from pipeline import dataset as D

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


def test_a_table_in_a_block_is_kept_and_the_rest_wrapped(tmp_path, monkeypatch):
    body = "a " * 60 + "\n\n| x | y |\n|---|---|\n| " + "1 " * 50 + "|\n\nb " + "c " * 60
    monkeypatch.setitem(readme.BLOCKS, "robust", ((), lambda stores: body))
    path = tmp_path / "README.md"
    path.write_text("<!-- report: robust -->old<!-- /report: robust -->", encoding="utf-8")
    readme.update(path, {})
    lines = path.read_text(encoding="utf-8").splitlines()
    table = [ln for ln in lines if ln.startswith("|")]
    assert table == ["| x | y |", "|---|---|", "| " + "1 " * 50 + "|"]               # as written, however long
    assert all(len(ln) <= 80 for ln in lines if not ln.startswith("|")) and "" in lines


def test_the_identification_block_quotes_the_fits_and_follows_a_changed_estimate(figure):
    stores = {"fig18": figure("fig18"), "fig19": figure("fig19")}
    text = readme.render(stores)["identification"]
    ss = stores["fig18"]["steady_state"]
    names = [str(n) for n in ss.parameter.values]
    off = abs(float(ss.estimate[names.index("vs")]) / float(ss.prior[names.index("vs")]) - 1)
    assert f"vs {100 * off:.2g} %" in text and "every Table 1 value lies inside its 95 % interval" in text
    frf = stores["fig19"]["frf"].copy(deep=True).load()
    frf["estimate"].values[0] = 1.5 * frf.prior.values[0]                # σ0 50 % off, its true value outside
    frf["ci_high"].values[0] = 1.6 * frf.prior.values[0]
    frf["ci_low"].values[0] = 1.4 * frf.prior.values[0]
    moved = readme.render({**stores, "fig19": {**stores["fig19"], "frf": frf}})["identification"]
    assert f"{frf.parameter.values[0]} 50 %" in moved and "the largest 50 %" in moved
    assert f"{frf.parameter.values[0]} outside its 95 % interval" in moved


def test_the_orbit_block_quotes_the_counts_and_follows_a_changed_exponent(figure):
    stores = {"fig23": figure("fig23"), "fig24": figure("fig24")}
    text = readme.render(stores)["orbit"]
    ki, counts, lam, _ = claims._orbit(stores)
    assert f"{len(ki)} values of k_i" in text
    first = claims.period_runs(stores)[0]
    assert f"{first[0]} from {first[1]:.4g}" in text                       # the claims' counting, first run
    lyap = stores["fig24"]["lyapunov"].copy(deep=True).load()
    lyap["lyapunov_n"].values[0, 2] = 0.5                                  # a chaotic value at the third k_i
    moved = readme.render({**stores, "fig24": {**stores["fig24"], "lyapunov": lyap}})["orbit"]
    assert "λ_max/ω_n up to 0.5" in moved and moved != text
    assert f"chaos (λ_max/ω_n > 0.01) from {ki[2]:.4g}" in moved or f"at {ki[2]:.4g} alone" in moved
    # two period doublings of branch (a) a grid step apart and inside the diagram: both judged, the claim's number
    a = stores["fig23"]["a"].copy(deep=True).load()
    pds = [i for i, k in enumerate(a.special_kind.values) if str(k) == "period_doubling"]
    a["special_ki"].values[pds[-1]] = 0.5 * (ki[-3] + ki[-2])
    edited = {**stores, "fig23": {**stores["fig23"], "a": a}}
    worst, judged = claims.doublings_off_splits(claims.cascade_doublings(edited), ki, counts, lam)
    assert len(judged) >= 1 and f"lie at most {worst:.2g} grid steps" in readme.render(edited)["orbit"]


def test_the_atlas_block_quotes_the_shares_and_follows_a_changed_flag(figure):
    stores = {"fig26": figure("fig26"), "fig09": figure("fig09")}
    text = readme.render(stores)["atlas"]
    st = stores["fig26"]["main"].stable.sel(system="beta")
    assert f"{100 * float(st.mean()):.3g} % of the {st.size:.3g} designs are stable" in text
    kd = st.mean([d for d in st.dims if d != "kd"]).values
    assert f"k_d from {100 * kd[0]:.3g} % at" in text
    ratio = claims.atlas_kd_rises_then_falls(stores).evidence
    assert f"the largest k_d is {ratio:.2g} of its peak" in text
    ds = stores["fig26"]["main"].copy(deep=True).load()
    ds["stable"].values[...] = False
    ds["stable"].values[..., 0] = True                                     # stable only at the smallest k_d
    moved = readme.render({**stores, "fig26": {"main": ds}})["atlas"]
    assert f"{100 / st.sizes['kd']:.3g} % of the" in moved and "k_d from 100 % at" in moved


def test_the_robust_block_is_a_table_of_the_shares_and_follows_a_changed_verdict(figure):
    stores = {"fig27": figure("fig27")}
    text = readme.render(stores)["robust"]
    sub = stores["fig27"]["pd_beta"].sel(system="beta")
    row = (f"| β, PD (`pd_beta`) | k_p–k_d | {sub.sizes['kp']} × {sub.sizes['kd']} | "
           f"{100 * float(sub.stable.mean()):.3g} % | {100 * float(sub.stable_robust.mean()):.3g} % |")
    assert row in text.splitlines()
    total = int(text.split(" of the ")[-1].split(" grid points")[0])       # stable nominally, not robustly
    assert total == sum(int((d.stable & ~d.stable_robust).sum()) for d in stores["fig27"].values())
    ds = stores["fig27"]["pd_beta"].copy(deep=True).load()
    ds["stable_robust"].values[...] = False                                # no gain robustly stable
    moved = readme.render({"fig27": {**stores["fig27"], "pd_beta": ds}})["robust"]
    assert row.rsplit("|", 2)[0] + "| 0 % |" in moved.splitlines()
    assert f"of the {total + int(sub.stable_robust.sum())} grid points" in moved


def test_the_pareto_block_quotes_each_front_and_follows_a_changed_margin(figure):
    stores = {"fig28": figure("fig28")}
    text = readme.render(stores)["pareto"]
    ds = stores["fig28"]["pareto"].copy(deep=True).load()
    for front in ds.front.values:
        assert f"(`{front}`): {float(ds.margin_worst.sel(front=front).min()):.4g} 1/s at" in text
    ds["margin_worst"].loc[{"front": "beta"}] = ds.margin_worst.sel(front="beta") - 100.0
    moved = readme.render({"fig28": {"pareto": ds}})["pareto"]
    assert f"(`beta`): {float(ds.margin_worst.sel(front='beta').min()):.4g} 1/s at" in moved and moved != text


def test_the_cascade_block_quotes_the_trivial_multiplier_and_follows_a_changed_one(figure):
    stores = {"fig23": figure("fig23")}
    text = readme.render(stores)["cascade"]
    smooth = max(float(ds.trivial_error.values[~ds.sticking.values].max()) for ds in stores["fig23"].values()
                 if ds.attrs.get(D.ROLE) == "cycles" and (~ds.sticking.values).any())
    assert f"the trivial multiplier is 1 within {smooth:.2g} before sticking" in text
    a = stores["fig23"]["a"].copy(deep=True).load()
    a["trivial_error"].values[int(np.flatnonzero(~a.sticking.values)[0])] = 0.125    # a smooth point far off
    moved = readme.render({"fig23": {**stores["fig23"], "a": a}})["cascade"]
    assert "the trivial multiplier is 1 within 0.12 before sticking" in moved


def test_a_block_is_never_wrapped_between_a_number_and_its_unit():
    for k in range(40):                       # the number at every position of a line
        text = readme._fill("a " * k + "52.9 % and 8.09 1/s and 11.8 mm/s " + "b " * 60)
        assert all(u in text for u in ("52.9 %", "8.09 1/s", "11.8 mm/s")), text
        assert all(len(ln) <= 80 for ln in text.splitlines())
