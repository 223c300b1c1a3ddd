"""The Target protocol (pd_mujoco.targets.target): every kind of target shows the same face
(angle, velocity, acceleration, phase, period, drives), the Eq. 8 profile is a face on the
compiled table, and target records read back."""

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.targets import MOTOR, PENDULUM, Target, check_target
from pd_mujoco.targets.curves import EQ8_FIELDS, EQ8_TABLE_LEN, curve_point, eq8_closure, eq8_table
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.targets.gait import Gait
from pd_mujoco.targets.records import target_from_dict

P = Params.paper()
SPLINE = {"period": 1.5, "knots": [0.1, 0.8, -0.3, -0.9, 0.0]}
TARGETS = {
    "profile": (Profile(P1=7.0, P2=1.5, P3=1.2, T2=0.05, theta_max=1.1), PENDULUM),
    "pdc eq8": (Gait.default("pdc"), PENDULUM),
    "viscoelastic spline": (Gait("spline", "viscoelastic", SPLINE), PENDULUM),
    "series eq8": (Gait.default("series"), MOTOR),
    "series spline": (Gait("spline", "series", SPLINE), MOTOR),
    "excitation": (Excitation(h=0.8, omega=1.7).target(P), MOTOR),
}


@pytest.mark.parametrize("name", TARGETS)
def test_every_target_shows_the_same_face(name):
    target, drives = TARGETS[name]
    assert isinstance(target, Target) and check_target(target) is target and target.drives == drives
    t = np.random.default_rng(0).uniform(0, 3 * target.period, (40, 25))  # any shape
    th, w, a = target.reference(t)
    assert th.shape == w.shape == a.shape == t.shape
    np.testing.assert_array_equal(target.angle(t), th)
    np.testing.assert_array_equal(target.velocity(t), w)
    np.testing.assert_array_equal(target.acceleration(t), a)
    for s in (0.37, np.float64(1.1), 2):  # scalars give floats, the same values
        assert all(isinstance(v, float) for v in target.reference(s))
        as_array = tuple(float(v[0]) for v in target.reference(np.array([s], dtype=float)))
        assert target.reference(s) == pytest.approx(as_array, rel=1e-15, abs=1e-15)
    np.testing.assert_allclose(target.angle(t + target.period), th, rtol=0, atol=1e-12)  # periodic
    # the derivatives are the derivatives (central differences; away from acceleration jumps)
    h = 1e-6
    np.testing.assert_allclose((target.angle(t + h) - target.angle(t - h)) / (2 * h), w, rtol=0, atol=1e-6)
    fd = (target.velocity(t + h) - target.velocity(t - h)) / (2 * h)
    smooth = np.abs(target.acceleration(t + h) - target.acceleration(t - h)) < 0.05  # no jump within 2 h
    assert smooth.mean() > 0.9
    np.testing.assert_allclose(fd[smooth], a[smooth], rtol=0, atol=1e-4)
    assert np.array_equal(target.restoring(t), target.restoring(t)) and target.restoring(t).shape == t.shape
    back = target_from_dict(target.to_dict(), P)
    np.testing.assert_array_equal(np.array(back.reference(t)), np.array(target.reference(t)))
    assert back.drives == drives and back.period == target.period


def test_phases_only_where_the_curve_has_them():
    profile, gait = TARGETS["profile"][0], Gait.from_profile(TARGETS["profile"][0], "series")
    t = np.random.default_rng(1).uniform(0, 3 * profile.period, 500)
    np.testing.assert_array_equal(gait.phase(t), profile.phase(t))
    assert set(np.unique(profile.phase(t))) == set(range(1, 8))
    np.testing.assert_array_equal(profile.restoring(t), profile.phase(t) >= 5)
    for name in ("viscoelastic spline", "excitation"):
        with pytest.raises(ValueError, match="no phases"):
            TARGETS[name][0].phase(0.2)


def test_profile_is_a_face_on_the_compiled_table():
    """One Eq. 8 implementation: the profile's table is `eq8_table` of its fields, its T4 and
    T6 are `eq8_closure`'s, and its values are `curve_point`'s, to the last bit."""
    profile = TARGETS["profile"][0]
    x = np.array([getattr(profile, n) for n in EQ8_FIELDS])
    table = np.zeros(EQ8_TABLE_LEN)
    assert eq8_table(x, table) == 0.0
    np.testing.assert_array_equal(profile.table, table)
    np.testing.assert_array_equal(Gait.from_profile(profile, "pdc").table, table)
    _, T4, T6 = eq8_closure(x)
    assert (profile.T4, profile.T6) == (T4, T6) and profile.period == sum(profile.durations)
    t = np.random.default_rng(2).uniform(0, 3 * profile.period, 300)
    points = np.array([curve_point(table, float(s)) for s in t]).T
    np.testing.assert_array_equal(np.array(profile.reference(t)), points)
    np.testing.assert_array_equal(np.array([profile.reference(float(s)) for s in t]).T, points)


def test_excitation_target_is_the_excitations_motor_angle():
    e = Excitation(h=0.8, omega=1.7)
    target = e.target(P)
    t = np.linspace(0.0, 2 * target.period, 101)
    u, th_m, th_m_dot = e.inputs(t, P)
    np.testing.assert_array_equal(target.angle(t), th_m)
    np.testing.assert_array_equal(target.velocity(t), th_m_dot)
    omega = e.frequency(P)
    np.testing.assert_allclose(target.acceleration(t), e.h * omega**2 * np.cos(omega * t), rtol=0, atol=1e-12)
    assert target.period == e.period(P)
    with pytest.raises(ValueError, match="torque"):
        Excitation(mode="torque").target(P)
    with pytest.raises(ValueError, match="params"):
        target_from_dict(target.to_dict())
    with pytest.raises(ValueError, match="period"):
        target_from_dict({**target.to_dict(), "period": 1.0}, P)


def test_not_a_target_refused_naming_it():
    with pytest.raises(ValueError, match="dict"):
        check_target({"P1": 6.0})
    with pytest.raises(ValueError, match="profile"):
        check_target(object(), "profile")
