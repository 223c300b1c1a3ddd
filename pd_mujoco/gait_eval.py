"""Deprecated: split into `pd_mujoco.design.gait_eval`, `pd_mujoco.design.cycles`,
`pd_mujoco.design.series_cycles`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from .design.cycles import MAX_CYCLES, VELOCITY_TOL, prescribed_cycle, prescribed_run
from .design.gait_eval import (
    DEFAULT_GRID,
    DEFAULT_STEPS,
    FROM_REST_CYCLES,
    GaitResult,
    evaluate,
    evaluate_table,
    mechanics,
)
from .design.series_cycles import (
    SERIES_DISTANCE_FLOOR,
    SERIES_MAX_DTAU,
    SERIES_MAX_STEPS,
    SERIES_MIN_PER_PIECE,
    SERIES_STEP_TOL,
    schedule_grid,
    series_cycle,
    series_evaluate,
    series_map,
    series_steady,
)

_warnings.warn("pd_mujoco.gait_eval is deprecated: import pd_mujoco.design.gait_eval", DeprecationWarning, stacklevel=2)

__all__ = [
    "GaitResult",
    "evaluate",
    "evaluate_table",
    "DEFAULT_GRID",
    "DEFAULT_STEPS",
    "FROM_REST_CYCLES",
    "mechanics",
    "VELOCITY_TOL",
    "MAX_CYCLES",
    "prescribed_cycle",
    "prescribed_run",
    "SERIES_MAX_DTAU",
    "SERIES_STEP_TOL",
    "SERIES_DISTANCE_FLOOR",
    "SERIES_MAX_STEPS",
    "SERIES_MIN_PER_PIECE",
    "schedule_grid",
    "series_cycle",
    "series_steady",
    "series_map",
    "series_evaluate",
]
