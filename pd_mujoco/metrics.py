"""Deprecated: moved to `pd_mujoco.analysis.metrics`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .analysis import metrics as _module

_warnings.warn("pd_mujoco.metrics is deprecated: import pd_mujoco.analysis.metrics", DeprecationWarning, stacklevel=2)
_sys.modules[__name__] = _module
