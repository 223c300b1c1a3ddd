"""Deprecated: moved to `pd_mujoco.analysis.crossval`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .analysis import crossval as _module

_warnings.warn("pd_mujoco.crossval is deprecated: import pd_mujoco.analysis.crossval", DeprecationWarning, stacklevel=2)
_sys.modules[__name__] = _module
