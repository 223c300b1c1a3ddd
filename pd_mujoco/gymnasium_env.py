"""The suite's tasks as Gymnasium environments (needs the `gymnasium` extra).

    import gymnasium
    import pd_mujoco.gymnasium_env  # registers the ids below
    env = gymnasium.make("pd_mujoco/Locomote-v0", system="pdc", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Ids (`IDS`): pd_mujoco/Locomote-v0, pd_mujoco/TrackProfile-v0, pd_mujoco/Excite-v0, one per
`pd_mujoco.suite.TASKS` entry; `gymnasium.make` keywords are `SuiteEnv`'s (system,
task_kwargs, environment_kwargs, params, contact, render_mode, width, height, camera).
Without the import, `gymnasium.make("pd_mujoco.gymnasium_env:pd_mujoco/Locomote-v0")`
imports this module first.

`SuiteEnv` is a thin `gymnasium.Env` around `pd_mujoco.suite.load` (the dm_control
environment does the physics, rewards and time limit):
- observation_space: a `Dict` of float64 `Box`es named and shaped as the suite task's
  observations, orientation and cycle_phase (cosine, sine) in [-1, 1], the rest
  unbounded; action_space: the task's action bounds (u [N m] or theta_m [rad]).
- reset(seed=s) seeds both Gymnasium's `np_random` and the task's start-state noise
  (a `numpy.random.RandomState` the task draws from), so one seed gives one episode;
  consecutive resets after it draw new start states.
- step: terminated when the suite ends the episode with discount 0 (the base would leave
  the floor), truncated at the time limit (10 s by default). Stepping a finished episode
  raises `RuntimeError`.
- render_mode "rgb_array": `render()` is a (height, width, 3) uint8 frame from the model's
  camera `camera` ("track" by default, following the base), 640 x 480 by default.

Why not Shimmy's `DmControlCompatibilityV0`: with Gymnasium 1.4, importing shimmy 2.1
imports `gymnasium.envs.mujoco`, which needs imageio (not a dependency here), and the
wrapper sets `render_fps` to 1000 x the control timestep (5 instead of 200 here) in a
metadata dict shared by all its instances.

`gymnasium.utils.env_checker.check_env` passes on every id with these warnings, all of
them about the spaces being physical rather than normalized:
- "A Box observation space minimum value is -infinity" and "... maximum value is
  infinity" (velocities, normal force, motor and reference angles have no fixed bounds);
- for Excite only, "For Box action spaces, we recommend using a symmetric and normalized
  space" (theta_m in [-2.5, 2.5] rad; the torque tasks' +/- 0.74 N m lie within [-1, 1]).
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from . import suite

__all__ = ["SuiteEnv", "IDS", "register_ids"]

#: Gymnasium id -> suite task name.
IDS = {
    "pd_mujoco/Locomote-v0": "locomote",
    "pd_mujoco/TrackProfile-v0": "track_profile",
    "pd_mujoco/Excite-v0": "excite",
}

#: Observations made of a cosine and a sine, bounded by [-1, 1]; the others are unbounded.
_UNIT_CIRCLE = ("orientation", "cycle_phase")


def _observation_box(name: str, shape: tuple[int, ...]) -> spaces.Box:
    bound = 1.0 if name in _UNIT_CIRCLE else np.inf
    return spaces.Box(low=-bound, high=bound, shape=shape, dtype=np.float64)


class SuiteEnv(gymnasium.Env):
    """A `pd_mujoco.suite` task as a `gymnasium.Env` (see the module docstring).

    Args:
        task: one of `pd_mujoco.suite.TASKS`.
        system: "viscoelastic" or "pdc" (Excite needs "viscoelastic"; with "pdc" its first
            reset raises the suite's ValueError).
        task_kwargs: the task's keywords (as `suite.load`), except "random": seed with
            `reset(seed=...)` instead.
        environment_kwargs, params, contact: as `suite.load`.
        render_mode: None or "rgb_array".
        width, height: rendered frame size [px]. camera: the model's camera name.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1.0 / suite.CONTROL_TIMESTEP}

    def __init__(self, task: str, system: str = "viscoelastic", task_kwargs: dict | None = None,
                 environment_kwargs: dict | None = None, params=None, contact=None,
                 render_mode: str | None = None, width: int = 640, height: int = 480, camera: str = "track"):
        task_kwargs = dict(task_kwargs or {})
        if "random" in task_kwargs:
            raise ValueError("task_kwargs 'random' is not taken here; seed with env.reset(seed=...)")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
                raise ValueError(f"{name} must be a positive number of pixels, got {v!r}")
        self._task_random = np.random.RandomState()
        self._env = suite.load(task, system, task_kwargs={**task_kwargs, "random": self._task_random},
                               environment_kwargs=environment_kwargs, params=params, contact=contact)
        if camera not in [self._env.physics.model.id2name(i, "camera") for i in range(self._env.physics.model.ncam)]:
            raise ValueError(f"unknown camera {camera!r}")
        self.render_mode, self._width, self._height, self._camera = render_mode, width, height, camera
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._env.control_timestep()}
        self.observation_space = spaces.Dict(
            {name: _observation_box(name, spec.shape) for name, spec in self._env.observation_spec().items()})
        a = self._env.action_spec()
        self.action_space = spaces.Box(low=np.asarray(a.minimum, dtype=np.float64),
                                       high=np.asarray(a.maximum, dtype=np.float64), shape=a.shape, dtype=np.float64)
        self._episode_over = True
        self._closed = False

    @property
    def dm_env(self):
        """The wrapped `dm_control.rl.control.Environment` (physics at `.physics`)."""
        return self._env

    @staticmethod
    def _observation(timestep) -> dict[str, np.ndarray]:
        return {name: np.array(value, dtype=np.float64) for name, value in timestep.observation.items()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; `seed` fixes its start state (and those of the resets after it)."""
        super().reset(seed=seed)
        if seed is not None:
            self._task_random.seed(int(self.np_random.integers(2**32)))
        timestep = self._env.reset()
        self._episode_over = False
        return self._observation(timestep), {}

    def step(self, action):
        """One control step (`suite.CONTROL_TIMESTEP`, 5 ms, by default)."""
        if self._episode_over:
            raise RuntimeError("the episode has ended (or not begun); call reset()")
        timestep = self._env.step(action)
        terminated = timestep.last() and timestep.discount == 0.0
        truncated = timestep.last() and not terminated
        self._episode_over = timestep.last()
        return self._observation(timestep), float(timestep.reward), bool(terminated), bool(truncated), {}

    def render(self):
        """(height, width, 3) uint8 frame of the current state, for render_mode "rgb_array"."""
        if self.render_mode is None:
            return None
        return self._env.physics.render(height=self._height, width=self._width, camera_id=self._camera)

    def close(self):
        """Release the renderer's GL context (safe to call twice)."""
        if not self._closed:
            self._env.close()
            self._env.physics.free()
            self._closed = True


def register_ids() -> None:
    """Register `IDS` with Gymnasium (done on import of this module)."""
    for env_id, task in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=SuiteEnv, kwargs={"task": task})


register_ids()
