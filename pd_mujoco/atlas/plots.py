"""Atlas figures: a 2-D slice of labels and the class shares."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..analysis import classify as C
from ..io import atomic_write
from .slices import axis_value_text, point_labels, select_slice

if TYPE_CHECKING:
    from pathlib import Path

    import xarray as xr

__all__ = ["slice_title", "plot_slice", "plot_shares"]


_SYMBOLS = {
    "h": "$h$ [rad]",
    "omega": r"$\omega = \Omega / \omega_n$",
    "rho": r"$\rho = k / (m g l)$",
    "nu": r"$\nu = c / (m l^2 \omega_n)$",
    "lambda_": r"$\lambda = M / m$",
    "mu": r"$\mu$",
    "excitation": "excitation",
    "normal_force": "normal force",
}


#: How a parameter's name reads in a title ("lambda", not the code's "lambda_").
_NAMES = {"lambda_": "lambda", "normal_force": "normal force"}


def _name(key: str) -> str:
    return _NAMES.get(key, key)


_CLASS_COLOURS = {
    "period-1": "#c6dbef",
    "quasi-periodic": "#2ca02c",
    "chaotic": "#d62728",
    "aperiodic": "#9467bd",
    "left-floor": "#636363",
    "unsettled": "#fdd0a2",
    "diverged": "#000000",
    "not computed": "#ffffff",
}


#: period-2 .. period-16, one colour each.
_PERIOD_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
    "#393b79",
    "#ffbb78",
    "#c49c94",
    "#f7b6d2",
    "#dbdb8d",
    "#9edae5",
    "#5254a3",
    "#8c6d31",
    "#e7969c",
)


def _edges(values):
    """Cell edges around the coordinate values (index cells for a categorical axis)."""
    v = np.asarray(values)
    if v.dtype.kind in "US" or len(v) == 1:
        return np.arange(len(v) + 1) - 0.5, v.dtype.kind in "US" or len(v) == 1
    v = v.astype(float)
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]]), False


def slice_title(ds: xr.Dataset, sl: xr.Dataset, x: str, y: str) -> str:
    """ "name = value, ..." of every fixed value of the slice `sl` of `ds`: the atlas's fixed
    parameters and the swept axes other than x and y, at the values the slice took."""
    fixed = dict(ds.attrs.get("fixed", {}))
    for d in ds["class"].dims:
        if d not in (x, y):
            fixed[d] = sl[d].values.item()
    return ", ".join(f"{_name(k)} = {axis_value_text(v)}" for k, v in fixed.items())


def plot_slice(ds: xr.Dataset, x: str, y: str, at: dict, path: str | Path, *, title: str | None = None) -> dict:
    """Heat maps of one 2-D slice (`select_slice`): the class of every point (period-k,
    quasi-periodic, chaotic, left-floor, ...; a dot where the base lifted off during the
    start-up only) and the mean progression per period [l]. Returns {label: count} over
    the slice."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from ..analysis.plots import _label_order

    sl = select_slice(ds, x, y, at)
    labels = point_labels(sl)
    kinds = sorted(set(labels.reshape(-1)), key=lambda s: (2, 0) if s == "not computed" else _label_order(s))
    colours = []
    for k in kinds:
        if k in _CLASS_COLOURS:
            colours.append(_CLASS_COLOURS[k])
        else:
            colours.append(_PERIOD_COLOURS[(int(k.split("-")[1]) - 2) % len(_PERIOD_COLOURS)])
    index = np.vectorize(kinds.index, otypes=[int])(labels)
    xe, xcat = _edges(sl[x].values)
    ye, ycat = _edges(sl[y].values)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    a1.pcolormesh(
        xe,
        ye,
        index,
        cmap=ListedColormap(colours),
        shading="flat",
        norm=BoundaryNorm(np.arange(len(kinds) + 1) - 0.5, len(kinds)),
    )
    counts = {k: int((labels == k).sum()) for k in kinds}
    handles = [Patch(facecolor=c, edgecolor="0.5", label=f"{k} ({counts[k]})") for k, c in zip(kinds, colours)]
    # points that lift off during the start-up only, then settle on the floor
    startup = np.isfinite(np.asarray(sl["first_liftoff"].values, dtype=float)) & (labels != "left-floor")
    if startup.any():
        xc = np.arange(len(sl[x])) if xcat else np.asarray(sl[x].values, dtype=float)
        yc = np.arange(len(sl[y])) if ycat else np.asarray(sl[y].values, dtype=float)
        jj, ii = np.nonzero(startup)
        handles.append(
            a1.scatter(
                xc[ii], yc[jj], marker=".", s=6, c="k", label=f"lifts off at start-up only ({int(startup.sum())})"
            )
        )
    a1.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    a1.set_title("class of the settled orbit (paper start)", fontsize=9)
    prog = np.asarray(sl["progression"].values, dtype=float)
    drift_tol = float(ds.attrs.get("settings", {}).get("drift_tol", C.DEFAULT_DRIFT_TOL))
    reach = max(float(np.nanmax(np.abs(prog), initial=0.0)), 2 * drift_tol)
    im = a2.pcolormesh(xe, ye, prog, cmap="coolwarm", shading="flat", vmin=-reach, vmax=reach)
    fig.colorbar(im, ax=a2, label="mean progression per period [l]")
    a2.set_title("progression", fontsize=9)
    for a in (a1, a2):
        a.set_xlabel(_SYMBOLS[x])
        a.set_ylabel(_SYMBOLS[y])
        if xcat:
            a.set_xticks(np.arange(len(sl[x])), [axis_value_text(v) for v in sl[x].values])
        if ycat:
            a.set_yticks(np.arange(len(sl[y])), [axis_value_text(v) for v in sl[y].values])
    settings = ds.attrs.get("settings", {})
    fig.suptitle(
        title
        or f"{slice_title(ds, sl, x, y)}\n{settings.get('engine', '')} engine, "
        f"{settings.get('n_transient')} transient periods, then blocks of {settings.get('n_periods')} up to "
        f"{settings.get('max_periods')}, grid {len(sl[x])} x {len(sl[y])}",
        fontsize=9,
    )
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)
    return counts


def plot_shares(ds: xr.Dataset, x: str, y: str, at: dict, path: str | Path) -> dict:
    """Heat maps over (x, y) of three shares over all the other axes (those not fixed by
    `at`): of the points whose settled orbit is not period-1 (period-k > 1, quasi-periodic,
    chaotic, unsettled; on the floor), of those whose settled orbit leaves the floor, and of
    those that lift off during the start-up only. Each cell is annotated with its share.
    Returns {'not_period_1', 'left_floor', 'startup_liftoff'}: (Y, X) each."""
    import matplotlib.pyplot as plt

    sl = select_slice(ds, x, y, at, keep_others=True)
    labels = point_labels(sl)
    done = np.asarray(sl["done"].values)
    others = tuple(range(2, labels.ndim))
    n = np.maximum(done.sum(axis=others), 1)
    left = labels == "left-floor"
    lifted = np.isfinite(np.asarray(sl["first_liftoff"].values)) & ~left
    on_floor_other = ~np.isin(labels, ("period-1", "left-floor", "diverged", "not computed"))
    shares = {
        "not_period_1": (on_floor_other & done).sum(axis=others) / n,
        "left_floor": (left & done).sum(axis=others) / n,
        "startup_liftoff": (lifted & done).sum(axis=others) / n,
    }
    rest = list(sl["class"].dims[2:])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    titles = {
        "not_period_1": "share not period-1 (settled, on the floor)",
        "left_floor": "share whose settled orbit leaves the floor",
        "startup_liftoff": "share lifting off at start-up only",
    }
    for a, (key, val) in zip(axes, shares.items()):
        a.imshow(val, origin="lower", aspect="auto", cmap="magma_r", vmin=0, vmax=1, interpolation="nearest")
        for (i, j), v in np.ndenumerate(val):
            a.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6, color="w" if v > 0.5 else "k")
        a.set_xticks(np.arange(len(sl[x])), [axis_value_text(v) for v in sl[x].values], fontsize=7)
        a.set_yticks(np.arange(len(sl[y])), [axis_value_text(v) for v in sl[y].values], fontsize=7)
        a.set_xlabel(_SYMBOLS[x])
        a.set_ylabel(_SYMBOLS[y])
        a.set_title(titles[key], fontsize=9)
    if rest:
        cells = int(np.prod([len(sl[d]) for d in rest]))
        over = " x ".join(f"{_name(str(d))} ({len(sl[d])})" for d in rest)
        what = f"each cell: the share of its {cells} points over {over}"
    else:
        what = "each cell is one point (no other axis is swept), so a share is 0 or 1"
    fixed = {**ds.attrs.get("fixed", {}), **at}
    held = ", ".join(f"{_name(k)} = {axis_value_text(v)}" for k, v in fixed.items())
    fig.suptitle(f"{what}; {held}" if held else what, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)
    return shares
