"""Deprecated: moved to `pd_mujoco.envs.gymnasium`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .envs import gymnasium as _module

_warnings.warn(
    "pd_mujoco.gymnasium_env is deprecated: import pd_mujoco.envs.gymnasium", DeprecationWarning, stacklevel=2
)
_sys.modules[__name__] = _module
