"""The MuJoCo model against closed forms (SPEC equations, Coulomb friction, momentum)."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from pd_mujoco import Params, Robot, build_model
from pd_mujoco.engines.mujoco.model import CONTACT_PAIR, FRICTION_DAMPING_STEPS, ContactSettings, build_spec
from pd_mujoco.params import SYSTEMS


def _warnings(data):
    return {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(data.warning) if w.number}


@pytest.mark.parametrize("system", SYSTEMS)
def test_compiles_and_steps_under_random_controls_without_warnings(system):
    model = build_model(Params.paper(), system)
    robot = Robot(model)
    robot.reset()
    assert _warnings(robot.data) == {}
    rng = np.random.default_rng(1234)
    for _ in range(int(2.0 / model.opt.timestep)):
        robot.set_controls(torque=rng.uniform(-0.3, 0.3), motor_angle=rng.uniform(-1, 1), motor_rate=rng.uniform(-5, 5))
        mujoco.mj_step(model, robot.data)
    assert _warnings(robot.data) == {}
    assert np.all(np.isfinite(robot.data.qpos))


def test_pdc_is_the_same_robot_without_spring_and_damper():
    p = Params.paper()
    v, c = build_model(p, "viscoelastic"), build_model(p, "pdc")
    hinge = v.joint("hinge").id
    assert v.jnt_stiffness[hinge] == pytest.approx(p.k) and v.dof_damping[v.jnt_dofadr[hinge]] == pytest.approx(p.c)
    assert c.jnt_stiffness[hinge] == 0 and c.dof_damping[c.jnt_dofadr[hinge]] == 0
    assert np.all(c.actuator_gainprm[1:, 0] == 0)
    np.testing.assert_array_equal(v.body_mass, c.body_mass)
    with pytest.raises(ValueError, match="'cart'"):
        build_model(p, "cart")


def test_every_element_named_and_two_cameras():
    m = build_model()
    kinds = {"body": m.nbody, "jnt": m.njnt, "geom": m.ngeom, "actuator": m.nu, "cam": m.ncam}
    for kind, n in kinds.items():
        for i in range(n):
            name = mujoco.mj_id2name(
                m, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper().replace('JNT', 'JOINT').replace('CAM', 'CAMERA')}"), i
            )
            assert name, f"{kind} {i} has no name"
    assert m.ncam >= 2 and {m.camera(i).name for i in range(m.ncam)} >= {"side", "track"}
    assert [m.actuator(i).name for i in range(m.nu)] == ["torque", "motor_angle", "motor_rate"]


def test_accessors_match_ball_position_convention():
    """The ball sits at pivot + (-l sin(theta), l cos(theta)) (SPEC conventions)."""
    p = Params.paper()
    model = build_model(p)
    robot = Robot(model)
    for theta in (-1.0, 0.3, 1.2):
        robot.reset(theta=theta, x=0.17)
        ball = robot.data.site("ball_center").xpos
        pivot = robot.data.site("pivot").xpos
        assert robot.theta == theta and robot.x == 0.17
        np.testing.assert_allclose(ball - pivot, [-p.l * math.sin(theta), 0, p.l * math.cos(theta)], atol=1e-12)


def test_readings_are_the_named_joints_and_actuators():
    """Each `Robot` reading is the MuJoCo entry of its name (joint base_x, base_z, hinge;
    actuators torque, motor_angle, motor_rate), as a float."""
    model = build_model()
    robot = Robot(model)
    robot.reset(theta=0.3, theta_dot=-0.4, x=0.17, x_dot=0.05)
    robot.set_controls(torque=0.1, motor_angle=-0.2, motor_rate=0.3)
    d = robot.data
    named = {
        "theta": d.joint("hinge").qpos[0],
        "theta_dot": d.joint("hinge").qvel[0],
        "x": d.joint("base_x").qpos[0],
        "x_dot": d.joint("base_x").qvel[0],
        "normal_force": d.joint("base_z").qfrc_constraint[0],
        "friction_force": d.joint("base_x").qfrc_constraint[0],
        "torque": d.actuator("torque").ctrl[0],
        "motor_angle": d.actuator("motor_angle").ctrl[0],
        "motor_rate": d.actuator("motor_rate").ctrl[0],
    }
    for name, value in named.items():
        assert type(getattr(robot, name)) is float and getattr(robot, name) == value, name
    assert (robot.theta, robot.theta_dot, robot.x, robot.x_dot) == (0.3, -0.4, 0.17, 0.05)
    assert (robot.torque, robot.motor_angle, robot.motor_rate) == (0.1, -0.2, 0.3)
    assert robot.normal_force > 0


def test_normal_force_at_rest_equals_weight():
    p = Params.paper()
    model = build_model(p)
    robot = Robot(model)
    robot.reset(theta=0.0)
    for _ in range(2000):
        mujoco.mj_step(model, robot.data)
    assert robot.normal_force == pytest.approx((p.M + p.m) * p.g, rel=1e-3)
    assert robot.sticks and abs(robot.friction_force) < 1e-9


def _zero_crossing_frequency(t, y):
    s = np.signbit(y)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])  # linear interpolation
    return math.pi / np.mean(np.diff(tc))  # half a period between crossings


@pytest.mark.parametrize("c", [0.0, None])
def test_small_oscillation_frequency_with_base_held(c):
    p = Params.paper().replace(mu=2.0)  # the range's top: the base holds at this swing
    if c is not None:
        p = p.replace(c=c)
    model = build_model(p)
    robot = Robot(model)
    robot.reset(theta=0.02)
    t, th = [], []
    for _ in range(int(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, robot.data)
        t.append(robot.time)
        th.append(robot.theta)
    inertia = p.m * p.l**2
    omega0_sq = (p.k - p.m * p.g * p.l) / inertia
    expected = math.sqrt(omega0_sq - (p.c / (2 * inertia)) ** 2)  # damped natural frequency
    measured = _zero_crossing_frequency(np.array(t), np.array(th))
    assert measured == pytest.approx(expected, rel=5e-3)
    assert abs(robot.x) < 1e-6  # the base stayed put


def test_frictionless_floor_conserves_horizontal_centre_of_mass():
    p = Params.paper().replace(mu=0.0, c=0.0)  # undamped: the swing stays large
    model = build_model(p)
    robot = Robot(model)
    robot.reset(theta=-math.pi / 3)
    base = model.body("base").id
    com0 = robot.data.subtree_com[base][0]
    worst, swing = 0.0, []
    for _ in range(int(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, robot.data)
        mujoco.mj_kinematics(model, robot.data)
        mujoco.mj_comPos(model, robot.data)
        worst = max(worst, abs(robot.data.subtree_com[base][0] - com0))
        swing.append(robot.theta)
    assert max(swing) - min(swing) > 1.5  # a large swing
    # closed form: M x + m (x - l sin(theta)) is constant
    assert worst <= 1e-4 * p.l


def _held_pendulum_spec(p):
    spec = build_spec(p)
    eq = spec.add_equality()
    eq.name = "hold_pendulum"
    eq.type = mujoco.mjtEq.mjEQ_JOINT
    eq.name1 = "hinge"
    eq.data[:5] = [0, 0, 0, 0, 0]
    eq.solref = [0.001, 1]
    return spec


def test_sliding_base_decelerates_at_mu_g_and_stops():
    p = Params.paper().replace(mu=0.2)
    model = _held_pendulum_spec(p).compile()
    data = mujoco.MjData(model)
    robot = Robot(model, data)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    data.qpos[Robot.QPOS_THETA] = 0.0
    data.qvel[Robot.QVEL_X] = 0.4
    t, v = [], []
    for _ in range(int(0.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        t.append(data.time)
        v.append(robot.x_dot)
    t, v = np.array(t), np.array(v)
    sliding = (v > 0.05) & (v < 0.35)
    decel = -np.polyfit(t[sliding], v[sliding], 1)[0]
    assert decel == pytest.approx(p.mu * p.g, rel=1e-2)
    t_stop = 0.4 / (p.mu * p.g)
    after = t > t_stop + 0.02
    assert after.sum() > 100 and np.max(np.abs(v[after])) < 1e-4


@pytest.mark.parametrize(
    "contact",
    [
        ContactSettings(),
        ContactSettings.precise(),
        ContactSettings.overdamped(),
        ContactSettings(solref_timeconst=0.02, solref_dampratio=10),
        ContactSettings(solref_timeconst=-1e5, solref_dampratio=-1000),
        ContactSettings(cone="pyramidal", solref_timeconst=0.001, solimp=(0.9, 0.95, 0.001, 0.5, 2)),
    ],
)
def test_keyframe_rests_on_the_floor_for_any_contact_softness(contact):
    """The keyframe's depth is where the floor carries (M + m) g: the base starts at rest."""
    p = Params.paper()
    model = build_model(p, contact=contact)
    robot = Robot(model)
    robot.reset(theta=0.0)
    assert robot.normal_force == pytest.approx((p.M + p.m) * p.g, rel=1e-9)
    assert abs(robot.data.qacc[Robot.QVEL_Z]) < 1e-6


def test_the_floor_is_one_contact_pair_carrying_the_settings():
    """The skid touches the floor only through the skid_floor pair, which carries mu, solref,
    solimp and the frictional rows' damping (b = -solreffriction[1] / dmax)."""
    p = Params.paper().replace(mu=0.2)
    c = ContactSettings()
    model = build_model(p, contact=c)
    robot = Robot(model)
    robot.reset(theta=0.0)
    assert model.npair == 1 and robot.data.ncon == 1
    pair = model.pair(CONTACT_PAIR)
    assert robot.mu == 0.2 and list(pair.friction[:2]) == [0.2, 0.2]
    assert list(pair.solref) == [c.solref_timeconst, c.solref_dampratio] and tuple(pair.solimp) == c.solimp
    assert -model.pair_solreffriction[0, 1] / pair.solimp[1] == pytest.approx(c.friction_damping)
    # With a constant impedance d (and the exact diagonal) the normal row is
    # z'' + B z' + K z = (1 - d) a0 with K = 1 / timeconst^2: at rest the base sits
    # (1 - d) g / K into the floor.
    d, K = c.solimp[0], 1.0 / c.solref_timeconst**2
    assert robot.data.qpos[Robot.QPOS_Z] == pytest.approx(-(1 - d) * p.g / K, rel=1e-6)
    overdamped = build_model(p, contact=ContactSettings.overdamped())
    assert list(overdamped.pair_solreffriction[0]) == [0, 0]  # MuJoCo's "as solref"
    assert build_model(p.replace(mu=0.0)).pair(CONTACT_PAIR).dim == 1


def test_friction_damping_is_capped_by_the_timestep():
    coarse = dataclasses.replace(ContactSettings(), timestep=0.002, solref_timeconst=0.004)
    assert coarse.effective_friction_damping() == pytest.approx(FRICTION_DAMPING_STEPS / 0.002)
    model = build_model(Params.paper(), contact=coarse)
    pair = model.pair(CONTACT_PAIR)
    assert -model.pair_solreffriction[0, 1] / pair.solimp[1] == pytest.approx(FRICTION_DAMPING_STEPS / 0.002)
    for c in (ContactSettings(), ContactSettings.precise()):
        assert c.effective_friction_damping() == c.friction_damping
    assert model.opt.timestep == 0.002  # the contact settings' timestep is the model's, its one source


def test_contact_settings_refuse_bad_values():
    with pytest.raises(ValueError, match="solref_timeconst"):
        ContactSettings(timestep=0.01, solref_timeconst=0.005)
    with pytest.raises(ValueError, match="both positive"):
        ContactSettings(solref_timeconst=-1e6, solref_dampratio=1.0)
    with pytest.raises(ValueError, match="solimp"):
        ContactSettings(solimp=(0.9, 0.95))
    with pytest.raises(ValueError, match="out of range"):
        ContactSettings(solimp=(0.0, 1.0, 0.001, 0.5, 2))
    with pytest.raises(ValueError, match="friction_damping"):
        ContactSettings(friction_damping=-1.0)
    with pytest.raises(ValueError, match="'bogus'"):
        ContactSettings.preset("bogus")
    assert ContactSettings.preset("default") == ContactSettings()
    assert ContactSettings.preset("precise") == ContactSettings.precise()
    assert ContactSettings.preset("overdamped") == ContactSettings.overdamped()
    with pytest.raises(ValueError, match="-0.001"):
        ContactSettings(timestep=-0.001)
    with pytest.raises(ValueError, match="Params, got dict"):
        build_model({"M": 1.0})


def test_scene_xml_mirrors_the_default_contact_settings():
    """`ContactSettings` owns the integrator and contact options (`build_model` writes them);
    models/scene.xml repeats the defaults, so that the raw scene (MuJoCo's viewer,
    `pd_mujoco.model_path()`) is the default model. The two must not drift apart."""
    from pd_mujoco import model_path

    raw = mujoco.MjModel.from_xml_path(str(model_path()))
    built = build_model(Params.paper())
    for name in (
        "timestep",
        "impratio",
        "noslip_iterations",
        "cone",
        "integrator",
        "solver",
        "iterations",
        "tolerance",
        "enableflags",
    ):
        assert getattr(raw.opt, name) == getattr(built.opt, name), name
    np.testing.assert_allclose(raw.pair_solref, built.pair_solref)
    np.testing.assert_allclose(raw.pair_solimp, built.pair_solimp)
    np.testing.assert_allclose(raw.pair_solreffriction, built.pair_solreffriction)
