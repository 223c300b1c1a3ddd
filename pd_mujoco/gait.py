"""Deprecated: split into `pd_mujoco.targets.gait`, `pd_mujoco.targets.curves`; this alias goes
in the next release."""

# one-house shim (issue 21): an old import path, kept for one release
import warnings as _warnings

from .targets.curves import (
    FAMILY_EQ8,
    FAMILY_SPLINE,
    TABLE_FAMILY,
    TABLE_PERIOD,
    curve_point,
    eq8_table,
    n_pieces,
    peak_acceleration,
    piece_bounds,
    piece_point,
    scaled_vector,
    spline_table,
    time_scaled,
)
from .targets.gait import (
    DEFAULT_KNOTS,
    DESIGNS,
    EQ8_BOUNDS,
    EQ8_FIELDS,
    FAMILIES,
    SPLINE_KNOT_BOUNDS,
    SPLINE_PERIOD_BOUNDS,
    THETA0_MIN,
    Gait,
    check_kind,
    design_params,
    holding_torque,
)

_warnings.warn("pd_mujoco.gait is deprecated: import pd_mujoco.targets.gait", DeprecationWarning, stacklevel=2)

__all__ = [
    "Gait",
    "DESIGNS",
    "FAMILIES",
    "EQ8_FIELDS",
    "EQ8_BOUNDS",
    "SPLINE_PERIOD_BOUNDS",
    "SPLINE_KNOT_BOUNDS",
    "DEFAULT_KNOTS",
    "design_params",
    "holding_torque",
    "THETA0_MIN",
    "check_kind",
    "curve_point",
    "eq8_table",
    "spline_table",
    "time_scaled",
    "peak_acceleration",
    "scaled_vector",
    "FAMILY_EQ8",
    "FAMILY_SPLINE",
    "TABLE_FAMILY",
    "TABLE_PERIOD",
    "n_pieces",
    "piece_bounds",
    "piece_point",
]
