"""Results that cannot be silently wrong: a damaged store is found, refused, and repaired.

Faults are injected into a copy of a tiny fig03 store (and of a fig18 store, written whole). For
each, the plot stage first refuses the store in one line naming it and what is damaged, with exit
status 3; then the compute stage says what it found (never "cached"), recomputes only that — a
damaged block alone, a derived result from the grid it already has, a store it cannot read from
scratch after moving it aside — and the store equals an undamaged run's bit for bit.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zarr

from pipeline import api, claims, cli, identity, plot, report, stores
from pipeline import compute as compute_stage
from pipeline import dataset as D
from pipeline import run as run_stage
from pipeline.conf import compose
from pipeline.store import DamagedStore, Store, inspect, open_complete, verify

ROOT = Path(__file__).resolve().parent.parent
#: 9 × 7 points, 2 rows of kp per block: 5 blocks per system, a chunk file per block and variable.
TINY = ["cluster=threads", "figure.axes.kp.num=9", "figure.axes.kd.num=7", "figure.chunk_points=20"]
WHOLE = ["cluster=threads"]


def overrides(out: Path, figure: str) -> list[str]:
    extra = TINY if figure == "fig03" else [*WHOLE, f"identification.write_params={out / 'identified.yaml'}"]
    return [f"paths.outputs={out}", *extra]


def science(path: Path) -> dict[str, tuple]:
    """Every array of every science group, as zarr reads it: (dtype, shape, bytes)."""
    root = zarr.open_group(str(path), mode="r", use_consolidated=False)
    out = {}
    for panel in D.panel_names(root.attrs):
        group = root if D.group_name(panel) is None else root[D.group_name(panel)]
        for name in group.array_keys():
            a = np.asarray(group[name][...])
            out[f"{panel}/{name}"] = (a.dtype.str, a.shape, a.tobytes() if a.dtype.kind not in "OT" else a.tolist())
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Undamaged stores of fig03 and fig18 (computed once), and what they hold."""
    made = {}
    for figure in ("fig03", "fig18"):
        out = tmp_path_factory.mktemp(f"reference-{figure}")
        path = run_stage.compute(api.resolve(figure, overrides(out, figure)))
        made[figure] = (path, science(path))
    return made


def copy_of(reference, figure: str, out: Path) -> tuple[list[str], Path]:
    """The reference store of ``figure`` copied to where a run with ``paths.outputs=out`` looks for it."""
    source, _ = reference[figure]
    ov = overrides(out, figure)
    path = identity.store_path(api.resolve(figure, ov))
    shutil.copytree(source, path)
    return ov, path


def block_with_true(path: Path) -> tuple[int, int]:
    """A block (system, row block) of ``stable`` holding a True: deleting its chunk changes what it reads."""
    stable = np.asarray(zarr.open_group(str(path), mode="r")["stable"][...])
    for s in range(stable.shape[0]):
        for b in range(0, stable.shape[1], 2):
            if stable[s, b:b + 2].any() and not stable[s, b:b + 2].all():
                return s, b // 2
    raise AssertionError("no block with both stable and unstable points")


def chunk(path: Path, name: str, s: int, b: int) -> Path:
    return path / name / f"{s}.{b}.0"


def delete_margin_chunk(path):
    chunk(path, "margin", 0, 1).unlink()
    return "block main[alpha, rows 2:4 of kp] is damaged (checksum mismatch)", 1


def delete_stable_chunk(path):
    s, b = block_with_true(path)
    chunk(path, "stable", s, b).unlink()            # reads back all False: a fill value, not an error
    return f"block main[{['alpha', 'beta'][s]}, rows {2 * b}:{2 * b + 2} of kp] is damaged (checksum mismatch)", 1


def zero_fill_margin_chunk(path):
    f = chunk(path, "margin", 1, 3)
    f.write_bytes(bytes(f.stat().st_size))
    return "block main[beta, rows 6:8 of kp] is damaged (unreadable", 1


def truncate_stable_chunk(path):
    s, b = block_with_true(path)
    f = chunk(path, "stable", s, b)
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    return f"block main[{['alpha', 'beta'][s]}, rows {2 * b}:{2 * b + 2} of kp] is damaged", 1


def delete_boundary_chunk(path):
    (chunk_file,) = [p for p in (path / "boundary_x").iterdir() if not p.name.startswith(".")]
    chunk_file.unlink()
    return "boundary_x of main is damaged (checksum mismatch)", 0


def replace_by_a_file(path):
    shutil.rmtree(path)
    path.write_text("a file of mine, not a store\n")
    return "moved it aside to", 10


def dangling_symlink(path):
    shutil.rmtree(path)
    path.symlink_to(path.parent / "nowhere.zarr")
    return "moved it aside to", 10


def truncate_root_attrs(path):
    meta = path / ".zattrs"
    meta.write_text(meta.read_text()[:40])
    return "moved it aside to", 10


def truncate_root_group(path):
    meta = path / ".zgroup"
    meta.write_text(meta.read_text()[:5])
    return "moved it aside to", 10


def delete_whole_store_chunk(path):
    (path / "frf" / "magnitude" / "0").unlink()
    return "magnitude of frf is damaged (checksum mismatch)", None


#: fault → (figure, inject(path) → (what the compute stage says, blocks it recomputes), unreadable as a whole)
FAULTS = {
    "a margin chunk deleted": ("fig03", delete_margin_chunk, False),
    "a stable chunk deleted (bool: reads back as all False)": ("fig03", delete_stable_chunk, False),
    "a margin chunk zero-filled": ("fig03", zero_fill_margin_chunk, False),
    "a stable chunk truncated": ("fig03", truncate_stable_chunk, False),
    "a boundary_x chunk deleted (derived)": ("fig03", delete_boundary_chunk, False),
    "the store replaced by a plain file": ("fig03", replace_by_a_file, True),
    "the store a dangling symlink": ("fig03", dangling_symlink, True),
    "the root .zattrs truncated": ("fig03", truncate_root_attrs, True),
    "the root .zgroup truncated": ("fig03", truncate_root_group, True),
    "a chunk deleted from a store written whole": ("fig18", delete_whole_store_chunk, False),
}


@pytest.mark.parametrize("fault", list(FAULTS))
def test_a_damaged_store_is_refused_by_the_plot_stage_then_repaired_bit_for_bit_never_reused(
        fault, reference, tmp_path, capsys):
    figure, inject, unreadable = FAULTS[fault]
    ov, path = copy_of(reference, figure, tmp_path)
    assert not verify(path)
    said, n_blocks = inject(path)
    before = path.read_bytes() if path.is_file() else None
    link = str(path.readlink()) if path.is_symlink() else None

    with pytest.raises(SystemExit) as refused:          # the plot stage: one line, exit 3, nothing drawn
        plot.plot(api.resolve(figure, ov))
    assert refused.value.code == cli.EXIT_DAMAGED_STORE == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err, err
    assert ("unreadable dataset" in err) if unreadable else (said in err), err
    assert not (tmp_path / "figures").exists()
    with pytest.raises(DamagedStore):
        api.open(figure, ov)

    run_stage.compute(api.resolve(figure, ov))          # the compute stage: says so, repairs only that
    out = capsys.readouterr().out
    assert "cached" not in out and said in out, out
    said_lines = [line for line in out.splitlines() if any(w in line for w in ("is damaged", "are damaged", "aside"))]
    assert len(said_lines) == 1, out
    if n_blocks is not None:
        assert f"in {n_blocks} blocks" in out, out
    assert science(path) == reference[figure][1]       # bit for bit
    assert not verify(path) and inspect(path).status == "complete"
    asides = list(path.parent.glob(path.name + ".damaged-*"))
    if unreadable:                                      # moved aside whole, nothing deleted
        (aside,) = asides
        assert aside.name in out
        if before is not None:
            assert aside.read_bytes() == before
        if link is not None:
            assert aside.is_symlink() and str(aside.readlink()) == link
    else:
        assert asides == []
    run_stage.compute(api.resolve(figure, ov))
    assert "cached" in capsys.readouterr().out          # repaired: whole and checked


def test_only_the_damaged_blocks_are_recomputed_and_then_the_derived_results_of_their_panel(
        reference, tmp_path, monkeypatch, capsys):
    ov, path = copy_of(reference, "fig03", tmp_path)
    chunk(path, "margin", 0, 1).unlink()
    chunk(path, "margin", 1, 4).unlink()
    written, derived = [], []
    mark, add = Store.mark, Store.add

    def spy_mark(self, blocks):              # every block written (by a worker or here) is marked here
        written.extend((block.system, block.start) for block, _ in blocks)
        mark(self, blocks)

    def spy_add(self, panel, ds):
        derived.append((panel, sorted(ds.data_vars)))
        add(self, panel, ds)

    monkeypatch.setattr(Store, "mark", spy_mark)
    monkeypatch.setattr(Store, "add", spy_add)
    run_stage.compute(api.resolve("fig03", ov))
    out = capsys.readouterr().out
    assert (f"fig03: {path}: 2 parts are damaged: block main[alpha, rows 2:4 of kp] (checksum mismatch), "
            "block main[beta, rows 8:9 of kp] (checksum mismatch); recomputing them") in out, out
    assert sorted(written) == [(0, 2), (1, 8)]
    assert derived == [("main", ["boundary_x", "boundary_y"])]
    assert science(path) == reference["fig03"][1]


def test_the_plot_command_refuses_a_store_with_a_deleted_chunk_in_one_line_with_exit_3(reference, tmp_path):
    ov, path = copy_of(reference, "fig03", tmp_path)
    chunk(path, "margin", 0, 1).unlink()
    proc = subprocess.run([sys.executable, "-m", "pipeline.plot", "figure=fig03", *ov], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 3, (proc.stdout, proc.stderr)
    assert proc.stderr.strip().splitlines() == [
        f"error: {path}: block main[alpha, rows 2:4 of kp] is damaged (checksum mismatch); "
        "rerun the compute stage to repair it"]


def test_a_store_that_does_not_read_back_as_written_is_never_marked_complete_and_exits_3(
        reference, tmp_path, monkeypatch, capsys):
    real = Store.mark

    def lossy(self, blocks):                            # a disk that loses one chunk as soon as it is written
        real(self, blocks)
        if any((block.system, block.start) == (0, 2) for block, _ in blocks):
            chunk(self.path, "margin", 0, 1).unlink()

    monkeypatch.setattr(Store, "mark", lossy)
    ov = overrides(tmp_path, "fig03")
    with pytest.raises(DamagedStore, match=r"block main\[alpha, rows 2:4 of kp\] is damaged .* not marked complete"):
        run_stage.compute(api.resolve("fig03", ov))
    path = api.path("fig03", ov)
    assert inspect(path).status == "partial"
    with pytest.raises(SystemExit) as exit_:            # the command line: exit 3
        compute_stage.main(compose(["figure=fig03", *ov]))
    assert exit_.value.code == 3
    assert "not marked complete" in capsys.readouterr().err


def test_a_damaged_store_is_left_out_of_the_report_with_the_reason_and_its_claims_are_not_evaluated(
        reference, tmp_path):
    source, _ = reference["fig03"]
    path = tmp_path / "data" / "fig03.zarr"
    shutil.copytree(source, path)
    on_fig03 = [c for c in claims.CLAIMS if c.figures == ("fig03",)]
    assert on_fig03
    found, left_out = report.load_stores(tmp_path, check_current=False)
    assert list(found) == ["fig03"] and left_out == {}
    assert all(v is not None for c, v, _ in report.evaluate(found, left_out) if c in on_fig03)   # it can be judged
    s, b = block_with_true(path)
    chunk(path, "stable", s, b).unlink()
    chunk(path, "margin", 1 - s, b).unlink()           # another block
    found, left_out = report.load_stores(tmp_path, check_current=False)
    assert found == {} and list(left_out) == ["fig03"]
    assert left_out["fig03"].startswith("2 parts are damaged: block main[") and "checksum mismatch" in left_out["fig03"]
    rows = [(c, v, note) for c, v, note in report.evaluate(found, left_out) if c in on_fig03]
    assert all(v is None and note.startswith("not evaluated: fig03 left out (2 parts are damaged")
               for _, v, note in rows)
    page = report.render(found, tmp_path, left_out)
    assert "id='left-out'" in page and "fig03 (2 parts are damaged: block main[" in page
    assert '<figure id="fig03">' not in page


def test_the_catalog_lists_a_damaged_store_as_damaged_and_a_moved_aside_one_as_moved_aside(reference, tmp_path):
    ov, path = copy_of(reference, "fig03", tmp_path)
    assert [e.status for e in stores.catalog(tmp_path)] == ["complete"]
    chunk(path, "margin", 0, 1).unlink()
    assert [e.status for e in stores.catalog(tmp_path)] == ["damaged"]
    shutil.rmtree(path)
    path.write_text("not a store")
    run_stage.compute(api.resolve("fig03", ov))
    assert sorted(e.status for e in stores.catalog(tmp_path)) == ["complete", "moved aside"]


def test_a_stale_store_is_deleted_but_anything_not_made_here_is_moved_aside(reference, tmp_path, capsys):
    ov, path = copy_of(reference, "fig03", tmp_path)
    zarr.open_group(str(path), mode="r+", use_consolidated=False).attrs[D.HASH] = "0123456789abcdef"
    run_stage.compute(api.resolve("fig03", ov))
    assert "another config or code version; recomputing" in capsys.readouterr().out
    assert list(path.parent.glob("*.damaged-*")) == []          # our own, readable: replaced
    shutil.rmtree(path)
    path.mkdir()
    (path / "notes.txt").write_text("mine")                      # a directory that is not a store
    run_stage.compute(api.resolve("fig03", ov))
    assert "moved it aside to" in capsys.readouterr().out
    (aside,) = path.parent.glob("*.damaged-*")
    assert (aside / "notes.txt").read_text() == "mine"
    assert science(path) == reference["fig03"][1]
    assert open_complete(path)


def test_a_resumed_store_loses_the_unfinished_chunk_writes_of_the_run_that_was_killed(reference, tmp_path, capsys):
    """A run killed while zarr wrote a chunk leaves that chunk's temporary ``<key>.<uuid>.partial`` file (zarr
    renames it into place once written). Resuming removes it; the store then equals an uninterrupted one."""
    ov, path = copy_of(reference, "fig03", tmp_path)
    root = zarr.open_group(str(path), mode="r+", use_consolidated=False)
    root.attrs[D.COMPLETE] = 0
    root["_progress"][D.progress_array("main")][0, 1] = 0           # the block being written when it was killed
    chunk(path, "margin", 0, 1).unlink()
    stray = path / "stable" / f"0.1.{'a' * 32}.partial"
    stray.write_bytes(b"half a chunk")
    mine = path / "stable" / "notes.partial"                        # not zarr's: left alone
    mine.write_text("kept")
    run_stage.compute(api.resolve("fig03", ov))
    assert "resuming" in capsys.readouterr().out
    assert not stray.exists() and mine.read_text() == "kept"
    mine.unlink()
    assert science(path) == reference["fig03"][1]
