"""Names that changed, and how the old ones are still read for one release.

The torque bound has one name, `torque_limit_Nm` (`TORQUE_LIMIT`): a bound on |motor
torque| [N m] (a measured peak is `peak_torque_Nm`). It was also spelled `max_torque_Nm`
(study summaries, gait files' "claimed" block, `GaitProblem`, `mujoco_check`) and
`torque_limit` (`build_model`, `TrackingLaw`, `run_cycles`, the suite's tasks: that name is
gone, the bound now travels in `pd_mujoco.engines.setup.RunSetup`).

    kwargs = renamed_keyword(kwargs, "max_torque_Nm", TORQUE_LIMIT, "GaitProblem")  # warns
    bound = torque_limit_of(summary_row)      # "torque_limit_Nm", or a file's old "max_torque_Nm"
"""

from __future__ import annotations

import warnings
from typing import Any

__all__ = ["TORQUE_LIMIT", "OLD_TORQUE_LIMIT_KEYS", "renamed_keyword", "torque_limit_of"]

#: The one name of the torque bound, as keyword and JSON key [N m].
TORQUE_LIMIT = "torque_limit_Nm"
#: JSON keys that files written before the rename use for it.
OLD_TORQUE_LIMIT_KEYS = ("max_torque_Nm",)

_MISSING = object()


def renamed_keyword(kwargs: dict, old: str, new: str, where: str) -> dict:
    """`kwargs` with `old` moved to `new` (DeprecationWarning naming both and `where`).

    Raises TypeError when both are given. Returns `kwargs` unchanged without `old`.
    """
    if old not in kwargs:
        return kwargs
    if new in kwargs:
        raise TypeError(f"{where}: give {new}= only ({old}= is its old name)")
    warnings.warn(f"{where}: {old}= is deprecated, use {new}=", DeprecationWarning, stacklevel=3)
    kwargs = dict(kwargs)
    kwargs[new] = kwargs.pop(old)
    return kwargs


def torque_limit_of(d: dict, default: Any = _MISSING) -> Any:
    """The torque bound [N m] a JSON object records: its "torque_limit_Nm", else an old
    file's "max_torque_Nm"; `default` (or KeyError naming the key) if it has neither."""
    for key in (TORQUE_LIMIT, *OLD_TORQUE_LIMIT_KEYS):
        if key in d:
            return d[key]
    if default is _MISSING:
        raise KeyError(TORQUE_LIMIT)
    return default
