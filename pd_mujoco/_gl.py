"""Deprecated: moved to `pd_mujoco.viz._gl`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .viz import _gl as _module

_warnings.warn("pd_mujoco._gl is deprecated: import pd_mujoco.viz._gl", DeprecationWarning, stacklevel=2)
_sys.modules[__name__] = _module
