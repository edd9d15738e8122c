"""``make report``: a reproduction report, ``outputs/report/index.html``.

Every figure with its caption, the config that made it and its dataset's path,
and the paper's claims (pipeline/claims.py) each evaluated from the stored
datasets: the claim, the evidence (a number), the threshold it is held to,
what the number is, pass or fail. Reads only stored
datasets and figures; computes nothing. A store that is incomplete, made by
another config or code version, or damaged (its data do not read back as
written) is left out with the reason, and its claims are not evaluated.

    python -m pipeline.report [--outputs outputs] [--readme README.md]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import html
import re
from pathlib import Path

import yaml

from . import dataset as D
from . import identity, readme
from .claims import CLAIMS
from .store import DamagedStore, StoreError, describe, open_complete

BEYOND = {"fig20", "fig21", "fig22", "fig23", "fig24", "fig25", "fig26", "fig27", "fig28", "fig29"}


def expected_hash(figure: str) -> str | None:
    """The hash a store of ``figure`` must carry to match the current configs and code (None: no such config)."""
    shipped = identity.shipped(figure)
    return None if shipped is None else identity.digest(shipped.sweep)


def load_stores(outputs: Path, check_current: bool = True) -> tuple[dict, dict[str, str]]:
    """The complete, undamaged stores of the figures' own configs (every array read back and checked),
    and those left out, ``{figure: why}``: incomplete, damaged, or made by another config or code, so
    that no claim is judged on them."""
    stores, left_out = {}, {}
    for path in sorted((outputs / "data").glob("fig[0-9][0-9].zarr")):
        try:
            panels = open_complete(path)
        except DamagedStore as exc:
            left_out[path.stem] = describe(exc.damage) if exc.damage else "unreadable"
            continue
        except StoreError:
            left_out[path.stem] = "incomplete"
            continue
        found = next(iter(panels.values())).attrs.get(D.HASH)
        if check_current and found != expected_hash(path.stem):
            left_out[path.stem] = "made by another config or code version"
            continue
        stores[path.stem] = panels
    return stores, left_out


def evaluate(stores: dict, left_out: dict[str, str] | None = None) -> list[tuple]:
    left_out = left_out or {}
    rows = []
    for claim in CLAIMS:
        missing = [f for f in claim.figures if f not in stores]
        if missing:
            why = "; ".join(f"{f} left out ({left_out[f]})" if f in left_out else f"no dataset for {f}"
                            for f in missing)
            rows.append((claim, None, f"not evaluated: {why}"))
            continue
        try:
            rows.append((claim, claim.evaluate(stores), ""))
        except Exception as exc:       # a claim that cannot be read from the data fails visibly
            rows.append((claim, None, f"not evaluated: {exc.__class__.__name__}: {exc}"))
    return rows


def _figure_config(ds) -> str:
    return yaml.safe_dump({"figure": D.science(ds.attrs).get("figure", {})}, sort_keys=False, allow_unicode=True)


def _latex_to_text(s: str) -> str:
    return re.sub(r"\$([^$]*)\$", lambda m: m.group(1).replace("\\", ""), s)


def _left_out_text(left_out: dict[str, str]) -> str:
    return ", ".join(f"{f} ({why})" for f, why in left_out.items())


def render(stores: dict, outputs: Path, left_out: dict[str, str] | None = None) -> str:
    left_out = left_out or {}
    rows = evaluate(stores, left_out)
    n_pass = sum(1 for _, v, _ in rows if v is not None and v.holds)
    parts = [f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>fistage — reproduction report</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }}
h1 {{ font-size: 1.6em; }} table {{ border-collapse: collapse; width: 100%; margin: 1em 0 2em; }}
th, td {{ border-bottom: 1px solid #ddd; padding: 0.45em 0.6em; text-align: left; vertical-align: top; }}
td.num {{ font-family: ui-monospace, monospace; white-space: nowrap; }}
.pass {{ color: #1a7f37; font-weight: 600; }} .fail {{ color: #c62828; font-weight: 600; }}
.na {{ color: #777; }} figure {{ margin: 2em 0; border-top: 1px solid #eee; padding-top: 1em; }}
figure img {{ max-width: 100%; }} figcaption {{ margin: 0.5em 0; }}
details pre {{ background: #f6f8fa; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }}
.path {{ font-family: ui-monospace, monospace; font-size: 0.9em; color: #555; }}
</style></head><body>
<h1>Reproduction report: PID-controlled stage with a friction isolator under LuGre friction</h1>
<p>Generated {_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")} from the stored datasets in
<span class="path">{html.escape(str(outputs / "data"))}</span>. {len(stores)} figure datasets;
<strong id="summary">{n_pass} of {len(rows)} claims hold</strong>.</p>
{"<p class='fail' id='left-out'>Left out, no claim judged on them (run make figures): "
 + html.escape(_left_out_text(left_out)) + "</p>" if left_out else ""}
<h2>The paper's claims</h2>
<table id="claims"><thead><tr><th>claim</th><th>evidence</th><th>threshold</th><th>what the number is</th>
<th>verdict</th></tr></thead><tbody>"""]
    for claim, verdict, note in rows:
        figs = ", ".join(claim.figures)
        if verdict is None:
            parts.append(f"<tr><td>{html.escape(claim.text)} <span class='path'>({figs})</span></td>"
                         f"<td class='num'>—</td><td class='num'>—</td><td class='na'>{html.escape(note)}</td>"
                         f"<td class='na verdict'>n/a</td></tr>")
        else:
            cls, word = ("pass", "pass") if verdict.holds else ("fail", "fail")
            parts.append(f"<tr><td>{html.escape(claim.text)} <span class='path'>({figs})</span></td>"
                         f"<td class='num'>{verdict.evidence:.4g}</td>"
                         f"<td class='num threshold'>{html.escape(verdict.threshold)}</td>"
                         f"<td>{html.escape(verdict.meaning)}</td><td class='{cls} verdict'>{word}</td></tr>")
    parts.append("</tbody></table><h2>Figures</h2>")
    for name, panels in stores.items():
        ds = next(iter(panels.values()))
        png = outputs / "figures" / f"{name}.png"
        shipped = identity.shipped(name)
        title = _latex_to_text(shipped.view.title if shipped else name)
        caption = shipped.view.caption if shipped else ""
        tag = " (beyond the paper)" if name in BEYOND else ""
        img = (f'<img src="../figures/{name}.png" alt="{html.escape(title)}">' if png.exists()
               else "<p class='na'>figure not drawn yet (make figures)</p>")
        parts.append(f"""<figure id="{name}"><h3>{name}{tag}: {html.escape(title)}</h3>{img}
<figcaption>{html.escape(caption)}</figcaption>
<p class="path">dataset: {html.escape(str(outputs / "data" / (name + ".zarr")))} · config hash
{html.escape(str(ds.attrs.get(D.HASH, "")))} · commit {html.escape(str(ds.attrs.get("git_commit", "")))}</p>
<details><summary>config</summary><pre>{html.escape(_figure_config(ds))}</pre></details></figure>""")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def main(argv=None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outputs", type=Path, default=Path("outputs"))
    ap.add_argument("--readme", type=Path, default=None,
                    help="rewrite the measured numbers this README quotes from the stores (pipeline/readme.py)")
    args = ap.parse_args(argv)
    stores, left_out = load_stores(args.outputs)
    out = args.outputs / "report" / "index.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render(stores, args.outputs, left_out), encoding="utf-8")
    if left_out:
        print(f"left out: {_left_out_text(left_out)}")
    rows = evaluate(stores, left_out)
    for claim, verdict, note in rows:
        status = "n/a " if verdict is None else ("pass" if verdict.holds else "FAIL")
        evidence = "" if verdict is None else f"{verdict.evidence:.4g}"
        threshold = "" if verdict is None else verdict.threshold
        print(f"{status}  {evidence:>10}  {threshold:<20}  {claim.text}")
    print(f"wrote {out}")
    _readme_numbers(stores, args.readme)
    return out


def _readme_numbers(stores: dict, path: Path | None) -> None:
    """Print the numbers README.md quotes (pipeline/readme.py); with ``path``, rewrite them there."""
    blocks = readme.update(path, stores) if path is not None else readme.render(stores)
    for name, text in blocks.items():
        print(f"README {name}: " + (text if text is not None else "not regenerated (its stores are missing)"))
    if path is not None:
        print(f"updated {path}")


if __name__ == "__main__":
    main()
