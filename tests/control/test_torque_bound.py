"""The torque bound's one name (torque_limit_Nm), one home (the torque actuator's ctrlrange,
built from the run's `RunSetup`), and one check (at the edge, the setup)."""

import numpy as np
import pytest

from pd_mujoco import Params, build_model
from pd_mujoco.control import MujocoTracking, TrackingLaw, run_cycles
from pd_mujoco.design.problem import GaitProblem
from pd_mujoco.engines.mujoco.model import torque_limit_of, without_torque_limit
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.envs import suite
from pd_mujoco.envs.physics import Physics, default_torque_limit
from pd_mujoco.motor import Motor
from pd_mujoco.targets.eq8 import Profile

P = Params.paper()
PROFILE = Profile.designed_for(P)


def test_build_model_writes_the_bound_as_the_torque_actuators_ctrlrange_and_reads_it_back():
    model = build_model(P, torque_limit_Nm=0.3)
    i = model.actuator("torque").id
    assert model.actuator_ctrllimited[i] == 1 and model.actuator_ctrlrange[i].tolist() == [-0.3, 0.3]
    assert torque_limit_of(model) == 0.3
    assert torque_limit_of(build_model(P)) is None
    free = without_torque_limit(model)
    assert torque_limit_of(free) is None and torque_limit_of(model) == 0.3  # a copy: the model keeps its bound
    with pytest.raises(TypeError):
        build_model(P, torque_limit=0.3)  # the old name is gone


def test_the_setups_model_is_built_once_with_the_setups_bound():
    setup = RunSetup(P, cycles=1, torque_limit_Nm=0.2)
    assert setup.model() is setup.model()
    assert torque_limit_of(setup.model()) == setup.torque_limit_Nm == 0.2
    assert TrackingLaw(setup, PROFILE).torque_limit_Nm == 0.2  # the law reads the same record


@pytest.mark.parametrize("bad", [True, 0.0, -1.0, float("nan"), "1"])
def test_a_bound_that_is_not_a_positive_number_is_refused_everywhere(bad):
    for make in (
        lambda: RunSetup(P, torque_limit_Nm=bad),
        lambda: build_model(P, torque_limit_Nm=bad),
        lambda: GaitProblem(P, design="pdc", torque_limit_Nm=bad),
        lambda: suite.Locomote(torque_limit_Nm=bad),
    ):
        with pytest.raises(ValueError, match=r"^torque_limit_Nm must be"):
            make()


def test_a_motor_needs_the_bound_its_stall_torque():
    with pytest.raises(ValueError, match="^a motor needs torque_limit_Nm, its stall torque$"):
        RunSetup(P, motor=Motor())


def test_the_law_clips_to_the_bound_and_mujoco_saturates_at_the_same_ctrlrange():
    """A tight bound: the recorded torque never leaves [-L, L] and reaches it; MuJoCo's
    actuator force (what acts on the pendulum) equals the clipped control."""
    bound = 0.05
    tr = run_cycles(RunSetup(P, cycles=1, torque_limit_Nm=bound), PROFILE)
    assert np.max(np.abs(tr.u)) == pytest.approx(bound, rel=1e-12)
    assert np.max(np.abs(tr.u)) <= bound
    free = run_cycles(RunSetup(P, cycles=1), PROFILE)
    assert np.max(np.abs(free.u)) > 2 * bound  # the bound binds


def test_an_unclipped_law_on_a_bounded_model_is_saturated_by_the_ctrlrange():
    """The ctrlrange alone enforces the bound: a law without one, run on the bounded model,
    moves the pendulum exactly as the law clipped to it does."""
    bound = 0.05
    setup = RunSetup(P, duration=0.1, torque_limit_Nm=bound, start=(*PROFILE.reference(0.0)[:2], 0.0, 0.0))
    clipped = simulate_mujoco(setup, controller=MujocoTracking(TrackingLaw(setup, PROFILE, hold=setup.timestep)))
    unclipped_law = TrackingLaw(setup.replace(torque_limit_Nm=None), PROFILE, hold=setup.timestep)
    saturated = simulate_mujoco(setup, controller=MujocoTracking(unclipped_law), model=setup.model())
    assert np.max(np.abs(saturated.u)) > bound  # the control asked for more
    np.testing.assert_allclose(saturated.theta, clipped.theta, rtol=0, atol=1e-12)
    unbounded = simulate_mujoco(
        setup, controller=MujocoTracking(unclipped_law), model=without_torque_limit(setup.model())
    )
    assert np.max(np.abs(unbounded.theta - clipped.theta)) > 1e-4


def test_the_suite_reads_its_action_bounds_from_the_models_ctrlrange():
    env = suite.load("locomote", task_kwargs={"random": 0, "torque_limit_Nm": 0.25})
    torque = env.physics.model.name2id("torque", "actuator")
    assert env.physics.model.actuator_ctrlrange[torque].tolist() == [-0.25, 0.25]  # built so, before any reset
    assert env.action_spec().maximum.tolist() == [0.25]
    default = suite.load("locomote", task_kwargs={"random": 0})
    assert default.action_spec().maximum[0] == default_torque_limit(P) == pytest.approx(5 * P.m * P.g * P.l)
    bare = Physics.from_setup(RunSetup(P, torque_limit_Nm=default_torque_limit(P)))  # a model with a range: as it is
    assert suite.Locomote().action_range(bare) == (-default_torque_limit(P), default_torque_limit(P))
    with pytest.raises(TypeError):
        suite.Locomote(torque_limit=0.1)  # the old name is gone
