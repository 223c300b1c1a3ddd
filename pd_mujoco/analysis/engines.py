"""Deprecated: moved to `pd_mujoco.engines.sweeps`; this alias goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import sys as _sys
import warnings as _warnings

from ..engines import sweeps as _module

_warnings.warn(
    "pd_mujoco.analysis.engines is deprecated: import pd_mujoco.engines.sweeps", DeprecationWarning, stacklevel=2
)
_sys.modules[__name__] = _module
