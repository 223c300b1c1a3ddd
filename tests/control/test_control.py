"""The PFL tracking controller on MuJoCo and on the reference ODE: tracking, progression,
stationary restoring stage, agreement of the two engines, the control-callback scope."""

import mujoco
import numpy as np
import pytest

from pd_mujoco import Params, Robot, build_model
from pd_mujoco.control import MujocoTracking, TrackingLaw, control_callback, run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.trajectory import State

PARAMS = Params.paper()
PROFILE = Profile.designed_for(Params.paper())
CYCLES = 2


@pytest.fixture(scope="module")
def mujoco_runs():
    return {s: run_cycles(RunSetup(PARAMS, cycles=CYCLES, system=s), PROFILE) for s in ("viscoelastic", "pdc")}


@pytest.fixture(scope="module")
def reference_runs():
    return {
        s: run_cycles(RunSetup(PARAMS, cycles=1, system=s, engine="exact"), PROFILE) for s in ("viscoelastic", "pdc")
    }


def _tracking_error(traj):
    late = traj.t >= 0.05
    return np.max(np.abs(traj.theta - PROFILE.angle(traj.t))[late])


@pytest.mark.slow
@pytest.mark.parametrize("system", ["viscoelastic", "pdc"])
def test_tracks_within_10_mrad(mujoco_runs, reference_runs, system):
    assert _tracking_error(mujoco_runs[system]) <= 0.01
    assert _tracking_error(reference_runs[system]) <= 0.01


@pytest.mark.parametrize("system", ["viscoelastic", "pdc"])
def test_every_cycle_forward_and_restoring_stage_still(mujoco_runs, system):
    tr = mujoco_runs[system]
    T, b = PROFILE.period, PROFILE.boundaries
    for k in range(CYCLES):
        cyc = (tr.t >= k * T) & (tr.t <= (k + 1) * T)
        assert tr.x[cyc][-1] - tr.x[cyc][0] > 0.0
        # progress happens in the progressive stage (phases I-III) ...
        prog = (tr.t >= k * T) & (tr.t <= k * T + b[3])
        assert tr.x[prog][-1] - tr.x[prog][0] > 0.0
        # ... and the base stands still over most of the restoring stage (V-VII)
        rest = (tr.t >= k * T + b[4]) & (tr.t < k * T + b[7])
        assert np.mean(np.abs(tr.x_dot[rest]) < 1e-4) > 0.9


@pytest.mark.slow
@pytest.mark.parametrize("system", ["viscoelastic", "pdc"])
def test_mujoco_and_reference_closed_loops_agree(mujoco_runs, reference_runs, system):
    mj, ref = mujoco_runs[system], reference_runs[system]
    one = mj.t <= ref.t[-1]
    d_mj, d_ref = mj.x[one][-1] - mj.x[0], ref.distance
    assert abs(d_mj - d_ref) <= 0.02 * abs(d_ref)
    u_mj, u_ref = np.max(np.abs(mj.u[one])), np.max(np.abs(ref.u))
    assert abs(u_mj - u_ref) <= 0.05 * u_ref


def test_same_profile_same_distance_different_energy(mujoco_runs):
    """SPEC: with the newtonian N the base's motion depends on theta(t) alone."""
    v, p = mujoco_runs["viscoelastic"], mujoco_runs["pdc"]
    assert abs(v.distance - p.distance) <= 1e-3 * abs(v.distance)
    assert not np.allclose(v.u, p.u, rtol=0.1)


def test_stick_law_is_inverse_dynamics_of_eq3():
    """Stick mode: u = m l^2 v - m g l sin(theta) + k theta + c theta' (x'' = 0)."""
    p = PARAMS.replace(mu=0.5)  # a floor that can hold the base
    law = TrackingLaw(RunSetup(p), PROFILE)
    th_d, w_d, a_d = PROFILE.reference(0.3)
    th, w = th_d + 0.01, w_d - 0.05
    s = State(0.3, th, w, 0.0, 0.0, True)
    v = a_d + law.kd * (w_d - w) + law.kp * (th_d - th)
    drive = p.m * p.l * (np.cos(th) * v - np.sin(th) * w**2)
    normal = (p.M + p.m) * p.g - p.m * p.l * (np.sin(th) * v + np.cos(th) * w**2)
    assert abs(drive) <= p.mu * normal  # friction can hold the base here
    expected = p.m * p.l**2 * v - p.m * p.g * p.l * np.sin(th) + p.k * th + p.c * w
    assert law(s) == pytest.approx(expected, rel=1e-12)
    # where it cannot (a large commanded v), the base slips along the drive: the slip law
    law = TrackingLaw(RunSetup(PARAMS), PROFILE)
    hard = State(0.3, 0.2, 1.5, 0.0, 0.0, True)
    v = a_d + law.kd * (w_d - 1.5) + law.kp * (th_d - 0.2)
    drive = PARAMS.m * PARAMS.l * (np.cos(0.2) * v - np.sin(0.2) * 1.5**2)
    assert law(hard) == pytest.approx(law(State(0.3, 0.2, 1.5, 0.0, np.copysign(1e-12, drive), False)), rel=1e-6)
    limited = TrackingLaw(RunSetup(PARAMS, torque_limit_Nm=0.05), PROFILE)
    assert abs(limited(s)) <= 0.05


def test_slip_law_makes_mujoco_accelerate_as_commanded():
    """Slip mode: with the base sliding, MuJoCo's theta'' equals the commanded v."""
    model = build_model(PARAMS)
    robot = Robot(model)
    robot.reset(theta=0.3, theta_dot=2.0, x_dot=0.05)
    law = TrackingLaw(RunSetup(PARAMS), PROFILE)
    ctl = MujocoTracking(law)
    ctl(model, robot.data)
    mujoco.mj_forward(model, robot.data)
    st = ctl.state(robot.data)
    assert not st.stick
    th_d, w_d, a_d = PROFILE.reference(st.t)
    v = a_d + law.kd * (w_d - st.theta_dot) + law.kp * (th_d - st.theta)
    assert robot.data.qacc[Robot.QVEL_THETA] == pytest.approx(v, rel=0.02)


def test_control_callback_tracks_and_restores_previous():
    model = build_model(PARAMS)
    robot = Robot(model)
    robot.reset(theta=-PROFILE.theta0)
    ctl = MujocoTracking(TrackingLaw(RunSetup(PARAMS), PROFILE))
    previous = mujoco.get_mjcb_control()
    err = 0.0
    with control_callback(ctl):
        assert mujoco.get_mjcb_control() is ctl
        for _ in range(int(0.6 / model.opt.timestep)):
            mujoco.mj_step(model, robot.data)
            if robot.time >= 0.05:
                err = max(err, abs(robot.theta - PROFILE.angle(robot.time)))
    assert mujoco.get_mjcb_control() is previous
    assert err <= 0.01
    assert robot.x > 0
    with pytest.raises(RuntimeError):
        with control_callback(ctl):
            raise RuntimeError("boom")
    assert mujoco.get_mjcb_control() is previous


def test_bad_arguments_refused():
    with pytest.raises(ValueError, match="natural_frequency"):
        TrackingLaw(RunSetup(PARAMS), PROFILE, natural_frequency=-1.0)
    with pytest.raises(ValueError, match="cycles"):
        run_cycles(RunSetup(PARAMS, cycles=0), PROFILE)
    with pytest.raises(ValueError, match="engine"):
        run_cycles(RunSetup(PARAMS, cycles=1, engine="bullet"), PROFILE)
    with pytest.raises(ValueError, match="needs engine='exact'"):
        run_cycles(RunSetup(PARAMS, cycles=1, normal_force="paper"), PROFILE)


def test_a_motor_angle_target_runs_open_loop_as_its_inputs():
    """run_cycles of a Target that drives the motor (here Section IV's excitation) is the open-
    loop run of the same theta_m(t), theta_m'(t) as `simulate_mujoco` inputs; the law refuses it."""
    from pd_mujoco.engines.mujoco.run import simulate_mujoco
    from pd_mujoco.targets.excitation import Excitation

    exc = Excitation(h=1.0, omega=1.7)
    target = exc.target(PARAMS)
    run = run_cycles(RunSetup(PARAMS, cycles=1), target)
    direct = simulate_mujoco(
        RunSetup(PARAMS, duration=target.period, start=(-exc.h, 0.0, 0.0, 0.0)), inputs=lambda t: exc.inputs(t, PARAMS)
    )
    for name in ("t", "theta", "theta_dot", "x", "theta_m", "u"):
        np.testing.assert_allclose(getattr(run, name), getattr(direct, name), rtol=0, atol=1e-9)
    assert np.all(run.u == 0) and np.ptp(run.theta_m) > 1.9 * exc.h
    with pytest.raises(ValueError, match="motor"):
        TrackingLaw(RunSetup(PARAMS), target)
    with pytest.raises(ValueError, match="system 'pdc'"):
        run_cycles(RunSetup(PARAMS, cycles=1, system="pdc"), target)
    with pytest.raises(ValueError, match="Target"):
        run_cycles(RunSetup(PARAMS, cycles=1), {"P1": 6.0})


def test_paper_normal_force_variant_tracks_and_moves_the_base_differently(reference_runs):
    """SPEC's printed-Eq.-4 normal force on the reference: the law still tracks, and the
    (unphysical) extra term changes the friction, hence the distance (reported, not bounded)."""
    paper = run_cycles(RunSetup(PARAMS, cycles=1, engine="exact", normal_force="paper"), PROFILE)
    newton = reference_runs["viscoelastic"]
    assert _tracking_error(paper) <= 0.01
    assert paper.distance > 0 and paper.distance != newton.distance
    n_extra = newton.normal_force - paper.normal_force  # the paper term: sin(theta) k theta / l here
    expected = np.sin(paper.theta) * (PARAMS.k * paper.theta + PARAMS.c * paper.theta_dot) / PARAMS.l
    late = paper.t > 0.05
    assert np.max(np.abs(n_extra - expected)[late]) < 0.02 * np.max(np.abs(expected))
