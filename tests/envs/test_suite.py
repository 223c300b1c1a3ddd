"""pd_mujoco.envs.suite against dm_control's suite invariants and against simulate_mujoco.

Modelled on dm_control's suite_test.py: every (task, system) runs through determinism, spec
conformance, non-constant observations and the reward range. Episodes are 2 s.
"""

import math

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.envs import suite
from pd_mujoco.params import SYSTEMS
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.excitation import Excitation

EPISODE_S = 2.0
CASES = [(task, system) for task in suite.TASKS for system in SYSTEMS if not (task == "excite" and system == "pdc")]


def _env(task, system, seed=0, task_kwargs=None, **environment_kwargs):
    return suite.load(
        task,
        system=system,
        task_kwargs={"random": seed, **(task_kwargs or {})},
        environment_kwargs={"time_limit": EPISODE_S, **environment_kwargs},
    )


def _random_actions(env, seed, n):
    spec = env.action_spec()
    return np.random.default_rng(seed).uniform(spec.minimum, spec.maximum, size=(n,) + spec.shape)


def _rollout(env, actions):
    timestep = env.reset()
    observations, rewards = [timestep.observation], []
    for a in actions:
        timestep = env.step(a)
        observations.append(timestep.observation)
        rewards.append(timestep.reward)
        if timestep.last():
            break
    return observations, rewards, timestep


@pytest.mark.parametrize("task,system", CASES)
def test_same_seed_same_actions_identical_observations_and_rewards(task, system):
    env1, env2 = _env(task, system, seed=7), _env(task, system, seed=7)
    actions = _random_actions(env1, 3, 100)
    obs1, rew1, _ = _rollout(env1, actions)
    obs2, rew2, _ = _rollout(env2, actions)
    assert rew1 == rew2
    for o1, o2 in zip(obs1, obs2, strict=True):
        for name in o1:
            np.testing.assert_array_equal(o1[name], o2[name])
    # the seed is used: another seed starts elsewhere
    other = _env(task, system, seed=8).reset().observation
    assert not np.array_equal(other["orientation"], obs1[0]["orientation"])


@pytest.mark.parametrize("task,system", CASES)
def test_observations_match_spec_vary_and_rewards_stay_in_range(task, system):
    env = _env(task, system, seed=1)
    n = int(round(EPISODE_S / env.control_timestep()))
    obs, rewards, last = _rollout(env, _random_actions(env, 2, n))
    assert last.last() and last.discount == 1.0 and len(rewards) == n  # ran the whole episode
    spec = env.observation_spec()
    assert list(spec) == list(obs[0])
    for o in obs:
        for name, s in spec.items():
            s.validate(o[name])
            assert o[name].dtype == s.dtype and o[name].shape == s.shape
    for name in spec:
        stacked = np.stack([o[name] for o in obs])
        assert np.all(np.ptp(stacked, axis=0) > 0), f"{name} has a constant element"
    lo, hi = env.task.reward_range()
    assert all(lo <= r <= hi for r in rewards)
    assert len(set(rewards)) > 1


@pytest.mark.parametrize("task", list(suite.TASKS))
def test_actions_outside_bounds_are_clipped_and_non_finite_refused(task):
    env_far, env_bound = _env(task, "viscoelastic"), _env(task, "viscoelastic")
    spec = env_far.action_spec()
    env_far.reset(), env_bound.reset()
    for far, bound in ((spec.maximum * 10, spec.maximum), (spec.minimum * 10, spec.minimum)):
        ts_far, ts_bound = env_far.step(far), env_bound.step(bound)
        assert ts_far.reward == ts_bound.reward
        np.testing.assert_array_equal(env_far.physics.data.ctrl, env_bound.physics.data.ctrl)
        np.testing.assert_array_equal(env_far.physics.data.qpos, env_bound.physics.data.qpos)
    for bad in ([math.nan], [math.inf], [0.0, 0.0]):
        with pytest.raises(ValueError, match="action"):
            env_far.step(bad)


def test_locomote_steps_the_model_as_simulate_mujoco_does_and_counts_its_energy():
    """Same piecewise-constant torque: the env and simulate_mujoco give the same motion,
    and the env's step energies sum to the record's integral of |u theta'| dt."""
    env = _env("locomote", "viscoelastic", seed=0, time_limit=1.0)
    dtc, dt = env.control_timestep(), env.physics.timestep()
    actions = _random_actions(env, 5, int(round(1.0 / dtc)))
    env.reset()
    theta0 = env.physics.pendulum_angle()
    thetas, energy = [theta0], 0.0
    for a in actions:
        env.step(a)
        thetas.append(env.physics.pendulum_angle())
        energy += env.physics.step_energy()
    per = int(round(dtc / dt))
    traj = simulate_mujoco(
        RunSetup(Params.paper(), duration=1.0, start=(theta0, 0.0, 0.0, 0.0)),
        inputs=lambda t: (float(actions[min(int(t / dt) // per, len(actions) - 1)][0]), 0.0, 0.0),
    )
    np.testing.assert_allclose(traj.theta[::per], thetas, rtol=0, atol=1e-9)
    record_energy = float(np.sum(np.abs(traj.u[:-1] * traj.theta_dot[:-1])) * dt)
    assert energy == pytest.approx(record_energy, rel=1e-9)
    assert env.physics.base_position() == pytest.approx(traj.x[-1], abs=1e-9)


def _excite_error(control_timestep):
    """Max |theta| difference over 1 s: excite env under a_k = -h cos(Omega t_k) vs simulate_mujoco."""
    p, exc = Params.paper(), Excitation()
    env = _env(
        "excite", "viscoelastic", task_kwargs={"theta_noise": 0.0}, control_timestep=control_timestep, time_limit=1.0
    )
    env.reset()
    big_omega = exc.frequency(p)
    # start the ramp at theta_m(0) = -h: a first step from 0 to -h, then follow Eq. 7
    thetas, times = [], []
    env.physics.data.ctrl[1] = -exc.h
    for k in range(1, int(round(1.0 / control_timestep)) + 1):
        env.step([-exc.h * math.cos(big_omega * k * control_timestep)])
        thetas.append(env.physics.pendulum_angle())
        times.append(env.physics.data.time)
    # simulate_mujoco holds Eq. 7 at each physics step's midpoint, as the env's ramp does
    traj = simulate_mujoco(RunSetup(p, duration=1.0), inputs=lambda t: exc.inputs(t, p))
    ref = np.interp(times, traj.t, traj.theta)
    return float(np.max(np.abs(np.array(thetas) - ref)))


def test_excite_applies_eq7_to_second_order_in_the_control_timestep():
    """The ramp interpolates Eq. 7 linearly, so halving the control step quarters the error."""
    coarse, fine = _excite_error(0.01), _excite_error(0.005)
    assert fine < coarse / 3


def test_bad_names_raise_value_error():
    with pytest.raises(ValueError, match="'walk'"):
        suite.load("walk")
    with pytest.raises(ValueError, match="'cart'"):
        suite.load("locomote", system="cart")
    with pytest.raises(ValueError, match="PDC"):  # at construction, not at the first reset
        suite.load("excite", system="pdc")
    with pytest.raises(ValueError, match="k = 0.0"):
        suite.load("excite", params=Params.paper().replace(k=0.0))


@pytest.mark.parametrize("limit", [float("nan"), -1.0, 0.0, "10", True])
def test_bad_time_limits_are_refused(limit):
    with pytest.raises(ValueError, match="^time_limit must be"):
        suite.load("locomote", environment_kwargs={"time_limit": limit})


def test_time_limit_below_the_control_step_is_refused_and_inf_means_none():
    with pytest.raises(ValueError, match="exceeds time_limit"):
        suite.load("locomote", environment_kwargs={"time_limit": 0.001})
    env = suite.load("locomote", environment_kwargs={"time_limit": float("inf")})
    env.reset()
    for _ in range(3):
        assert not env.step(0.0).last()


def _policy_return(env, policy):
    timestep, total = env.reset(), 0.0
    while not timestep.last():
        timestep = env.step(policy(env.physics))
        total += timestep.reward
    return total


@pytest.fixture(scope="module")
def profile():
    return Profile.designed_for(Params.paper())


@pytest.mark.slow
@pytest.mark.parametrize("system", SYSTEMS)
def test_tracking_controller_as_policy_moves_the_base_forward_in_locomote(system, profile):
    """One Eq. 8 cycle under the tracking law held over 5 ms control steps: the base moves
    forward, as far as run_cycles' 0.5 ms closed loop takes it (within 5 %), and the
    reward ranks that gait above standing still (u = 0)."""
    params = Params.paper()
    policy = suite.TrackingPolicy(params.for_system(system), profile)
    env = _env("locomote", system, time_limit=profile.period)
    tracked = _policy_return(env, policy)
    x_policy = env.physics.base_position()
    x_closed_loop = float(run_cycles(RunSetup(params, cycles=1, system=system), profile).x[-1])
    assert x_policy > 0
    assert x_policy == pytest.approx(x_closed_loop, rel=0.05)
    assert tracked > _policy_return(_env("locomote", system, time_limit=profile.period), lambda physics: [0.0])


def test_track_profile_rewards_the_tracking_controller(profile):
    """The tracking law keeps the reward near 1; standing still (u = 0) does not."""
    env = _env("track_profile", "viscoelastic", time_limit=profile.period)
    steps = int(round(profile.period / env.control_timestep()))
    tracked = _policy_return(env, suite.TrackingPolicy(Params.paper(), profile)) / steps
    idle = _policy_return(env, lambda physics: [0.0]) / steps
    assert tracked > 0.95 > idle
    t = env.physics.data.time
    reference = env.task.get_observation(env.physics)["reference"]
    np.testing.assert_array_equal(reference, [profile.angle(t), profile.velocity(t)])


def test_physics_step_is_nstep_mujoco_steps_then_forward_ramping_the_motor_angle():
    """The `Physics.step(nstep)` contract the tasks rely on, against bare `mujoco.mj_step`:
    nstep steps with the controls held (theta_m ramped linearly to a pending target, at
    its midpoint per step, theta_m' the slope, clipped to the rate limit), then
    `mj_forward`; `step_energy` is the left Riemann sum of |u theta'| + |tau_j theta_m'|."""
    import mujoco

    from pd_mujoco.engines.mujoco.model import Robot, build_model

    params, nstep = Params.paper(), 7
    physics = suite.Physics.from_setup(RunSetup(params))
    model = build_model(params, "viscoelastic")
    data = mujoco.MjData(model)
    key = model.key("initial").id
    mujoco.mj_resetDataKeyframe(physics.model.ptr, physics.data.ptr, key)
    mujoco.mj_resetDataKeyframe(model, data, key)
    dt, k, c = model.opt.timestep, params.k, params.c
    for target, rate_limit in ((0.05, math.inf), (2.0, 3.0), (None, None)):
        physics.data.ctrl[Robot.CTRL_TORQUE] = data.ctrl[Robot.CTRL_TORQUE] = 0.02
        start = float(data.ctrl[Robot.CTRL_MOTOR_ANGLE])
        if target is not None:
            physics.set_motor_angle_target(target, rate_limit)
            rate = float(np.clip((target - start) / (nstep * dt), -rate_limit, rate_limit))
        energy = 0.0
        for i in range(nstep):
            if target is not None:
                data.ctrl[Robot.CTRL_MOTOR_ANGLE] = start + rate * dt * (i + 0.5)
                data.ctrl[Robot.CTRL_MOTOR_RATE] = rate
            th, w = data.qpos[Robot.QPOS_THETA], data.qvel[Robot.QVEL_THETA]
            tm, tm_dot = data.ctrl[Robot.CTRL_MOTOR_ANGLE], data.ctrl[Robot.CTRL_MOTOR_RATE]
            energy += (abs(data.ctrl[Robot.CTRL_TORQUE] * w) + abs((k * (tm - th) + c * (tm_dot - w)) * tm_dot)) * dt
            mujoco.mj_step(model, data)
        if target is not None:
            data.ctrl[Robot.CTRL_MOTOR_ANGLE] = start + rate * nstep * dt
        mujoco.mj_forward(model, data)
        physics.step(nstep)
        assert physics.data.time == pytest.approx(data.time, abs=1e-15)
        for name in ("qpos", "qvel", "qacc", "ctrl", "qfrc_constraint"):
            np.testing.assert_array_equal(getattr(physics.data, name), getattr(data, name), err_msg=name)
        assert physics.step_energy() == pytest.approx(energy, rel=1e-12)
    # the second target was out of reach at 3 rad/s: theta_m moved 3 rad/s * nstep * dt
    assert physics.motor_rate() == pytest.approx(3.0)
