"""Run the MuJoCo model and record a `Trajectory`.

`simulate_mujoco` steps the model in an explicit loop: per step it sets the controls from
the open-loop `inputs` and then the closed-loop `controller` (which reads the state at t),
runs `mj_forward` so that the contact forces belong to that state and those controls,
records the row, and takes the step with `mj_step` (the controls held over the step). So
each row of the record is one consistent instant. (`mj_step1`/`mj_step2` would save the
extra forward pass but cannot run the RK4 integrator the model uses.)

Open-loop inputs are sampled at the step's midpoint, t + dt/2, and held over the step
(`step_times`; holding the value at t would lag the input by half a step: docs/model.md).
The recorded u / theta_m / theta_m_dot of a row are the controls applied over the step
that starts there.

What the loop refuses or records:

- inputs that are not three finite numbers below MuJoCo's `mjMAXVAL` (1e10) in magnitude,
  and a non-finite start state, raise `ValueError` (MuJoCo itself would zero a bad control
  with a warning and run on as if there were no input);
- a run whose record would not fit in the memory available is refused before it starts
  (`ROW_BYTES` per recorded row);
- divergence: MuJoCo's warnings are caught while the loop runs (none is printed). A NaN,
  infinite or huge position, velocity, acceleration or control stops the run at that step
  with `SimulationDiverged`, which names the time and the quantity and carries the record
  up to the step before (its `divergence` set); MuJoCo would otherwise reset the state
  and carry on from the start pose;
- lift-off is simulated (MuJoCo can hop) and left in the record: `Trajectory.liftoff_intervals`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ... import checks
from ...trajectory import Divergence, Trajectory
from .model import Robot

if TYPE_CHECKING:
    from ..setup import RunSetup

__all__ = [
    "simulate_mujoco",
    "prepared_run",
    "step_times",
    "Inputs",
    "Controller",
    "SimulationDiverged",
    "ROW_BYTES",
    "capture_mujoco_warnings",
    "divergence_of",
]

#: Open-loop inputs: t [s] -> (u [N m], theta_m [rad], theta_m_dot [rad/s]).
Inputs = Callable[[float], tuple]
#: Closed-loop controller: called once per step on (model, data); writes data.ctrl.
Controller = Callable[[mujoco.MjModel, mujoco.MjData], None]


#: Memory held per recorded row during a run [bytes]: the (n, 11) float64 record and the
#: bool stick column the Trajectory makes from it.
ROW_BYTES = 11 * 8 + 1
#: Largest |control| MuJoCo accepts; larger (or NaN) controls it zeroes with a warning.
_MAXVAL = mujoco.mjMAXVAL
#: The robot's degrees of freedom (qpos = qvel indices), in words.
_DOF_WORDS = {
    Robot.QPOS_X: ("base position x", "base velocity x'", "base acceleration x''"),
    Robot.QPOS_Z: ("base height z", "base vertical velocity z'", "base vertical acceleration z''"),
    Robot.QPOS_THETA: ("pendulum angle theta", "pendulum rate theta'", "pendulum acceleration theta''"),
}
_BAD_STATE = {
    mujoco.mjtWarning.mjWARN_BADQPOS: 0,
    mujoco.mjtWarning.mjWARN_BADQVEL: 1,
    mujoco.mjtWarning.mjWARN_BADQACC: 2,
}


class SimulationDiverged(ValueError):
    """A MuJoCo run's state (or a controller's output) became NaN, infinite or huge.

    Attributes:
        divergence: the `Divergence` (time [s], what).
        trajectory: the record up to the last row before it, with `divergence` set.
    """

    def __init__(self, divergence: Divergence, trajectory: Trajectory):
        self.divergence = divergence
        self.trajectory = trajectory
        super().__init__(str(divergence))


@contextlib.contextmanager
def capture_mujoco_warnings() -> Iterator[list[str]]:
    """Collect MuJoCo's warnings into the yielded list instead of printing them (the
    previous handler is put back on exit)."""
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(caught.append)
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def divergence_of(model: mujoco.MjModel, data: mujoco.MjData, time: float, caught: list[str]) -> Divergence:
    """What the warnings MuJoCo just gave are about, in words."""
    for warning, column in _BAD_STATE.items():
        stat = data.warning[warning]
        if stat.number:
            words = _DOF_WORDS.get(stat.lastinfo, (f"qpos[{stat.lastinfo}]",) * 3)[column]
            return Divergence(time, f"the {words} became NaN, infinite or larger than {_MAXVAL:g}")
    stat = data.warning[mujoco.mjtWarning.mjWARN_BADCTRL]
    if stat.number:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, stat.lastinfo)
        return Divergence(time, f"the controller set control {name!r} to NaN, infinity or a value beyond {_MAXVAL:g}")
    return Divergence(time, f"MuJoCo warned: {caught[0]}")


def _checked_inputs(values, t: float) -> tuple:
    try:
        u, theta_m, theta_m_dot = values
        if abs(u) < _MAXVAL and abs(theta_m) < _MAXVAL and abs(theta_m_dot) < _MAXVAL:
            return u, theta_m, theta_m_dot
    except (TypeError, ValueError):
        raise ValueError(
            f"inputs({t:.6g}) must return three numbers (u, theta_m, theta_m_dot), got {values!r}"
        ) from None
    raise ValueError(
        f"inputs({t:.6g}) returned {values!r}: each value must be finite and below {_MAXVAL:g} in magnitude"
    )


def step_times(first_step: int, nsteps: int, timestep: float) -> np.ndarray:
    """(nsteps,) times [s] at which to sample open-loop inputs for steps first_step, ...:
    the midpoints (k + 1/2) timestep (see the module docstring)."""
    return (first_step + np.arange(nsteps) + 0.5) * timestep


def prepared_run(
    setup: RunSetup, model: mujoco.MjModel | None, record_every: int, on_divergence: str
) -> tuple[mujoco.MjModel, int, Robot, np.ndarray]:
    """What a run of `setup` starts from (`simulate_mujoco`'s arguments checked): (the model,
    `setup.model()` if None; the number of steps; a `Robot` reset to `setup.start_of()`; the
    zeroed (n, 11) record, after checking that it fits in the memory available)."""
    duration = setup.duration_of()
    theta0, theta_dot0, x0, x_dot0 = setup.start_of()
    checks.integer(record_every=record_every, minimum=1)
    checks.one_of(("raise", "stop"), on_divergence=on_divergence)
    model = setup.model() if model is None else model
    dt = model.opt.timestep
    nsteps = int(round(duration / dt))
    nrec = nsteps // record_every + 1
    checks.check_memory(
        nrec * ROW_BYTES,
        f"a {duration:g} s MuJoCo run recording {nrec:.4g} rows ({dt:g} s steps)",
        "shorten it or keep fewer rows (record_every)",
    )
    robot = Robot(model)
    robot.reset(theta=theta0, theta_dot=theta_dot0, x=x0, x_dot=x_dot0)
    return model, nsteps, robot, np.zeros((nrec, 11))


def simulate_mujoco(
    setup: RunSetup,
    *,
    inputs: Inputs | None = None,
    controller: Controller | None = None,
    model: mujoco.MjModel | None = None,
    record_every: int = 1,
    on_step: Callable[[int, int], None] | None = None,
    on_divergence: str = "raise",
) -> Trajectory:
    """Simulate `setup.duration` seconds from `setup.start_of()` and record every step.

    Args:
        setup: the run's `pd_mujoco.engines.setup.RunSetup` (params, system, contact,
            torque bound, start state (default: theta = -pi/3 at rest), duration [s]).
        inputs: open-loop inputs t -> (u, theta_m, theta_m_dot), e.g.
            `lambda t: excitation.inputs(t, params)`, sampled at each step's midpoint;
            zero if None.
        controller: closed-loop controller (model, data) -> None, called after `inputs`; it
            may overwrite data.ctrl.
        model: the model to run; `setup.model()` if None (a caller that runs one robot with
            another bound passes its own, e.g. `model.without_torque_limit(setup.model())`).
        record_every: keep one sample in this many steps (>= 1).
        on_step: progress callback (steps done, steps total).
        on_divergence: "raise" (`SimulationDiverged`) or "stop" (return the record up to
            the step before, with `divergence` set).

    Returns:
        The `Trajectory` (engine "mujoco"), with n = floor(steps / record_every) + 1 rows
        (fewer if it diverged).

    Raises:
        ValueError: bad arguments, bad inputs, or a record too big for the memory available.
        SimulationDiverged: the run diverged (with on_divergence="raise").
    """
    if inputs is not None and not callable(inputs):
        raise ValueError(f"inputs must be a callable t -> (u, theta_m, theta_m_dot) or None, got {inputs!r}")
    model, nsteps, robot, rec = prepared_run(setup, model, record_every, on_divergence)
    dt = model.opt.timestep
    data = robot.data
    zero = (0.0, 0.0, 0.0)
    half_step = 0.5 * dt
    r = 0
    divergence = None
    with capture_mujoco_warnings() as caught:
        for i in range(nsteps + 1):
            t = data.time
            robot.set_controls(*(_checked_inputs(inputs(t + half_step), t + half_step) if inputs is not None else zero))
            if controller is not None:
                controller(model, data)
            if i % record_every == 0:
                mujoco.mj_forward(model, data)
                ctrl = data.ctrl
                rec[r] = (
                    t,
                    robot.theta,
                    robot.theta_dot,
                    robot.x,
                    robot.x_dot,
                    ctrl[Robot.CTRL_TORQUE],
                    ctrl[Robot.CTRL_MOTOR_ANGLE],
                    ctrl[Robot.CTRL_MOTOR_RATE],
                    robot.normal_force,
                    robot.friction_force,
                    robot.sticks,
                )
                r += 1
            if i < nsteps:
                mujoco.mj_step(model, data)
            if caught:  # MuJoCo found a bad state or control at t (and reset the data)
                divergence = divergence_of(model, data, t, caught)
                r = int(np.searchsorted(rec[:r, 0], t))  # keep the rows before t
                break
            if on_step is not None:
                on_step(i, nsteps)
    traj = Trajectory.from_array(
        rec[:r], setup.system_params, system=setup.system, engine="mujoco", divergence=divergence
    )
    if divergence is not None and on_divergence == "raise":
        raise SimulationDiverged(divergence, traj)
    return traj
