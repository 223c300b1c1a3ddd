"""A target from its JSON record (what `Target.to_dict` wrote): the one place that tells the
kinds of record apart."""

from __future__ import annotations

from ..params import Params
from .eq8 import Profile
from .excitation import Excitation
from .gait import Gait
from .target import Target

__all__ = ["target_from_dict"]


def target_from_dict(d: dict, params: Params | None = None) -> Target:
    """The `Target` that the JSON object `d` records.

    A gait object (`Gait.is_gait_dict`) gives a `Gait`; an excitation record
    (`MotorAngleTarget.to_dict`: {"excitation": {"h", "omega", "mode"}, "period"}) gives
    `Excitation(...).target(params)` (its period checked against `params`); anything else
    is an Eq. 8 profile (`Profile.from_dict`). A malformed record raises one ValueError.
    """
    if Gait.is_gait_dict(d):
        return Gait.from_dict(d)
    if isinstance(d, dict) and "excitation" in d:
        if params is None:
            raise ValueError("an excitation record needs the run's params to become a target")
        spec = d["excitation"]
        if not isinstance(spec, dict) or set(spec) - {"h", "omega", "mode"}:
            raise ValueError(f"an excitation record's 'excitation' must be an object of h, omega, mode; got {spec!r}")
        target = Excitation(**spec).target(params)
        period = d.get("period", target.period)
        if not isinstance(period, (int, float)) or abs(period - target.period) > 1e-9 * target.period:
            raise ValueError(
                f"excitation period = {period!r} s disagrees with the {target.period!r} s of its "
                "h, omega and the run's params"
            )
        return target
    return Profile.from_dict(d)
