"""Deprecated: split into `pd_mujoco.engines.kernel`, `pd_mujoco.engines.kernel_runs`; this
alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from ..engines.kernel import (
    FORCING_MOTOR_ANGLE,
    FORCING_SCHEDULE,
    FORCING_TORQUE,
    NPAR,
    PAR_FORCING,
    PAR_H,
    PAR_LAMBDA,
    PAR_MU,
    PAR_NU,
    PAR_OMEGA,
    PAR_PAPER,
    PAR_RHO,
    accel,
    accel_forced,
    init_mode,
    schedule_params,
    step,
    step_forced,
)
from ..engines.kernel_runs import run_batch, run_blocks, set_threads, simulate_history

_warnings.warn(
    "pd_mujoco.analysis.kernel is deprecated: import pd_mujoco.engines.kernel", DeprecationWarning, stacklevel=2
)

__all__ = [
    "PAR_LAMBDA",
    "PAR_RHO",
    "PAR_NU",
    "PAR_MU",
    "PAR_H",
    "PAR_OMEGA",
    "PAR_FORCING",
    "PAR_PAPER",
    "NPAR",
    "FORCING_MOTOR_ANGLE",
    "FORCING_TORQUE",
    "FORCING_SCHEDULE",
    "schedule_params",
    "accel",
    "accel_forced",
    "step",
    "step_forced",
    "init_mode",
    "run_batch",
    "run_blocks",
    "simulate_history",
    "set_threads",
]
