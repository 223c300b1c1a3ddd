"""Deprecated: moved to `pd_mujoco.engines.exact`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from .engines import exact as _module

_warnings.warn("pd_mujoco.reference is deprecated: import pd_mujoco.engines.exact", DeprecationWarning, stacklevel=2)
_sys.modules[__name__] = _module
