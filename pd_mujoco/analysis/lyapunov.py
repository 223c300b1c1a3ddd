"""Largest Lyapunov exponent by the two-trajectory (Benettin) method.

A reference and a twin at distance d0 are advanced over one interval dt at a time; after
each interval the separation d is measured, log(d / d0) accumulated, and the twin pulled
back along the separation to distance d0. The exponent is the sum divided by the elapsed
time. `benettin` works for any map that advances a batch of states over one interval (a
discrete map, a stroboscopic map of a flow). For the robot, whose stick-slip switches are
resolved inside the kernel's steps, `pd_mujoco.analysis.bifurcation.orbit_diagram(...,
lyapunov=True)` runs the same method inside the compiled kernel.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = ["benettin"]


def benettin(advance: Callable[[np.ndarray], np.ndarray], x0, *, dt: float = 1.0, d0: float = 1e-8,
             n_transient: int = 0, n_steps: int = 1000, norm_axes=None) -> float:
    """Largest Lyapunov exponent [1 / unit of dt] of the map `advance`.

    Args:
        advance: (2, d) states -> (2, d) states one interval dt later (reference and twin).
        x0: (d,) initial state.
        dt: the interval's length (1 for a discrete map).
        d0: separation kept between the reference and the twin.
        n_transient: intervals run before the twin is started.
        n_steps: intervals averaged over (>= 1).
        norm_axes: coordinates the separation is measured and rescaled in (all if None).
    """
    if n_steps < 1 or not (d0 > 0) or not (dt > 0):
        raise ValueError(f"need n_steps >= 1, d0 > 0, dt > 0; got {n_steps!r}, {d0!r}, {dt!r}")
    x = np.array(x0, dtype=float).reshape(-1)
    axes = np.arange(x.size) if norm_axes is None else np.asarray(norm_axes)
    pair = np.stack([x, x])
    for _ in range(n_transient):
        pair = np.asarray(advance(pair), dtype=float)
    direction = np.zeros(x.size)
    direction[axes] = 1.0 / math.sqrt(len(axes))
    pair[1] = pair[0] + d0 * direction
    total = 0.0
    for _ in range(n_steps):
        pair = np.asarray(advance(pair), dtype=float)
        sep = pair[1] - pair[0]
        d = float(np.linalg.norm(sep[axes]))
        d = d if d > 0 else 1e-300
        total += math.log(d / d0)
        pair[1] = pair[0]
        pair[1, axes] += sep[axes] * (d0 / d)
    return total / (n_steps * dt)
