"""The face every target shows its consumers: `Target`.

A target is one periodic curve that a run follows, and what follows it:

- `drives == "pendulum"` (`PENDULUM`): the curve is the pendulum angle theta_d(t), tracked in
  closed loop by the motor torque (`pd_mujoco.control.TrackingLaw`): the Eq. 8 profile
  (`pd_mujoco.targets.eq8.Profile`) and the pdc and viscoelastic gaits.
- `drives == "motor"` (`MOTOR`): the curve is the motor-side angle theta_m(t) of the
  viscoelastic joint, applied open loop (u = 0): the series gaits and Section IV's
  motor-angle excitation (`pd_mujoco.targets.excitation.Excitation.target`).

Time t is in seconds, angles in rad, rates in rad/s, accelerations in rad/s^2. Each
method takes a scalar t (returns floats) or an array (returns arrays of its shape).
Consumers (control, metrics, viz.render, runs, the run_cycle and render_video commands)
read a target only through this face.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Target", "PENDULUM", "MOTOR", "DRIVES", "check_target", "CurveFace"]

#: The two things a target's angle can prescribe.
PENDULUM, MOTOR = "pendulum", "motor"
DRIVES = (PENDULUM, MOTOR)

#: A value at a time: a float for a scalar t, else an array of t's shape.
Value = float | NDArray[np.float64]


@runtime_checkable
class Target(Protocol):
    """A periodic curve and what it drives (module docstring)."""

    @property
    def period(self) -> float:
        """Duration of one cycle [s]; the curve repeats with it."""
        ...

    @property
    def drives(self) -> str:
        """`PENDULUM` (the pendulum angle, tracked) or `MOTOR` (the motor angle, open loop)."""
        ...

    def angle(self, t: ArrayLike) -> Value:
        """The curve's angle [rad] at t [s]."""
        ...

    def velocity(self, t: ArrayLike) -> Value:
        """Its rate [rad/s] at t [s]."""
        ...

    def acceleration(self, t: ArrayLike) -> Value:
        """Its acceleration [rad/s^2] at t [s] (right-continuous where it jumps)."""
        ...

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        """(angle, velocity, acceleration) at t in one evaluation (the controllers' hot path)."""
        ...

    def phase(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """The phase index 1..7 (Eq. 8's I..VII) at t; ValueError for a curve without phases."""
        ...

    def restoring(self, t: ArrayLike) -> bool | NDArray[np.bool_]:
        """True in the return stroke at t (in which the base should hold still)."""
        ...

    def to_dict(self) -> dict:
        """A JSON-able record of the target (what a run's summary stores)."""
        ...


class CurveFace:
    """`angle`, `velocity`, `acceleration` and `restoring` (where the rate is negative) of a
    target from its `reference(t)`, for the classes that implement `Target`."""

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        raise NotImplementedError

    def angle(self, t: ArrayLike) -> Value:
        """The curve's angle [rad] at t [s]: a float for a scalar t, else an array of its shape."""
        return self.reference(t)[0]

    def velocity(self, t: ArrayLike) -> Value:
        """Its rate [rad/s] at t [s]."""
        return self.reference(t)[1]

    def acceleration(self, t: ArrayLike) -> Value:
        """Its acceleration [rad/s^2] at t [s] (right-continuous where it jumps)."""
        return self.reference(t)[2]

    def restoring(self, t: ArrayLike) -> bool | NDArray[np.bool_]:
        """True where the curve returns (rate < 0): the stroke in which the base should hold."""
        return np.asarray(self.velocity(t)) < 0


def check_target(target: object, where: str = "target") -> Target:
    """`target` if it is a `Target` whose `drives` is one of `DRIVES`, else one ValueError
    naming it."""
    if not isinstance(target, Target):
        raise ValueError(
            f"{where} must be a pd_mujoco.targets.Target (an Eq. 8 Profile, a Gait or an excitation's "
            f"target), got {type(target).__name__}"
        )
    if target.drives not in DRIVES:
        raise ValueError(f"{where}.drives must be one of {DRIVES}, got {target.drives!r}")
    return target
