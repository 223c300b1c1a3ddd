"""The motor that drives the pendulum: a DC motor through a gear, instead of box limits.

A brushed DC motor's torque at the output shaft falls linearly with its speed, from the
stall torque at rest to zero at the no-load speed (the torque-speed line of any permanent-
magnet DC motor: the back-EMF k_e w eats the supply voltage, so the current and with it the
torque fall as (1 - |w| / w0)); and its torque cannot change faster than its current can,
which the winding's inductance and the driver's current loop limit (a torque-rise time):

    |u_m| <= tau_stall (1 - |w| / w0)        (the torque-speed line)
    |du_m/dt| <= tau_stall / t_rise          (the slew limit)
    u_m = u + J_r w'                         (the motor's torque also turns its rotor)

where u is the torque the gear delivers to the pendulum (or to the series spring's far
end), w the output speed and J_r the rotor's inertia reflected through the gear (the rotor's
own inertia times the gear ratio squared). The rotor is what makes a step in the motor's
speed cost torque: without it a motor-angle schedule could jump in rate for free.

The stall torque is the study's torque bound (each answer's own), so the motor is a
property of a search (`GaitProblem.motor`) and of a MuJoCo run (`run_cycles(motor=...)`),
not of the robot's body (`Params`): one Params serves every bound.

Defaults, `Motor.micro_gearmotor()`: the class of 6 V micro metal gearmotors with a
high-power brushed motor and a 100:1 gearbox, about 320 rpm (33 rad/s) no-load at the
output (the figure such catalogues list for that class); stall torques of that class,
0.2-0.6 N m across gear ratios, span the study's bounds. The rise time, 2 ms, is that of a
PWM H-bridge's current loop at about 500 Hz bandwidth (the winding's own L/R, well under
1 ms for motors of this size, is faster). The reflected rotor inertia, 5e-5 kg m^2, is an
estimate for the class: a 10-12 mm iron-core rotor of about 0.5 g cm^2 (5e-9 kg m^2) times
100^2; it is 1.1 % of the pendulum's m l^2 (4.5e-3 kg m^2), so it matters only for rate
steps shorter than a few milliseconds. The docs' gait page (docs/studies.md, "The motor")
gives the derivation and what binds.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from . import checks

__all__ = ["Motor", "MOTOR_CLASS"]


#: The named class of the defaults (`Motor.micro_gearmotor`).
MOTOR_CLASS = "6 V micro metal gearmotor, high-power motor, 100:1 gearbox"


@dataclass(frozen=True)
class Motor:
    """A DC gearmotor's limits beside its stall torque (which is the study's bound).

    Attributes:
        no_load_speed_rad_per_s: w0, the output speed at zero torque [rad/s], > 0 (inf: no
            torque-speed line).
        rise_time_s: t_rise, the time the torque takes to rise from 0 to the stall torque
            at its fastest [s], >= 0 (0: no slew limit).
        rotor_inertia_kg_m2: J_r, the rotor's inertia reflected to the output [kg m^2], >= 0.
    """

    no_load_speed_rad_per_s: float = 33.0
    rise_time_s: float = 0.002
    rotor_inertia_kg_m2: float = 5e-5

    def __post_init__(self):
        w0 = self.no_load_speed_rad_per_s
        if not (isinstance(w0, (int, float)) and w0 > 0 and not math.isnan(w0)):
            raise ValueError(f"Motor.no_load_speed_rad_per_s must be a number > 0, got {w0!r}")
        object.__setattr__(self, "no_load_speed_rad_per_s", float(w0))
        object.__setattr__(self, "rise_time_s", checks.non_negative(**{"Motor.rise_time_s": self.rise_time_s}))
        object.__setattr__(
            self,
            "rotor_inertia_kg_m2",
            checks.non_negative(**{"Motor.rotor_inertia_kg_m2": self.rotor_inertia_kg_m2}),
        )

    @classmethod
    def micro_gearmotor(cls) -> Motor:
        """The defaults: `MOTOR_CLASS` (module docstring)."""
        return cls()

    @classmethod
    def unlimited(cls) -> Motor:
        """No torque-speed line, no slew limit, no rotor: the stall torque is the only limit."""
        return cls(math.inf, 0.0, 0.0)

    @property
    def inverse_no_load_speed(self) -> float:
        """1 / w0 [s/rad] (0 without a torque-speed line)."""
        return 0.0 if math.isinf(self.no_load_speed_rad_per_s) else 1.0 / self.no_load_speed_rad_per_s

    def available_torque(self, stall_torque_Nm: float, speed_rad_per_s: float) -> float:
        """The largest |u| [N m] the motor gives at this speed: tau_stall (1 - |w| / w0), >= 0."""
        return stall_torque_Nm * max(0.0, 1.0 - abs(speed_rad_per_s) * self.inverse_no_load_speed)

    def slew_limit(self, stall_torque_Nm: float) -> float:
        """The largest |du/dt| [N m/s]: tau_stall / t_rise (inf without a slew limit)."""
        return math.inf if self.rise_time_s == 0 else stall_torque_Nm / self.rise_time_s

    def as_dict(self) -> dict:
        """Strict-JSON dict (an infinite no-load speed as None)."""
        d = asdict(self)
        if math.isinf(d["no_load_speed_rad_per_s"]):
            d["no_load_speed_rad_per_s"] = None
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Motor:
        """Inverse of `as_dict`."""
        w0 = d.get("no_load_speed_rad_per_s")
        return cls(math.inf if w0 is None else w0, d.get("rise_time_s", 0.0), d.get("rotor_inertia_kg_m2", 0.0))
