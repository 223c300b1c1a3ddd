"""Gait families (pd_mujoco.targets.gait): the compiled eq8 curve against Profile, the spline's
continuity and interpolation, time scaling, JSON, and refusals."""

import json
import math

import numpy as np
import pytest

from pd_mujoco.params import Params
from pd_mujoco.targets.curves import time_scaled
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.gait import EQ8_BOUNDS, EQ8_FIELDS, Gait, holding_torque


def test_eq8_curve_is_the_profile():
    """One Eq. 8 implementation: the gait and the profile read the same compiled table."""
    prof = Profile(P1=7.0, P2=1.5, P3=1.2, T2=0.05, theta_max=1.1)
    gait = Gait.from_profile(prof, "pdc")
    t = np.random.default_rng(0).uniform(0, 3 * prof.period, 2000)
    for a, b in zip(gait.reference(t), prof.reference(t)):
        np.testing.assert_array_equal(a, b)
    assert gait.period == prof.period
    assert gait.start == (pytest.approx(-prof.theta0), 0.0)
    assert gait.reference(0.7) == prof.reference(0.7)


def test_spline_is_c2_periodic_and_interpolates():
    knots = [-0.9, -0.2, 0.6, 1.1, 0.7, 0.1, -0.5, -1.0]
    gait = Gait("spline", "viscoelastic", {"period": 2.0, "knots": knots})
    h = 2.0 / len(knots)
    np.testing.assert_allclose(gait.angle(np.arange(len(knots)) * h), knots, atol=1e-13)
    eps = 1e-9
    for tk in np.arange(len(knots) + 1) * h:  # the knots, and the cycle boundary
        before = np.array(gait.reference(np.array([tk + 2.0 - eps if tk == 0 else tk - eps])))[:, 0]
        after = np.array(gait.reference(np.array([tk + eps])))[:, 0]
        np.testing.assert_allclose(before, after, atol=1e-6)
    t = np.linspace(0.01, 1.99, 4001)
    th, w, acc = gait.reference(t)
    np.testing.assert_allclose(np.gradient(th, t)[1:-1], w[1:-1], atol=2e-5)
    # the third derivative jumps at the knots, where a central difference errs by ~|jump| dt / 4
    np.testing.assert_allclose(np.gradient(w, t)[2:-2], acc[2:-2], atol=3e-2)
    assert np.median(np.abs(np.gradient(w, t) - acc)[2:-2]) < 1e-5


def test_time_scaled_curve():
    for gait in (Gait.default("pdc"), Gait("spline", "pdc", {"period": 1.5, "knots": [0.1, 0.8, -0.3, -0.9, 0.0]})):
        rate = 5.7
        scaled = time_scaled(gait.table, rate)
        ref = Gait.__new__(Gait)
        object.__setattr__(ref, "table", scaled)
        t = np.linspace(0, 2 * gait.period, 777)
        a, w, acc = gait.reference(t)
        b, v, bcc = Gait.reference(ref, t * rate)
        np.testing.assert_allclose(b, a, atol=1e-12)
        np.testing.assert_allclose(v * rate, w, atol=1e-10)
        np.testing.assert_allclose(bcc * rate**2, acc, atol=1e-8)


def test_json_round_trip(tmp_path):
    for gait in (Gait.default("viscoelastic"), Gait.default("series", "spline", knots=6)):
        path = tmp_path / f"{gait.family}.json"
        gait.save(path)
        back = Gait.load(path)
        assert back == gait
        np.testing.assert_array_equal(back.table, gait.table)
        assert json.loads(path.read_text())["period"] == pytest.approx(gait.period)


@pytest.mark.parametrize(
    "d, match",
    [
        ({"family": "wave", "design": "pdc", "parameters": {}}, "family"),
        ({"family": "eq8", "design": "legs", "parameters": {}}, "design"),
        ({"family": "eq8", "design": "pdc", "parameters": {"theta0": 1.0}}, "missing"),
        (
            {"family": "spline", "design": "pdc", "parameters": {"period": 100.0, "knots": [0, 1, 0, -1]}},
            "period = 100",
        ),
        ({"family": "spline", "design": "pdc", "parameters": {"period": 1.0, "knots": [0, 2.0, 0, -1]}}, "knot 1"),
        ({"family": "spline", "design": "pdc", "parameters": {"period": 1.0, "knots": [0, "a", 0, -1]}}, "knot 1"),
        (
            {"family": "spline", "design": "pdc", "parameters": {"period": 1.0, "knots": [0, 1, 0, -1]}, "period": 2.0},
            "disagrees",
        ),
        ({"family": "spline", "design": "pdc", "parameters": {"period": 1.0, "knots": [0, 1]}}, ">= 4"),
        ([1, 2], "object"),
    ],
)
def test_bad_gaits_name_the_value(d, match):
    with pytest.raises(ValueError, match=match):
        Gait.from_dict(d)


def test_eq8_bounds_and_structure_refused():
    x = dict(Gait.default("pdc").parameters)
    with pytest.raises(ValueError, match="P1 = 40"):
        Gait("eq8", "pdc", {**x, "P1": 40.0})
    with pytest.raises(ValueError, match="infeasible"):  # P2 > P1
        Gait("eq8", "pdc", {**x, "P1": 1.0, "P2": 2.0})
    assert set(EQ8_BOUNDS) == set(EQ8_FIELDS)
    for n in EQ8_FIELDS:  # the default profile lies inside the documented bounds
        lo, hi = EQ8_BOUNDS[n]
        assert lo <= x[n] <= hi


def test_holding_torque_closed_forms():
    p = Params.paper()
    th = -math.pi / 3
    assert holding_torque(p, "pdc", th) == pytest.approx(p.m * p.g * p.l * math.sin(math.pi / 3))
    assert holding_torque(p, "viscoelastic", th) == pytest.approx(
        abs(-p.m * p.g * p.l * math.sin(math.pi / 3) + p.k * math.pi / 3)
    )
    assert holding_torque(p, "series", th) == holding_torque(p, "pdc", th)


def test_peak_acceleration_is_the_curves():
    from pd_mujoco.targets.curves import peak_acceleration

    for gait in (
        Gait.default("pdc"),
        Gait.from_profile(Profile(P1=7.0, P2=1.5, P3=1.2, T2=0.05, theta_max=1.1)),
        Gait("spline", "series", {"period": 1.5, "knots": [0.1, 0.8, -0.3, -0.9, 0.0]}),
    ):
        t = np.linspace(0, gait.period, 200001)
        acc = gait.reference(t)[2]
        assert peak_acceleration(gait.table) == pytest.approx(np.max(np.abs(acc)), rel=1e-6)


def test_phase_and_scaling():
    from pd_mujoco.targets.curves import scaled_vector

    prof = Profile(P1=7.0, P2=1.5, P3=1.2, T2=0.05, theta_max=1.1)
    gait = Gait.from_profile(prof, "pdc")
    t = np.random.default_rng(1).uniform(0, 3 * prof.period, 500)
    np.testing.assert_array_equal(gait.phase(t), prof.phase(t))
    assert gait.phase(0.0) == 1
    with pytest.raises(ValueError, match="no phases"):
        Gait("spline", "pdc", {"period": 1.0, "knots": [0, 1, 0, -1]}).phase(0.2)
    slow = Gait.from_vector("eq8", "pdc", scaled_vector("eq8", gait.vector(), time=1.5))
    assert slow.period == pytest.approx(1.5 * gait.period)
    np.testing.assert_allclose(slow.angle(1.5 * t), gait.angle(t), atol=1e-12)
    small = Gait.from_vector("eq8", "pdc", scaled_vector("eq8", gait.vector(), amplitude=0.8))
    np.testing.assert_allclose(small.angle(t), 0.8 * gait.angle(t), atol=1e-12)
