"""The one Benettin step (the largest Lyapunov exponent from a renormalised twin), in numba.

A reference trajectory and a twin are advanced side by side over one interval at a time;
after each interval the separation d is measured over some coordinates (`axes`), log(d / d0)
is accumulated and the twin is pulled back along the separation to distance d0 in those
coordinates, its other coordinates set to the reference's. The exponent is the sum over the
intervals divided by the time they span.

Every Benettin estimate of the package takes its steps here: the compiled kernel's runs
(`kernel_runs.run_batch`, `run_blocks`), the exact ODE's periods (`atlas.compute`), the
MuJoCo twins of `sweeps.run_mujoco` (separation measured in the section coordinates, the
full MuJoCo state pulled back) and the generic driver for any map,
`pd_mujoco.analysis.lyapunov.benettin`.

For the robot's section state y = (theta, theta', X, X') the separation is measured over
`SECTION_AXES` (X drifts: the model is invariant under a shift of the base) and a fresh
twin starts d0 away along (theta, theta') (`START_AXES`).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["LYAPUNOV_D0", "SECTION_AXES", "START_AXES", "separation", "pull_back", "renormalise", "start_twin"]

#: The coordinates of the section state (theta, theta', X, X') the separation is measured in
#: (a tuple, so that compiled code holds it as a constant; `axes` may also be an int array).
SECTION_AXES = (0, 1, 3)
#: The coordinates a fresh twin is displaced along (each by d0 / sqrt(2)).
START_AXES = (0, 1)

#: Separation of the Benettin twin (Euclidean, over theta, theta', X' of the section state; `benettin`).
LYAPUNOV_D0 = 1e-8


@njit(cache=True)
def separation(ref, twin, axes):
    """The Euclidean distance of twin from ref over `axes` (1e-300 where it is 0, so that a
    log and a division stay finite)."""
    s = 0.0
    for i in axes:
        s += (twin[i] - ref[i]) ** 2
    d = math.sqrt(s)
    if d == 0.0:
        d = 1e-300
    return d


@njit(cache=True)
def pull_back(ref, twin, factor, axes):
    """Scale twin's offset from ref by `factor` over `axes` (in place); twin's other
    coordinates become ref's."""
    for i in range(twin.shape[0]):
        along = False
        for a in axes:
            if a == i:
                along = True
        twin[i] = ref[i] + factor * (twin[i] - ref[i]) if along else ref[i]


@njit(cache=True)
def renormalise(ref, twin, d0, axes):
    """Benettin's step: returns log(separation / d0) over `axes` and pulls the twin back (in
    place) along the separation to d0 (`pull_back`)."""
    d = separation(ref, twin, axes)
    pull_back(ref, twin, d0 / d, axes)
    return math.log(d / d0)


@njit(cache=True)
def start_twin(ref, twin, d0, axes):
    """A fresh twin (written into `twin`): ref displaced by d0 / sqrt(len(axes)) along each of
    `axes`, so d0 away in them."""
    step = d0 / math.sqrt(float(len(axes)))
    for i in range(twin.shape[0]):
        twin[i] = ref[i]
    for i in axes:
        twin[i] = ref[i] + step
