"""Reading an atlas: each point's label, the lift-off shares, and 2-D slices of a Dataset
(`open_atlas`), for the pages, the plots and `atlas.py info` / `slice`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .spec import CATEGORICAL_AXES, LABELS

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["point_labels", "liftoff_shares", "select_slice", "axis_value_text"]


def point_labels(ds: xr.Dataset) -> np.ndarray:
    """Labels ('period-1', 'period-3', 'chaotic', 'left-floor', 'not computed', ...) of every
    point of an atlas Dataset (or a slice of one), same shape as its `class`."""
    cls = np.asarray(ds["class"].values)
    period = np.asarray(ds["period"].values).reshape(-1)
    names = np.array(LABELS, dtype=object)[cls.reshape(-1)]
    periodic = names == "periodic"
    names[periodic] = np.char.add("period-", period[periodic].astype(str))
    return names.astype(str).reshape(cls.shape)


def liftoff_shares(ds: xr.Dataset) -> dict:
    """Over the done points of an atlas Dataset (or a slice): {'settled': share whose settled
    orbit leaves the floor ("left-floor"), 'startup': share that lifted off during the
    start-up only (a first lift-off, then a settled orbit on the floor)}; None if none done."""
    done = np.asarray(ds["done"].values)
    n = int(done.sum())
    if n == 0:
        return {"settled": None, "startup": None}
    labels = point_labels(ds)
    lifted = np.isfinite(np.asarray(ds["first_liftoff"].values))
    settled = (labels == "left-floor") & done
    return {"settled": float(settled.sum() / n), "startup": float((lifted & ~settled & done).sum() / n)}


def select_slice(ds: xr.Dataset, x: str, y: str, at: dict, *, keep_others: bool = False) -> xr.Dataset:
    """The 2-D slice (y, x) of an atlas Dataset: every other axis at its value in `at` (one
    that has a single value may be left out). Numeric values match to 1e-9 (relative).
    keep_others: the axes not in `at` stay whole (after y and x) instead of being refused.

    Raises ValueError (one line) for an unknown or repeated axis, a missing or unknown value.
    """
    dims: list[Any] = [d for d in ds["class"].dims]
    for name in (x, y):
        if name not in dims:
            raise ValueError(f"{name!r} is not an axis of this atlas; its axes: {', '.join(dims)}")
    if x == y:
        raise ValueError(f"--x and --y are both {x!r}")
    for name in at:
        if name not in dims or name in (x, y):
            raise ValueError(
                f"--at {name}: not one of the other axes ({', '.join(d for d in dims if d not in (x, y))})"
            )
    sel = {}
    for d in dims:
        if d in (x, y):
            continue
        coord = ds[d].values
        if d not in at:
            if keep_others:
                continue
            if len(coord) != 1:
                raise ValueError(f"--at: give {d}=VALUE (one of {', '.join(map(axis_value_text, coord))})")
            sel[d] = 0
            continue
        value = at[d]
        if d in CATEGORICAL_AXES:
            hits = [i for i, c in enumerate(coord) if str(c) == str(value)]
        else:
            v = float(value)
            hits = [i for i, c in enumerate(coord) if abs(float(c) - v) <= 1e-9 * max(1.0, abs(v))]
        if not hits:
            raise ValueError(f"--at {d}={value}: not on the grid ({', '.join(map(axis_value_text, coord))})")
        sel[d] = hits[0]
    return ds.isel(sel).transpose(y, x, ...)


def axis_value_text(v) -> str:
    """An axis value as a label shows it: a number in %g, a categorical value as it is."""
    return f"{v:g}" if isinstance(v, (float, np.floating)) else str(v)
