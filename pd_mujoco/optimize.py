"""Deprecated: split into `pd_mujoco.design.problem`, `pd_mujoco.design.optimize`,
`pd_mujoco.design.mujoco_check`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from .design.mujoco_check import MujocoCheck, mujoco_check, rest_state
from .design.optimize import (
    Evaluations,
    OptimumReport,
    Search,
    combine,
    maximize_speed,
    run_searches,
    search_jobs,
    speed_cot_front,
    start_points,
    warm_evaluator,
)
from .design.problem import (
    CONSTRAINT_NAMES,
    CONVERGED_TOLERANCE,
    DEFAULT_BUDGET,
    FROM_REST_CYCLES,
    MIN_NORMAL_FRACTION,
    MUJOCO_CHECK_CYCLES,
    MUJOCO_CHECK_TOLERANCE,
    OBJECTIVES,
    OPT_MAX_CYCLES,
    RULES,
    SATURATION_TOLERANCE,
    SERVO_ACCEL,
    SERVO_SPEED,
    START_PERIODS,
    TORQUE_SLACK,
    Assessment,
    GaitProblem,
    check_bound,
)

_warnings.warn("pd_mujoco.optimize is deprecated: import pd_mujoco.design.optimize", DeprecationWarning, stacklevel=2)

__all__ = [
    "GaitProblem",
    "Assessment",
    "check_bound",
    "MIN_NORMAL_FRACTION",
    "MUJOCO_CHECK_CYCLES",
    "MUJOCO_CHECK_TOLERANCE",
    "SATURATION_TOLERANCE",
    "OPT_MAX_CYCLES",
    "OBJECTIVES",
    "FROM_REST_CYCLES",
    "START_PERIODS",
    "CONVERGED_TOLERANCE",
    "DEFAULT_BUDGET",
    "TORQUE_SLACK",
    "CONSTRAINT_NAMES",
    "SERVO_SPEED",
    "SERVO_ACCEL",
    "RULES",
    "Search",
    "OptimumReport",
    "maximize_speed",
    "run_searches",
    "speed_cot_front",
    "start_points",
    "Evaluations",
    "warm_evaluator",
    "search_jobs",
    "combine",
    "mujoco_check",
    "MujocoCheck",
    "rest_state",
]
