"""Energy audit of a `Trajectory` from either engine (SPEC "Energy").

Power balance of the robot (SPEC Eq. 3-4): the actuators put in

    P_u     = u theta'                                       (motor torque on the pendulum)
    P_motor = [k (theta_m - theta) + c (theta_m' - theta')] theta_m'   (through theta_m)

and that goes into

    kinetic  T = 1/2 (M + m) x'^2 + 1/2 m l^2 theta'^2 - m l cos(theta) theta' x'
    gravity  V_g = m g l cos(theta)
    spring   V_k = 1/2 k (theta - theta_m)^2
    damper   c (theta' - theta_m')^2           (dissipated)
    friction -F x'                             (dissipated; >= 0 for Coulomb friction)

so  W_u + W_motor = dT + dV_g + dV_k + E_damper + E_friction + residual. The integrals are
trapezoidal on the record's samples, so a MuJoCo record (one row per step) and a reference
record (rows every `sample_dt`) are audited the same way. The normal force does no work in
this model (the base does not move vertically; MuJoCo's millimetre-scale contact motion is
left in the residual).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid

from ..trajectory import Trajectory

__all__ = ["EnergyAudit", "energy_audit"]


@dataclass(frozen=True)
class EnergyAudit:
    """Energy terms of one run, all in J.

    Attributes:
        work_torque_J: integral of u theta' dt (motor torque's work).
        work_motor_J: integral of [k (theta_m - theta) + c (theta_m' - theta')] theta_m' dt,
            the work the motor side does on the joint as it moves theta_m: the torque it
            must apply to the joint's motor end times the motor end's rate (positive when
            the motor drives the joint).
        actuator_work_J: work_torque_J + work_motor_J.
        absolute_work_J: integral of |u theta'| dt (SPEC's energy consumption).
        positive_work_J: integral of max(u theta', 0) dt.
        kinetic_change_J: T(end) - T(start).
        gravity_change_J: V_g(end) - V_g(start).
        spring_change_J: V_k(end) - V_k(start).
        damper_dissipation_J: integral of c (theta' - theta_m')^2 dt (>= 0).
        friction_dissipation_J: integral of -F x' dt.
        residual_J: actuator_work_J minus the sum of the changes and dissipations.
    """

    work_torque_J: float
    work_motor_J: float
    actuator_work_J: float
    absolute_work_J: float
    positive_work_J: float
    kinetic_change_J: float
    gravity_change_J: float
    spring_change_J: float
    damper_dissipation_J: float
    friction_dissipation_J: float
    residual_J: float

    def as_dict(self) -> dict[str, float]:
        """The fields by name [J]."""
        return dict(self.__dict__)


def energy_audit(traj: Trajectory) -> EnergyAudit:
    """Audit `traj` (either engine) with its own params (k = c = 0 for the PDC).

    Raises:
        ValueError: fewer than two samples.
    """
    if len(traj) < 2:
        raise ValueError(f"an energy audit needs at least two samples, got {len(traj)}")
    p = traj.params
    t, th, thd, xd = traj.t, traj.theta, traj.theta_dot, traj.x_dot
    twist, twist_rate = th - traj.theta_m, thd - traj.theta_m_dot
    joint_torque = p.k * twist + p.c * twist_rate
    p_torque = traj.u * thd
    kinetic = 0.5 * (p.M + p.m) * xd**2 + 0.5 * p.m * p.l**2 * thd**2 - p.m * p.l * np.cos(th) * thd * xd
    gravity = p.m * p.g * p.l * np.cos(th)
    spring = 0.5 * p.k * twist**2
    work_torque = float(trapezoid(p_torque, t))
    work_motor = float(trapezoid(-joint_torque * traj.theta_m_dot, t))
    damper = float(trapezoid(p.c * twist_rate**2, t))
    friction = float(trapezoid(-traj.friction * xd, t))
    d_kin, d_grav, d_spring = (float(e[-1] - e[0]) for e in (kinetic, gravity, spring))
    actuator = work_torque + work_motor
    return EnergyAudit(
        work_torque_J=work_torque,
        work_motor_J=work_motor,
        actuator_work_J=actuator,
        absolute_work_J=float(trapezoid(np.abs(p_torque), t)),
        positive_work_J=float(trapezoid(np.maximum(p_torque, 0.0), t)),
        kinetic_change_J=d_kin,
        gravity_change_J=d_grav,
        spring_change_J=d_spring,
        damper_dissipation_J=damper,
        friction_dissipation_J=friction,
        residual_J=actuator - (d_kin + d_grav + d_spring + damper + friction),
    )
