"""Run the MuJoCo model and record a `Trajectory`.

`simulate_mujoco` steps the model in an explicit loop: per step it sets the controls from
the open-loop `inputs` and then the closed-loop `controller` (which reads the state at t),
runs `mj_forward` so that the contact forces belong to that state and those controls,
records the row, and takes the step with `mj_step` (the controls held over the step). So
each row of the record is one consistent instant. (`mj_step1`/`mj_step2` would save the
extra forward pass but cannot run the RK4 integrator the model uses.)

Open-loop inputs are sampled at the step's midpoint, t + dt/2, and held over the step
(`step_times`): holding the value at t instead lags the input by half a step, which on the
paper's excitation costs 4.0e-3 rad of theta against the exact reference over ten periods,
against 2.3e-3 rad at the midpoint (the rest is the contact's softness). The recorded
u / theta_m / theta_m_dot of a row are the controls applied over the step that starts there.
"""

from __future__ import annotations

import math
from typing import Callable

import mujoco
import numpy as np

from .model import ContactSettings, Robot, build_model
from .params import Params
from .trajectory import Trajectory

__all__ = ["simulate_mujoco", "step_times", "Inputs", "Controller"]

#: Open-loop inputs: t [s] -> (u [N m], theta_m [rad], theta_m_dot [rad/s]).
Inputs = Callable[[float], tuple]
#: Closed-loop controller: called once per step on (model, data); writes data.ctrl.
Controller = Callable[[mujoco.MjModel, mujoco.MjData], None]


def step_times(first_step: int, nsteps: int, timestep: float) -> np.ndarray:
    """(nsteps,) times [s] at which to sample open-loop inputs for steps first_step, ...:
    the midpoints (k + 1/2) timestep (see the module docstring)."""
    return (first_step + np.arange(nsteps) + 0.5) * timestep


def _check_duration(duration) -> float:
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) or duration < 0:
        raise ValueError(f"duration must be a non-negative number of seconds, got {duration!r}")
    return float(duration)


def simulate_mujoco(
    params: Params,
    duration: float,
    *,
    system: str = "viscoelastic",
    inputs: Inputs | None = None,
    controller: Controller | None = None,
    theta0: float = -math.pi / 3,
    theta_dot0: float = 0.0,
    x0: float = 0.0,
    x_dot0: float = 0.0,
    contact: ContactSettings | None = None,
    model: mujoco.MjModel | None = None,
    record_every: int = 1,
    on_step: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Simulate `duration` seconds from rest (or the given state) and record every step.

    Args:
        params: physical parameters; for system "pdc" k and c are taken as 0.
        duration: simulated time [s], >= 0.
        system: "viscoelastic" or "pdc".
        inputs: open-loop inputs t -> (u, theta_m, theta_m_dot), e.g.
            `lambda t: excitation.inputs(t, params)`, sampled at each step's midpoint;
            zero if None.
        controller: closed-loop controller (model, data) -> None, called after `inputs`; it
            may overwrite data.ctrl.
        theta0, theta_dot0, x0, x_dot0: initial state [rad, rad/s, m, m/s].
        contact: contact settings for the model built here (ignored if `model` is given).
        model: a model already built with `build_model(params, system, ...)`.
        record_every: keep one sample in this many steps (>= 1).
        on_step: progress callback (steps done, steps total).

    Returns:
        The `Trajectory` (engine "mujoco"), with n = floor(steps / record_every) + 1 rows.
    """
    duration = _check_duration(duration)
    if not isinstance(record_every, int) or record_every < 1:
        raise ValueError(f"record_every must be a positive integer, got {record_every!r}")
    model = build_model(params, system, contact=contact) if model is None else model
    robot = Robot(model)
    robot.reset(theta=theta0, theta_dot=theta_dot0, x=x0, x_dot=x_dot0)
    data = robot.data
    nsteps = int(round(duration / model.opt.timestep))
    nrec = nsteps // record_every + 1
    rec = np.zeros((nrec, 11))
    zero = (0.0, 0.0, 0.0)
    half_step = 0.5 * model.opt.timestep
    r = 0
    for i in range(nsteps + 1):
        robot.set_controls(*(inputs(data.time + half_step) if inputs is not None else zero))
        if controller is not None:
            controller(model, data)
        if i % record_every == 0:
            mujoco.mj_forward(model, data)
            ctrl = data.ctrl
            rec[r] = (data.time, robot.theta, robot.theta_dot, robot.x, robot.x_dot, ctrl[Robot.CTRL_TORQUE],
                      ctrl[Robot.CTRL_MOTOR_ANGLE], ctrl[Robot.CTRL_MOTOR_RATE], robot.normal_force,
                      robot.friction_force, robot.sticks)
            r += 1
        if i < nsteps:
            mujoco.mj_step(model, data)
        if on_step is not None:
            on_step(i, nsteps)
    c = rec.T
    p = params.pdc() if system == "pdc" else params
    return Trajectory(t=c[0], theta=c[1], theta_dot=c[2], x=c[3], x_dot=c[4], u=c[5], theta_m=c[6],
                      theta_m_dot=c[7], normal_force=c[8], friction=c[9], stick=c[10].astype(bool),
                      params=p, system=system, engine="mujoco")
