"""Closed-loop tracking of a target (the Eq. 8 profile, a gait) by collocated partial feedback
linearisation.

A MuJoCo controller is any callable `(model, data) -> None` called once per step (it writes
`data.ctrl`). The control law itself is engine-independent, `TrackingLaw(state) -> u`, on a
`pd_mujoco.trajectory.State`, so the MuJoCo model and the reference ODE run the same closed loop:
`MujocoTracking` adapts a law to `(model, data)`; the reference takes the law directly as
its `torque_law`.

The law (SPEC Eqs. 3, 4, 1 with newtonian N, theta_m = 0; s = sgn(x')):
    v = theta_d'' + Kd (theta_d' - theta') + Kp (theta_d - theta)        commanded theta''
    stick (x'' = 0):   u = m l^2 v + h
    slip:  x'' = a v + b with
           a = m l (cos(theta) + mu s sin(theta)) / (M + m),
           b = (-m l sin(theta) theta'^2 + mu s (m l cos(theta) theta'^2 - (M + m) g)) / (M + m),
           u = (m l^2 - m l cos(theta) a) v - m l cos(theta) b + h
    h = -m g l sin(theta) + k theta + c theta'      (gravity, spring, damper; k = c = 0 for the PDC)
which makes theta'' = v in either contact mode, hence the error e = theta_d - theta obeys
e'' + Kd e' + Kp e = 0. Gains: Kp = wc^2, Kd = 2 zeta wc, default wc = 60 rad/s, zeta = 1
(critically damped, settling ~ 0.1 s, well inside MuJoCo's 0.5 ms step). Optional torque
limit: u is clipped to [-torque_limit_Nm, torque_limit_Nm] N m; with a `Motor` as well
(`pd_mujoco.motor`: that bound is its stall torque) the motor's own torque, u + J_r v (its
rotor turns with the pendulum), to its torque-speed line, tau_stall (1 - |theta'| / w0), and
its change since the last time the law was asked to tau_stall / t_rise per second (the slew
limit).

Contact mode: the reference passes its exact mode in `State.stick`. On the MuJoCo side,
`MujocoTracking` decides it from the base's speed: slip when |x'| > `slip_speed`
(default 3e-4 m/s), else stick. MuJoCo's contact creeps at about 1e-6 m/s while it sticks
(default profile); a larger threshold misreads a slip reversal, where x' passes through
zero, as a stick for several steps, and the stick-mode torque it then applies overshot the
exact one by 4-6.5 % on fast PDC gaits (1e-3 m/s, the earlier default). A stick the law is
told of holds only while friction can carry the drive, |D| <= mu N with
D = m l (cos(theta) v - sin(theta) theta'^2) and N = (M + m) g - m l (sin(theta) v + cos(theta) theta'^2)
at the commanded v (SPEC Eq. 1); otherwise the base slips along D and the slip law applies.
So a slip reversal, whose |x'| dips below `slip_speed` for a step, no longer gets the
stick-mode torque. At a breakaway (stick False, x' = 0) the slip direction is that of D.

Zero-order hold: `simulate_mujoco(controller=...)` (what `run_cycles` and `run_cycle.py`
use) calls the controller once per 0.5 ms step and holds u over the RK4 step. A law told
its hold interval h (`hold`, which `run_cycles` sets to the MuJoCo step) feeds forward the
reference's mean acceleration over the step, (theta_d'(t + h) - theta_d'(t)) / h, instead of
theta_d''(t): an eq8 acceleration step inside a control step is then spread over that step
rather than applied one step late, so the rate error it would leave (and the PD torque that
would correct it, which pushed the peak torque past the evaluator's) does not arise, and
the held u lies between the torques before and after the step.
`control_callback` instead installs it as MuJoCo's `mjcb_control`, which MuJoCo calls at
every RK4 stage (four times per step), each with that stage's state.

The law restates the model's equations (inverted for u); tests/control/test_control.py holds it to
them: test_stick_law_is_inverse_dynamics_of_eq3 (against `pd_mujoco.engines.exact`'s
right-hand side), test_slip_law_makes_mujoco_accelerate_as_commanded (against MuJoCo) and
test_mujoco_and_reference_closed_loops_agree.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterable, Iterator
from typing import Any, cast

import mujoco

from . import checks
from .engines.exact import NORMAL_FORCES
from .engines.mujoco.model import Robot, build_model
from .engines.mujoco.run import Controller, simulate_mujoco
from .motor import Motor
from .params import SYSTEMS, Params
from .renames import TORQUE_LIMIT, old_keyword
from .targets.eq8 import Profile
from .targets.target import MOTOR, PENDULUM, Target, check_target
from .trajectory import State, Trajectory

#: `Target.reference` at a scalar time: three floats.
_FloatReference = tuple[float, float, float]

__all__ = ["TrackingLaw", "MujocoTracking", "control_callback", "run_cycles", "closed_loop_run", "TRACKING_ENGINES"]

#: The engines a closed-loop run can use: MuJoCo or the exact stick-slip ODE.
TRACKING_ENGINES = ("mujoco", "exact")
#: Simulated time per progress "step" of the exact engine [s].
_PROGRESS_STEP_S = 5e-4


class TrackingLaw:
    """u(state) [N m] that makes theta track `profile` (module docstring has the law).

    Args:
        params: the system's parameters (k = c = 0 for the PDC: pass `params.pdc()`).
        profile: the `Target` (one that drives the pendulum); theta_d(t), theta_d'(t),
            theta_d''(t) from its `reference`. `Profile.designed_for(Params.paper())` if None.
        natural_frequency: wc [rad/s] of the error dynamics, > 0; Kp = wc^2, Kd = 2 zeta wc.
        damping_ratio: zeta [-], > 0.
        torque_limit_Nm: |u| bound [N m], or None for none (`torque_limit`: its old name,
            DeprecationWarning).
        motor: with torque_limit_Nm as its stall torque, the motor's torque-speed line, slew
            limit and rotor, applied to its own torque u + J_r v (`pd_mujoco.motor.Motor`),
            or None (the bound alone, on u).
        hold: the interval [s] over which u is held (zero-order hold), >= 0; 0: the law is
            evaluated continuously. With hold > 0 the feedforward is the reference's mean
            acceleration over [t, t + hold] (module docstring).
    """

    def __init__(
        self,
        params: Params,
        profile: Target | None = None,
        *,
        natural_frequency: float = 60.0,
        damping_ratio: float = 1.0,
        torque_limit_Nm: float | None = None,
        hold: float = 0.0,
        torque_limit: float | None = None,
        motor: Motor | None = None,
    ):
        checks.instance(Params, params=params)
        checks.positive(natural_frequency=natural_frequency, damping_ratio=damping_ratio)
        limit = old_keyword(torque_limit_Nm, torque_limit, "torque_limit", TORQUE_LIMIT, "TrackingLaw")
        self.torque_limit_Nm = None if limit is None else checks.positive(torque_limit_Nm=limit)
        self.hold = checks.non_negative(hold=hold)
        if motor is not None:
            checks.instance(Motor, motor=motor)
            if self.torque_limit_Nm is None:
                raise ValueError("TrackingLaw: a motor needs torque_limit_Nm, its stall torque")
        self.motor = motor
        # the slew limit's memory: (time, u) at the last earlier time the law was asked, and now
        self._last: tuple[float, float] | None = None
        self._now: tuple[float, float] | None = None
        self.params = params
        self.profile = Profile.designed_for(Params.paper()) if profile is None else check_target(profile, "profile")
        if self.profile.drives != PENDULUM:
            raise ValueError(
                f"TrackingLaw tracks a pendulum-angle target; this one drives the {self.profile.drives} "
                "angle (run_cycles applies a motor-angle target open loop)"
            )
        self.kp = float(natural_frequency) ** 2
        self.kd = 2.0 * float(damping_ratio) * float(natural_frequency)

    def __call__(self, state: State) -> float:
        p = self.params
        m, l, g, mu, Mt = p.m, p.l, p.g, p.mu, p.M + p.m
        th, w = state.theta, state.theta_dot
        th_d, w_d, a_d = cast(_FloatReference, self.profile.reference(state.t))
        if self.hold > 0:
            a_d = (cast(_FloatReference, self.profile.reference(state.t + self.hold))[1] - w_d) / self.hold
        v = a_d + self.kd * (w_d - w) + self.kp * (th_d - th)
        sin, cos = math.sin(th), math.cos(th)
        h = -m * g * l * sin + p.k * th + p.c * w
        stick, s = state.stick, 0.0
        if stick:  # the base holds only while friction can carry the drive (SPEC Eq. 1)
            drive = m * l * (cos * v - sin * w * w)
            if abs(drive) > mu * (Mt * g - m * l * (sin * v + cos * w * w)):
                stick, s = False, math.copysign(1.0, drive)
        if stick:
            u = m * l * l * v + h
        else:
            if s == 0.0:
                s = math.copysign(1.0, state.x_dot) if state.x_dot != 0 else math.copysign(1.0, cos * v - sin * w * w)
            a = m * l * (cos + mu * s * sin) / Mt
            b = (-m * l * sin * w * w + mu * s * (m * l * cos * w * w - Mt * g)) / Mt
            u = (m * l * l - m * l * cos * a) * v - m * l * cos * b + h
        if self.motor is None:
            if self.torque_limit_Nm is not None:
                u = min(max(u, -self.torque_limit_Nm), self.torque_limit_Nm)
            return u
        # the motor's own torque turns its rotor too: u_m = u + J_r theta'' (theta'' = v)
        assert self.torque_limit_Nm is not None  # a motor needs its stall torque (checked at construction)
        rotor = self.motor.rotor_inertia_kg_m2 * v
        limit = self.motor.available_torque(self.torque_limit_Nm, w)
        u_motor = min(max(u + rotor, -limit), limit)
        if self.motor.rise_time_s > 0:
            u_motor = self._slew(state.t, u_motor)
        return u_motor - rotor

    def _slew(self, t: float, u: float) -> float:
        """The motor's torque u limited to its slew limit since the last earlier time the law
        was asked (MuJoCo asks several times at one time: each is held to the same earlier
        value)."""
        if self._now is not None and t > self._now[0]:
            self._last = self._now
        elif self._now is not None and t < self._now[0]:  # a new run from an earlier time
            self._last = None
        if self._last is not None:
            assert self.torque_limit_Nm is not None and self.motor is not None  # checked at construction
            step = self.motor.slew_limit(self.torque_limit_Nm) * (t - self._last[0])
            u = min(max(u, self._last[1] - step), self._last[1] + step)
        self._now = (t, u)
        return u


class MujocoTracking:
    """MuJoCo controller `(model, data) -> None` running a `TrackingLaw`.

    Writes data.ctrl = [u, 0, 0] (theta_m = 0 in Section V). The contact mode is slip when
    |x'| > slip_speed [m/s], else stick (module docstring).
    """

    def __init__(self, law: TrackingLaw, slip_speed: float = 3e-4):
        self.law = law
        self.slip_speed = checks.positive(slip_speed=slip_speed)

    def state(self, data: mujoco.MjData) -> State:
        """The `State` the law sees at data (stick from |x'|)."""
        x_dot = float(data.qvel[Robot.QVEL_X])
        return State(
            float(data.time),
            float(data.qpos[Robot.QPOS_THETA]),
            float(data.qvel[Robot.QVEL_THETA]),
            float(data.qpos[Robot.QPOS_X]),
            x_dot,
            abs(x_dot) <= self.slip_speed,
        )

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        ctrl = data.ctrl
        ctrl[Robot.CTRL_TORQUE] = self.law(self.state(data))
        ctrl[Robot.CTRL_MOTOR_ANGLE] = 0.0
        ctrl[Robot.CTRL_MOTOR_RATE] = 0.0


@contextlib.contextmanager
def control_callback(controller: Controller | None) -> Iterator[Controller | None]:
    """Install `controller` as MuJoCo's global `mjcb_control` for the `with` block.

    The previous callback is put back on exit, also when the block raises. MuJoCo calls it
    inside every `mj_forward` and at each RK4 stage of `mj_step`.
    """
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(controller)
    try:
        yield controller
    finally:
        mujoco.set_mjcb_control(previous)


def run_cycles(
    params: Params,
    profile: Target | None = None,
    cycles: int = 10,
    *,
    system: str = "viscoelastic",
    engine: str = "mujoco",
    natural_frequency: float = 60.0,
    damping_ratio: float = 1.0,
    torque_limit_Nm: float | None = None,
    model: mujoco.MjModel | None = None,
    normal_force: str = "newtonian",
    start_state: tuple | None = None,
    on_step: Callable[[int, int], None] | None = None,
    torque_limit: float | None = None,
    motor: Motor | None = None,
) -> Trajectory:
    """Run `cycles` periods of `profile` from the start of its curve, the base at rest
    (a `StartedGait`: its start-up cycles, then the gait's).

    A `Target` that drives the pendulum (a `Profile`, a `Gait` of the pdc or viscoelastic
    design) is a theta(t) target, tracked in closed loop by `TrackingLaw`. One that drives
    the motor (a `Gait` of the series design, `Excitation.target`) is a motor-angle schedule
    theta_m(t), applied open loop (u = 0) on the viscoelastic model.

    Args:
        params: parameters; for "pdc" k = c = 0 are used (by the engine and the law).
        profile: the `Target`; `Profile.designed_for(Params.paper())` if None.
        cycles: number of periods, >= 1.
        system: "viscoelastic" or "pdc" (a series gait needs "viscoelastic").
        engine: "mujoco" (zero-order hold per 0.5 ms step) or "exact" (the exact
            stick-slip ODE of `pd_mujoco.engines.exact`, law evaluated continuously).
        natural_frequency, damping_ratio: the law's gains (see `TrackingLaw`).
        torque_limit_Nm: bound on |u| [N m] (tracked gaits): the law clips to it and, on
            MuJoCo, the model built here enforces it as the actuator's ctrlrange
            (`torque_limit`: its old name, DeprecationWarning).
        model: a MuJoCo model already built for (params, system) (and torque_limit_Nm).
        normal_force: "newtonian" or, with the exact engine only, "paper" (SPEC's
            printed Eq. 4 variant; MuJoCo computes the newtonian force). The law cancels
            the newtonian force either way; its PD feedback absorbs the difference.
        start_state: (theta [rad], theta' [rad/s], x' [m/s]) at t = 0; default: the
            curve's start (angle and rate) with the base at rest.
        on_step: progress callback (done, total) in steps (the exact engine counts
            0.5 ms of simulated time as a step, and may report a step more than once).
        motor: the motor whose torque-speed line, slew limit and rotor the law applies, with
            torque_limit_Nm as its stall torque (tracked gaits; `TrackingLaw`).

    Returns:
        The `Trajectory`, with info["profile"] = profile.to_dict().
    """
    torque_limit_Nm = old_keyword(torque_limit_Nm, torque_limit, "torque_limit", TORQUE_LIMIT, "run_cycles")
    profile = Profile.designed_for(Params.paper()) if profile is None else check_target(profile, "profile")
    checks.integer(cycles=cycles, minimum=1)
    if engine not in TRACKING_ENGINES:
        raise ValueError(f"engine must be one of {TRACKING_ENGINES}, got {engine!r}")
    if normal_force not in NORMAL_FORCES:
        raise ValueError(f"normal_force must be one of {NORMAL_FORCES}, got {normal_force!r}")
    if engine == "mujoco" and normal_force != "newtonian":
        raise ValueError(
            f"normal_force={normal_force!r} needs engine='exact': MuJoCo's contact computes the newtonian normal force"
        )
    if system not in SYSTEMS:
        raise ValueError(f"system must be one of {SYSTEMS}, got {system!r}")
    schedule = profile.drives == MOTOR
    if schedule and system != "viscoelastic":
        raise ValueError(
            f"a motor-angle target drives the viscoelastic model's motor angle; system {system!r} has none"
        )
    th0, w0, v0 = (*profile.reference(0.0)[:2], 0.0) if start_state is None else start_state
    duration = profile.duration(cycles) if hasattr(profile, "duration") else cycles * profile.period
    start: dict[str, Any] = dict(theta0=float(th0), theta_dot0=float(w0), x_dot0=float(v0))
    if schedule:

        def inputs(t):
            angle, rate, _ = profile.reference(float(t))
            return 0.0, angle, rate

        law = None
    else:
        model = (
            build_model(params, system, torque_limit_Nm=torque_limit_Nm)
            if model is None and engine == "mujoco"
            else model
        )
        sys_params = params.for_system(system)
        law = TrackingLaw(
            sys_params,
            profile,
            natural_frequency=natural_frequency,
            damping_ratio=damping_ratio,
            torque_limit_Nm=torque_limit_Nm,
            hold=float(model.opt.timestep) if engine == "mujoco" and model is not None else 0.0,
            motor=motor,
        )
    if engine == "mujoco":
        model = build_model(params, system) if model is None else model
        if schedule:
            traj = simulate_mujoco(
                params, duration, system=system, inputs=inputs, model=model, on_step=on_step, **start
            )
        else:
            assert law is not None
            traj = simulate_mujoco(
                params, duration, system=system, controller=MujocoTracking(law), model=model, on_step=on_step, **start
            )
    else:
        from .engines.exact import simulate_reference

        total = int(round(duration / _PROGRESS_STEP_S))

        def progress(t):  # in 0.5 ms "steps", like the MuJoCo engine
            if on_step is not None:
                on_step(min(int(t / _PROGRESS_STEP_S), total), total)

        # the wrappers only report progress: without on_step the ODE calls inputs / law directly
        if schedule:

            def schedule_inputs(t):
                progress(t)
                return inputs(t)

            traj = simulate_reference(
                params,
                duration,
                system=system,
                inputs=inputs if on_step is None else schedule_inputs,
                normal_force=normal_force,
                **start,
            )
        else:

            def torque_law(state):
                progress(state.t)
                return law(state)

            traj = simulate_reference(
                params,
                duration,
                system=system,
                torque_law=law if on_step is None else torque_law,
                normal_force=normal_force,
                **start,
            )
    traj.info["profile"] = profile.to_dict()
    return traj


def closed_loop_run(
    cycles: int, systems: Iterable[str] = SYSTEMS, *, params: Params | None = None, profile: Target | None = None
) -> tuple[dict, Target]:
    """Run each system afresh: `cycles` periods of a pendulum-angle target (the Eq. 8 profile
    by default), tracked in closed loop.

    `run_cycles` (MuJoCo engine) at `params` (`Params.paper()` if None) and `profile`
    (`Profile.designed_for(Params.paper())` if None). Returns ({system: Trajectory}, profile).
    """
    params = Params.paper() if params is None else params
    profile = Profile.designed_for(Params.paper()) if profile is None else profile
    return {system: run_cycles(params, profile, cycles, system=system) for system in systems}, profile
