"""The suite under its peers' test suites: dm_env's `EnvironmentTestMixin` on every task and
system, and the two dm_control suite checks (`suite_test.py`) that tests/envs/test_suite.py lacks:
consecutive observations share no memory, consecutive resets start from different states."""

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from pd_mujoco.envs import suite
from pd_mujoco.params import SYSTEMS

#: Every (task, system) the suite runs (excite needs the viscoelastic joint).
CASES = [(t, s) for t in suite.TASKS for s in SYSTEMS if not (t == "excite" and s == "pdc")]
#: Short episodes (10 control steps), so that the action sequences cross episode ends.
TIME_LIMIT = 10 * suite.CONTROL_TIMESTEP


class _MixinCase(test_utils.EnvironmentTestMixin):
    """dm_env's contract tests on suite.load(task, system) with TIME_LIMIT episodes."""

    task = system = None

    def make_object_under_test(self):
        return suite.load(
            self.task, self.system, task_kwargs={"random": 0}, environment_kwargs={"time_limit": TIME_LIMIT}
        )

    def make_action_sequence(self):
        """2.5 episodes of actions drawn uniformly from the action bounds."""
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(25):
            yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)

    def test_action_sequence_reaches_episode_ends(self):
        self.environment.reset()
        lasts = sum(self.environment.step(a).last() for a in self.make_action_sequence())
        self.assertEqual(lasts, 2)


for _task, _system in CASES:
    _name = f"Test{_task.title().replace('_', '')}{_system.title()}DmEnvContract"
    globals()[_name] = type(_name, (_MixinCase, absltest.TestCase), {"task": _task, "system": _system})


@pytest.mark.parametrize("task, system", CASES)
def test_observation_arrays_dont_share_memory(task, system):
    env = suite.load(task, system)
    first = env.reset()
    second = env.step(np.zeros(env.action_spec().shape))
    for name, array in first.observation.items():
        assert not np.may_share_memory(array, second.observation[name]), name


@pytest.mark.parametrize("task, system", CASES)
def test_initial_state_is_randomized(task, system):
    env = suite.load(task, system, task_kwargs={"random": 42})
    obs1, obs2 = env.reset().observation, env.reset().observation
    assert not all(np.array_equal(obs1[k], obs2[k]) for k in obs1), (obs1, obs2)
