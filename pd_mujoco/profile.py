"""Deprecated: moved to `pd_mujoco.targets.eq8`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .targets import eq8 as _module

_warnings.warn("pd_mujoco.profile is deprecated: import pd_mujoco.targets.eq8", DeprecationWarning, stacklevel=2)
_sys.modules[__name__] = _module
