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
(critically damped, settling ~ 0.1 s, well inside MuJoCo's 0.5 ms step). The torque bound
is the run's (`RunSetup.torque_limit_Nm`, None for none; the setup's MuJoCo model enforces
the same one as its ctrlrange): u is clipped to [-torque_limit_Nm, torque_limit_Nm] N m;
with the setup's `Motor` as well (`pd_mujoco.motor`: that bound is its stall torque) the
motor's own torque, u + J_r v (its rotor turns with the pendulum), to its torque-speed line,
tau_stall (1 - |theta'| / w0), and its change since the last time the law was asked to
tau_stall / t_rise per second (the slew limit).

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
use) calls the controller once per step (the contact settings' timestep, 0.5 ms by default)
and holds u over the RK4 step. A law told
its hold interval h (`hold`, which `run_cycles` sets to the MuJoCo step) feeds forward the
reference's mean acceleration over the step, (theta_d'(t + h) - theta_d'(t)) / h, instead of
theta_d''(t): an eq8 acceleration step inside a control step is then spread over that step
rather than applied one step late, so the rate error it would leave (and the PD torque that
would correct it, which pushed the peak torque past the evaluator's) does not arise, and
the held u lies between the torques before and after the step.
`control_callback` instead installs it as MuJoCo's `mjcb_control`, which MuJoCo calls at
every RK4 stage (four times per step), each with that stage's state.

Compiled: `run_cycles` runs the law and the loop compiled by default
(`pd_mujoco.control_compiled`, no Python call per step; `compiled=False` runs this module's
law in `simulate_mujoco`'s loop, the reference), and `CompiledTracking` is `MujocoTracking`
with the compiled law, for loops stepped from Python. Both give this law's trajectories to
1e-12 (tests/control/test_control_compiled.py). The feedback linearisation itself (v -> u in
the contact mode the law sees) is one function for both, `control_compiled.feedback_torque`,
which `TrackingLaw` runs as plain Python.

The law restates the model's equations (inverted for u); tests/control/test_control.py holds it to
them: test_stick_law_is_inverse_dynamics_of_eq3 (against `pd_mujoco.engines.exact`'s
right-hand side), test_slip_law_makes_mujoco_accelerate_as_commanded (against MuJoCo) and
test_mujoco_and_reference_closed_loops_agree.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import cast

import mujoco
import numpy as np

from . import checks
from .control_compiled import feedback_torque, law_vector, simulate_tracking, target_tables, tracking_torque
from .engines.mujoco.model import Robot
from .engines.mujoco.run import Controller, simulate_mujoco
from .engines.setup import RUN_ENGINES, RunSetup
from .params import Params
from .targets.eq8 import Profile
from .targets.target import MOTOR, PENDULUM, Target, check_target
from .trajectory import State, Trajectory

#: `Target.reference` at a scalar time: three floats.
_FloatReference = tuple[float, float, float]

__all__ = [
    "TrackingLaw",
    "MujocoTracking",
    "CompiledTracking",
    "control_callback",
    "run_cycles",
    "TRACKING_ENGINES",
]

#: The engines a closed-loop run can use: MuJoCo or the exact stick-slip ODE.
TRACKING_ENGINES = RUN_ENGINES


class TrackingLaw:
    """u(state) [N m] that makes theta track `profile` (module docstring has the law).

    Args:
        setup: the run's `RunSetup`: its system's parameters (k = c = 0 for the PDC), its
            torque bound (|u| is clipped to setup.torque_limit_Nm [N m], the bound the
            MuJoCo model of the setup enforces as its ctrlrange; None: none) and its motor
            (with the bound as its stall torque, the motor's torque-speed line, slew limit
            and rotor, applied to its own torque u + J_r v; `pd_mujoco.motor.Motor`).
        profile: the `Target` (one that drives the pendulum); theta_d(t), theta_d'(t),
            theta_d''(t) from its `reference`. `Profile.designed_for(Params.paper())` if None.
        natural_frequency: wc [rad/s] of the error dynamics, > 0; Kp = wc^2, Kd = 2 zeta wc.
        damping_ratio: zeta [-], > 0.
        hold: the interval [s] over which u is held (zero-order hold), >= 0; 0: the law is
            evaluated continuously. With hold > 0 the feedforward is the reference's mean
            acceleration over [t, t + hold] (module docstring).
    """

    def __init__(
        self,
        setup: RunSetup,
        profile: Target | None = None,
        *,
        natural_frequency: float = 60.0,
        damping_ratio: float = 1.0,
        hold: float = 0.0,
    ):
        checks.instance(RunSetup, setup=setup)
        checks.positive(natural_frequency=natural_frequency, damping_ratio=damping_ratio)
        self.torque_limit_Nm = setup.torque_limit_Nm
        self.motor = setup.motor
        self.hold = checks.non_negative(hold=hold)
        # the slew limit's memory: (time, u) at the last earlier time the law was asked, and now
        self._last: tuple[float, float] | None = None
        self._now: tuple[float, float] | None = None
        self.params = setup.system_params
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
        th, w = state.theta, state.theta_dot
        th_d, w_d, a_d = cast(_FloatReference, self.profile.reference(state.t))
        if self.hold > 0:
            a_d = (cast(_FloatReference, self.profile.reference(state.t + self.hold))[1] - w_d) / self.hold
        v = a_d + self.kd * (w_d - w) + self.kp * (th_d - th)
        u = feedback_torque((p.m, p.l, p.g, p.mu, p.M + p.m, p.k, p.c), th, w, v, state.stick, state.x_dot)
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


class CompiledTracking:
    """`MujocoTracking` with the law compiled (`control_compiled.tracking_torque`): the same
    controller `(model, data) -> None`, its torque the Python law's to rounding, one numba
    call per step in place of the Python law, for loops that step MuJoCo from Python (an
    environment, a course whose floor changes under the base). For a target with compiled
    tables (`control_compiled.target_tables`: a `Profile`, `Gait` or `StartedGait`);
    `run_cycles` runs the whole loop compiled instead.
    """

    def __init__(self, law: TrackingLaw, slip_speed: float = 3e-4):
        tables = target_tables(law.profile)
        if tables is None:
            raise ValueError(
                f"CompiledTracking needs a Profile, Gait or StartedGait target, got a {type(law.profile).__name__}; "
                "use MujocoTracking"
            )
        self.law = law
        self.slip_speed = checks.positive(slip_speed=slip_speed)
        self._vector = law_vector(law.params, law.kp, law.kd, law.hold, law.torque_limit_Nm, law.motor, slip_speed)
        self._tables, self._starts = tables
        self._memory = np.zeros(6)  # the slew limit's (control_compiled module docstring)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        ctrl = data.ctrl
        ctrl[Robot.CTRL_TORQUE] = tracking_torque(
            self._vector,
            self._tables,
            self._starts,
            self._memory,
            float(data.time),
            float(data.qpos[Robot.QPOS_THETA]),
            float(data.qvel[Robot.QVEL_THETA]),
            float(data.qvel[Robot.QVEL_X]),
        )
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
    setup: RunSetup,
    profile: Target | None = None,
    *,
    natural_frequency: float = 60.0,
    damping_ratio: float = 1.0,
    model: mujoco.MjModel | None = None,
    on_step: Callable[[int, int], None] | None = None,
    compiled: bool = True,
) -> Trajectory:
    """Run `setup.cycles` periods of `profile` (or `setup.duration` seconds) from
    `setup.start_of(profile)`: by default the start of its curve, the base at rest (a
    `StartedGait`: its start-up cycles, then the gait's).

    A `Target` that drives the pendulum (a `Profile`, a `Gait` of the pdc or viscoelastic
    design) is a theta(t) target, tracked in closed loop by `TrackingLaw`. One that drives
    the motor (a `Gait` of the series design, `Excitation.target`) is a motor-angle schedule
    theta_m(t), applied open loop (u = 0) on the viscoelastic model.

    Args:
        setup: the run's `RunSetup`: params (for "pdc" k = c = 0, by the engine and the
            law), system (a series gait needs "viscoelastic"), contact (its timestep is
            MuJoCo's step, the law's hold and the exact engine's recording interval), torque
            bound (tracked gaits: the law clips to it and, on MuJoCo, `setup.model()`
            enforces it as the actuator's ctrlrange), motor (its torque-speed line, slew
            limit and rotor, applied by the law), start state, cycles, normal_force
            ("paper", SPEC's printed Eq. 4 variant, with the exact engine only; the law
            cancels the newtonian force either way, its PD feedback absorbs the difference)
            and engine ("mujoco": zero-order hold per step; "exact": the exact stick-slip
            ODE of `pd_mujoco.engines.exact`, law evaluated continuously).
        profile: the `Target`; `Profile.designed_for(Params.paper())` if None.
        natural_frequency, damping_ratio: the law's gains (see `TrackingLaw`).
        model: the MuJoCo model to run; `setup.model()` if None.
        on_step: progress callback (done, total) in steps (the exact engine counts a
            timestep of simulated time as a step, and may report a step more than once;
            the compiled loop reports every `compiled_loop.CHUNK_STEPS` steps).
        compiled: on MuJoCo, track with the compiled law and loop
            (`pd_mujoco.control_compiled`: the same trajectory to 1e-12, no Python call per
            step) where the target has compiled tables (a `Profile`, `Gait` or
            `StartedGait`); False: the Python `TrackingLaw` and `simulate_mujoco`'s loop.

    Returns:
        The `Trajectory`, with info["profile"] = profile.to_dict().
    """
    checks.instance(RunSetup, setup=setup)
    profile = Profile.designed_for(Params.paper()) if profile is None else check_target(profile, "profile")
    schedule = profile.drives == MOTOR
    if schedule and setup.system != "viscoelastic":
        raise ValueError(
            f"a motor-angle target drives the viscoelastic model's motor angle; system {setup.system!r} has none"
        )
    run = setup.replace(duration=setup.duration_of(profile), cycles=None, start=setup.start_of(profile))
    mujoco_engine = setup.engine == "mujoco"
    model = (setup.model() if model is None else model) if mujoco_engine else None
    if schedule:

        def inputs(t):
            angle, rate, _ = profile.reference(float(t))
            return 0.0, angle, rate

        law = None
    else:
        law = TrackingLaw(
            setup,
            profile,
            natural_frequency=natural_frequency,
            damping_ratio=damping_ratio,
            hold=setup.timestep if mujoco_engine else 0.0,
        )
    if mujoco_engine:
        if schedule:
            traj = simulate_mujoco(run, inputs=inputs, model=model, on_step=on_step)
        else:
            assert law is not None
            controller = MujocoTracking(law)
            tables = target_tables(profile) if compiled else None
            if tables is None:
                traj = simulate_mujoco(run, controller=controller, model=model, on_step=on_step)
            else:
                vector = law_vector(
                    law.params, law.kp, law.kd, law.hold, law.torque_limit_Nm, law.motor, controller.slip_speed
                )
                traj = simulate_tracking(
                    run,
                    vector,
                    *tables,
                    model=model,
                    on_step=on_step,
                    reference=lambda: simulate_mujoco(run, controller=controller, model=model, on_step=on_step),
                )
    else:
        from .engines.exact import simulate_reference

        step = setup.timestep
        total = int(round(run.duration_of() / step))

        def progress(t):  # in timesteps, like the MuJoCo engine
            if on_step is not None:
                on_step(min(int(t / step), total), total)

        # the wrappers only report progress: without on_step the ODE calls inputs / law directly
        if schedule:

            def schedule_inputs(t):
                progress(t)
                return inputs(t)

            traj = simulate_reference(run, inputs=inputs if on_step is None else schedule_inputs)
        else:

            def torque_law(state):
                progress(state.t)
                return law(state)

            traj = simulate_reference(run, torque_law=law if on_step is None else torque_law)
    traj.info["profile"] = profile.to_dict()
    return traj
