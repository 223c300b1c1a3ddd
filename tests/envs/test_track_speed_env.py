"""The speed task for learning controllers: the dm_env task passes EnvironmentTestMixin,
the Gymnasium id passes check_env and is made by id, and the feedback policy on its
observation plays the controller (it beats a fixed member on the same episode)."""

import unittest

import gymnasium
import numpy as np
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

import pd_mujoco  # noqa: F401  (registers the ids)
from pd_mujoco.envs.gymnasium import TrackSpeedEnv
from pd_mujoco.envs.track_speed import FeedbackPolicy, TrackSpeedTask


class TestTrackSpeedTask(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return TrackSpeedTask(seed=0, cycles=3, segment_cycles=2)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(5):
            yield rng.uniform(spec.minimum, spec.maximum, size=spec.shape)


def test_the_gymnasium_id_passes_check_env():
    env = gymnasium.make("pd_mujoco/TrackSpeed-v0", cycles=3, segment_cycles=2)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (6,) and env.action_space.contains(np.array([1.2], dtype=np.float32))


def _episode(env, act, seed):
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(act(obs))
        total += reward
        done = terminated or truncated
    return total


def test_feedback_policy_beats_a_fixed_member():
    env = TrackSpeedEnv(cycles=10, segment_cycles=5)
    policy = FeedbackPolicy(env.family)
    policy.reset()
    closed = _episode(env, policy, seed=3)
    fixed = env.family.member_for(0.7 * env.family.robust_speed_m_per_s)
    still = _episode(env, lambda obs: np.array([fixed], dtype=np.float32), seed=3)
    assert closed > still
    assert closed / 10 > -0.2  # mean tracking error under 20 % of the command
