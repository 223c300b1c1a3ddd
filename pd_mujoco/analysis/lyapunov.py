"""Largest Lyapunov exponent by the two-trajectory (Benettin) method, for any map.

A reference and a twin at distance d0 are advanced over one interval dt at a time; after
each interval the separation d is measured, log(d / d0) accumulated, and the twin pulled
back along the separation to distance d0. The exponent is the sum divided by the elapsed
time. The step is the package's one (`pd_mujoco.engines.benettin.renormalise`, compiled),
the same the engines take inside their runs: the kernel's batches, the exact ODE's periods
(atlas check) and MuJoCo's twin rollouts (`orbit_diagram(..., lyapunov=True)`). `benettin`
drives it for any map that advances a pair of states over one interval (a discrete map, a
stroboscopic map of a flow).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..engines.benettin import renormalise, start_twin

__all__ = ["benettin"]


def benettin(
    advance: Callable[[np.ndarray], np.ndarray],
    x0: ArrayLike,
    *,
    dt: float = 1.0,
    d0: float = 1e-8,
    n_transient: int = 0,
    n_steps: int = 1000,
    norm_axes: ArrayLike | None = None,
) -> float:
    """Largest Lyapunov exponent [1 / unit of dt] of the map `advance`.

    Args:
        advance: (2, d) states -> (2, d) states one interval dt later (reference and twin).
        x0: (d,) initial state.
        dt: the interval's length (1 for a discrete map).
        d0: separation kept between the reference and the twin.
        n_transient: intervals run before the twin is started.
        n_steps: intervals averaged over (>= 1).
        norm_axes: coordinates the separation is measured and rescaled in (all if None); the
            twin's other coordinates are set to the reference's at every renormalisation.
    """
    if n_steps < 1 or not (d0 > 0) or not (dt > 0):
        raise ValueError(f"need n_steps >= 1, d0 > 0, dt > 0; got {n_steps!r}, {d0!r}, {dt!r}")
    x = np.array(x0, dtype=float).reshape(-1)
    axes = np.arange(x.size, dtype=np.int64) if norm_axes is None else np.asarray(norm_axes, dtype=np.int64)
    pair = np.stack([x, x])
    for _ in range(n_transient):
        pair = np.asarray(advance(pair), dtype=float)
    pair = np.array(pair, dtype=float)
    start_twin(pair[0], pair[1], float(d0), axes)
    total = 0.0
    for _ in range(n_steps):
        pair = np.array(advance(pair), dtype=float)  # a fresh C-contiguous pair
        total += renormalise(pair[0], pair[1], float(d0), axes)
    return total / (n_steps * dt)
