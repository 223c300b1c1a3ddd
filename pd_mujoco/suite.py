"""Deprecated: split into `pd_mujoco.envs.suite`, `pd_mujoco.envs.physics`; this alias goes in
the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from .envs.physics import Physics
from .envs.suite import CONTROL_TIMESTEP, TASKS, TIME_LIMIT, Excite, Locomote, TrackingPolicy, TrackProfile, load

_warnings.warn("pd_mujoco.suite is deprecated: import pd_mujoco.envs.suite", DeprecationWarning, stacklevel=2)

__all__ = [
    "Locomote",
    "TrackProfile",
    "Excite",
    "TrackingPolicy",
    "TASKS",
    "CONTROL_TIMESTEP",
    "TIME_LIMIT",
    "load",
    "Physics",
]
