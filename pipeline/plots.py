"""Plotting functions, one per kind of figure. Each takes the stored panels of a
figure (name → dataset) and the figure's :class:`pipeline.spec.View` (titles,
marks, which states), and returns a matplotlib Figure; none computes physics.
Stored names and attributes are read through :mod:`pipeline.dataset`."""

from __future__ import annotations

import math
from pathlib import Path

import dask
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm, TwoSlopeNorm  # noqa: E402
from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, MaxNLocator, NullFormatter  # noqa: E402

from fistage.params import DEFAULTS  # noqa: E402
from fistage.sections import at_crossings, distinct_counts, upward_crossings  # noqa: E402

from . import dataset as D  # noqa: E402
from .analyses import cycles as cycle_store  # noqa: E402
from .spec import View  # noqa: E402

SYSTEM_TITLES = {"alpha": "System α (rigid stage)", "beta": "System β (with friction isolator)"}
STABLE_COLOUR = "#cfe3f5"
FAMILY_STABLE_COLOUR = "#3b7dc4"
BOUNDARY_COLOUR = "#d62728"
ROBUST_COLOUR = "#5b9bd5"
CLASS_COLOURS = ("#f7d94c", "#f39c34", "#3b6fb6", "#bbbbbb")   # Fig. 5: yellow, orange, blue (+ grey)
CLASS_LABELS = ("stable at $v_r$ and isolated", "unstable at $v_r$, stable isolated", "unstable in both",
                "stable at $v_r$, unstable isolated")

plt.rcParams.update({
    "font.size": 9, "axes.titlesize": 9.5, "axes.labelsize": 9, "legend.fontsize": 7.5,
    "figure.dpi": 100, "savefig.dpi": 200, "savefig.bbox": "tight", "axes.grid": False,
    "mathtext.fontset": "dejavusans",
})

SYMBOLS = {
    "kp": r"$k_p$", "kd": r"$k_d$", "ki": r"$k_i$", "vr": r"$v_r$", "vs": r"$v_s$", "fC": r"$f_C$", "fS": r"$f_S$",
    "sigma0": r"$\sigma_0$", "sigma1": r"$\sigma_1$", "sigma2": r"$\sigma_2$", "uk": r"$\upsilon_k$",
    "uc": r"$\upsilon_c$", "ut": r"$\upsilon_t$", "ub": r"$\upsilon_b$", "mt": r"$m_t$", "mb": r"$m_b$",
    "kfi": r"$k_{fi}$", "cfi": r"$c_{fi}$",
}


def axis_label(da: xr.DataArray) -> str:
    name = str(da.name)
    units = da.attrs.get("units", "")
    label = SYMBOLS.get(name, name)
    return f"{label} ({units})" if units and units != "1" else label


def _fmt(value: float, name: str, units: str = "") -> str:
    """A parameter value for a label: velocities in mm/s, others as 2e5 (no "e+05"), with ``units``."""
    if name in ("vr", "vs"):
        return f"{1e3 * value:.3g} mm/s"
    text = _short_number(value) if value else "0"
    return f"{text} {units}" if units and units != "1" else text


def _setup(ax, ds, xname, yname):
    ax.set_xlabel(axis_label(ds[xname]))
    ax.set_ylabel(axis_label(ds[yname]))
    if ds[xname].attrs.get("scale") == "log":
        ax.set_xscale("log")
    if ds[yname].attrs.get("scale") == "log":
        ax.set_yscale("log")
    ax.set_xlim(float(ds[xname].min()), float(ds[xname].max()))
    ax.set_ylim(float(ds[yname].min()), float(ds[yname].max()))


def _mark_default(ax, ds, xname, yname):
    """The parameter set the figure sits at (Eq. 17 unless fixed otherwise), where it is in the plane."""
    values = DEFAULTS.as_dict()
    values.update({k: float(ds[k]) for k in ds.coords if ds[k].ndim == 0 and k in values})
    x, y = values.get(xname), values.get(yname)
    if x is None or y is None:
        return
    if float(ds[xname].min()) <= x <= float(ds[xname].max()) and float(ds[yname].min()) <= y <= float(ds[yname].max()):
        ax.plot(x, y, marker="*", ms=9, mfc="gold", mec="k", mew=0.7, ls="none", zorder=6)


def _plane(ds: xr.Dataset):
    return (D.families(ds), *D.plane(ds))


def _members(ds: xr.Dataset, expand: bool) -> list[dict]:
    """The family members of a panel, as isel selections ([{}] without families or when not expanded)."""
    if not expand:
        return [{}]
    fams = D.families(ds)
    return [dict(zip(fams, idx)) for idx in np.ndindex(*(ds.sizes[f] for f in fams))] or [{}]


def _member_title(ds: xr.Dataset, member: dict) -> str:
    return ", ".join(f"{SYMBOLS.get(k, k)} = {_fmt(float(ds[k].values[i]), k)}" for k, i in member.items())


def _layout(panels: dict[str, xr.Dataset], width=3.2, height=2.8, expand_families=False):
    """One subplot per (panel, system[, family member]): panels down, systems across (wrapped when
    one system). With ``expand_families`` a panel with family dimensions gets a subplot per member."""
    cells = [(p, s, m) for p, ds in panels.items() for m in _members(ds, expand_families)
             for s in ds["system"].values]
    systems = max(len(ds["system"]) for ds in panels.values())
    ncols = systems if systems > 1 else min(3, len(cells))
    nrows = math.ceil(len(cells) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False,
                             constrained_layout=True)
    for ax in axes.flat[len(cells):]:
        ax.set_visible(False)
    return fig, list(zip(cells, axes.flat))


def _single_system(panels: dict[str, xr.Dataset]) -> str | None:
    names = {str(s) for ds in panels.values() for s in ds["system"].values}
    return names.pop() if len(names) == 1 else None


def _title(view: View, pname: str, system: str, n_panels: int, single: bool = False) -> str:
    title = SYSTEM_TITLES.get(system, system)
    panel_title = view.panels[pname].title
    if single and panel_title:
        return panel_title
    return f"{panel_title} — {title}" if (panel_title and n_panels > 1) else title


def _boundary(ax, sub: xr.Dataset, colour=BOUNDARY_COLOUR, lw=1.4, **kw):
    if "boundary_x" in sub:
        ax.plot(sub["boundary_x"].values, sub["boundary_y"].values, color=colour, lw=lw, **kw)


def _suptitle(fig, panels: dict[str, xr.Dataset], view: View):
    ds = next(iter(panels.values()))
    fixed = []
    for k in ds.coords:
        if ds[k].ndim == 0 and all(k in d.coords for d in panels.values()):
            units = ds[k].attrs.get("units", "")
            fixed.append(f"{SYMBOLS.get(k, k)} = {float(ds[k]):g}" + (f" {units}" if units not in ("", "1") else ""))
    title = view.title
    single = _single_system(panels)
    if single and len(panels) > 1 and not _names_system(title, single):
        title = f"{title} — {SYSTEM_TITLES.get(single, single)}"
    fig.suptitle(title + (f"   ({', '.join(fixed)})" if fixed else ""))


def _names_system(title: str, system: str) -> bool:
    """Whether ``title`` already names ``system`` ("System β …"), so that it is not said twice."""
    return SYSTEM_TITLES.get(system, system).split(" (")[0] in title


def _stable_region(ax, ds: xr.Dataset, sub: xr.Dataset) -> tuple[str, str]:
    """Shade where ``sub`` (one system and member of panel ``ds``) is linearly stable; returns the plane's axes."""
    _, xname, yname = _plane(ds)
    stable = sub["stable"].transpose(yname, xname).values.astype(float)
    ax.contourf(ds[xname].values, ds[yname].values, stable, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
    return xname, yname


def region(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Stable region (shaded) and its refined boundary (red), a subplot per panel and system (and
    family member, where an axis beyond the plane was added)."""
    fig, cells = _layout(panels, expand_families=True)
    for (pname, system, member), ax in cells:
        ds = panels[pname]
        sub = ds.sel(system=system).isel(member)
        xname, yname = _stable_region(ax, ds, sub)
        _boundary(ax, sub)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        title = _title(view, pname, system, len(panels), _single_system(panels) is not None)
        ax.set_title(title + (f"\n{_member_title(ds, member)}" if member else ""))
        ax.text(0.03, 0.97, f"stable: {100 * float(sub.stable.mean()):.1f}% of grid", transform=ax.transAxes,
                va="top", fontsize=7, bbox=dict(fc="white", ec="none", alpha=0.8, pad=1.5))
    handles = [plt.Rectangle((0, 0), 1, 1, fc=STABLE_COLOUR, ec="none"),
               plt.Line2D([], [], color=BOUNDARY_COLOUR, lw=1.4),
               plt.Line2D([], [], marker="*", ms=9, mfc="gold", mec="k", ls="none")]
    fig.legend(handles, ["stable", "boundary (max Re λ = 0)", "default parameters"], loc="outside lower center",
               ncol=3, frameon=False)
    _suptitle(fig, panels, view)
    return fig


def families(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """One refined boundary per value of the family parameter; the configured value red."""
    fig, cells = _layout(panels, width=4.3)
    for (pname, system, _), ax in cells:
        ds = panels[pname]
        fam_dims, xname, yname = _plane(ds)
        (fname,) = fam_dims
        values = ds[fname].values
        default = D.family_default(ds, fname)
        marks = view.panels[pname].marks
        cmap = plt.get_cmap("viridis")
        order = np.argsort(values)
        for rank, i in enumerate(order):
            v = float(values[i])
            colour, lw, z = cmap(rank / max(1, len(values) - 1) * 0.9), 1.0, 2
            for mcolour, mvalue in marks.items():
                if np.isclose(v, mvalue, rtol=1e-6, atol=0):
                    colour, lw, z = mcolour, 1.6, 3
            if default is not None and np.isclose(v, default, rtol=1e-9, atol=0):
                colour, lw, z = BOUNDARY_COLOUR, 1.8, 4
            sub = ds.sel(system=system).isel({fname: i})
            label = f"{SYMBOLS.get(fname, fname)} = {_fmt(v, fname, ds[fname].attrs.get('units', ''))}"
            if "stable" in sub:                  # the stable side: each member's region, lightly (darker: more members)
                ax.contourf(ds[xname].values, ds[yname].values,
                            sub["stable"].transpose(yname, xname).values.astype(float), levels=[0.5, 1.5],
                            colors=[FAMILY_STABLE_COLOUR], alpha=0.16, zorder=1)
            if not np.isfinite(sub["boundary_x"].values).any():
                everywhere = "stable" in sub and bool(sub["stable"].all())
                label += " (stable everywhere)" if everywhere else " (none in range)"
            _boundary(ax, sub, colour=colour, lw=lw, zorder=z, label=label)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        ax.set_title(_title(view, pname, system, len(panels), _single_system(panels) is not None))
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, handlelength=1.4, borderpad=0.2,
                  labelspacing=0.25, fontsize=7)
    fig.text(0.5, 0.0, "shaded: the stable side of each boundary (darker where stable for more members of the family)",
             ha="center", va="top", fontsize=7.5)
    _suptitle(fig, panels, view)
    return fig


def classes(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Three stability classes (Fig. 5): coupled friction at v_r against the isolated limit."""
    fig, cells = _layout(panels, expand_families=True)
    cmap = ListedColormap(CLASS_COLOURS)
    for (pname, system, member), ax in cells:
        ds = panels[pname]
        _, xname, yname = _plane(ds)
        sub = ds.sel(system=system).isel(member)
        k = sub["stability_class"].transpose(yname, xname).values.astype(float)
        ax.pcolormesh(ds[xname].values, ds[yname].values, k, cmap=cmap, vmin=-0.5, vmax=3.5, shading="nearest",
                      rasterized=True)
        _boundary(ax, sub, colour="k", lw=0.8)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        title = _title(view, pname, system, len(panels), _single_system(panels) is not None)
        ax.set_title(title + (f"\n{_member_title(ds, member)}" if member else ""))
    present = sorted({int(c) for ds in panels.values() for c in np.unique(ds["stability_class"].values)})
    handles = [plt.Rectangle((0, 0), 1, 1, fc=CLASS_COLOURS[c]) for c in present]
    handles += [plt.Line2D([], [], color="k", lw=0.8),
                plt.Line2D([], [], marker="*", ms=9, mfc="gold", mec="k", ls="none")]
    fig.legend(handles, [CLASS_LABELS[c] for c in present] + ["boundary at $v_r$ (max Re λ = 0)", "default gains"],
               loc="outside lower center", ncol=3, frameon=False)
    _suptitle(fig, panels, view)
    return fig


def locus(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Non-dimensional root loci: a colour per branch, dashed where that branch has Re λ > 0, x at start,
    + at end; λ_z (the mode that lives in z) left out and named with its range."""
    fig, cells = _layout(panels, width=3.4, height=3.0)
    colours = plt.get_cmap("tab10").colors
    for (pname, system, _), ax in cells:
        ds = panels[pname]
        (axis,) = [d for d in ds["margin"].dims if d != "system"]
        sub = ds.sel(system=system)
        c = 0
        drawn = []
        for b in range(sub.sizes["branch"]):
            re, im = sub["eig_re"].values[:, b], sub["eig_im"].values[:, b]
            if np.all(np.isnan(re)):
                continue
            if not bool(sub["lambda_z"].values[b]):
                drawn.append(re)
            if bool(sub["lambda_z"].values[b]):
                ax.text(0.03, 0.03, rf"$\lambda_z/\omega_n$ (left out): {re[0]:.3g} → {re[-1]:.3g}",
                        transform=ax.transAxes, fontsize=6.5, va="bottom",
                        bbox=dict(fc="white", ec="none", alpha=0.8, pad=1.0))
                continue
            colour = colours[c % len(colours)]
            c += 1
            right = re > 0                                     # this branch in the right half-plane
            for mask, ls in ((~right, "-"), (right, "--")):
                seg_re, seg_im = np.where(mask, re, np.nan), np.where(mask, im, np.nan)
                # join each run to its neighbour so the line is continuous where the branch crosses the axis
                edge = np.flatnonzero(np.diff(mask.astype(int)) != 0)
                for e in edge:
                    seg_re[e:e + 2], seg_im[e:e + 2] = re[e:e + 2], im[e:e + 2]
                ax.plot(seg_re, seg_im, ls=ls, color=colour, lw=1.1)
            ax.plot(re[0], im[0], "x", color=colour, ms=6, mew=1.3)
            ax.plot(re[-1], im[-1], "+", color=colour, ms=8, mew=1.3)
        ax.axvline(0.0, color="0.5", lw=0.6, zorder=0)
        ax.axhline(0.0, color="0.8", lw=0.5, zorder=0)
        # branches span decades to the left (e.g. −k_d/m_t grows with k_d): linear near the axis, log beyond
        ax.set_xscale("symlog", linthresh=1.0, linscale=1.5)
        if drawn:                                 # every drawn branch whole, with a margin either side
            lo_re, hi_re = float(np.nanmin(drawn)), float(np.nanmax(drawn))
            ax.set_xlim(min(2.0 * lo_re, -1.5), max(2.0 * hi_re, 1.5))
        ax.set_xlabel(r"Re $\lambda/\omega_n$ (linear in ±1, logarithmic beyond)")
        ax.set_ylabel(r"Im $\lambda/\omega_n$")
        lo, hi = float(ds[axis].min()), float(ds[axis].max())
        ax.set_title(f"{SYSTEM_TITLES.get(system, system)}\nalong {SYMBOLS.get(axis, axis)}: "
                     f"{_short_number(lo)} → {_short_number(hi)} {ds[axis].attrs.get('units', '')}")
    handles = [plt.Line2D([], [], color="k", ls="-"), plt.Line2D([], [], color="k", ls="--"),
               plt.Line2D([], [], color="k", marker="x", ls="none"),
               plt.Line2D([], [], color="k", marker="+", ls="none")]
    fig.legend(handles, ["Re λ < 0 (this branch stable)", "Re λ > 0 (this branch unstable)", "start", "end"],
               loc="outside lower center", ncol=4, frameon=False)
    _suptitle(fig, panels, view)
    return fig


# -- nonlinear simulations ------------------------------------------------------------------------

CASE_STYLES = [dict(color="#2ca02c", ls="-", lw=1.2), dict(color="#d62728", ls=":", lw=1.6),
               dict(color="#1f77b4", ls="-.", lw=1.2), dict(color="k", ls="--", lw=1.1)]
STATE_LABELS = {"eps": r"$\varepsilon$ (m)", "deps": r"$\dot\varepsilon$ (m/s)", "eps_b": r"$\varepsilon_b$ (m)",
                "deps_b": r"$\dot\varepsilon_b$ (m/s)", "z": "$z$ (m)", "eps_i": r"$\varepsilon_i$ (N)"}
STATUS_TEXT = {1: "diverged", 2: "step size underflow", 3: "non-finite", 4: "step budget exhausted"}


OUTCOME_COLOURS = {0: "#9ecae1", 1: "#f39c34", 2: "#74c476", 3: "#9467bd", 4: "#d62728", 5: "#7f7f7f"}
OUTCOME_TEXT = {0: "settled", 1: "steady oscillation", 2: "still decaying at the horizon",
                3: "still changing at the horizon", 4: "ran away", 5: "integration failed"}


def simmap(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 12: linear stability region, the simulated tail amplitude of ε and how each run to its end
    state ended (settled, steady oscillation, still decaying or changing at its horizon, ran away), the
    boundary over all three."""
    lin, sim = D.role(panels, "linear"), D.role(panels, "map")
    systems = list(sim["system"].values)
    with_outcome = "outcome" in sim
    ncols = 3 if with_outcome else 2
    fig, axes = plt.subplots(len(systems), ncols, figsize=(3.7 * ncols, 3.0 * len(systems)), squeeze=False,
                             constrained_layout=True)
    _, xname, yname = _plane(lin)
    amp = sim["amp_eps"].values
    finite = amp[np.isfinite(amp) & (amp > 0)]
    lo = max(float(np.quantile(finite, 0.01)), float(finite.max()) * 1e-7) if finite.size else 1e-9
    norm = LogNorm(vmin=lo, vmax=float(finite.max()) if finite.size else 1.0)
    mesh = None
    for r, system in enumerate(systems):
        a0, a1 = axes[r][:2]
        l_sub = lin.sel(system=system)
        stable = l_sub["stable"].transpose(yname, xname).values.astype(float)
        a0.contourf(lin[xname].values, lin[yname].values, stable, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
        _boundary(a0, l_sub)
        a0.set_title(f"{SYSTEM_TITLES[system]}:\nlinear analysis")
        s_sub = sim.sel(system=system)
        z = np.clip(s_sub["amp_eps"].transpose(yname, xname).values, norm.vmin, None)
        mesh = a1.pcolormesh(sim[xname].values, sim[yname].values, z, norm=norm, cmap="magma", shading="nearest",
                             rasterized=True)
        status = s_sub["status"].transpose(yname, xname).values
        yy, xx = np.meshgrid(sim[yname].values, sim[xname].values, indexing="ij")
        bad = status != 0
        if bad.any():
            a1.plot(xx[bad], yy[bad], "x", color="#1f9bff", ms=3.5, mew=0.9, ls="none", zorder=4,
                    label="diverged / failed")
        _boundary(a1, l_sub, colour=BOUNDARY_COLOUR, lw=1.3)
        a1.set_title(f"{SYSTEM_TITLES[system]}:\nsimulated tail amplitude of ε"
                     + ("\n(blue ×: diverged or failed)" if bad.any() else ""))
        shown = [(a0, lin), (a1, sim)]
        if with_outcome:
            a2 = axes[r][2]
            oc = s_sub["outcome"].transpose(yname, xname).values.astype(int)
            cmap = ListedColormap([OUTCOME_COLOURS[k] for k in sorted(OUTCOME_COLOURS)])
            a2.pcolormesh(sim[xname].values, sim[yname].values, oc, cmap=cmap, vmin=-0.5,
                          vmax=len(OUTCOME_COLOURS) - 0.5, shading="nearest", rasterized=True)
            _boundary(a2, l_sub, colour="k", lw=1.1)
            kinds = [k for k in sorted(OUTCOME_TEXT) if (oc == k).any()]
            a2.set_title(f"{SYSTEM_TITLES[system]}:\nhow each run ended ({oc.size} runs)")
            # the counts beside the map, not over it
            a2.legend([plt.Rectangle((0, 0), 1, 1, fc=OUTCOME_COLOURS[k]) for k in kinds],
                      [f"{OUTCOME_TEXT[k]}: {int((oc == k).sum())}" for k in kinds], loc="upper left",
                      bbox_to_anchor=(1.02, 1.0), fontsize=6.5, frameon=False, handlelength=1.2)
            shown.append((a2, sim))
        for ax, ds in shown:
            _setup(ax, ds, xname, yname)
            _mark_default(ax, ds, xname, yname)
    cb = fig.colorbar(mesh, ax=axes[:, 1], shrink=0.85, location="right")
    cb.set_label(r"tail amplitude of $\varepsilon$, (max − min)/2 (m)")
    _suptitle(fig, panels, view)
    return fig


def timeseries(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Figs. 13–14: velocity error against t_n, one line per case in the caption's styles."""
    cells = []
    for pname, ds in panels.items():
        shows = list(view.panels[pname].show) or ["deps"]
        cells += [(pname, str(s), state) for s in ds["system"].values for state in shows]
    fig, axes = plt.subplots(len(cells), 1, figsize=(8.6, 2.4 * len(cells)), squeeze=False, constrained_layout=True)
    for (pname, system, state), ax in zip(cells, axes.flat):
        ds = panels[pname]
        sub = ds.sel(system=system)
        tn = ds["tn"].values
        bounded, runaway = [], []
        # the case with the largest tail motion underneath, the smallest on top, so that none is hidden
        size = [float(np.nanmax(np.abs(sub[f"x_{state}"].isel(case=c).values[tn >= D.tail_start(ds)]), initial=0.0))
                for c in range(sub.sizes["case"])]
        depth = {c: 2 + r for r, c in enumerate(np.argsort(size)[::-1])}
        for c in range(sub.sizes["case"]):
            y = _scaled(state, sub[f"x_{state}"].isel(case=c).values)
            st = int(sub["status"].isel(case=c))
            label = view.panels[pname].case_labels[c]
            style = CASE_STYLES[c % len(CASE_STYLES)]
            if st != 0:
                label += f" — {STATUS_TEXT.get(st, 'failed')}"
                last = np.flatnonzero(np.isfinite(y))
                if st == 1 and last.size:               # diverged: mark where it left the bounds
                    i = int(last[-1])
                    label += f" at $t_n$ = {tn[i]:.0f}"
                    runaway.append(np.nanmax(np.abs(y)))
                    ax.plot(tn[i], y[i], marker="^" if y[i] > 0 else "v", color=style["color"], ms=7, zorder=5)
            elif "outcome" in sub:
                label += f" — {OUTCOME_TEXT.get(int(sub['outcome'].isel(case=c)), '?')}"
            ax.plot(tn, y, label=label, zorder=depth[c], **style)
            if st == 0:
                bounded.append(np.nanmax(np.abs(y)))
        if bounded:
            lim = 1.15 * max(bounded)
            if runaway and max(runaway) > lim:
                # a run-away case: linear over the bounded ones, logarithmic beyond, up to where it went
                top = 2.0 * max(runaway)
                ax.set_yscale("symlog", linthresh=lim, linscale=2.0)
                ax.set_ylim(-top, top)
                ax.axhspan(lim, top, color="0.93", zorder=0)
                ax.axhspan(-top, -lim, color="0.93", zorder=0)
                ax.text(0.995, 0.97, f"logarithmic beyond ±{lim:.2g} {DISPLAY_UNITS.get(state, (1, ''))[1]}",
                        transform=ax.transAxes, ha="right",
                        va="top", fontsize=6.5, color="0.35")
            else:
                ax.set_ylim(-lim, lim)
        ax.set_xlim(tn[0], tn[-1])
        if tn[-1] > 2000:                                  # a long run: its start linear, its approach to the limit log
            ax.set_xscale("symlog", linthresh=100.0, linscale=1.5)
            ax.set_xlim(0.0, tn[-1])
        ax.set_xlabel(r"$t_n = \omega_n t$" + (" (linear to 100, logarithmic beyond)" if tn[-1] > 2000 else ""))
        ax.set_ylabel(_state_label(state))
        ax.set_title(_title(view, pname, system, len(panels), _single_system(panels) is not None), fontsize=9)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, frameon=False)
    _suptitle(fig, panels, view)
    return fig


#: Display units of the phase portraits and Poincaré sections: (factor from SI, unit) per state.
DISPLAY_UNITS = {"eps": (1e6, "µm"), "eps_b": (1e6, "µm"), "deps": (1e3, "mm/s"), "deps_b": (1e3, "mm/s")}
#: A limit set spanning less than this share of the portrait's width or height also gets an enlarged inset.
SMALL_LIMIT_SET = 0.3


def _state_label(state: str) -> str:
    """The axis label of a state in its display unit (``DISPLAY_UNITS``), e.g. "ε̇ (mm/s)"."""
    name = STATE_LABELS.get(state, state).split(" (")[0]
    return f"{name} ({DISPLAY_UNITS[state][1]})" if state in DISPLAY_UNITS else STATE_LABELS.get(state, state)


def _scaled(state: str, values):
    return np.asarray(values) * DISPLAY_UNITS.get(state, (1.0, ""))[0]


def _limit_set_share(x: np.ndarray, y: np.ndarray, tail: np.ndarray) -> float:
    """The larger of the tail's width and height, each as a share of the whole portrait's (1 without a tail)."""
    finite = np.isfinite(x) & np.isfinite(y)
    late = tail & finite
    if not late.any():
        return 1.0
    return max(float(np.ptp(v[late])) / max(float(np.ptp(v[finite])), 1e-300) for v in (x, y))


def phase(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 15: phase portraits; the transient grey, the tail (limit cycle or attractor) red; a limit set that is
    small against its transient is enlarged in an inset."""
    n = len(panels)
    ncols = min(2, n)
    fig, axes = plt.subplots(math.ceil(n / ncols), ncols, figsize=(4.2 * ncols, 3.4 * math.ceil(n / ncols)),
                             squeeze=False, constrained_layout=True)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for (pname, ds), ax in zip(panels.items(), axes.flat):
        shows = list(view.panels[pname].show) or ["eps", "deps"]
        xs, ys = shows[0], shows[1]
        system = str(ds["system"].values[0])
        sub = ds.sel(system=system).isel(case=0)
        tn = ds["tn"].values
        tail = tn >= D.tail_start(ds)
        x, y = _scaled(xs, sub[f"x_{xs}"].values), _scaled(ys, sub[f"x_{ys}"].values)
        ax.plot(x[~tail], y[~tail], color="0.7", lw=0.5, label="transient")
        ax.plot(x[tail], y[tail], color=BOUNDARY_COLOUR, lw=0.8, label="limit set (tail)")
        ax.set_xlabel(_state_label(xs))
        ax.set_ylabel(_state_label(ys))
        amp = _scaled(ys, float(sub[f"amp_{ys}"])) if f"amp_{ys}" in sub else float("nan")
        reached = (f" ({OUTCOME_TEXT.get(int(sub['outcome']), '?')})" if "outcome" in sub else "")
        order = ("ki", "kp", "kd")                                   # as the paper's caption lists them
        case = sorted(D.case_params(ds, 0).items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else 9)
        gains = ", ".join(f"{SYMBOLS.get(k, k)} = {_short_number(v)}" for k, v in case)
        ax.set_title(f"{view.panels[pname].title or pname}\n" + gains
                     + (f"\ntail amplitude of {_state_label(ys).split(' (')[0]} {amp:.2g} {DISPLAY_UNITS[ys][1]}"
                        if np.isfinite(amp) and ys in DISPLAY_UNITS else "") + reached, fontsize=8)
        ax.legend(loc="upper right", fontsize=6.5, framealpha=0.85)
        if _limit_set_share(x, y, tail) < SMALL_LIMIT_SET:
            ins = ax.inset_axes([0.60, 0.05, 0.38, 0.36])
            ins.plot(x[tail], y[tail], color=BOUNDARY_COLOUR, lw=0.8)
            ins.set_facecolor("white")
            ins.tick_params(labelsize=6, length=2, pad=1.5)
            ins.set_title("limit set, enlarged", fontsize=6.5, pad=2)
            ax.indicate_inset_zoom(ins, edgecolor="0.35", lw=0.6)
    _suptitle(fig, panels, view)
    return fig


def cycles(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 16: limit cycles over (dimensional) time, systems overlaid, a few periods of the tail."""
    fig, ax = plt.subplots(figsize=(6.4, 3.2), constrained_layout=True)
    styles = {"alpha": dict(color="#1f77b4", ls=":", lw=1.6), "beta": dict(color="#d62728", ls="-", lw=1.2)}
    periods = []
    for ds in panels.values():
        system = str(ds["system"].values[0])
        sub = ds.sel(system=system).isel(case=0)
        periods.append(float(sub["period"]))
    window = 4 * np.nanmax(periods) if np.isfinite(np.nanmax(periods)) else None
    for ds in panels.values():
        system = str(ds["system"].values[0])
        sub = ds.sel(system=system).isel(case=0)
        t = sub[D.TIME].values
        y = sub["x_deps"].values
        keep = t >= (t[-1] - window) if window else slice(None)
        ax.plot(1e3 * (t[keep] - t[keep][0]), _scaled("deps", y[keep]), label=f"{SYSTEM_TITLES[system]}: amplitude "
                f"{_scaled('deps', float(sub['amp_deps'])):.2g} {DISPLAY_UNITS['deps'][1]}, period "
                f"{1e3 * float(sub['period']):.3g} ms", **styles[system])
    ax.set_xlabel("time within the tail (ms)")
    ax.set_ylabel(_state_label("deps"))
    fig.legend(loc="outside lower center", fontsize=7, frameon=False, ncol=1)   # below: it hides no peak
    _suptitle(fig, panels, view)
    return fig


def section(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Poincaré sections: (ε, ε̇_b) where ε̇ crosses zero upwards, one panel per case; a ``lyapunov`` panel's
    λ_max ± its standard error at the same case goes into the section's title."""
    lyap = next((ds for ds in panels.values() if ds.attrs.get(D.ROLE) == "lyapunov"), None)
    sections = {k: ds for k, ds in panels.items() if ds.attrs.get(D.ROLE) != "lyapunov"}
    n = len(sections)
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, 3.5), squeeze=False, constrained_layout=True)
    for (pname, ds), ax in zip(sections.items(), axes[0]):
        system = str(ds["system"].values[0])
        sub = ds.sel(system=system).isel(case=0)
        count = int(sub["n_crossings"])
        x = _scaled("eps", sub["section_eps"].values[:count])
        y = _scaled("deps_b", sub["section_deps_b"].values[:count])
        ax.plot(x, y, ".", ms=1.6, color=BOUNDARY_COLOUR, alpha=0.7, rasterized=True)
        ax.set_xlabel(_state_label("eps"))
        ax.set_ylabel(_state_label("deps_b"))
        exponent = ""
        if lyap is not None:
            case = D.case_params(ds, 0)
            for i in range(lyap.sizes["case"]):
                if D.case_params(lyap, i) == case:
                    lam = lyap.sel(system=system).isel(case=i)
                    exponent = (f"\nλ_max = {float(lam.lyapunov):.3g} ± {float(lam.lyapunov_stderr):.2g} 1/s "
                                f"(λ_max/ω_n = {float(lam.lyapunov_n):.3g})")
        ax.set_title(f"{view.panels[pname].title or pname}\n{count} crossings{exponent}", fontsize=8.5)
    _suptitle(fig, sections, view)
    return fig


def lyapmap(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """λ_max/ω_n over a plane (diverging colours: blue contracting, red chaotic), linear boundary in black."""
    lin, lyap = D.role(panels, "linear"), D.role(panels, "lyapunov")
    _, xname, yname = _plane(lin)
    systems = list(lyap["system"].values)
    fig, axes = plt.subplots(1, len(systems), figsize=(4.8 * len(systems), 3.8), squeeze=False,
                             constrained_layout=True)
    lam = lyap["lyapunov_n"].values
    top = float(np.nanmax(np.abs(lam))) if np.isfinite(lam).any() else 1.0
    norm = TwoSlopeNorm(vmin=-top, vcenter=0.0, vmax=top)
    for ax, system in zip(axes[0], systems):
        sub = lyap.sel(system=system)
        mesh = ax.pcolormesh(lyap[xname].values, lyap[yname].values, sub["lyapunov_n"].transpose(yname, xname).values,
                             cmap="RdBu_r", norm=norm, shading="nearest", rasterized=True)
        bad = sub["status"].transpose(yname, xname).values != 0
        if bad.any():
            yy, xx = np.meshgrid(lyap[yname].values, lyap[xname].values, indexing="ij")
            ax.plot(xx[bad], yy[bad], "x", color="k", ms=4, ls="none", label="diverged / failed")
            ax.legend(loc="lower right", fontsize=7)
        _boundary(ax, lin.sel(system=system), colour="k", lw=1.2)
        _setup(ax, lyap, xname, yname)
        _mark_default(ax, lyap, xname, yname)
        ax.set_title(f"{lyap.sizes[xname]} × {lyap.sizes[yname]} runs" if _names_system(view.title, system)
                     else SYSTEM_TITLES.get(system, system))
        fig.colorbar(mesh, ax=ax, label=r"$\lambda_{max}/\omega_n$")
    _suptitle(fig, panels, view)
    return fig


HOPF_COLOURS = {-1: "#1f5fb4", 1: "#d62728", 0: "0.5"}       # supercritical, subcritical, undetermined
HOPF_SPECIAL_MARKS = {"bogdanov_takens": ("s", "#2ca02c", "Bogdanov–Takens"),
                      "zero_hopf": ("D", "#8c564b", "zero–Hopf"),
                      "double_hopf": ("X", "k", "double Hopf"),
                      "generalized_hopf": ("*", "#e377c2", "generalized Hopf (l1 = 0)")}


def _hopf_runs(sub: xr.Dataset):
    """Runs of consecutive curve points with one criticality and one boundary flag (each run extended by
    the next point of its curve, so the coloured pieces join)."""
    x, y = sub["hopf_x"].values, sub["hopf_y"].values
    crit, onb, idx = sub["hopf_criticality"].values, sub["hopf_on_boundary"].values, sub["hopf_curve_index"].values
    start = 0
    for i in range(1, len(x) + 1):
        if i == len(x) or idx[i] != idx[start] or crit[i] != crit[start] or onb[i] != onb[start]:
            if idx[start] >= 0:
                stop = i + 1 if i < len(x) and idx[i] == idx[start] else i
                yield x[start:stop], y[start:stop], int(crit[start]), bool(onb[start])
            start = i


def hopf(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Hopf curves from continuation coloured by the sign of l1, solid on the stability boundary,
    special points marked, over the linear stable region; a subplot per panel and system, and per
    family member where the panel has an axis beyond its plane."""
    fig, cells = _layout(panels, width=3.6, height=3.1, expand_families=True)
    kinds = [k for k in HOPF_SPECIAL_MARKS]
    for (pname, system, member), ax in cells:
        ds = panels[pname]
        sub = ds.sel(system=system).isel(member)
        xname, yname = _stable_region(ax, ds, sub)
        for xs, ys, crit, onb in _hopf_runs(sub):
            ax.plot(xs, ys, color=HOPF_COLOURS[crit], lw=1.9 if onb else 0.8, ls="-" if onb else "--",
                    zorder=3 if onb else 2)
        code = sub["special_kind"].values
        for k, kind in enumerate(kinds):
            at = code == k
            if at.any():
                marker, colour, _ = HOPF_SPECIAL_MARKS[kind]
                ax.plot(sub["special_x"].values[at], sub["special_y"].values[at], marker=marker, color=colour,
                        mec="k", mew=0.5, ms=8 if marker == "*" else 6, ls="none", zorder=5)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        title = _title(view, pname, system, len(panels)).replace(" — ", "\n")
        ax.set_title(title + (f"\n{_member_title(ds, member)}" if member else ""), fontsize=9.5)
    handles = [plt.Rectangle((0, 0), 1, 1, fc=STABLE_COLOUR, ec="none"),
               plt.Line2D([], [], color=HOPF_COLOURS[-1], lw=1.9), plt.Line2D([], [], color=HOPF_COLOURS[1], lw=1.9),
               plt.Line2D([], [], color="0.3", lw=0.8, ls="--")]
    found = {int(c) for ds in panels.values() for c in np.unique(ds["hopf_criticality"].values)}
    labels = ["linearly stable", "supercritical Hopf (l1 < 0)" + ("" if -1 in found else ": none here"),
              "subcritical Hopf (l1 > 0)" + ("" if 1 in found else ": none here"),
              "Hopf curve inside the unstable region"]
    present = {int(c) for ds in panels.values() for c in np.unique(ds["special_kind"].values) if c >= 0}
    for k, kind in enumerate(kinds):
        if k in present:
            marker, colour, label = HOPF_SPECIAL_MARKS[kind]
            handles.append(plt.Line2D([], [], marker=marker, color=colour, mec="k", mew=0.5, ls="none",
                                      ms=8 if marker == "*" else 6))
            labels.append(label)
    handles.append(plt.Line2D([], [], marker="*", ms=9, mfc="gold", mec="k", ls="none"))
    labels.append("default parameters")
    fig.legend(handles, labels, loc="outside lower center", ncol=4, frameon=False)
    vrs = {float(D.params(ds).vr) for ds in panels.values()}
    # one v_r for every panel (not a family, nor derived from one): in the title; else the panel or
    # member titles name it
    varies = any("vr" in D.families(ds) or "vr" in D.derived(ds) for ds in panels.values())
    fig.suptitle(f"{view.title}   ($v_r$ = {_fmt(vrs.pop(), 'vr')})" if len(vrs) == 1 and not varies
                 else view.title)
    return fig


# -- friction identification (appendix) ------------------------------------------------------------

def _estimate_table(ax, ds, corner="upper left"):
    rows = []
    for i, name in enumerate(ds.parameter.values):
        est, lo, hi, prior = (_short_number(float(ds[v].values[i]), digits=4)
                              for v in ("estimate", "ci_low", "ci_high", "prior"))
        rows.append(f"{SYMBOLS.get(str(name), name)} = {est} [{lo}, {hi}] {ds.units.values[i]}   (Table 1: {prior})")
    pct = 100 * float(ds.attrs.get("confidence", 0.95))
    x, ha = (0.98, "right") if corner.endswith("right") else (0.02, "left")
    ax.text(x, 0.98, f"estimate [{pct:g} % interval]\n" + "\n".join(rows), transform=ax.transAxes, va="top",
            ha=ha, fontsize=7, bbox=dict(fc="white", ec="0.8", alpha=0.9, pad=3))


def stribeck(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 18: measured steady-state friction and the fitted Stribeck curve (Eq. 37)."""
    ds = D.role(panels, "steady_state")
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    ax.plot(1e3 * ds.velocity.values, ds.force.values, "o", ms=3.5, mfc="none", color="k", label="measured")
    ax.plot(1e3 * ds.velocity_curve.values, ds.force_model.values, "-", color=BOUNDARY_COLOUR, lw=1.5,
            label=f"identified (loss {ds.attrs.get('loss')}, rms {float(ds.attrs.get('residual_rms')):.3g} N)")
    ax.set_xscale("log")
    ax.set_xlabel(r"velocity $v$ (mm/s)")
    ax.set_ylabel(r"steady-state friction $f_{f,ss}$ (N)")
    ax.legend(loc="lower left", fontsize=7.5)               # the lower right holds the Stribeck minimum
    _estimate_table(ax, ds)
    fig.suptitle(view.title)
    return fig


def frf(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 19: measured and identified FRF magnitude (Eq. 40)."""
    ds = D.role(panels, "frf")
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    ax.loglog(ds.frequency.values, ds.magnitude.values, "o", ms=3.5, mfc="none", color="k", label="measured")
    ax.loglog(ds.frequency_curve.values, ds.magnitude_model.values, "-", color=BOUNDARY_COLOUR, lw=1.5,
              label=f"identified (rms {100 * float(ds.attrs.get('residual_rms')):.2g} % in magnitude)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"$|G(j2\pi f)|$ (m/N)")
    ax.legend(loc="lower left", fontsize=7.5)
    top = float(np.nanmax(np.concatenate([ds.magnitude.values, ds.magnitude_model.values])))
    ax.set_ylim(top=12.0 * top)                                  # headroom: the estimates sit above the resonance
    _estimate_table(ax, ds, "upper right")
    fig.suptitle(view.title)
    return fig


# -- limit-cycle branches (beyond the paper) --------------------------------------------------------------

CYCLE_SPECIAL_MARKS = {"hopf": ("H", "o", "k"), "sticking": ("S", "s", "#2ca02c"),
                       "period_doubling": ("PD", "D", "#d62728"),
                       "fold": ("F", "v", "#9467bd"), "torus": ("NS", "^", "#ff7f0e")}
BRANCH_COLOURS = ("#1f4e9c", "#d62728", "#2ca02c", "#9467bd", "#8c564b")


def _branch_line(ds: xr.Dataset, par: str):
    """The points of a branch (parameter, amplitude of ε̇ in mm/s) with its located stability changes (period
    doubling, torus, fold) inserted where they lie, and the stability of each segment between consecutive points."""
    x, amp = list(ds[par].values), list(1e3 * ds.amp_deps.values)
    stable = [bool(v) for v in ds.stable.values]
    joints = [False] * len(x)
    inserts = [(int(ds.special_index.values[q]), q) for q, k in enumerate(ds.special_kind.values)
               if str(k) in ("period_doubling", "torus", "fold") and int(ds.special_index.values[q]) > 0]
    for where, q in sorted(inserts, reverse=True):          # from the back, so earlier indices stay valid
        x.insert(where, float(ds[f"special_{par}"].values[q]))
        amp.insert(where, 1e3 * float(ds.special_amplitude.values[q]))
        stable.insert(where, stable[where - 1])
        joints.insert(where, True)
    seg = [stable[i + 1] if joints[i] else stable[i] for i in range(len(x) - 1)]
    return np.array(x), np.array(amp), seg


def _style_runs(seg):
    """[i, j] point ranges over which the segments share one stability (consecutive runs share a point)."""
    out, start = [], 0
    for i in range(1, len(seg) + 1):
        if i == len(seg) or seg[i] != seg[start]:
            out.append((start, i, seg[start]))
            start = i
    return out


def _tick_text(v: float) -> str:
    """A tick label: plain between 0.01 and 10^4, else a × 10^n (10^n for a = 1)."""
    if v == 0 or 0.01 <= abs(v) < 1e4:
        return f"{v:g}"
    e = int(math.floor(math.log10(abs(v)) + 1e-9))
    m = v / 10.0 ** e
    return f"$10^{{{e}}}$" if abs(m - 1) < 1e-9 else f"${m:.3g}\\times10^{{{e}}}$"


def _log_ticks(axis, lo: float, hi: float) -> None:
    """Major ticks of a log axis over [lo, hi] at 1, 2, 5 × 10^k (or every digit, if that leaves fewer than three;
    or decades, if it gives more than seven), labelled by :func:`_tick_text`; unlabelled minor ticks."""
    lo, hi = min(lo, hi), max(lo, hi)
    decades = range(int(math.floor(math.log10(lo))) - 1, int(math.ceil(math.log10(hi))) + 1)
    ticks = []
    for subs in ((1, 2, 5), tuple(range(1, 10))):
        ticks = [d * 10.0 ** k for k in decades for d in subs if lo <= d * 10.0 ** k <= hi]
        if len(ticks) >= 3:
            break
    if len(ticks) > 7:
        ticks = [10.0 ** k for k in decades if lo <= 10.0 ** k <= hi] or ticks
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(lambda v, _: _tick_text(v)))
    axis.set_minor_locator(LogLocator(subs=tuple(range(2, 10))))
    axis.set_minor_formatter(NullFormatter())


def _lin_ticks(axis, n: int = 3) -> None:
    axis.set_major_locator(MaxNLocator(n))
    axis.set_major_formatter(FuncFormatter(lambda v, _: _tick_text(v)))


def _branch_colour(ds: xr.Dataset) -> str:
    """A branch's colour: by its period (its level), side branches in the colour of their period."""
    return BRANCH_COLOURS[int(ds.attrs.get("level", 0)) % len(BRANCH_COLOURS)]


def _draw_amplitudes(ax, group: list[xr.Dataset], par: str, window=None, legend: bool = True) -> list:
    """The branches' amplitude of ε̇ against the parameter on ``ax`` (stable solid, unstable dashed) and their special
    points' markers; the special points inside ``window`` (or all) returned as (x, y, text, colour)."""
    labels, named = [], set()
    for ds in group:
        colour, level = _branch_colour(ds), int(ds.attrs.get("level", 0))
        x, amp, seg = _branch_line(ds, par)
        multiple = int(ds.attrs.get("period_multiple", 2 ** level))
        side = not cycle_store.in_cascade(ds)     # beneath the cascade's lines: along its parent both show
        for i, j, st in _style_runs(seg):
            label = f"period-{multiple} branch" if legend and multiple not in named else None
            named.add(multiple)
            ax.plot(x[i:j + 1], amp[i:j + 1], color=colour, lw=(1.5 if st else 1.1) + (0.9 if side else 0.0),
                    ls="-" if st else "--", label=label, zorder=1.5 if side else 2)
        for q, kind in enumerate(ds.special_kind.values):
            if level > 0 and q == 0:
                continue                     # a doubled branch starts at its parent's period doubling
            text, marker, mc = CYCLE_SPECIAL_MARKS.get(str(kind), ("?", "x", "k"))
            xv, yv = float(ds[f"special_{par}"].values[q]), 1e3 * float(ds.special_amplitude.values[q])
            ax.plot(xv, yv, marker=marker, ms=6 if window is None else 5, mfc=mc, mec="k", mew=0.6, ls="none",
                    zorder=6 if kind != "sticking" else 7)
            if window is None or window[0] <= xv <= window[1]:
                labels.append((xv, yv, text, mc))
    return labels


def _place_labels(ax, items: list, fontsize: float = 7.0) -> None:
    """Labels beside their points without overlapping each other: for each point (in order of x) the first of a few
    offsets whose box is clear of the labels placed so far and of the other points; a thin leader line where the
    label sits away from its point."""
    fig = ax.figure
    fig.canvas.draw_idle()
    to_px = ax.transData.transform
    pts = np.array([to_px((x, y)) for x, y, _, _ in items]) if items else np.empty((0, 2))
    char_w, h = 0.62 * fontsize * fig.dpi / 72, 1.05 * fontsize * fig.dpi / 72
    unit = fontsize * fig.dpi / 72
    offsets = [(0.5, 0.6), (0.5, -1.6), (-1.0, 0.6), (-1.0, -1.6), (0.5, 1.9), (0.5, -2.9), (-1.0, 1.9),
               (-1.0, -2.9), (1.9, 0.6), (1.9, -1.6), (0.5, 3.2), (0.5, -4.2), (-1.0, 3.2), (-1.0, -4.2)]
    placed: list[tuple[float, float, float, float]] = []
    for n in np.argsort(pts[:, 0], kind="stable"):
        x, y, text, colour = items[n]
        w = char_w * len(text)
        px, py = pts[n]
        choice = None
        for ox, oy in offsets:
            dx = ox * unit if ox > 0 else ox * unit - w + unit
            box = (px + dx, py + oy * unit, px + dx + w, py + oy * unit + h)
            clear = all(box[2] < b[0] or box[0] > b[2] or box[3] < b[1] or box[1] > b[3] for b in placed)
            clear = clear and all(not (box[0] - 3 < qx < box[2] + 3 and box[1] - 3 < qy < box[3] + 3)
                                  for m, (qx, qy) in enumerate(pts) if m != n)
            if clear:
                choice = (dx, oy * unit, box)
                break
        if choice is None:
            dx, dy = offsets[0][0] * unit, offsets[0][1] * unit
            box = (px + dx, py + dy, px + dx + w, py + dy + h)
        else:
            dx, dy, box = choice
        placed.append(box)
        far = abs(dy) > 1.5 * unit or dx < -w
        ax.annotate(text, (x, y), xytext=(dx * 72 / fig.dpi, dy * 72 / fig.dpi), textcoords="offset points",
                    fontsize=fontsize, color=colour, ha="left", va="bottom", zorder=8,
                    arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.5, "shrinkA": 0, "shrinkB": 3}
                    if far else None)


def _zoom_inset(top, group: list[xr.Dataset], par: str, window: tuple, at: tuple) -> None:
    """An inset of ``top`` showing the branches over the parameter window enlarged, its special points labelled."""
    ins = top.inset_axes(at)
    items = _draw_amplitudes(ins, group, par, window, legend=False)
    def inside(ds):          # a branch with a special point of its own in the window sets the inset's height
        return any(window[0] <= float(v) <= window[1] for v in ds[f"special_{par}"].values[1:])

    ys = [1e3 * float(v) for ds in group if inside(ds) for v, x in zip(ds.amp_deps.values, ds[par].values)
          if window[0] <= x <= window[1]] + [y for _, y, _, _ in items]
    if ys:
        pad = 0.12 * (max(ys) - min(ys)) + 1e-3 * max(abs(v) for v in ys)
        ins.set_ylim(min(ys) - pad, max(ys) + 2.2 * pad)
    ins.set_xlim(*window)
    _lin_ticks(ins.xaxis, 3)
    ins.yaxis.set_major_locator(MaxNLocator(4))
    ins.tick_params(labelsize=6, length=2, pad=1.5)
    ins.set_facecolor("white")
    top.indicate_inset_zoom(ins, edgecolor="0.35", lw=0.6)
    _place_labels(ins, items, 6.5)


def _cascade_table(ax, group: list[xr.Dataset], par: str) -> None:
    """The period doublings of the cascade (each doubled level's start, and the first loss of stability of the last
    level; side branches left out) with the ratios of successive intervals, in a box at the upper right; nothing
    without a doubled level."""
    group = [ds for ds in group if cycle_store.in_cascade(ds)]
    rows = []
    for ds in group[1:]:
        m = int(ds.attrs.get("period_multiple", 2))
        rows.append((m // 2, m, float(ds[f"special_{par}"].values[0])))
    if not rows:
        return
    last = group[-1]
    loses = (last.special_kind.values == "period_doubling") & (last.special_unstable_after.values
                                                               > last.special_unstable_before.values)
    loses[0] = False
    if loses.any():
        m = int(last.attrs.get("period_multiple", 1))
        rows.append((m, 2 * m, float(last[f"special_{par}"].values[np.flatnonzero(loses)[0]])))
    scale = 10.0 ** math.floor(math.log10(max(abs(v) for _, _, v in rows)))
    unit = _tick_text(scale)
    lines = [f"period doublings, {SYMBOLS.get(par, par)} ({unit if scale != 1 else ''}"
             f"{' ' if scale != 1 else ''}{group[0][par].attrs.get('units', '')}):"]
    lines += [f"  {a} → {b}:  {v / scale:.5f}" for a, b, v in rows]
    values = [v for _, _, v in rows]
    ratios = [(values[i + 1] - values[i]) / (values[i + 2] - values[i + 1]) for i in range(len(values) - 2)]
    if ratios:
        lines.append("  interval ratios: " + ", ".join(f"{r:.2f}" for r in ratios))
    ax.text(0.985, 0.975, "\n".join(lines), transform=ax.transAxes, ha="right", va="top", fontsize=6.5,
            family="DejaVu Sans", bbox={"boxstyle": "round,pad=0.35", "fc": "white", "ec": "0.6", "lw": 0.6})


def branches(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Limit-cycle branches: amplitude of ε̇ against the continued parameter (top) and the largest nontrivial
    Floquet multiplier modulus (bottom); stable solid, unstable dashed; special points marked and labelled, the
    crowded ones in insets (the panel's ``zoom`` windows) and the doubled branches in colours by period."""
    by_panel = cycle_store.cycle_branches(panels)
    cols = list(by_panel)
    fig, axes = plt.subplots(2, len(cols), figsize=(5.6 * len(cols), 7.0), squeeze=False, sharex="col",
                             constrained_layout=True, gridspec_kw={"height_ratios": [1.7, 1]})
    for c, pname in enumerate(cols):
        top, bottom = axes[0, c], axes[1, c]
        group = by_panel[pname]
        par = str(group[0].attrs["parameter"])
        pview = view.panels.get(pname)
        zooms = tuple(pview.zoom) if pview is not None else ()
        items = _draw_amplitudes(top, group, par)
        for ds in group:
            colour, level = _branch_colour(ds), int(ds.attrs.get("level", 0))
            xp = ds[par].values
            mod = np.hypot(ds.multiplier_real.values[:, 1:], ds.multiplier_imag.values[:, 1:]).max(axis=1)
            for i, j, st in _style_runs(list(ds.stable.values[:-1])):
                bottom.plot(xp[i:j + 1], mod[i:j + 1], color=colour, lw=1.5 if st else 1.1, ls="-" if st else "--")
            for q, kind in enumerate(ds.special_kind.values):
                if not (level > 0 and q == 0):
                    mc = CYCLE_SPECIAL_MARKS.get(str(kind), ("?", "x", "k"))[2]
                    bottom.axvline(float(ds[f"special_{par}"].values[q]), color=mc, lw=0.5, alpha=0.6)
        for kind, (text, marker, mc) in CYCLE_SPECIAL_MARKS.items():
            if any(kind in ds.special_kind.values for ds in group):
                top.plot([], [], marker=marker, mfc=mc, mec="k", mew=0.6, ls="none",
                         label=f"{text}: {kind.replace('_', ' ')}" + (" (v = 0)" if kind == "sticking" else ""))
        top.plot([], [], color="0.3", ls="--", lw=1.1, label="unstable")
        top.legend(loc="upper left", fontsize=6.5, ncol=2, framealpha=0.9)
        top.set_ylabel(r"amplitude of $\dot\varepsilon$ (mm/s)")
        top.set_title(pview.title if pview is not None else pname)
        log_x = group[0][par].attrs.get("scale") == "log"
        if log_x:
            top.set_xscale("log")
        lo = min(min(float(ds[par].min()), float(ds[f"special_{par}"].min())) for ds in group)
        hi = max(max(float(ds[par].max()), float(ds[f"special_{par}"].max())) for ds in group)
        span = (hi / lo) ** 0.03 if log_x else None
        top.set_xlim(*((lo / span, hi * span) if log_x else (lo - 0.03 * (hi - lo), hi + 0.03 * (hi - lo))))
        ytop = top.get_ylim()
        top.set_ylim(ytop[0], ytop[1] + 0.32 * (ytop[1] - ytop[0]))        # room for the legend above the branches
        if log_x:
            _log_ticks(top.xaxis, *top.get_xlim())
        bottom.axhline(1.0, color="0.4", lw=0.8)
        bottom.set_yscale("log")
        _log_ticks(bottom.yaxis, *bottom.get_ylim())
        bottom.set_ylabel(r"max nontrivial $|m|$ (Floquet)")
        bottom.set_xlabel(axis_label(group[0][par]))
        _cascade_table(top, group, par)
        zoomed = [it for it in items if not any(w[0] <= it[0] <= w[1] for w, _ in zooms)]
        _place_labels(top, zoomed)
        for window, at in zooms:
            _zoom_inset(top, group, par, window, at)
    fig.suptitle(view.title)
    return fig


# -- orbits and coexisting attractors (beyond the paper) ---------------------------------------------

#: Section values closer than this many |v_r| are one point of an orbit (period counting, Fig. 24).
SECTION_TOL = 1e-3


def _line_axis(ds: xr.Dataset) -> str:
    """The one grid axis of a panel computed along a line."""
    return next(d for d in ds["status"].dims if d != D.SYSTEM)


def hopf_crossings(lin: xr.Dataset, name: str) -> list[float]:
    """Where the stored margin along ``name`` changes sign from stable to unstable (interpolated, log axis)."""
    x = lin[name].values
    log = lin[name].attrs.get("scale") == "log"
    up, w = upward_crossings(lin["margin"].values)
    c = at_crossings(np.log(x) if log else x, np.flatnonzero(up), w)
    return [float(v) for v in (np.exp(c) if log else c)]


def orbit(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 24: the orbit diagram (section values after the transient) along one parameter, the number of
    distinct section points, and the largest Lyapunov exponent beneath; the linear (Hopf) limit dashed."""
    sec, lyap = D.role(panels, "poincare"), D.role(panels, "lyapunov")
    lin = next((ds for ds in panels.values() if ds.attrs.get(D.ROLE) == "linear"), None)
    system = str(sec["system"].values[0])
    sec, lyap = sec.sel(system=system), lyap.sel(system=system)
    name = _line_axis(sec)
    state = "deps" if "section_deps" in sec else next(v[len("section_"):] for v in sec.data_vars
                                                        if v.startswith("section_"))
    vr = abs(float(D.params(sec).vr))
    fig, (a0, a1, a2) = plt.subplots(3, 1, figsize=(7.4, 7.0), sharex=True, constrained_layout=True,
                                     gridspec_kw={"height_ratios": [3.0, 1.0, 1.6]})
    x = sec[name].values
    vals = sec[f"section_{state}"].values
    scale = 1e3 if state.startswith("deps") else 1.0
    xx = np.broadcast_to(x[:, None], vals.shape)
    keep = np.isfinite(vals)
    a0.plot(xx[keep], scale * vals[keep], ",", color="k", alpha=0.6, rasterized=True)
    a0.plot(xx[keep], scale * vals[keep], ".", ms=0.8, color="k", alpha=0.35, rasterized=True)
    a0.set_ylabel(f"{STATE_LABELS[state].split(' (')[0]} on the section" + (" (mm/s)" if scale != 1 else ""))
    a0.set_title(view.panels[sec.attrs[D.PANEL]].title or "Poincaré section", fontsize=8.5)
    counts = distinct_counts(vals, SECTION_TOL * vr, SECTION_TOL * vr)
    a1.step(x, np.maximum(counts, 0.7), where="mid", color="#3b6fb6", lw=1.0)
    a1.set_yscale("log")
    a1.set_yticks([1, 2, 4, 8, 100])
    a1.set_yticklabels(["1", "2", "4", "8", "100"])
    a1.set_ylim(0.7, max(200, counts.max() * 1.5))
    a1.set_ylabel("distinct\npoints")
    lam = lyap["lyapunov_n"].values
    a2.plot(lyap[name].values, lam, ".-", ms=2.0, lw=0.6, color=BOUNDARY_COLOUR)
    a2.axhline(0.0, color="k", lw=0.8)
    a2.set_ylabel(r"$\lambda_{max}/\omega_n$")
    a2.set_xlabel(axis_label(sec[name]))
    if sec[name].attrs.get("scale") == "log":
        a2.set_xscale("log")
        a2.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        a2.xaxis.set_major_formatter(FuncFormatter(_short_number))
        a2.xaxis.set_minor_formatter(NullFormatter())
    a2.set_xlim(float(x.min()), float(x.max()))
    for h in hopf_crossings(lin.sel(system=system), name) if lin is not None else []:
        for ax in (a0, a1, a2):
            ax.axvline(h, color="#555555", ls="--", lw=0.9)
        a0.annotate(f"Hopf (linear)\n{SYMBOLS.get(name, name)} = {h:.3g}", (h, 0.97),
                    xycoords=("data", "axes fraction"), xytext=(4, 0), textcoords="offset points", va="top",
                    fontsize=7.5, color="#333333")
    _suptitle(fig, panels, view)
    return fig


END_STATE_COLOURS = ("#bbbbbb", "#cfe3f5", "#f39c34", "#7b1fa2", "#2b0a3d")   # none of them a boundary colour
END_STATE_LABELS = ("none reached by the horizon", "one end state", "two coexisting", "three coexisting",
                    "four or more")


def _short_number(v: float, _=None, digits: int = 3) -> str:
    """A tick label: 2e6, 1.2e5, 45, 0.5 (no "e+06"), to ``digits`` significant digits."""
    k = int(np.floor(np.log10(abs(v)))) if v else 0
    return f"{v / 10 ** k:.{digits}g}e{k}" if abs(k) >= 3 else f"{v:.{digits}g}"


def _narrow_log_ticks(axis, lo: float, hi: float) -> None:
    """A log axis spanning less than a decade: four or five plain labels instead of crowded 10^k multiples."""
    ticks = [t for t in MaxNLocator(5, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
             if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9)]
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(_short_number))
    axis.set_minor_formatter(NullFormatter())


def coexistence(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 25: the number of distinct end states from several initial states over a plane, beside the largest
    tail amplitude of ε̇ among them; the stability boundary over both — on the left the continued Hopf curve
    coloured by the sign of l1 (subcritical stretches are where the linear map can be optimistic), generalized
    Hopf points starred — and the default gains starred."""
    lin, co = D.role(panels, "hopf"), D.role(panels, "coexistence")
    _, xname, yname = _plane(co)
    systems = list(co["system"].values)
    fig, axes = plt.subplots(len(systems), 2, figsize=(9.0, 3.8 * len(systems)), squeeze=False,
                             constrained_layout=True)
    cmap = ListedColormap(END_STATE_COLOURS)
    amp = co["amp_deps"].max("initial").values
    finite = amp[np.isfinite(amp) & (amp > 0)]
    norm = LogNorm(vmin=max(float(finite.min()), float(finite.max()) * 1e-3) if finite.size else 1e-9,
                   vmax=float(finite.max()) if finite.size else 1.0)
    mesh = None
    labels = ", ".join(str(v) for v in co["initial"].values)
    for r, system in enumerate(systems):
        a0, a1 = axes[r]
        sub, l_sub = co.sel(system=system), lin.sel(system=system)
        n = np.clip(sub["n_end_states"].transpose(yname, xname).values, 0, len(END_STATE_COLOURS) - 1)
        a0.pcolormesh(co[xname].values, co[yname].values, n, cmap=cmap, vmin=-0.5,
                      vmax=len(END_STATE_COLOURS) - 0.5, shading="nearest", rasterized=True)
        both = (sub["coexist"] & sub["linear_stable"]).transpose(yname, xname).values
        yy, xx = np.meshgrid(co[yname].values, co[xname].values, indexing="ij")
        if both.any():
            a0.plot(xx[both], yy[both], "s", mfc="none", mec="k", ms=4.5, mew=0.8, ls="none",
                    label="coexisting, linearly stable")
        present = sorted(set(np.unique(n).tolist()))
        handles = [plt.Rectangle((0, 0), 1, 1, fc=END_STATE_COLOURS[i], ec="0.5", lw=0.5) for i in present]
        leg = [END_STATE_LABELS[i] for i in present]
        if both.any():
            handles.append(a0.lines[-1])
            leg.append("coexisting, linearly stable")
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="none", ec="k", lw=0.5, hatch="////"))
        leg.append("linearly stable")
        crit = set(np.unique(l_sub["hopf_criticality"].values[l_sub["hopf_on_boundary"].values]).tolist())
        for code, text in ((-1, "boundary: supercritical Hopf (l1 < 0)"), (1, "boundary: subcritical Hopf (l1 > 0)")):
            if code in crit:
                handles.append(plt.Line2D([], [], color=HOPF_COLOURS[code], lw=1.9))
                leg.append(text)
        gh = l_sub["special_kind"].values == list(HOPF_SPECIAL_MARKS).index("generalized_hopf")
        if gh.any():
            marker, colour, text = HOPF_SPECIAL_MARKS["generalized_hopf"]
            a0.plot(l_sub["special_x"].values[gh], l_sub["special_y"].values[gh], marker=marker, color=colour,
                    mec="k", mew=0.5, ms=9, ls="none", zorder=6)
            handles.append(plt.Line2D([], [], marker=marker, color=colour, mec="k", mew=0.5, ms=9, ls="none"))
            leg.append(text)
        a0.legend(handles, leg, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, fontsize=6.5, frameon=False)
        stable = l_sub["stable"].transpose(yname, xname).values.astype(float)
        a0.contourf(lin[xname].values, lin[yname].values, stable, levels=[0.5, 1.5], colors="none", hatches=["////"])
        for xs, ys, c, onb in _hopf_runs(l_sub):
            if onb:
                a0.plot(xs, ys, color=HOPF_COLOURS[c], lw=1.9, zorder=4)
        a0.set_title(f"{SYSTEM_TITLES.get(system, system)}: distinct end states from {labels}", fontsize=8.5)
        z = np.clip(sub["amp_deps"].max("initial").transpose(yname, xname).values, norm.vmin, None)
        mesh = a1.pcolormesh(co[xname].values, co[yname].values, z, norm=norm, cmap="magma", shading="nearest",
                             rasterized=True)
        _boundary(a1, l_sub, colour="#1f9bff", lw=1.3)
        a1.set_title(f"{SYSTEM_TITLES.get(system, system)}: largest tail amplitude of " + r"$\dot\varepsilon$",
                     fontsize=8.5)
        for ax in (a0, a1):
            _setup(ax, co, xname, yname)
            _mark_default(ax, co, xname, yname)
            for axis, name in ((ax.xaxis, xname), (ax.yaxis, yname)):
                values = co[name].values
                if co[name].attrs.get("scale") == "log" and values.max() / values.min() < 10:
                    _narrow_log_ticks(axis, values.min(), values.max())
        fig.colorbar(mesh, ax=a1, label=r"max over initial states of amp $\dot\varepsilon$ (m/s)")
    _suptitle(fig, panels, view)
    return fig


# -- the design atlas (Fig. 26): read lazily, reduced chunk by chunk ----------------------------------------

#: the atlas's slices: (x, y, values away from the default design), each at the nearest grid values
ATLAS_SLICES = (
    ("kp", "kd", {}), ("kp", "kd", {"uk": 10.0}), ("kp", "kd", {"uc": 100.0}),
    ("uk", "uc", {}), ("kp", "ki", {}), ("kd", "ki", {}),
)
ATLAS_CMAP = "viridis"
ATLAS_LINE = "#1f4e8c"


def atlas_reductions(ds: xr.Dataset, system: str) -> dict:
    """What the atlas figure draws, as lazy dask results: the stable share along each dimension and
    over the kp–kd and υk–υc planes (the other dimensions summed out), and slices through the default
    design (Eq. 17, υ = 1; nearest grid values). Nothing is read from the store until it is computed."""
    st = ds["stable"].sel(system=system)
    dims = list(st.dims)
    n = st.size
    out = {("share", d): st.sum([o for o in dims if o != d], dtype="int64") / (n // st.sizes[d]) for d in dims}
    for x, y in (("kp", "kd"), ("uk", "uc")):
        if x in dims and y in dims:
            rest = [o for o in dims if o not in (x, y)]
            out[("share", x, y)] = st.sum(rest, dtype="int64") / (n // (st.sizes[x] * st.sizes[y]))
    default = DEFAULTS.as_dict()
    for i, (x, y, at) in enumerate(ATLAS_SLICES):
        if x in dims and y in dims:
            where = {d: at.get(d, default[d]) for d in dims if d not in (x, y)}
            out[("slice", i)] = st.sel(where, method="nearest")
    return out


def _num(v: float) -> str:
    """A value for a title: 0.1, 10, 2×10⁴."""
    if v == 0 or 1e-2 <= abs(v) < 1e4:
        return f"{v:.3g}"
    e = int(np.floor(np.log10(abs(v))))
    m = v / 10.0**e
    return f"$10^{{{e}}}$" if abs(m - 1) < 5e-3 else f"${m:.3g}\\times10^{{{e}}}$"


def _share_curve(ax, da: xr.DataArray, name: str, ds: xr.Dataset, default: float, top: float):
    x = da[name].values
    ax.plot(x, da.values, color=ATLAS_LINE, lw=1.3, marker="o", ms=2.0)
    ax.set_xscale("log" if ds[name].attrs.get("scale") == "log" else "linear")
    ax.set_xlim(x.min(), x.max())
    ax.set_ylim(0, top)
    if x.min() <= default <= x.max():
        ax.axvline(default, color=BOUNDARY_COLOUR, lw=0.8, ls="--")
    ax.set_xlabel(axis_label(ds[name]))
    ax.grid(True, lw=0.3, alpha=0.5)


def _slice_map(ax, da: xr.DataArray, x: str, y: str, ds: xr.Dataset) -> str:
    """A slice: stable shaded, its grid boundary, the default gains starred; returns the fixed values."""
    flag = da.transpose(y, x).values.astype(float)
    xs, ys = ds[x].values, ds[y].values
    if flag.any():
        ax.contourf(xs, ys, flag, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
    if 0 < flag.mean() < 1:
        ax.contour(xs, ys, flag, levels=[0.5], colors=[ATLAS_LINE], linewidths=0.9)
    _setup(ax, ds, x, y)
    default = DEFAULTS.as_dict()
    px, py = default[x], default[y]
    if xs.min() <= px <= xs.max() and ys.min() <= py <= ys.max():
        ax.plot(px, py, marker="*", ms=8, mfc="gold", mec="k", mew=0.6, ls="none", zorder=6)
    ax.text(0.04, 0.95, f"{100 * float(flag.mean()):.0f} % stable", transform=ax.transAxes, va="top",
            fontsize=6.5, bbox=dict(fc="white", ec="none", alpha=0.8, pad=1.0))
    fixed = [f"{SYMBOLS.get(k, k)} = {_num(float(da[k]))}" for k in ("kp", "kd", "ki", "uk", "uc")
             if k in da.coords and da[k].ndim == 0]
    return ", ".join(fixed)


def atlas(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """The design atlas: the stable share along each swept dimension (top row), over the kp–kd and
    υk–υc planes (left), and slices through the default design. Reads the store lazily: one
    ``dask.compute`` for everything, every chunk read once, reduced and let go."""
    ds = panels[D.MAIN] if D.MAIN in panels else next(iter(panels.values()))
    system = str(ds["system"].values[0])
    lazy = atlas_reductions(ds, system)
    done = dict(zip(lazy, dask.compute(*lazy.values())))
    dims = [d for d in ds["stable"].dims if d != "system"]
    order = [d for d in ("kp", "kd", "ki", "uk", "uc") if d in dims] + [d for d in dims if d not in
                                                                         ("kp", "kd", "ki", "uk", "uc")]
    fig = plt.figure(figsize=(7.4, 8.4))
    rows = [fig.add_gridspec(1, len(order), left=0.085, right=0.975, top=0.915, bottom=0.755, wspace=0.28),
            fig.add_gridspec(1, 4, left=0.085, right=0.87, top=0.64, bottom=0.42, wspace=0.24),
            fig.add_gridspec(1, 4, left=0.085, right=0.87, top=0.32, bottom=0.10, wspace=0.24)]
    default = DEFAULTS.as_dict()
    letters = iter("abcdefghijklmnopqrstuvwxyz")
    top = 1.1 * max(float(done[("share", d)].max()) for d in order)
    for i, d in enumerate(order):
        ax = fig.add_subplot(rows[0][0, i])
        _share_curve(ax, done[("share", d)], d, ds, default.get(d, np.nan), top)
        ax.xaxis.set_major_locator(LogLocator(base=10, numticks=4))
        ax.set_title(f"({next(letters)}) along {SYMBOLS.get(d, d)}", loc="left")
        if i == 0:
            ax.set_ylabel("stable share")
        else:
            ax.tick_params(labelleft=False)
    cells = [(1, 0, ("share", "kp", "kd"))] + [(1, j + 1, ("slice", j)) for j in (0, 1, 2)]
    cells += [(2, 0, ("share", "uk", "uc"))] + [(2, j - 2, ("slice", j)) for j in (3, 4, 5)]
    mesh, previous_y = None, None
    for row, col, key in cells:
        if key not in done:
            continue
        ax = fig.add_subplot(rows[row][0, col])
        if key[0] == "share":
            x, y = key[1:]
            mesh = ax.pcolormesh(ds[x].values, ds[y].values, done[key].transpose(y, x).values, cmap=ATLAS_CMAP,
                                 vmin=0, vmax=1, shading="nearest", rasterized=True)
            _setup(ax, ds, x, y)
            others = ", ".join(SYMBOLS.get(d, d) for d in order if d not in key[1:])
            ax.set_title(f"({next(letters)}) share over\n{others}", loc="left", fontsize=8.5)
        else:
            x, y, _ = ATLAS_SLICES[key[1]]
            fixed = _slice_map(ax, done[key], x, y, ds)
            first, _, rest = fixed.partition(", ")
            ax.set_title(f"({next(letters)}) {first},\n{rest}", loc="left", fontsize=8)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(LogLocator(base=10, numticks=4))
        if y == previous_y and col > 0:
            ax.set_ylabel("")
            ax.tick_params(labelleft=False)
        elif col > 0:                 # a new quantity on the y axis: its label closer, in the gap of the row
            ax.yaxis.labelpad = 1
        previous_y = y
    if mesh is not None:
        cax = fig.add_axes([0.895, 0.10, 0.016, 0.54])
        fig.colorbar(mesh, cax=cax, label="stable share of the other dimensions")
    handles = [plt.Rectangle((0, 0), 1, 1, fc=STABLE_COLOUR, ec="none"), plt.Line2D([], [], color=ATLAS_LINE, lw=0.9),
               plt.Line2D([], [], marker="*", ms=8, mfc="gold", mec="k", ls="none"),
               plt.Line2D([], [], color=BOUNDARY_COLOUR, lw=0.8, ls="--")]
    fig.legend(handles, ["stable (slice)", "slice boundary (grid)", "default gains (Eq. 17)", "default value"],
               loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=4, frameon=False)
    n = int(np.prod([ds.sizes[d] for d in dims]))
    share = float(done[("share", order[0])].mean())
    fig.suptitle(f"{view.title}: {_num(n)} designs, {100 * share:.1f} % stable", y=0.975)
    return fig


def robust_region(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Nominal stable region (light) and the region stable for every member of the uncertainty set
    (dark), with both refined boundaries; a subplot per panel and system (and family member), two across."""
    cells = [(p, s, m) for p, ds in panels.items() for m in _members(ds, True) for s in ds["system"].values]
    ncols = min(2, len(cells))
    nrows = math.ceil(len(cells) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.3 * ncols, 3.4 * nrows + 0.6), squeeze=False,
                             layout="constrained")
    for ax in axes.flat[len(cells):]:
        ax.set_visible(False)
    for (pname, system, member), ax in zip(cells, axes.flat):
        ds = panels[pname]
        sub = ds.sel(system=system).isel(member)
        xname, yname = _stable_region(ax, ds, sub)
        robust = sub["stable_robust"].transpose(yname, xname).values.astype(float)
        if robust.any():
            ax.contourf(ds[xname].values, ds[yname].values, robust, levels=[0.5, 1.5], colors=[ROBUST_COLOUR])
        ax.plot(sub.nominal_boundary_x.values, sub.nominal_boundary_y.values, color="0.25", lw=1.0, ls="--")
        _boundary(ax, sub)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        title = view.panels[pname].title or _title(view, pname, system, len(panels))
        ax.set_title(title + (f"\n{_member_title(ds, member)}" if member else ""))
        ax.text(0.03, 0.97, f"stable: nominal {100 * float(sub.stable.mean()):.1f}%, robust "
                f"{100 * float(sub.stable_robust.mean()):.1f}% of grid", transform=ax.transAxes,
                va="top", fontsize=7, bbox=dict(fc="white", ec="none", alpha=0.8, pad=1.5))
    handles = [plt.Rectangle((0, 0), 1, 1, fc=STABLE_COLOUR, ec="none"),
               plt.Rectangle((0, 0), 1, 1, fc=ROBUST_COLOUR, ec="none"),
               plt.Line2D([], [], color="0.25", lw=1.0, ls="--"),
               plt.Line2D([], [], color=BOUNDARY_COLOUR, lw=1.4),
               plt.Line2D([], [], marker="*", ms=9, mfc="gold", mec="k", ls="none")]
    fig.legend(handles, ["stable at the nominal parameters", "stable for every member of the set",
                         "nominal boundary", "robust boundary (worst-case max Re λ = 0)", "default gains (Eq. 17)"],
               loc="outside lower center", ncol=3, frameon=False, fontsize=8)
    fig.suptitle(view.title)
    return fig


PARETO_STYLE = {"alpha": ("#1f77b4", "o", "System α: $k_d$, $k_i$ free"),
                "beta": ("#d62728", "s", "System β: $k_d$, $k_i$ free"),
                "beta_fi": ("#2ca02c", "D", "System β: $k_d$, $k_i$, $υ_k$, $υ_c$ free")}


def pareto(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Bandwidth against the least worst-case margin, one line per front (filled markers: non-dominated; star:
    the design optimum the front was continued from), and the design variables that attain each point."""
    ds = D.role(panels, "pareto")
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.6), layout="constrained")
    front, kd_ax, ki_ax, fi_ax = axes.ravel()
    for name in ds.front.values:
        f = ds.sel(front=name)
        colour, marker, label = PARETO_STYLE.get(str(name), ("k", "o", str(name)))
        bw, m, nd = f.bandwidth.values, f.margin_worst.values, f.nondominated.values.astype(bool)
        front.plot(bw, m, color=colour, lw=1.0, alpha=0.7)
        front.plot(bw[nd], m[nd], ls="none", marker=marker, ms=5, color=colour, label=label)
        front.plot(bw[~nd], m[~nd], ls="none", marker=marker, ms=5, mfc="white", color=colour)
        if "design_margin" in f:                       # the design optimum the front was continued from
            front.plot(float(f.design_bandwidth), float(f.design_margin), ls="none", marker="*", ms=12, mfc=colour,
                       mec="k", mew=0.7, zorder=5)
        kd_ax.plot(bw, f.kd.values, color=colour, marker=marker, ms=4, lw=1.0)
        ki_ax.plot(bw, f.ki.values, color=colour, marker=marker, ms=4, lw=1.0)
        if "uk" in str(f.front_variables.values):
            fi_ax.plot(bw, f.uk.values, color=colour, marker=marker, ms=4, lw=1.0, label=r"$υ_k$")
            fi_ax.plot(bw, f.uc.values, color=colour, marker=marker, ms=4, lw=1.0, ls="--", mfc="white",
                       label=r"$υ_c$")
    front.axhline(0.0, color="0.3", lw=0.8)
    front.set_ylabel("least worst-case margin (1/s)")
    front.set_title("(a) Pareto front (filled: non-dominated)")
    if "design_margin" in ds:
        front.plot([], [], ls="none", marker="*", ms=10, mfc="0.6", mec="k", mew=0.7,
                   label="design optimum (make design's search)")
    front.legend(fontsize=7, frameon=False, loc="best")
    for ax, label, title in ((kd_ax, r"$k_d$ (N·s/m)", "(b) derivative gain"),
                             (ki_ax, r"$k_i$ (N/(m·s))", "(c) integral gain"),
                             (fi_ax, "scaling (1)", r"(d) β, FI scalings $υ_k$, $υ_c$ (green front)")):
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.set_title(title)
    if fi_ax.lines:
        fi_ax.legend(fontsize=7, frameon=False, loc="best")
    lo, hi = float(ds.bandwidth.min()), float(ds.bandwidth.max())
    for ax in axes.ravel():
        ax.set_xscale("log")
        ax.set_xlim(lo / 1.08, hi * 1.08)
        ax.set_xlabel(r"bandwidth $\sqrt{k_p/m_\alpha}$ (rad/s)")
        ticks = [v for v in (20, 50, 100, 200, 500, 1000) if lo / 1.1 <= v <= hi * 1.1]
        ax.xaxis.set_major_locator(FixedLocator(ticks))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="major", lw=0.3, alpha=0.5)
    fig.suptitle(view.title)
    return fig


KINDS = {"region": region, "families": families, "classes": classes, "locus": locus, "simmap": simmap,
         "timeseries": timeseries, "phase": phase, "cycles": cycles, "section": section, "lyapmap": lyapmap,
         "stribeck": stribeck, "frf": frf, "hopf": hopf, "branches": branches, "orbit": orbit,
         "coexistence": coexistence, "atlas": atlas, "robust": robust_region, "pareto": pareto}


def draw(view: View, panels: dict[str, xr.Dataset]) -> plt.Figure:
    """The figure ``view.plot`` draws from the stored panels."""
    try:
        fn = KINDS[view.plot]
    except KeyError:
        raise ValueError(f"unknown plot kind {view.plot!r}; known: {', '.join(KINDS)}") from None
    return fn(panels, view)


def save(fig: plt.Figure, png: Path) -> None:
    png = Path(png)
    fig.savefig(png)
    fig.savefig(png.with_suffix(".pdf"))
    plt.close(fig)


# -- Eq. 35 measured (beyond the paper, Fig. 29; helper eq35) ---------------------------------------------

def eq35(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 29: the critical k_d against σ0 (with its σ0 → ∞ limit and Eq. 35) and against v_r (worst case)."""
    ds = D.role(panels, "eq35")
    names = list(ds.system.values)
    fig, axes = plt.subplots(2, len(names), figsize=(3.6 * len(names), 5.8), constrained_layout=True, squeeze=False)
    vs = float(ds.attrs["vs"])
    for c, name in enumerate(names):
        sub = ds.sel(system=name)
        top, bottom = axes[0, c], axes[1, c]
        top.semilogx(sub.sigma0.values, sub.kd_crit.values, "o", color="k", ms=4, label="margin bisection")
        top.semilogx(sub.sigma0.values, sub.kd_crit_routh.values, "x", color=BOUNDARY_COLOUR, ms=6,
                     label="Routh bisection")
        top.axhline(float(sub.kd_limit), color="#1f5fb4", lw=1.2, label=f"σ0 → ∞: {float(sub.kd_limit):.4g}")
        if name == "alpha":
            top.axhline(float(ds.attrs["eq35_derived_at_vr"]), color="#2ca02c", ls="--", lw=1.2,
                        label=f"Eq. 35 derived: {float(ds.attrs['eq35_derived_at_vr']):.4g}")
            top.axhline(float(ds.attrs["eq35_printed_at_vr"]), color="#9467bd", ls=":", lw=1.4,
                        label=f"Eq. 35 printed: {float(ds.attrs['eq35_printed_at_vr']):.4g}")
        top.set_xlabel(r"$\sigma_0$ (N/m)")
        top.set_ylabel(r"critical $k_d$ (N·s/m)")
        top.set_title(f"{SYSTEM_TITLES.get(name, name)}, $v_r$ = {1e3 * float(ds.attrs['vr_params']):.3g} mm/s",
                      fontsize=9)
        top.legend(fontsize=6.5, loc="lower right")
        vr = 1e3 * ds.vr.values
        for regime, colour, label in (("sigma0", "k", f"σ0 = {float(ds.sigma0.values[0]):.3g} N/m"),
                                      ("limit", "#1f5fb4", "σ0 → ∞")):
            r = sub.sel(regime=regime)
            bottom.plot(vr, r.kd_scan.values, "-", color=colour, lw=1.2, label=label)
            bottom.plot(1e3 * float(r.vr_worst), float(r.kd_worst), "o", mfc="none", color=colour, ms=7,
                        label=f"worst $v_r$ = {1e3 * float(r.vr_worst):.4g} mm/s")
        if name == "alpha":
            bottom.plot(vr, ds.eq35_derived.values, "--", color="#2ca02c", lw=1.0, label="Eq. 35 derived")
            bottom.plot(vr, ds.eq35_printed.values, ":", color="#9467bd", lw=1.4, label="Eq. 35 printed")
        bottom.axvline(1e3 * vs / np.sqrt(2), color="0.6", lw=0.8)
        bottom.set_xlabel(r"$v_r$ (mm/s)")
        bottom.set_ylabel(r"critical $k_d$ (N·s/m)")
        bottom.legend(fontsize=6, loc="upper right")
    fig.suptitle(view.title)
    return fig


KINDS["eq35"] = eq35
