"""pd_mujoco.engines.mujoco.run: bad inputs refused, divergence stopped at its step, lift-off recorded,
and runs too big for the memory refused before they start."""

import math

import mujoco
import numpy as np
import pytest

from pd_mujoco import Params, Robot, build_model
from pd_mujoco.engines.exact import NegativeNormalForce, simulate_reference
from pd_mujoco.engines.mujoco.run import SimulationDiverged, simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation

P = Params.paper()


@pytest.mark.parametrize(
    "value,message",
    [
        ((math.nan, 0.0, 0.0), "must be finite"),
        ((1e12, 0.0, 0.0), "must be finite and below 1e\\+10 in magnitude"),
        ((0.0, -math.inf, 0.0), "must be finite"),
        ((0.0, 0.0), "must return three numbers"),
        ((0.0, 0.0, 0.0, 0.0), "must return three numbers"),
        (0.0, "must return three numbers"),
        ((0.0, "a", 0.0), "must return three numbers"),
    ],
)
def test_bad_inputs_are_refused_not_zeroed(value, message):
    with pytest.raises(ValueError, match=r"inputs\(0.00025\) .*" + message):
        simulate_mujoco(RunSetup(P, duration=0.01), inputs=lambda t: value)


def test_a_bad_input_late_in_the_run_names_its_time():
    with pytest.raises(ValueError, match=r"inputs\(0.00525\) returned \(nan, 0.0, 0.0\)"):
        simulate_mujoco(RunSetup(P, duration=0.01), inputs=lambda t: (math.nan if t > 0.005 else 0.0, 0.0, 0.0))


@pytest.mark.parametrize("i, name", list(enumerate(["theta", "theta'", "x", "x'"])))
def test_non_finite_start_state_is_refused(i, name):
    start = [0.0] * 4
    start[i] = math.nan
    with pytest.raises(ValueError, match=f"^start {name} must be a finite number, got nan"):
        RunSetup(P, duration=0.01, start=tuple(start))


def _first_bad_instant(model):
    """Step the bare model (zero controls) and return the first t whose position, velocity or
    acceleration is NaN, infinite or beyond mjMAXVAL."""
    data = mujoco.MjData(model)
    Robot(model, data).reset()
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: None)
    try:
        while data.time < 1.0:
            mujoco.mj_forward(model, data)
            state = np.concatenate([data.qpos, data.qvel, data.qacc])
            if not np.all(np.abs(state) < mujoco.mjMAXVAL):
                return data.time
            mujoco.mj_step(model, data)
    finally:
        mujoco.set_mju_user_warning(previous)
    raise AssertionError("did not diverge")


def test_divergence_stops_at_its_step_with_one_message_and_a_sound_record(capfd):
    # a damper far too stiff for RK4 at 0.5 ms: c = 100 N m s/rad, beyond what Params accepts
    # (nu = 3886), set on the model itself
    params = P
    model = build_model(params)
    model.dof_damping[model.dof_damping == P.c] = 100.0
    t_bad = _first_bad_instant(model)
    handler = mujoco.get_mju_user_warning()  # None, or dm_control's once it is imported
    with pytest.raises(SimulationDiverged, match=r"diverged at t = .* s: the .* became NaN") as err:
        simulate_mujoco(RunSetup(params, duration=1.0), model=model)
    div, traj = err.value.divergence, err.value.trajectory
    assert div.time == pytest.approx(t_bad, abs=1e-12)
    assert traj.divergence == div and len(traj) > 0
    assert traj.t[-1] < div.time <= traj.t[-1] + model.opt.timestep + 1e-12
    assert np.all(np.isfinite(traj.as_array())) and np.all(np.abs(traj.theta) < 1e3)
    assert "WARNING" not in capfd.readouterr().out + capfd.readouterr().err  # MuJoCo's warning was caught
    assert mujoco.get_mju_user_warning() is handler  # and the handler put back

    kept = simulate_mujoco(RunSetup(params, duration=1.0), model=model, on_divergence="stop")
    assert kept.divergence == div and len(kept) == len(traj)


def test_a_controller_that_sets_nan_is_reported_by_name():
    def bad(model, data):
        data.ctrl[Robot.CTRL_TORQUE] = math.nan if data.time > 0.001 else 0.0

    with pytest.raises(SimulationDiverged, match="the controller set control 'torque' to NaN"):
        simulate_mujoco(RunSetup(P, duration=0.01), controller=bad)


def test_runs_too_big_for_memory_are_refused_before_allocating():
    with pytest.raises(ValueError, match=r"a 1e\+09 s MuJoCo run recording 2e\+12 rows .* would need 1\d\d TiB"):
        simulate_mujoco(RunSetup(P, duration=1e9))
    with pytest.raises(ValueError, match=r"a 1e\+09 s reference run .* would need .*TiB of memory"):
        simulate_reference(RunSetup(P, duration=1e9))


def test_lift_off_is_simulated_and_recorded_where_the_exact_normal_force_reaches_zero():
    ex = Excitation(h=2.0, omega=1.7)  # Eq. 7 excitation at the paper's values lifts the base

    def inputs(t):
        return ex.inputs(t, P)

    with pytest.raises(NegativeNormalForce) as exact:
        simulate_reference(RunSetup(P, duration=1.0), inputs=inputs)
    traj = simulate_mujoco(RunSetup(P, duration=1.0), inputs=inputs)
    iv = traj.liftoff_intervals
    assert iv.shape[1] == 2 and len(iv) >= 1
    assert iv[0, 0] == pytest.approx(exact.value.time, abs=5e-3)
    off = traj.normal_force <= 0
    summary = traj.liftoff_summary()
    assert summary["rows_off_floor"] == int(off.sum())
    inside = np.zeros(len(traj), bool)  # the rows off the floor, rebuilt from the intervals
    for a, b in iv:
        inside |= (traj.t >= a) & (traj.t < b)
    inside[-1] |= bool(off[-1]) and iv[-1, 1] == traj.t[-1]
    assert np.array_equal(inside, off)
