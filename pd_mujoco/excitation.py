"""Deprecated: moved to `pd_mujoco.targets.excitation`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .targets import excitation as _module

_warnings.warn(
    "pd_mujoco.excitation is deprecated: import pd_mujoco.targets.excitation", DeprecationWarning, stacklevel=2
)
_sys.modules[__name__] = _module
