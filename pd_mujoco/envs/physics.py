"""The suite's Physics: dm_control's mujoco.Physics of the robot with its named readings
(pendulum angle, base position, normal force, stick) and the built model's settings."""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper

from ..engines.mujoco.model import Robot
from ..engines.setup import RunSetup
from ..params import Params

__all__ = ["Physics"]


def default_torque_limit(params: Params) -> float:
    """The suite's torque bound when none is given [N m]: 5 m g l (5 x Eq. 7's torque scale,
    above what the paper's Section V needs)."""
    return 5.0 * params.m * params.g * params.l


def _robot_reading(name: str) -> Callable[[Physics], float]:
    """A `Physics` method returning its `Robot`'s reading `name` (docstring: the reading's)."""

    def read(physics: Physics) -> float:
        return getattr(physics.robot(), name)

    read.__doc__ = getattr(Robot, name).__doc__
    return read


class Physics(dm_mujoco.Physics):
    """dm_control `Physics` of the robot, with named accessors (SI units, see `Robot`).

    `step(nstep)` differs from dm_control's in two ways, both for the tasks:

    - a pending motor-angle target (`set_motor_angle_target`) is reached by a linear ramp
      of theta_m over the `nstep` physics steps, theta_m' being the ramp's slope;
    - it integrates the absolute actuator work of those steps (`step_energy`) and ends
      with `mj_forward`, so that the contact forces read afterwards belong to the current
      state and controls.
    """

    _motor_angle_target = None
    _motor_rate_limit = math.inf
    _step_energy = 0.0

    @classmethod
    def from_setup(cls, setup: RunSetup) -> Physics:
        """Build from `setup.model()` (`pd_mujoco.engines.setup.RunSetup`: its params, system
        and contact, and its torque bound as the torque actuator's ctrlrange [N m]; the
        suite's `load` gives it `default_torque_limit(params)` when the task names none)."""
        return cls.from_model(wrapper.MjModel(setup.model()))

    # --- state (read through the project's `Robot` accessors) ---------------------------
    def robot(self) -> Robot:
        """The `pd_mujoco.engines.mujoco.model.Robot` view of this physics' current model and data."""
        return Robot(self.model.ptr, self.data.ptr)

    pendulum_angle = _robot_reading("theta")
    pendulum_velocity = _robot_reading("theta_dot")
    base_position = _robot_reading("x")
    base_velocity = _robot_reading("x_dot")
    normal_force = _robot_reading("normal_force")
    friction_force = _robot_reading("friction_force")
    torque = _robot_reading("torque")
    motor_angle = _robot_reading("motor_angle")
    motor_rate = _robot_reading("motor_rate")

    def base_sticks(self) -> bool:
        """Whether the base is in static friction (`Robot.sticks`)."""
        return self.robot().sticks

    def joint_gains(self) -> tuple[float, float]:
        """(k [N m/rad], c [N m s/rad]) of the viscoelastic joint (0, 0 for the PDC)."""
        hinge = self.model.name2id("hinge", "joint")
        return float(self.model.jnt_stiffness[hinge]), float(self.model.dof_damping[self.model.jnt_dofadr[hinge]])

    def actuator_power(self, gains: tuple[float, float] | None = None) -> float:
        """Absolute mechanical power of the actuators [W]: |u theta'| + |tau_j theta_m'|.

        tau_j = k (theta_m - theta) + c (theta_m' - theta') is the joint torque the motor
        side delivers through the viscoelastic joint (zero for the PDC, k = c = 0).
        `gains` = `joint_gains()`, to save looking them up in a loop.
        """
        k, c = self.joint_gains() if gains is None else gains
        qpos, qvel, ctrl = self.data.qpos, self.data.qvel, self.data.ctrl
        theta_dot = qvel[Robot.QVEL_THETA]
        theta_m_dot = ctrl[Robot.CTRL_MOTOR_RATE]
        tau_j = k * (ctrl[Robot.CTRL_MOTOR_ANGLE] - qpos[Robot.QPOS_THETA]) + c * (theta_m_dot - theta_dot)
        return float(abs(ctrl[Robot.CTRL_TORQUE] * theta_dot) + abs(tau_j * theta_m_dot))

    def step_energy(self) -> float:
        """Absolute actuator work during the last `step()` [J] (left Riemann sum per step)."""
        return self._step_energy

    # --- inputs ------------------------------------------------------------------------
    def set_motor_angle_target(self, theta_m: float, rate_limit: float = math.inf) -> None:
        """Ramp theta_m linearly from its present value towards `theta_m` [rad] over the next
        step(), at a slope of at most `rate_limit` [rad/s] (short of the target if need be)."""
        self._motor_angle_target = float(theta_m)
        self._motor_rate_limit = float(rate_limit)

    def step(self, nstep: int = 1) -> None:
        """Advance `nstep` physics steps (see the class docstring), then `mj_forward`."""
        model, data = self.model.ptr, self.data.ptr
        dt = float(model.opt.timestep)
        target, self._motor_angle_target = self._motor_angle_target, None
        if target is not None:
            start = float(data.ctrl[Robot.CTRL_MOTOR_ANGLE])
            rate = float(np.clip((target - start) / (nstep * dt), -self._motor_rate_limit, self._motor_rate_limit))
            target = start + rate * nstep * dt
        energy, gains = 0.0, self.joint_gains()
        with self.check_invalid_state():
            for i in range(nstep):
                if target is not None:
                    # midpoint of the ramp over this step: RK4 holds the control over it
                    data.ctrl[Robot.CTRL_MOTOR_ANGLE] = start + rate * dt * (i + 0.5)
                    data.ctrl[Robot.CTRL_MOTOR_RATE] = rate
                energy += self.actuator_power(gains) * dt
                mujoco.mj_step(model, data)
            if target is not None:
                data.ctrl[Robot.CTRL_MOTOR_ANGLE] = target
            mujoco.mj_forward(model, data)
        self._step_energy = energy
