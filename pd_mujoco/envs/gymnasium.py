"""The suite's tasks as Gymnasium environments (needs the `gymnasium` extra).

    import gymnasium
    import pd_mujoco  # registers the ids below (pd_mujoco.registration)
    env = gymnasium.make("pd_mujoco/Locomote-v0", system="pdc", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Ids: pd_mujoco/Locomote-v0 (`LocomoteEnv`), pd_mujoco/TrackProfile-v0 (`TrackProfileEnv`),
pd_mujoco/Excite-v0 (`ExciteEnv`), one per `pd_mujoco.envs.suite.TASKS` entry (`IDS`); the
`gymnasium.make` keywords are `SuiteEnv`'s (system, task_kwargs, environment_kwargs, params,
contact: `suite.load`'s; render_mode, width, height, camera). Without importing pd_mujoco,
`gymnasium.make("pd_mujoco:pd_mujoco/Locomote-v0")` imports it first.

`SuiteEnv` is a thin `gymnasium.Env` around `pd_mujoco.envs.suite.load` (the dm_control
environment does the physics, rewards and time limit):

- observation_space: a `Dict` of float64 `Box`es named and shaped as the suite task's
  observations, orientation and cycle_phase (cosine, sine) in [-1, 1], the rest
  unbounded; action_space: the task's action bounds, which are the model's actuator
  `ctrlrange` (u [N m] or theta_m [rad]; see `pd_mujoco.envs.suite`).
- reset(seed=s) seeds both Gymnasium's `np_random` and the task's start-state noise
  (a `numpy.random.RandomState` the task draws from), so one seed gives one episode;
  consecutive resets after it draw new start states.
- step: the reward is the suite's, in [0, 1]; `info` holds its terms (the task's
  `reward_terms`). Terminated when the suite ends the episode with discount 0 (the base
  would leave the floor), truncated at the time limit (10 s by default). Stepping a
  finished episode raises `RuntimeError`.
- render_mode "rgb_array": `render()` is a (height, width, 3) uint8 frame from the model's
  camera `camera` ("track" by default, following the base), 640 x 480 by default.

The spaces are physical, not normalized: observation boxes are unbounded where the
quantity has no fixed bound, and actions are in N m or rad (docs/environments.md lists
what `gymnasium.utils.env_checker.check_env` says about that, and why not Shimmy).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from .. import checks
from ..registration import GYMNASIUM_IDS, register_gymnasium_ids
from . import suite

if TYPE_CHECKING:
    from ..design.speed_family import SpeedFamily

__all__ = ["SuiteEnv", "LocomoteEnv", "TrackProfileEnv", "ExciteEnv", "TrackSpeedEnv", "IDS"]

#: Observations made of a cosine and a sine, bounded by [-1, 1]; the others are unbounded.
_UNIT_CIRCLE = ("orientation", "cycle_phase")


def _observation_box(name: str, shape: tuple[int, ...]) -> spaces.Box:
    bound = 1.0 if name in _UNIT_CIRCLE else np.inf
    return spaces.Box(low=-bound, high=bound, shape=shape, dtype=np.float64)


class SuiteEnv(gymnasium.Env):
    """A `pd_mujoco.envs.suite` task as a `gymnasium.Env` (see the module docstring; the ids are
    its subclasses `LocomoteEnv`, `TrackProfileEnv` and `ExciteEnv`).

    Args:
        task: one of `pd_mujoco.envs.suite.TASKS`.
        render_mode: None or "rgb_array".
        width, height: rendered frame size [px], at most the model's off-screen framebuffer
            (1920 x 1080; refused at construction). camera: the model's camera name.
        load_kwargs: `suite.load`'s keywords: system ("viscoelastic" or "pdc"; Excite
            needs "viscoelastic"), task_kwargs (the task's keywords, except "random": seed
            with `reset(seed=...)` instead), environment_kwargs, params, contact.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1.0 / suite.CONTROL_TIMESTEP}

    def __init__(
        self,
        task: str,
        *,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "track",
        **load_kwargs: Any,
    ):
        task_kwargs = dict(load_kwargs.pop("task_kwargs", None) or {})
        if "random" in task_kwargs:
            raise ValueError("task_kwargs 'random' is not taken here; seed with env.reset(seed=...)")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        checks.integer(width=width, height=height, minimum=1)
        self._task_random = np.random.RandomState()
        self._env = suite.load(task, task_kwargs={**task_kwargs, "random": self._task_random}, **load_kwargs)
        if camera not in [self._env.physics.model.id2name(i, "camera") for i in range(self._env.physics.model.ncam)]:
            raise ValueError(f"unknown camera {camera!r}")
        frame = self._env.physics.model.vis.global_
        if width > frame.offwidth or height > frame.offheight:  # render() would fail, in 4 lines
            raise ValueError(
                f"width x height = {width} x {height} px exceeds the model's off-screen framebuffer "
                f"({frame.offwidth} x {frame.offheight} px); render at most that"
            )
        self.render_mode, self._width, self._height, self._camera = render_mode, width, height, camera
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._env.control_timestep()}
        self.observation_space = spaces.Dict(
            {name: _observation_box(name, spec.shape) for name, spec in self._env.observation_spec().items()}
        )
        a = self._env.action_spec()
        self.action_space = spaces.Box(
            low=np.asarray(a.minimum, dtype=np.float64),
            high=np.asarray(a.maximum, dtype=np.float64),
            shape=a.shape,
            dtype=np.float64,
        )
        self._episode_over = True
        self._closed = False

    @property
    def dm_env(self) -> Any:
        """The wrapped `dm_control.rl.control.Environment` (physics at `.physics`)."""
        return self._env

    @staticmethod
    def _observation(timestep) -> dict[str, np.ndarray]:
        return {name: np.array(value, dtype=np.float64) for name, value in timestep.observation.items()}

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode; `seed` fixes its start state (and those of the resets after it)."""
        super().reset(seed=seed)
        if seed is not None:
            self._task_random.seed(int(self.np_random.integers(2**32)))
        timestep = self._env.reset()
        self._episode_over = False
        return self._observation(timestep), {}

    def step(self, action: ArrayLike) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One control step (`suite.CONTROL_TIMESTEP`, 5 ms, by default)."""
        if self._episode_over:
            raise RuntimeError("the episode has ended (or not begun); call reset()")
        timestep = self._env.step(action)
        terminated = timestep.last() and timestep.discount == 0.0
        truncated = timestep.last() and not terminated
        self._episode_over = timestep.last()
        info = {k: v for k, v in self._env.task.reward_terms.items() if k != "reward"}
        return self._observation(timestep), float(timestep.reward), bool(terminated), bool(truncated), info

    def render(self) -> np.ndarray | None:
        """(height, width, 3) uint8 frame of the current state, for render_mode "rgb_array"."""
        if self.render_mode is None:
            return None
        return self._env.physics.render(height=self._height, width=self._width, camera_id=self._camera)

    def close(self) -> None:
        """Release the renderer's GL context (safe to call twice)."""
        if not self._closed:
            self._env.close()
            self._env.physics.free()
            self._closed = True


_ARGUMENTS = """
    ## Arguments
    `gymnasium.make(id, **kwargs)` passes these to `SuiteEnv`:

    | argument | default | meaning |
    | --- | --- | --- |
    | `system` | "viscoelastic" | "viscoelastic" or "pdc" (the same robot with k = c = 0) |
    | `task_kwargs` | {} | the task's keywords (`pd_mujoco.envs.suite`), e.g. {"energy_weight": 0}; seed: `reset` |
    | `environment_kwargs` | {} | `dm_control.rl.control.Environment`'s: `time_limit` [s] (10), `control_timestep` |
    | `params` | `Params.paper()` | the physical parameters (`pd_mujoco.Params`) |
    | `contact` | the model's | `pd_mujoco.engines.mujoco.model.ContactSettings` |
    | `render_mode` | None | None or "rgb_array" |
    | `width`, `height` | 640, 480 | rendered frame size [px] |
    | `camera` | "track" | the model's camera ("track" follows the base; "side" is fixed) |
"""

_START_AND_END = """
    ## Starting State
    The model's keyframe `initial`: the base at rest, settled on the floor, the pendulum at
    rest at theta0 (default -pi/3 rad) plus U(-theta_noise, theta_noise) (default 0.05 rad),
    drawn from the seed given to `reset`.

    ## Episode End
    - Termination: the floor's normal force reaches zero (the base would leave the floor,
      which the model does not cover).
    - Truncation: the time limit, `environment_kwargs={"time_limit": ...}` (default 10 s,
      2000 steps of 5 ms).
"""

_OBSERVATIONS = """
    ## Observation Space
    A `Dict` of float64 `Box`es:

    | key | shape | entries | bounds |
    | --- | --- | --- | --- |
    | orientation | (2,) | cos theta, sin theta | [-1, 1] |
    | velocity | (2,) | theta' [rad/s], x' [m/s] | unbounded |
    | normal_force | (1,) | the floor's upward force on the base N [N] | unbounded |
"""

_PROGRESS_REWARD = """
    ## Rewards
    In [0, 1] per step (dm_control's convention), the weighted mean of two terms in [0, 1]:
    r = (2 s + w e) / (2 + w), with s = (1 + tanh(v / speed_scale)) / 2 (forward speed;
    1/2 standing still) and e = 1 - tanh(P / power_scale) (thrift; 1 with the actuators
    idle). v is the base's forward progress over the step divided by its length [m/s], P the
    mean absolute actuator power over it [W], w = energy_weight. Defaults: speed_scale
    0.05 m/s, power_scale 1 W, energy_weight 0.2 (`task_kwargs`). The version 0 reward of
    pd_mujoco 0.1.0, r_old = tanh(v / speed_scale) - w tanh(P / power_scale) in
    [-1 - w, 1], maps to it as r = (r_old + 1 + w) / (2 + w), so it ranks episodes of
    equal length the same way.

    `info` after each step: "reward_forward" (s), "reward_energy" (e), "forward_speed"
    (v [m/s]), "actuator_power" (P [W]).
"""

_PROGRESS_HISTORY = """
    ## Version History
    - v0: first version (pd_mujoco 0.1.0); rewards moved into [0, 1] and their terms
      into `info` in the release after 0.1.0.
    """


class _TaskEnv(SuiteEnv):
    """A `SuiteEnv` of the task its class names (`TASK`): what `gymnasium.make` builds for an id."""

    TASK: ClassVar[str]

    def __init__(self, **kwargs: Any):
        super().__init__(self.TASK, **kwargs)


class LocomoteEnv(_TaskEnv):
    __doc__ = (
        """Move the base forward with the pendulum's motor torque, sparing energy.

    ## Description
    The viscoelastic pendulum-driven robot (or its PDC baseline): a base sliding on a floor
    with Coulomb friction mu and a pendulum hinged on it, whose swing drives the base by
    stick-slip. The action is the motor torque u on the pendulum. The dm_control task is
    `pd_mujoco.envs.suite.Locomote`.

    ## Action Space
    `Box(low, high, (1,), float64)`: u [N m]. The bounds are the torque actuator's
    `ctrlrange` in the model (`model.actuator_ctrlrange`), written by `build_model`:
    `task_kwargs={"torque_limit_Nm": L}` gives +/- L, else +/- 5 m g l
    (`pd_mujoco.envs.physics.default_torque_limit`, 0.74 N m at the paper's values).
    Actions outside are clipped.
    """
        + _OBSERVATIONS
        + _PROGRESS_REWARD
        + _START_AND_END
        + _ARGUMENTS
        + _PROGRESS_HISTORY
    )

    TASK = "locomote"


class TrackProfileEnv(_TaskEnv):
    __doc__ = (
        """Make the pendulum follow the Eq. 8 profile with the motor torque.

    ## Description
    The robot of `LocomoteEnv`; the goal is the angle theta_d(t) of the repaired
    seven-phase Eq. 8 profile (`pd_mujoco.targets.eq8.Profile`, by default
    `Profile.designed_for(Params.paper())`, repeated cycle after cycle), which moves the
    base forward when tracked. The dm_control task is `pd_mujoco.envs.suite.TrackProfile`.

    ## Action Space
    As `LocomoteEnv`: u [N m] in the torque actuator's `ctrlrange`.
    """
        + _OBSERVATIONS
        + """    | reference | (2,) | theta_d [rad], theta_d' [rad/s] now | unbounded |
    | cycle_phase | (2,) | cos, sin of 2 pi t / period | [-1, 1] |

    ## Rewards
    r = exp(-(theta - theta_d)^2 / (2 tracking_scale^2)) in [0, 1], at the end of each
    step; tracking_scale 0.05 rad by default (`task_kwargs`). `info`: "tracking_error"
    (theta - theta_d [rad]).
    """
        + _START_AND_END.replace("theta0 (default -pi/3 rad)", "the profile's start angle")
        + _ARGUMENTS
        + """
    ## Version History
    - v0: first version (pd_mujoco 0.1.0); the tracking error in `info` from the release
      after 0.1.0.
    """
    )

    TASK = "track_profile"


class ExciteEnv(_TaskEnv):
    __doc__ = (
        """Drive the viscoelastic joint's motor side (Section IV's excitation is one policy).

    ## Description
    The viscoelastic robot only (the PDC has no joint to drive: its first reset raises
    `ValueError`). The action is the motor-side angle theta_m, which acts on the pendulum
    through the joint's spring k and damper c; theta_m = -h cos(omega tau) is the paper's
    Eq. 7 excitation. The dm_control task is `pd_mujoco.envs.suite.Excite`.

    ## Action Space
    `Box(low, high, (1,), float64)`: theta_m [rad] at the end of the step, reached by a
    linear ramp over it at no more than rate_limit (40 rad/s by default). The bounds are the
    motor_angle actuator's `ctrlrange`: `task_kwargs={"angle_limit": L}` gives +/- L;
    without it the model's own range if it has one, else +/- 2.5 rad. Actions outside are
    clipped.
    """
        + _OBSERVATIONS
        + """    | motor | (2,) | theta_m [rad], theta_m' [rad/s] | unbounded |
    """
        + _PROGRESS_REWARD.replace("mean absolute actuator power", "mean absolute power of the motor side")
        + _START_AND_END
        + _ARGUMENTS
        + _PROGRESS_HISTORY
    )

    TASK = "excite"


#: Gymnasium id -> suite task name.
IDS = {env_id: globals()[name].TASK for env_id, name in GYMNASIUM_IDS.items()}

register_gymnasium_ids(gymnasium)


class TrackSpeedEnv(gymnasium.Env):
    """`pd_mujoco/TrackSpeed-v0`: speed on command, one step a cycle (`pd_mujoco.envs.track_speed`,
    whose docstring has the episode, action, observation and reward); keyword arguments as
    its `TASK_DEFAULTS`."""

    metadata = {"render_modes": []}

    def __init__(self, **kwargs: Any):
        from .track_speed import OBSERVATION_SIZE, TASK_DEFAULTS, Episodes  # the design wing, on make only

        self._core = Episodes(**{**TASK_DEFAULTS, **kwargs})
        lo, hi = self._core.family.sigma_range
        self.action_space = gymnasium.spaces.Box(lo, hi, shape=(1,), dtype=np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(OBSERVATION_SIZE,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._core.reset(self.np_random), {}

    def step(self, action):
        obs, reward, done = self._core.step(action)
        return obs, reward, False, done, {}

    @property
    def family(self) -> SpeedFamily:
        return self._core.family
