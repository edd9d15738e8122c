"""Plotting functions, one per kind of figure. Each takes the stored panels of a
figure (name → dataset) and the figure's :class:`pipeline.spec.View` (titles,
marks, which states), and returns a matplotlib Figure; none computes physics.
Stored names and attributes are read through :mod:`pipeline.dataset`."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm, TwoSlopeNorm  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

from fistage.params import DEFAULTS  # noqa: E402

from . import dataset as D  # noqa: E402
from .spec import View  # noqa: E402

SYSTEM_TITLES = {"alpha": "System α (rigid stage)", "beta": "System β (with friction isolator)"}
STABLE_COLOUR = "#cfe3f5"
BOUNDARY_COLOUR = "#d62728"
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


def _fmt(value: float, name: str) -> str:
    if name in ("vr", "vs"):
        return f"{1e3 * value:.3g} mm/s"
    return f"{value:.3g}"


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
    if single and len(panels) > 1:
        title = f"{title} — {SYSTEM_TITLES.get(single, single)}"
    fig.suptitle(title + (f"   ({', '.join(fixed)})" if fixed else ""))


def region(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Stable region (shaded) and its refined boundary (red), a subplot per panel and system (and
    family member, where an axis beyond the plane was added)."""
    fig, cells = _layout(panels, expand_families=True)
    for (pname, system, member), ax in cells:
        ds = panels[pname]
        sub = ds.sel(system=system).isel(member)
        _, xname, yname = _plane(ds)
        stable = sub["stable"].transpose(yname, xname).values.astype(float)
        ax.contourf(ds[xname].values, ds[yname].values, stable, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
        _boundary(ax, sub)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        title = _title(view, pname, system, len(panels), _single_system(panels) is not None)
        ax.set_title(title + (f"\n{_member_title(ds, member)}" if member else ""))
        ax.text(0.03, 0.97, f"stable: {100 * float(stable.mean()):.1f}% of grid", transform=ax.transAxes,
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
            label = f"{SYMBOLS.get(fname, fname)} = {_fmt(v, fname)}"
            if not np.isfinite(sub["boundary_x"].values).any():
                label += " (none in range)"
            _boundary(ax, sub, colour=colour, lw=lw, zorder=z, label=label)
        _setup(ax, ds, xname, yname)
        _mark_default(ax, ds, xname, yname)
        ax.set_title(_title(view, pname, system, len(panels), _single_system(panels) is not None))
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, handlelength=1.4, borderpad=0.2,
                  labelspacing=0.25, fontsize=7)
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
    fig.legend(handles, [CLASS_LABELS[c] for c in present], loc="outside lower center", ncol=len(present),
               frameon=False)
    _suptitle(fig, panels, view)
    return fig


def locus(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Non-dimensional root loci: a colour per branch, dashed where unstable, x at start, + at end."""
    fig, cells = _layout(panels, width=3.4, height=3.0)
    colours = plt.get_cmap("tab10").colors
    for (pname, system, _), ax in cells:
        ds = panels[pname]
        (axis,) = [d for d in ds["margin"].dims if d != "system"]
        sub = ds.sel(system=system)
        stable = sub["stable"].values
        c = 0
        for b in range(sub.sizes["branch"]):
            re, im = sub["eig_re"].values[:, b], sub["eig_im"].values[:, b]
            if np.all(np.isnan(re)) or bool(sub["lambda_z"].values[b]):
                continue
            colour = colours[c % len(colours)]
            c += 1
            for mask, ls in ((stable, "-"), (~stable, "--")):
                seg_re, seg_im = np.where(mask, re, np.nan), np.where(mask, im, np.nan)
                # join each run to its neighbour so the line is continuous where stability changes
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
        ax.set_xlabel(r"Re $\lambda/\omega_n$ (linear in ±1, logarithmic beyond)")
        ax.set_ylabel(r"Im $\lambda/\omega_n$")
        lo, hi = float(ds[axis].min()), float(ds[axis].max())
        ax.set_title(f"{SYSTEM_TITLES.get(system, system)}\nalong {SYMBOLS.get(axis, axis)}: "
                     f"{lo:.3g} → {hi:.3g} {ds[axis].attrs.get('units', '')}")
    handles = [plt.Line2D([], [], color="k", ls="-"), plt.Line2D([], [], color="k", ls="--"),
               plt.Line2D([], [], color="k", marker="x", ls="none"),
               plt.Line2D([], [], color="k", marker="+", ls="none")]
    fig.legend(handles, ["stable", "unstable", "start", "end"], loc="outside lower center", ncol=4, frameon=False)
    _suptitle(fig, panels, view)
    return fig


# -- nonlinear simulations ------------------------------------------------------------------------

CASE_STYLES = [dict(color="#2ca02c", ls="-", lw=1.2), dict(color="#d62728", ls=":", lw=1.6),
               dict(color="#1f77b4", ls="-.", lw=1.2), dict(color="k", ls="--", lw=1.1)]
STATE_LABELS = {"eps": r"$\varepsilon$ (m)", "deps": r"$\dot\varepsilon$ (m/s)", "eps_b": r"$\varepsilon_b$ (m)",
                "deps_b": r"$\dot\varepsilon_b$ (m/s)", "z": "$z$ (m)", "eps_i": r"$\varepsilon_i$ (N)"}
STATUS_TEXT = {1: "diverged", 2: "step size underflow", 3: "non-finite", 4: "step budget exhausted"}


def simmap(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 12: linear stability region beside the simulated tail amplitude of ε, boundary over both."""
    lin, sim = D.role(panels, "linear"), D.role(panels, "map")
    systems = list(sim["system"].values)
    fig, axes = plt.subplots(len(systems), 2, figsize=(7.4, 3.0 * len(systems)), squeeze=False,
                             constrained_layout=True)
    _, xname, yname = _plane(lin)
    amp = sim["amp_eps"].values
    finite = amp[np.isfinite(amp) & (amp > 0)]
    lo = max(float(np.quantile(finite, 0.01)), float(finite.max()) * 1e-7) if finite.size else 1e-9
    norm = LogNorm(vmin=lo, vmax=float(finite.max()) if finite.size else 1.0)
    mesh = None
    for r, system in enumerate(systems):
        a0, a1 = axes[r]
        l_sub = lin.sel(system=system)
        stable = l_sub["stable"].transpose(yname, xname).values.astype(float)
        a0.contourf(lin[xname].values, lin[yname].values, stable, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
        _boundary(a0, l_sub)
        a0.set_title(f"{SYSTEM_TITLES[system]}: linear analysis")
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
            a1.legend(loc="lower right", fontsize=7, framealpha=0.85)
        _boundary(a1, l_sub, colour=BOUNDARY_COLOUR, lw=1.3)
        a1.set_title(f"{SYSTEM_TITLES[system]}: simulated")
        for ax, ds in ((a0, lin), (a1, sim)):
            _setup(ax, ds, xname, yname)
            _mark_default(ax, ds, xname, yname)
    cb = fig.colorbar(mesh, ax=axes[:, 1], shrink=0.85)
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
        bounded = []
        for c in range(sub.sizes["case"]):
            y = sub[f"x_{state}"].isel(case=c).values
            st = int(sub["status"].isel(case=c))
            label = view.panels[pname].case_labels[c]
            style = CASE_STYLES[c % len(CASE_STYLES)]
            if st != 0:
                label += f" — {STATUS_TEXT.get(st, 'failed')}"
            ax.plot(tn, y, label=label, **style)
            if st == 0:
                bounded.append(np.nanmax(np.abs(y)))
        if bounded:
            lim = 1.15 * max(bounded)
            ax.set_ylim(-lim, lim)
        ax.set_xlim(tn[0], tn[-1])
        ax.set_xlabel(r"$t_n = \omega_n t$")
        ax.set_ylabel(STATE_LABELS.get(state, state))
        ax.set_title(_title(view, pname, system, len(panels), _single_system(panels) is not None), fontsize=9)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, frameon=False)
    _suptitle(fig, panels, view)
    return fig


def phase(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Fig. 15: phase portraits; the transient grey, the tail (limit cycle or attractor) red."""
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
        x, y = sub[f"x_{xs}"].values, sub[f"x_{ys}"].values
        ax.plot(x[~tail], y[~tail], color="0.7", lw=0.5, label="transient")
        ax.plot(x[tail], y[tail], color=BOUNDARY_COLOUR, lw=0.8, label="limit set (tail)")
        ax.set_xlabel(STATE_LABELS[xs])
        ax.set_ylabel(STATE_LABELS[ys])
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-2, 2))
        amp = float(sub[f"amp_{ys}"]) if f"amp_{ys}" in sub else float("nan")
        ax.set_title(f"{view.panels[pname].title or pname}\n"
                     + ", ".join(f"{SYMBOLS[k]} = {v:g}" for k, v in D.case_params(ds, 0).items())
                     + (f"; tail amplitude {amp:.2g}" if np.isfinite(amp) else ""), fontsize=8.5)
        ax.legend(loc="upper right", fontsize=6.5, framealpha=0.85)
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
        ax.plot(1e3 * (t[keep] - t[keep][0]), y[keep], label=f"{SYSTEM_TITLES[system]}: amplitude "
                f"{float(sub['amp_deps']):.2g} m/s, period {1e3 * float(sub['period']):.3g} ms", **styles[system])
    ax.set_xlabel("time within the tail (ms)")
    ax.set_ylabel(STATE_LABELS["deps"])
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    _suptitle(fig, panels, view)
    return fig


def section(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Poincaré sections: (ε, ε̇_b) where ε̇ crosses zero upwards, one panel per case."""
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, 3.5), squeeze=False, constrained_layout=True)
    for (pname, ds), ax in zip(panels.items(), axes[0]):
        system = str(ds["system"].values[0])
        sub = ds.sel(system=system).isel(case=0)
        count = int(sub["n_crossings"])
        x, y = sub["section_eps"].values[:count], sub["section_deps_b"].values[:count]
        ax.plot(x, y, ".", ms=1.6, color=BOUNDARY_COLOUR, alpha=0.7, rasterized=True)
        ax.set_xlabel(STATE_LABELS["eps"])
        ax.set_ylabel(STATE_LABELS["deps_b"])
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-2, 2))
        ax.set_title(f"{view.panels[pname].title or pname}\n{count} crossings", fontsize=8.5)
    _suptitle(fig, panels, view)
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
        ax.set_title(SYSTEM_TITLES.get(system, system))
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
    special points marked, over the linear stable region; a subplot per panel and system."""
    fig, cells = _layout(panels, width=3.6, height=3.1)
    kinds = [k for k in HOPF_SPECIAL_MARKS]
    for (pname, system, _), ax in cells:
        ds = panels[pname]
        sub = ds.sel(system=system)
        _, xname, yname = _plane(ds)
        stable = sub["stable"].transpose(yname, xname).values.astype(float)
        ax.contourf(ds[xname].values, ds[yname].values, stable, levels=[0.5, 1.5], colors=[STABLE_COLOUR])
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
        ax.set_title(_title(view, pname, system, len(panels)).replace(" — ", "\n"), fontsize=9.5)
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
    # one v_r for every panel: in the title; else each panel's title names its own
    fig.suptitle(f"{view.title}   ($v_r$ = {_fmt(vrs.pop(), 'vr')})" if len(vrs) == 1 else view.title)
    return fig


# -- friction identification (appendix) ------------------------------------------------------------

def _estimate_table(ax, ds, corner="upper left"):
    rows = []
    for i, name in enumerate(ds.parameter.values):
        est, lo, hi = (float(ds[v].values[i]) for v in ("estimate", "ci_low", "ci_high"))
        prior = float(ds.prior.values[i])
        rows.append(f"{SYMBOLS.get(str(name), name)} = {est:.4g} [{lo:.4g}, {hi:.4g}] {ds.units.values[i]}"
                    f"   (Table 1: {prior:.4g})")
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
    ax.legend(loc="lower right", fontsize=7.5)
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


def _plain_log_ticks(axis):
    """A log axis labelled with plain numbers at 1, 2, 5 × 10^k (a narrow range has no decade to label)."""
    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def branches(panels: dict[str, xr.Dataset], view: View) -> plt.Figure:
    """Limit-cycle branches: amplitude of ε̇ against the continued parameter (top) and the largest nontrivial
    Floquet multiplier modulus (bottom); stable solid, unstable dashed; special points marked and labelled."""
    found = {name: ds for name, ds in panels.items() if ds.attrs.get(D.ROLE) == "cycles"}
    by_panel: dict[str, list[str]] = {}
    for name in found:                      # doubled branches (<panel>-pdK) are drawn with their panel
        by_panel.setdefault(name.split("-pd")[0], []).append(name)
    cols = list(by_panel)
    fig, axes = plt.subplots(2, len(cols), figsize=(4.6 * len(cols), 6.2), squeeze=False, sharex="col",
                             constrained_layout=True, gridspec_kw={"height_ratios": [1.6, 1]})
    for c, pname in enumerate(cols):
        top, bottom = axes[0, c], axes[1, c]
        for k, name in enumerate(sorted(by_panel[pname])):
            ds = found[name]
            par = str(ds.attrs["parameter"])
            colour = BRANCH_COLOURS[k % len(BRANCH_COLOURS)]
            x, amp, seg = _branch_line(ds, par)
            label = "period-1 branch" if k == 0 else f"period-{2 ** k} branch"
            for i, j, st in _style_runs(seg):
                top.plot(x[i:j + 1], amp[i:j + 1], color=colour, lw=1.5 if st else 1.1, ls="-" if st else "--",
                         label=label if i == 0 else None)
            xp = ds[par].values
            mod = np.hypot(ds.multiplier_real.values[:, 1:], ds.multiplier_imag.values[:, 1:]).max(axis=1)
            for i, j, st in _style_runs(list(ds.stable.values[:-1])):
                bottom.plot(xp[i:j + 1], mod[i:j + 1], color=colour, lw=1.5 if st else 1.1, ls="-" if st else "--")
            kinds = ds.special_kind.values
            for q, kind in enumerate(kinds):
                if k > 0 and q == 0:
                    continue                     # a doubled branch starts at its parent's period doubling
                text, marker, mc = CYCLE_SPECIAL_MARKS.get(str(kind), ("?", "x", "k"))
                xv, yv = float(ds[f"special_{par}"].values[q]), 1e3 * float(ds.special_amplitude.values[q])
                top.plot(xv, yv, marker=marker, ms=6, mfc=mc, mec="k", mew=0.6, ls="none", zorder=6)
                top.annotate(text, (xv, yv), textcoords="offset points", xytext=(3, 5 if q % 2 else -10), fontsize=7,
                             color=mc)
                bottom.axvline(xv, color=mc, lw=0.5, alpha=0.6)
            if ds[par].attrs.get("scale") == "log":
                top.set_xscale("log")
                _plain_log_ticks(top.xaxis)
        for kind, (text, marker, mc) in CYCLE_SPECIAL_MARKS.items():
            if any(kind in found[n].special_kind.values for n in by_panel[pname]):
                top.plot([], [], marker=marker, mfc=mc, mec="k", mew=0.6, ls="none",
                         label=f"{text}: {kind.replace('_', ' ')}" + (" (v = 0)" if kind == "sticking" else ""))
        top.plot([], [], color="0.3", ls="--", lw=1.1, label="unstable")
        top.legend(loc="best", fontsize=6.5, ncol=2)
        top.set_ylabel(r"amplitude of $\dot\varepsilon$ (mm/s)")
        top.set_title(view.panels[pname].title if pname in view.panels else pname)
        bottom.axhline(1.0, color="0.4", lw=0.8)
        bottom.set_yscale("log")
        _plain_log_ticks(bottom.yaxis)
        bottom.set_ylabel(r"max nontrivial $|m|$")
        first = found[sorted(by_panel[pname])[0]]
        par = str(first.attrs["parameter"])
        bottom.set_xlabel(axis_label(first[par]))
    fig.suptitle(view.title)
    return fig


KINDS = {"region": region, "families": families, "classes": classes, "locus": locus, "simmap": simmap,
         "timeseries": timeseries, "phase": phase, "cycles": cycles, "section": section, "lyapmap": lyapmap,
         "stribeck": stribeck, "frf": frf, "hopf": hopf, "branches": branches}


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
