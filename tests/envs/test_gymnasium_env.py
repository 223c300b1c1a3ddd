"""pd_mujoco.envs.gymnasium: Gymnasium's own checker on every id, seeding, episode ends, rendering."""

import re
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from pd_mujoco import Params
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.envs import suite
from pd_mujoco.envs.gymnasium import IDS, SuiteEnv
from pd_mujoco.registration import GYMNASIUM_ENTRY_POINTS, GYMNASIUM_MAX_EPISODE_STEPS

#: The warnings check_env may give (the module docstring explains them): unbounded
#: observations, and Excite's action in radians rather than normalized.
ALLOWED_WARNINGS = {
    "A Box observation space minimum value is -infinity. This is probably too low.",
    "A Box observation space maximum value is infinity. This is probably too high.",
    "For Box action spaces, we recommend using a symmetric and normalized space (range=[-1, 1] or [0, 1]). "
    "See https://stable-baselines3.readthedocs.io/en/master/guide/rl_tips.html for more information.",
}
#: (id, system, render check): each id on its default system with the render check, the
#: torque tasks also on the PDC (rendering is the same code for both systems).
CASES = [
    ("pd_mujoco/Locomote-v0", "viscoelastic", True),
    ("pd_mujoco/Locomote-v0", "pdc", False),
    ("pd_mujoco/TrackProfile-v0", "viscoelastic", True),
    ("pd_mujoco/TrackProfile-v0", "pdc", False),
    ("pd_mujoco/Excite-v0", "viscoelastic", True),
]


def _make(env_id, **kwargs):
    return gymnasium.make(env_id, **{"width": 64, "height": 48, **kwargs}).unwrapped


def test_every_suite_task_has_an_id_and_every_id_a_case():
    assert sorted(IDS.values()) == sorted(suite.TASKS)
    suite_ids = {i for i in gymnasium.registry if i.startswith("pd_mujoco/")} - set(GYMNASIUM_ENTRY_POINTS)
    assert {c[0] for c in CASES} == set(IDS) == suite_ids  # the others: tests/envs/test_track_speed_env.py


def test_every_id_has_its_episode_length_as_max_episode_steps():
    from pd_mujoco.envs.track_speed import TASK_DEFAULTS

    steps = {env_id: round(suite.TIME_LIMIT / suite.CONTROL_TIMESTEP) for env_id in IDS}
    steps["pd_mujoco/TrackSpeed-v0"] = TASK_DEFAULTS["cycles"]  # one step a cycle
    assert GYMNASIUM_MAX_EPISODE_STEPS == steps
    for env_id, n in steps.items():
        assert gymnasium.spec(env_id).max_episode_steps == n
    env = gymnasium.make("pd_mujoco/Locomote-v0", width=64, height=48)
    assert env.spec.max_episode_steps == 2000 and isinstance(env, gymnasium.wrappers.TimeLimit)


@pytest.mark.slow
@pytest.mark.parametrize("env_id, system, render", CASES)
def test_check_env_passes_with_only_the_documented_warnings(env_id, system, render):
    env = _make(env_id, system=system, render_mode="rgb_array" if render else None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=not render)
    messages = {re.sub(r"\x1b\[[0-9;]*m", "", str(w.message)).removeprefix("WARN: ") for w in caught}
    assert messages <= ALLOWED_WARNINGS, sorted(messages - ALLOWED_WARNINGS)
    env.close()


def _first_observations(env, seed, n=20):
    env.action_space.seed(0)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n - 1):
        obs, *_ = env.step(env.action_space.sample())
        out.append(obs)
    return np.array([np.concatenate([o[k] for k in sorted(o)]) for o in out])


@pytest.mark.parametrize("env_id", sorted(IDS))
def test_same_seed_same_first_20_observations_other_seed_other_start(env_id):
    a, b = _make(env_id), _make(env_id)
    first = _first_observations(a, seed=7)
    assert first.shape[0] == 20 and np.all(np.isfinite(first))
    np.testing.assert_array_equal(first, _first_observations(b, seed=7))
    np.testing.assert_array_equal(first, _first_observations(a, seed=7))  # the same env, reseeded
    assert not np.array_equal(first[0], _first_observations(b, seed=8)[0])
    a.close(), b.close()


def test_time_limit_truncates_lift_off_terminates_and_a_finished_episode_refuses_steps():
    env = _make("pd_mujoco/Locomote-v0", environment_kwargs={"time_limit": 0.05})
    env.reset(seed=0)
    ends = [env.step(np.zeros(1))[2:4] for _ in range(10)]
    assert ends[:-1] == [(False, False)] * 9 and ends[-1] == (False, True)  # 10 steps of 5 ms
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env = _make("pd_mujoco/Locomote-v0")
    env.reset(seed=0)
    for _ in range(200):  # full torque spins the pendulum until it lifts the base
        obs, reward, terminated, truncated, _ = env.step(env.action_space.high)
        if terminated or truncated:
            break
    assert terminated and not truncated and obs["normal_force"][0] <= 0.0


def test_render_gives_frames_of_the_asked_size_and_bad_arguments_are_refused():
    env = _make("pd_mujoco/Locomote-v0", render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 10
    assert env.metadata["render_fps"] == pytest.approx(200.0)  # 1 / 5 ms control step
    env.close()
    env.close()
    assert _make("pd_mujoco/Locomote-v0").render() is None
    for kwargs, match in (
        ({"render_mode": "human"}, "render_mode"),
        ({"camera": "nope"}, "camera"),
        ({"width": 0}, "width"),
        ({"render_mode": "rgb_array", "width": 5000}, "width x height = 5000 x 480 px exceeds"),  # not at render()
        ({"height": 1081}, "framebuffer"),
        ({"task_kwargs": {"random": 1}}, "seed"),
        ({"system": "rigid"}, "system"),
    ):
        with pytest.raises(ValueError, match=match):
            SuiteEnv("locomote", **kwargs)


@pytest.mark.parametrize(
    "program",
    [
        "import pd_mujoco, gymnasium as g; e = g.make('pd_mujoco/Locomote-v0')",
        "import gymnasium as g, pd_mujoco; e = g.make('pd_mujoco/Locomote-v0')",
        "import gymnasium as g; e = g.make('pd_mujoco:pd_mujoco/Locomote-v0')",
    ],
)
@pytest.mark.slow
def test_gymnasium_make_works_as_typed(program):
    """In a fresh interpreter, without importing pd_mujoco.envs.gymnasium by name."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", program + "; o, i = e.reset(seed=0); print(type(e.unwrapped).__name__)"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0 and done.stdout.strip() == "LocomoteEnv", done.stderr


def test_info_holds_the_reward_terms_and_the_reward_is_their_weighted_mean_in_0_1():
    env = _make("pd_mujoco/Locomote-v0")
    env.reset(seed=0)
    env.action_space.seed(1)
    for _ in range(30):
        _, reward, *_, info = env.step(env.action_space.sample())
        assert 0.0 <= reward <= 1.0
        s, e = info["reward_forward"], info["reward_energy"]
        assert s == pytest.approx(0.5 * (1 + np.tanh(info["forward_speed"] / 0.05)))
        assert e == pytest.approx(1 - np.tanh(info["actuator_power"] / 1.0))
        assert reward == pytest.approx((2 * s + 0.2 * e) / 2.2)
        # the 0.1.0 reward, mapped: r = (r_old + 1.2) / 2.2
        old = np.tanh(info["forward_speed"] / 0.05) - 0.2 * np.tanh(info["actuator_power"] / 1.0)
        assert reward == pytest.approx((old + 1.2) / 2.2)
    env = _make("pd_mujoco/TrackProfile-v0")
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(1))
    assert reward == pytest.approx(np.exp(-0.5 * (info["tracking_error"] / 0.05) ** 2))


def test_action_space_is_the_actuator_ctrlrange():
    """The model's own ctrlrange when it has one; the task's limit written into the model otherwise."""
    from dm_control.rl import control

    physics = suite.Physics.from_setup(RunSetup(Params.paper()))
    torque = physics.model.name2id("torque", "actuator")
    physics.model.actuator_ctrllimited[torque] = 1
    physics.model.actuator_ctrlrange[torque] = [-0.3, 0.2]
    env = control.Environment(physics, suite.Locomote())
    spec = env.action_spec()
    assert spec.minimum.tolist() == [-0.3] and spec.maximum.tolist() == [0.2]
    env.reset()
    env.step([5.0])
    assert physics.data.ctrl[torque] == 0.2  # clipped, as MuJoCo's ctrlrange would
    gym = _make("pd_mujoco/Locomote-v0", task_kwargs={"torque_limit_Nm": 0.1})
    gym.reset(seed=0)
    model = gym.dm_env.physics.model
    assert gym.action_space.high.tolist() == [0.1] and model.actuator_ctrlrange[torque].tolist() == [-0.1, 0.1]
    assert model.actuator_ctrllimited[torque] == 1
    default = _make("pd_mujoco/Locomote-v0")  # no limit anywhere: +/- 5 m g l, written into the model
    default.reset(seed=0)
    assert default.action_space.high[0] == pytest.approx(5 * 0.05 * 9.81 * 0.3)
    assert default.dm_env.physics.model.actuator_ctrlrange[torque].tolist() == [
        -default.action_space.high[0],
        default.action_space.high[0],
    ]
