"""The compiled closed loop (`pd_mujoco.control_compiled`, `run_cycles`' default on MuJoCo)
against the Python controller it compiles: the same trajectories to 1e-12 on each kind of
target and limit, the same divergence, and the targets it leaves to the Python loop."""

import math

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.control import CompiledTracking, MujocoTracking, TrackingLaw, run_cycles
from pd_mujoco.control_compiled import law_vector, target_tables, tracking_torque
from pd_mujoco.engines.mujoco.run import SimulationDiverged, simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.motor import Motor
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.gait import Gait
from pd_mujoco.targets.started_gait import StartedGait
from pd_mujoco.trajectory import State

PARAMS = Params.paper()
COLUMNS = ("t", "theta", "theta_dot", "x", "x_dot", "u", "theta_m", "theta_m_dot", "normal_force", "friction", "stick")


def _same(a, b):
    assert len(a) == len(b)
    for col in COLUMNS:
        np.testing.assert_allclose(getattr(a, col), getattr(b, col), rtol=0, atol=1e-12, err_msg=col)


GAIT = Gait.default("viscoelastic")
CASES = {
    "profile, viscoelastic": (RunSetup(PARAMS, cycles=2), None),
    "profile, pdc, bound": (RunSetup(PARAMS, cycles=2, system="pdc", torque_limit_Nm=0.25), None),
    "spline gait, pdc": (RunSetup(PARAMS, cycles=2, system="pdc"), Gait.default("pdc", "spline")),
    "started gait, motor": (
        RunSetup(PARAMS, cycles=2, torque_limit_Nm=0.3, motor=Motor(40.0, 0.01, 2e-5)),
        StartedGait(GAIT, (GAIT,)),
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_loop_runs_the_python_controllers_trajectory(case):
    setup, target = CASES[case]
    _same(run_cycles(setup, target), run_cycles(setup, target, compiled=False))


def test_compiled_law_is_the_python_law_state_by_state():
    setup = RunSetup(PARAMS, torque_limit_Nm=0.3, motor=Motor(40.0, 0.01, 2e-5))
    law = TrackingLaw(setup, GAIT, hold=5e-4)
    slip = MujocoTracking(law).slip_speed
    p = law_vector(law.params, law.kp, law.kd, law.hold, law.torque_limit_Nm, law.motor, slip)
    tables = target_tables(GAIT)
    assert tables is not None
    memory = np.zeros(6)
    rng = np.random.default_rng(3)
    for k in range(200):  # times increase, as in a run: the slew limit's memory is exercised
        t = 1e-3 * k
        th, w, x_dot = rng.normal(0, 1.0), rng.normal(0, 5.0), rng.choice([0.0, 1e-4, -0.02, 0.03])
        want = law(State(t, th, w, 0.0, x_dot, abs(x_dot) <= slip))
        assert tracking_torque(p, *tables, memory, t, th, w, x_dot) == pytest.approx(want, abs=1e-12)


def test_a_diverging_loop_stops_where_the_python_loop_stops():
    setup = RunSetup(PARAMS, cycles=1)
    errors = []
    for compiled in (True, False):
        with pytest.raises(SimulationDiverged) as caught:
            run_cycles(setup, natural_frequency=3e4, compiled=compiled)
        errors.append(caught.value)
    assert str(errors[0]) == str(errors[1])
    _same(errors[0].trajectory, errors[1].trajectory)


def test_other_targets_go_through_the_python_law():
    class Curve:  # a pendulum-angle target without compiled tables
        drives, period = "pendulum", 1.0

        def reference(self, t):
            return 0.3 * math.sin(t), 0.3 * math.cos(t), -0.3 * math.sin(t)

    assert target_tables(Curve()) is None
    assert target_tables(Profile()) is not None


def test_compiled_tracking_is_mujoco_tracking_step_by_step():
    setup = RunSetup(PARAMS, duration=2.0, torque_limit_Nm=0.3, motor=Motor(40.0, 0.01, 2e-5), start=(-1.0, 0, 0, 0))
    law = TrackingLaw(setup, GAIT, hold=setup.timestep)
    runs = [simulate_mujoco(setup, controller=c(law)) for c in (CompiledTracking, MujocoTracking)]
    _same(*runs)


def test_compiled_tracking_refuses_a_target_without_tables():
    class Curve:
        drives, period = "pendulum", 1.0

        def reference(self, t):
            return 0.0, 0.0, 0.0

        def to_dict(self):
            return {}

    law = TrackingLaw(RunSetup(PARAMS), GAIT)
    law.profile = Curve()
    with pytest.raises(ValueError, match="CompiledTracking needs a Profile, Gait or StartedGait target, got a Curve"):
        CompiledTracking(law)
