"""The robot as a dm_control environment, in the style of the dm_control suite.

    env = pd_mujoco.envs.suite.load("locomote", system="viscoelastic", task_kwargs={"random": 0})
    timestep = env.reset()
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))

`Physics` is a `dm_control.mujoco.Physics` built from the project's own model
(`pd_mujoco.engines.mujoco.model.build_model`, so the keyframe `initial` carries the settled base depth)
with one-line named accessors; the tasks are `dm_control.suite.base.Task`s run by
`dm_control.rl.control.Environment`.

Tasks (`TASKS`):
    locomote       action: motor torque u [N m]. Reward: forward speed and thrift.
    track_profile  action: motor torque u [N m]. Reward: how closely theta follows the Eq. 8
                   profile (`pd_mujoco.targets.eq8.Profile`).
    excite         action: the motor-side angle theta_m [rad] at the end of the control
                   step (viscoelastic system only). Reward: as locomote.

Rewards follow the dm_control convention: each step's reward is in [0, 1], so an episode's
return is at most its number of steps and ending early (lift-off) never pays. After each
step `task.reward_terms` holds the terms the reward was made of (the Gymnasium env's
`info`).

Timesteps: the physics runs at the model's 0.5 ms RK4 step (the default contact's; see
models/README.md). The control timestep is `CONTROL_TIMESTEP`
= 5 ms (200 Hz, 10 physics steps): 1/100 of the Eq. 7 excitation period at the paper's
omega = 1.7 and fast enough for the tracking controller to run as a policy with a zero-order
hold. Override it with `environment_kwargs={"control_timestep": ...}` (a multiple of 0.5 ms).

Action bounds are the actuator's `ctrlrange` in the model, the one home of the torque
bound: `load` builds the model with the torque actuator's range +/- `torque_limit_Nm` (the
task keyword; default `physics.default_torque_limit`, 5 m g l) through `build_model`. A
task's explicit limit (`torque_limit_Nm`, `angle_limit`) is written into the model's
`ctrlrange` (and `ctrllimited` set) at each episode start; without one the task reads the
model's range (for the motor angle, 2.5 rad if the model has none), so MuJoCo clamps the
control to the same range the action spec states. Actions outside the bounds
are clipped to them; a non-finite action, or one of the wrong shape, raises `ValueError`.

Episodes: `TIME_LIMIT` = 10 s by default. An episode ends early, with discount 0, if the
floor's normal force reaches zero (the base would leave the floor, which the model does not
cover; SPEC "N < 0")."""

from __future__ import annotations

import collections
import math
from typing import Any

import mujoco
import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs
from numpy.typing import ArrayLike

from .. import checks
from ..control import MujocoTracking, TrackingLaw
from ..engines.mujoco.model import ContactSettings, Robot
from ..engines.setup import RunSetup
from ..params import SYSTEMS, Params
from ..targets.eq8 import Profile
from .physics import Physics, default_torque_limit

__all__ = ["Locomote", "TrackProfile", "Excite", "TrackingPolicy", "TASKS", "CONTROL_TIMESTEP", "TIME_LIMIT", "load"]


#: Control timestep [s]: 10 physics steps of 0.5 ms.
CONTROL_TIMESTEP = 0.005


#: Default episode length [s].
TIME_LIMIT = 10.0


class _RobotTask(base.Task):
    """Shared start state, termination and observations of the tasks.

    Start state: the keyframe `initial` (theta = -pi/3 at rest, base settled on the floor),
    with theta perturbed by U(-theta_noise, theta_noise) from the task's `random`.
    """

    def __init__(self, theta0: float = -math.pi / 3, theta_noise: float = 0.05, random=None):
        self._theta0 = checks.finite(theta0=theta0)
        self._theta_noise = checks.non_negative(theta_noise=theta_noise)
        super().__init__(random=random)

    #: The actuator the action drives (its name in the model).
    _ACTUATOR = "torque"
    #: The last step's reward and its terms (empty before the first step of an episode).
    reward_terms: dict = {}

    def _default_limit(self, physics: Physics) -> float:
        """+/- bound of the action when neither the task nor the model gives one (or a
        ValueError saying what to give)."""
        raise NotImplementedError

    def action_range(self, physics: Physics) -> tuple[float, float]:
        """(low, high) bound of the action, in the actuator's units (see the module docstring):
        the task's explicit limit, else the model's `ctrlrange` of the actuator if limited,
        else the task's default limit."""
        if self._limit is not None:
            return -self._limit, self._limit
        i = physics.model.name2id(self._ACTUATOR, "actuator")
        if physics.model.actuator_ctrllimited[i]:
            low, high = physics.model.actuator_ctrlrange[i]
            return float(low), float(high)
        lim = self._default_limit(physics)
        return -lim, lim

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        low, high = self.action_range(physics)
        return specs.BoundedArray(shape=(1,), dtype=float, minimum=[low], maximum=[high], name=self._ACTUATOR)

    def initialize_episode(self, physics: Physics) -> None:
        i = physics.model.name2id(self._ACTUATOR, "actuator")
        physics.model.actuator_ctrlrange[i] = self.action_range(physics)
        physics.model.actuator_ctrllimited[i] = 1
        self.reward_terms = {}
        mujoco.mj_resetDataKeyframe(physics.model.ptr, physics.data.ptr, physics.model.name2id("initial", "key"))
        physics.data.qpos[Robot.QPOS_THETA] = self._theta0 + self.random.uniform(-self._theta_noise, self._theta_noise)
        physics.data.ctrl[:] = 0.0
        super().initialize_episode(physics)

    def get_termination(self, physics: Physics):
        return 0.0 if physics.normal_force() <= 0.0 else None

    def _robot_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = collections.OrderedDict()
        theta = physics.pendulum_angle()
        obs["orientation"] = np.array([math.cos(theta), math.sin(theta)])
        obs["velocity"] = np.array([physics.pendulum_velocity(), physics.base_velocity()])
        obs["normal_force"] = np.array([physics.normal_force()])
        return obs

    def observation_spec(self, physics: Physics) -> collections.OrderedDict:
        """Array specs (float64) matching `get_observation` in names, shapes and dtypes."""
        return collections.OrderedDict(
            (name, specs.Array(shape=value.shape, dtype=value.dtype, name=name))
            for name, value in self.get_observation(physics).items()
        )

    @staticmethod
    def _checked_action(action, spec: specs.BoundedArray) -> np.ndarray:
        a = np.asarray(action, dtype=float)
        if a.size != 1:
            raise ValueError(f"action must have shape {spec.shape}, got shape {a.shape}")
        a = a.reshape(spec.shape)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {action!r}")
        return np.clip(a, spec.minimum, spec.maximum)


class _TorqueTask(_RobotTask):
    """Tasks whose action is the motor torque u [N m], bounded by the torque actuator's range.

    `torque_limit_Nm` (N m, > 0) sets the range to +/- torque_limit_Nm (written into the
    model's ctrlrange); None takes the model's `ctrlrange` of the torque actuator, which
    `load` always writes (`Physics.from_setup`).
    """

    def __init__(self, torque_limit_Nm: float | None = None, **kwargs):
        self._limit = None if torque_limit_Nm is None else checks.positive(torque_limit_Nm=torque_limit_Nm)
        super().__init__(**kwargs)

    def _default_limit(self, physics: Physics) -> float:
        raise ValueError(
            "the model's torque actuator has no ctrlrange: build it with "
            "build_model(..., torque_limit_Nm=L) or give the task torque_limit_Nm=L"
        )

    def before_step(self, action: ArrayLike, physics: Physics) -> None:
        u = self._checked_action(action, self.action_spec(physics))
        physics.data.ctrl[Robot.CTRL_TORQUE] = u[0]


class _ProgressReward:
    """r = (2 s + w e) / (2 + w) in [0, 1], the weighted mean of two terms in [0, 1]:

        s = (1 + tanh(v / speed_scale)) / 2   forward speed (1/2 standing still)
        e = 1 - tanh(P / power_scale)         thrift (1 with the actuators idle)

    v = (x_end - x_start) / dt is the base's forward progress per unit time over the control
    step [m/s]; P = step_energy / dt is the mean absolute actuator power over it [W]; w is
    energy_weight. This is the earlier reward r_old = tanh(v / speed_scale) - w tanh(P /
    power_scale), in [-1 - w, 1], moved into [0, 1]: r = (r_old + 1 + w) / (2 + w). The map
    is affine and increasing, so it ranks episodes of equal length as r_old did.
    """

    def __init__(self, speed_scale: float = 0.05, power_scale: float = 1.0, energy_weight: float = 0.2):
        self.speed_scale, self.power_scale = checks.positive(speed_scale=speed_scale, power_scale=power_scale)
        self.energy_weight = checks.non_negative(energy_weight=energy_weight)

    def reward_range(self) -> tuple[float, float]:
        """(lowest, highest) reward (approached, reached only where tanh saturates)."""
        return (0.0, 1.0)

    def terms(self, dx: float, energy: float, dt: float) -> dict:
        """The reward of one control step and its terms: {"reward", "reward_forward" (s),
        "reward_energy" (e), "forward_speed" (v [m/s]), "actuator_power" (P [W])}."""
        v, power = dx / dt, energy / dt
        s = 0.5 * (1.0 + math.tanh(v / self.speed_scale))
        e = 1.0 - math.tanh(power / self.power_scale)
        w = self.energy_weight
        return {
            "reward": (2.0 * s + w * e) / (2.0 + w),
            "reward_forward": s,
            "reward_energy": e,
            "forward_speed": v,
            "actuator_power": power,
        }


class _ProgressTask(_RobotTask):
    """The bookkeeping of the tasks rewarded by `_ProgressReward` (`Locomote`, `Excite`):
    `_start_step` marks the base's position and the time when an action is applied,
    `get_reward` scores the control step from there."""

    def __init__(self, speed_scale: float = 0.05, power_scale: float = 1.0, energy_weight: float = 0.2, **kwargs):
        self.reward = _ProgressReward(speed_scale, power_scale, energy_weight)
        self._x_before, self._t_before = 0.0, 0.0
        super().__init__(**kwargs)

    def reward_range(self) -> tuple[float, float]:
        return self.reward.reward_range()

    def _start_step(self, physics: Physics) -> None:
        self._x_before, self._t_before = physics.base_position(), physics.data.time

    def get_reward(self, physics: Physics) -> float:
        self.reward_terms = self.reward.terms(
            physics.base_position() - self._x_before, physics.step_energy(), physics.data.time - self._t_before
        )
        return self.reward_terms["reward"]


class Locomote(_ProgressTask, _TorqueTask):
    """Move the base forward (+x) with the pendulum's motor torque, sparing energy.

    Action: u [N m], shape (1,), in the torque actuator's range (`_TorqueTask`; clipped).
    Observations (float64): orientation (cos theta, sin theta); velocity (theta' [rad/s],
        x' [m/s]); normal_force (N [N]).
    Reward per control step, in [0, 1] (`_ProgressReward`):
        r = (2 s + w e) / (2 + w), s = (1 + tanh(v / speed_scale)) / 2 and
        e = 1 - tanh(P / power_scale), v the base's forward progress per unit time over the
        step [m/s], P the mean absolute actuator power |u theta'| over it [W], w the
        energy_weight. Defaults: speed_scale 0.05 m/s, power_scale 1 W, energy_weight 0.2.
        The tracking controller's Eq. 8 gait scores above standing still (u = 0) and far
        above uniformly random torques (tests/envs/test_suite.py).
    """

    def before_step(self, action: ArrayLike, physics: Physics) -> None:
        super().before_step(action, physics)
        self._start_step(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        return self._robot_observation(physics)


class Excite(_ProgressTask):
    """Drive the viscoelastic joint's motor side (the Eq. 7 excitation is one such policy).

    Action: theta_m [rad] at the end of the control step, shape (1,), in
        [-angle_limit, angle_limit] (clipped); angle_limit None takes the motor_angle
        actuator's `ctrlrange` if the model has one, else 2.5 rad (above the paper's h range).
        Over the step theta_m ramps linearly from its last value to the action and theta_m'
        is the ramp's slope (a finite difference, the exact rate of the ramp), so
        a policy a_k = -h cos(Omega t_k) applies Eq. 7's excitation interpolated linearly
        between control times (angle error at most h Omega^2 dt^2 / 8). The slope is
        clipped to +/- rate_limit (default 40 rad/s, above the 2.5 x 9.7 rad/s that Eq. 7
        needs at omega = 1.7): a step in theta_m would put an impulse c theta_m' through the
        damper and throw the base off the floor.
    Observations (float64): as `Locomote`, plus motor (theta_m [rad], theta_m' [rad/s]).
    Reward: as `Locomote`, the power being |tau_j theta_m'| (tau_j the joint torque).
    Needs the viscoelastic system: for the PDC (k = c = 0) theta_m acts on nothing.
    """

    _ACTUATOR = "motor_angle"
    #: angle_limit when neither the task nor the model gives one [rad].
    DEFAULT_ANGLE_LIMIT = 2.5

    def __init__(self, angle_limit: float | None = None, rate_limit: float = 40.0, **kwargs: Any):
        self._limit = None if angle_limit is None else checks.positive(angle_limit=angle_limit)
        self._rate_limit = checks.positive(rate_limit=rate_limit, allow_inf=True)
        super().__init__(**kwargs)

    def _default_limit(self, physics: Physics) -> float:
        return self.DEFAULT_ANGLE_LIMIT

    def initialize_episode(self, physics: Physics) -> None:
        if physics.joint_gains()[0] == 0.0:  # a Physics built outside `load`
            raise ValueError("excite needs the viscoelastic system (k > 0); got the PDC (k = 0)")
        super().initialize_episode(physics)

    def before_step(self, action: ArrayLike, physics: Physics) -> None:
        physics.set_motor_angle_target(self._checked_action(action, self.action_spec(physics))[0], self._rate_limit)
        self._start_step(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._robot_observation(physics)
        obs["motor"] = np.array([physics.motor_angle(), physics.motor_rate()])
        return obs


class TrackProfile(_TorqueTask):
    """Follow the Eq. 8 profile theta_d(t) (`pd_mujoco.targets.eq8.Profile`) with the motor torque.

    Action: u [N m], as `Locomote`.
    Observations (float64): as `Locomote`, plus reference (theta_d [rad], theta_d' [rad/s]
        at the current time) and cycle_phase (cos, sin of 2 pi t / period).
    Reward per control step: r = exp(-(theta - theta_d)^2 / (2 tracking_scale^2)) in
        [0, 1], at the end of the step; tracking_scale default 0.05 rad. Its terms
        (`reward_terms`): "reward", "tracking_error" (theta - theta_d [rad]).
    Start: theta_d(0) = -profile.theta0 plus the start noise, at rest.
    """

    def __init__(self, profile: Profile | None = None, tracking_scale: float = 0.05, **kwargs: Any):
        self._tracking_scale = checks.positive(tracking_scale=tracking_scale)
        self.profile = checks.instance(
            Profile, profile=Profile.designed_for(Params.paper()) if profile is None else profile
        )
        super().__init__(theta0=-self.profile.theta0, **kwargs)

    def reward_range(self) -> tuple[float, float]:
        return (0.0, 1.0)

    def tracking_error(self, physics: Physics) -> float:
        """theta - theta_d(t) [rad] now."""
        return physics.pendulum_angle() - self.profile.angle(physics.data.time)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._robot_observation(physics)
        t = physics.data.time
        obs["reference"] = np.array([self.profile.angle(t), self.profile.velocity(t)])
        angle = 2.0 * math.pi * t / self.profile.period
        obs["cycle_phase"] = np.array([math.cos(angle), math.sin(angle)])
        return obs

    def get_reward(self, physics: Physics) -> float:
        error = self.tracking_error(physics)
        self.reward_terms = {"reward": math.exp(-0.5 * (error / self._tracking_scale) ** 2), "tracking_error": error}
        return self.reward_terms["reward"]


class TrackingPolicy:
    """`pd_mujoco.control.TrackingLaw` as a policy on a suite `Physics`: physics -> action (1,).

    The law reads the `State` that `MujocoTracking` builds (stick from |x'| <= slip_speed)
    and its torque is held over the control step (zero-order hold), so it tracks less
    tightly than `run_cycles`, which updates it every 0.5 ms.

    Args:
        params: the system's parameters (`params.pdc()` for the PDC).
        profile: the target; `Profile.designed_for(Params.paper())` if None.
        slip_speed: |x'| above which the base counts as slipping [m/s]; None: `MujocoTracking`'s
            default (the one `run_cycles` uses).
        law_kwargs: further `TrackingLaw` keywords (natural_frequency, damping_ratio, hold).
    """

    def __init__(
        self, params: Params, profile: Profile | None = None, slip_speed: float | None = None, **law_kwargs: Any
    ):
        law = TrackingLaw(RunSetup(params), profile, **law_kwargs)
        self.controller = MujocoTracking(law) if slip_speed is None else MujocoTracking(law, slip_speed)

    def __call__(self, physics: Physics) -> np.ndarray:
        return np.array([self.controller.law(self.controller.state(physics.data.ptr))])


#: The tasks by name: `load(name)` builds `TASKS[name](**task_kwargs)`.
TASKS = {"locomote": Locomote, "track_profile": TrackProfile, "excite": Excite}


def load(
    task_name: str,
    system: str = "viscoelastic",
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    params: Params | None = None,
    contact: ContactSettings | None = None,
) -> control.Environment:
    """A `dm_control.rl.control.Environment` running `task_name` on `system`.

    Args:
        task_name: one of `TASKS`.
        system: "viscoelastic" or "pdc".
        task_kwargs: keyword arguments of the task class, e.g. {"random": 42} (an int seed,
            a `numpy.random.RandomState`, or None for a fresh one) or {"energy_weight": 0}.
        environment_kwargs: keyword arguments of `control.Environment`; defaults
            control_timestep = CONTROL_TIMESTEP and time_limit = TIME_LIMIT. time_limit must
            be > 0 (inf: no limit) and not below control_timestep; NaN or <= 0 is refused.
        params: physical parameters; `Params.paper()` if None.
        contact: contact settings; the model's defaults if None.
    """
    if task_name not in TASKS:
        raise ValueError(f"unknown task {task_name!r}; known: {', '.join(TASKS)}")
    if system not in SYSTEMS:
        raise ValueError(f"system must be one of {SYSTEMS}, got {system!r}")
    env_kwargs = {"control_timestep": CONTROL_TIMESTEP, "time_limit": TIME_LIMIT, **(environment_kwargs or {})}
    limit, step = env_kwargs["time_limit"], env_kwargs["control_timestep"]
    checks.positive(time_limit=limit, allow_inf=True)
    if step is not None:
        step = checks.positive(control_timestep=step)
        if step > limit:
            raise ValueError(
                f"control_timestep = {step!r} s exceeds time_limit = {limit!r} s: "
                "an episode would end after its first step"
            )
    params = Params.paper() if params is None else params
    if task_name == "excite" and (system == "pdc" or params.k == 0.0):  # refused here, not at the first reset
        raise ValueError(
            f"task 'excite' drives the joint's motor side, which acts on nothing on {system!r} with k = {params.k!r}"
            " (the PDC has no spring); use system 'viscoelastic' with k > 0"
        )
    task = TASKS[task_name](**(task_kwargs or {}))
    limit = getattr(task, "_limit", None) if isinstance(task, _TorqueTask) else None
    setup = RunSetup(
        params,
        system=system,
        contact=ContactSettings() if contact is None else contact,
        torque_limit_Nm=default_torque_limit(params) if limit is None else limit,
    )
    physics = Physics.from_setup(setup)
    return control.Environment(physics, task, **env_kwargs)
