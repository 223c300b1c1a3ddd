"""Deprecated: split into `pd_mujoco.design.study`, `pd_mujoco.design.study_files`; this alias
goes in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from .design.study import Level, Study, claims, gait_file_name, run_study, summary
from .design.study_files import write_study

_warnings.warn("pd_mujoco.gait_study is deprecated: import pd_mujoco.design.study", DeprecationWarning, stacklevel=2)

__all__ = [
    "Study",
    "Level",
    "run_study",
    "gait_file_name",
    "claims",
    "summary",
    "write_study",
]
