"""Plotting functions, one per kind of figure. Each takes a stored dataset and
returns a matplotlib Figure; none computes physics."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from fistage.params import DEFAULTS  # noqa: E402

SYSTEM_TITLES = {"alpha": "System α (rigid stage)", "beta": "System β (with friction isolator)"}
STABLE_COLOUR = "#cfe3f5"
BOUNDARY_COLOUR = "#d62728"

plt.rcParams.update({
    "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
    "figure.dpi": 100, "savefig.dpi": 200, "savefig.bbox": "tight", "axes.grid": False,
    "mathtext.fontset": "dejavuserif",
})

LABELS = {
    "kp": r"$k_p$", "kd": r"$k_d$", "ki": r"$k_i$", "vr": r"$v_r$", "vs": r"$v_s$", "fC": r"$f_C$",
    "sigma0": r"$\sigma_0$", "sigma1": r"$\sigma_1$", "sigma2": r"$\sigma_2$", "uk": r"$\upsilon_k$",
    "uc": r"$\upsilon_c$", "ut": r"$\upsilon_t$", "ub": r"$\upsilon_b$",
}


def axis_label(da: xr.DataArray) -> str:
    name = str(da.name)
    units = da.attrs.get("units", "")
    label = LABELS.get(name, name)
    return f"{label} ({units})" if units and units != "1" else label


def _log_axis(values) -> bool:
    v = np.asarray(values, float)
    if len(v) < 3 or np.any(v <= 0):
        return False
    r = v[1:] / v[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-6)) and not np.allclose(np.diff(v), np.diff(v)[0], rtol=1e-6)


def _setup_axes(ax, ds, xname, yname):
    ax.set_xlabel(axis_label(ds[xname]))
    ax.set_ylabel(axis_label(ds[yname]))
    if _log_axis(ds[xname].values):
        ax.set_xscale("log")
    if _log_axis(ds[yname].values):
        ax.set_yscale("log")


def _mark_default(ax, xname, yname):
    defaults = DEFAULTS.as_dict()
    if xname in defaults and yname in defaults:
        ax.plot(defaults[xname], defaults[yname], marker="*", ms=9, mfc="gold", mec="k", mew=0.7, ls="none",
                label="default gains (Eq. 17)", zorder=5)


def region(ds: xr.Dataset) -> plt.Figure:
    """Stable region (shaded) and its boundary (red, margin = 0) in a 2-D plane, one panel per system."""
    xname, yname = [d for d in ds["stable"].dims if d != "system"]   # first axis horizontal
    systems = list(ds["system"].values)
    fig, axes = plt.subplots(1, len(systems), figsize=(3.4 * len(systems), 3.0), squeeze=False,
                             sharex=True, sharey=True, constrained_layout=True)
    for ax, name in zip(axes[0], systems):
        sub = ds.sel(system=name)
        x, y = ds[xname].values, ds[yname].values
        stable = sub["stable"].transpose(yname, xname).values
        ax.contourf(x, y, stable.astype(float), levels=[0.5, 1.5], colors=[STABLE_COLOUR])
        margin = sub["margin"].transpose(yname, xname).values
        if np.nanmin(margin) < 0 < np.nanmax(margin):
            ax.contour(x, y, margin, levels=[0.0], colors=BOUNDARY_COLOUR, linewidths=1.4)
        _setup_axes(ax, ds, xname, yname)
        _mark_default(ax, xname, yname)
        ax.set_title(SYSTEM_TITLES.get(name, name))
        frac = float(np.mean(stable))
        ax.text(0.03, 0.97, f"stable: {100 * frac:.1f}% of grid", transform=ax.transAxes, va="top", fontsize=7,
                bbox=dict(fc="white", ec="none", alpha=0.8, pad=1.5))
    handles = [plt.Rectangle((0, 0), 1, 1, fc=STABLE_COLOUR, ec="none"),
               plt.Line2D([], [], color=BOUNDARY_COLOUR, lw=1.4),
               plt.Line2D([], [], marker="*", ms=9, mfc="gold", mec="k", ls="none")]
    fig.legend(handles, ["stable", "boundary (max Re λ = 0)", "default gains (Eq. 17)"], loc="outside lower center",
               ncol=3, frameon=False)
    fig.suptitle(_suptitle(ds))
    return fig


def _suptitle(ds: xr.Dataset) -> str:
    fixed = [f"{LABELS.get(k, k)} = {float(ds[k]):g} {ds[k].attrs.get('units', '')}".strip()
             for k in ds.coords if ds[k].ndim == 0]
    title = ds.attrs.get("title", "")
    return title + (f"  ({', '.join(fixed)})" if fixed else "")


KINDS = {"region": region}


def draw(kind: str, ds: xr.Dataset) -> plt.Figure:
    try:
        return KINDS[kind](ds)
    except KeyError:
        raise ValueError(f"unknown plot kind {kind!r}; known: {', '.join(KINDS)}") from None


def save(fig: plt.Figure, png: Path) -> None:
    png = Path(png)
    fig.savefig(png)
    fig.savefig(png.with_suffix(".pdf"))
    plt.close(fig)
