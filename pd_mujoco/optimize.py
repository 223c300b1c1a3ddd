"""Deprecated: split into `pd_mujoco.design.problem`, `pd_mujoco.design.optimize`,
`pd_mujoco.design.mujoco_check`; this alias goes in the next release."""

# one-house shim: written by tools_move/move.py
import warnings as _warnings

from .design.problem import (GaitProblem, Assessment, check_bound, MIN_NORMAL_FRACTION, MUJOCO_CHECK_CYCLES,
                             MUJOCO_CHECK_TOLERANCE, SATURATION_TOLERANCE, OPT_MAX_CYCLES, SETTLE_CYCLES, OBJECTIVES,
                             FROM_REST_CYCLES, START_PERIODS, CONVERGED_TOLERANCE, ROBUST_MU_FACTORS, MU_FACTORS,
                             DEFAULT_BUDGET, TORQUE_SLACK, CONSTRAINT_NAMES, SERVO_SPEED, SERVO_ACCEL, RULES)
from .design.optimize import (Search, OptimumReport, maximize_speed, run_searches, speed_cot_front, start_points,
                              Evaluations, warm_evaluator, search_jobs, combine)
from .design.mujoco_check import mujoco_check, MujocoCheck, rest_state

_warnings.warn(
    "pd_mujoco.optimize is deprecated: import pd_mujoco.design.optimize", DeprecationWarning, stacklevel=2
)

__all__ = [
    "GaitProblem",
    "Assessment",
    "check_bound",
    "MIN_NORMAL_FRACTION",
    "MUJOCO_CHECK_CYCLES",
    "MUJOCO_CHECK_TOLERANCE",
    "SATURATION_TOLERANCE",
    "OPT_MAX_CYCLES",
    "SETTLE_CYCLES",
    "OBJECTIVES",
    "FROM_REST_CYCLES",
    "START_PERIODS",
    "CONVERGED_TOLERANCE",
    "ROBUST_MU_FACTORS",
    "MU_FACTORS",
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
