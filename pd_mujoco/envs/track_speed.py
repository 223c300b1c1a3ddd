"""Speed on command for learning controllers: a dm_env task whose step is one cycle (its
Gymnasium face, `pd_mujoco/TrackSpeed-v0`, is `pd_mujoco.envs.gymnasium.TrackSpeedEnv`).

Each episode (`reset(seed)`) draws a floor of tiles (`engines.mujoco.floor.TiledFloor`,
friction x `mu_range`), a payload (base mass x uniform in `payload_range`) and a command
that steps between 50 % and 90 % of the design's robust maximum every `segment_cycles`
cycles, all from the seed, and starts the robot walking at the first command's member
(`design.speed_control.CourseStepper`). The action is the family parameter sigma (the
member's time stretch, bounded to the family's range, (1,)); the observation (6,) float32:
[the command of the cycle just run, its speed measured by the encoder (noisy), the next
cycle's command (m/s), the pendulum's theta (rad), theta' (rad/s), the last sigma]; the
reward is minus the cycle's true tracking error as a share of its command, -|y - c| / c
(0 is perfect). An episode ends after `cycles` cycles (truncation, not termination).

`FeedbackPolicy` is the cycle-to-cycle controller (`design.speed_control.SpeedController`)
as a policy on this observation: obs -> action.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_env import specs

from ..design.speed_control import DEFAULT_GAIN, Course, CourseStepper, SpeedCommand, SpeedController
from ..design.speed_family import SpeedFamily, speed_family
from ..engines.mujoco.floor import DEFAULT_MU_RANGE, TiledFloor

__all__ = ["TrackSpeedTask", "Episodes", "TASK_DEFAULTS", "FeedbackPolicy", "OBSERVATION_SIZE"]

#: Length of the observation vector (module docstring).
OBSERVATION_SIZE = 6


class Episodes:
    """The shared core: draws an episode's course and steps it one cycle per action."""

    def __init__(self, design, torque_limit_Nm, cycles, segment_cycles, mu_range, payload_range, noise_mm):
        self.family: SpeedFamily = speed_family(design, torque_limit_Nm)
        self.cycles = int(cycles)
        self.segment_cycles = int(segment_cycles)
        self.mu_range = tuple(mu_range)
        self.payload_range = tuple(payload_range)
        self.noise_m = float(noise_mm) / 1000.0
        self.stepper: CourseStepper | None = None
        self.sigma = 1.0
        self.last = (0.0, 0.0)

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        fam = self.family
        seed = int(rng.integers(0, 2**31 - 1))
        top = fam.robust_speed_m_per_s
        segs = tuple((k, float(rng.uniform(0.5, 0.9)) * top, 0) for k in range(0, self.cycles, self.segment_cycles))
        reach = 1.2 * self.cycles * fam.max_speed_m_per_s * fam.period_s(fam.sigma_range[1]) + 0.5
        length = TiledFloor.lengths_for(fam.max_speed_m_per_s * fam.base.period)
        floor = TiledFloor.generate(seed, length, self.mu_range, extent_m=reach)
        payload = float(rng.uniform(*self.payload_range))
        course = Course(fam, SpeedCommand(segs), self.cycles, floor, payload, self.noise_m, seed)
        self.stepper = CourseStepper(course)
        self.sigma = fam.member_for(segs[0][1])
        self.stepper.start(self.sigma)
        c = self.stepper.command(0)
        self.last = (c, c)
        return self.observation()

    def observation(self) -> np.ndarray:
        assert self.stepper is not None
        theta, rate = self.stepper.pendulum
        nxt = self.stepper.command(self.stepper.k)
        return np.array([self.last[0], self.last[1], nxt, theta, rate, self.sigma], dtype=np.float32)

    def step(self, action) -> tuple[np.ndarray, float, bool]:
        assert self.stepper is not None
        lo, hi = self.family.sigma_range
        self.sigma = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], lo, hi))
        command, speed, measured = self.stepper.cycle(self.sigma)[:3]
        self.last = (command, measured)
        reward = -abs(speed - command) / command
        return self.observation(), float(reward), self.stepper.k >= self.cycles


TASK_DEFAULTS: dict[str, Any] = dict(
    design="viscoelastic",
    torque_limit_Nm=0.3,
    cycles=24,
    segment_cycles=8,
    mu_range=DEFAULT_MU_RANGE,
    payload_range=(0.8, 1.2),
    noise_mm=0.2,
)


class TrackSpeedTask(dm_env.Environment):
    """The dm_env task (module docstring); keyword arguments as `TASK_DEFAULTS`, and `seed`."""

    def __init__(self, seed: int | None = None, **kwargs: Any):
        self._core = Episodes(**{**TASK_DEFAULTS, **kwargs})
        self._rng = np.random.default_rng(seed)
        self._reset_next = True

    def reset(self) -> dm_env.TimeStep:
        self._reset_next = False
        return dm_env.restart({"observations": self._core.reset(self._rng)})

    def step(self, action) -> dm_env.TimeStep:
        if self._reset_next:
            return self.reset()
        obs, reward, done = self._core.step(action)
        if done:
            self._reset_next = True
            return dm_env.truncation(reward, {"observations": obs})
        return dm_env.transition(reward, {"observations": obs})

    def observation_spec(self):
        return {"observations": specs.Array((OBSERVATION_SIZE,), np.float32, name="observations")}

    def action_spec(self):
        lo, hi = self._core.family.sigma_range
        return specs.BoundedArray((1,), np.float64, lo, hi, name="sigma")

    def reward_spec(self):
        return specs.Array((), np.float64, name="reward")


class FeedbackPolicy:
    """The cycle-to-cycle controller as a policy: observation (6,) -> action (1,) sigma."""

    def __init__(self, family: SpeedFamily, gain: float = DEFAULT_GAIN):
        self.controller = SpeedController(family, gain)

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, observation) -> np.ndarray:
        command_now, measured, command_next = (float(v) for v in np.asarray(observation)[:3])
        return np.array([self.controller(command_now, measured, command_next)], dtype=np.float32)
