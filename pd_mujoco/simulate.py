"""Deprecated: moved to `pd_mujoco.engines.mujoco.run`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .engines.mujoco import run as _module

_warnings.warn(
    "pd_mujoco.simulate is deprecated: import pd_mujoco.engines.mujoco.run", DeprecationWarning, stacklevel=2
)
_sys.modules[__name__] = _module
