"""The reference ODE against closed forms, its own scaling, symmetry, and its input checks."""

import math

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.exact import (
    NegativeNormalForce,
    dimensionalize,
    simulate_reference,
    simulate_reference_nondimensional,
)
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation

P = Params.paper()
EX = Excitation(1.0, 1.7)


def _inputs(p, ex=EX, sign=1.0):
    def f(t):
        u, th, thd = ex.inputs(t, p)
        return sign * u, sign * th, sign * thd

    return f


def _stick_drive_and_normal(p, theta, theta_dot, t, ex=EX):
    """D and N of a stuck base from Eq. 3 alone (x'' = 0), written out independently."""
    u, th_m, th_m_dot = ex.inputs(t, p)
    th_dd = (u + p.m * p.g * p.l * math.sin(theta) - p.k * (theta - th_m) - p.c * (theta_dot - th_m_dot)) / (
        p.m * p.l**2
    )
    drive = p.m * p.l * (math.cos(theta) * th_dd - math.sin(theta) * theta_dot**2)
    normal = (p.M + p.m) * p.g - p.m * p.l * (math.sin(theta) * th_dd + math.cos(theta) * theta_dot**2)
    return drive, normal


def test_dimensional_and_nondimensional_agree():
    p = P.replace(mu=0.2)  # stick and slip both present
    nd = p.nondimensional()
    periods = 4
    dtau = 5e-3
    big_omega_tau = EX.omega  # frequency in tau

    def nd_inputs(tau):
        return 0.0, -EX.h * math.cos(big_omega_tau * tau), EX.h * big_omega_tau * math.sin(big_omega_tau * tau)

    duration_tau = periods * 2 * math.pi / EX.omega
    ref_nd = simulate_reference_nondimensional(nd, duration_tau, inputs=nd_inputs, sample_dtau=dtau)
    ref = simulate_reference(
        RunSetup(p, duration=duration_tau / nd.omega_n), inputs=_inputs(p), sample_dt=dtau / nd.omega_n
    )
    back = dimensionalize(ref_nd, p)
    assert len(ref) == len(back) and ref.stick.mean() > 0.3 and (~ref.stick).mean() > 0.1
    np.testing.assert_allclose(back.t, ref.t, rtol=1e-12, atol=0)
    for name in ("theta", "theta_dot", "x", "x_dot", "normal_force", "friction"):
        a, b = getattr(ref, name), getattr(back, name)
        scale = np.max(np.abs(a))
        assert np.max(np.abs(a - b)) <= 1e-8 * scale, name
    np.testing.assert_array_equal(ref.stick, back.stick)
    np.testing.assert_allclose(back.switch_times, ref.switch_times, rtol=1e-8)


def test_switch_events_are_located():
    p = P.replace(mu=0.2)
    ref = simulate_reference(RunSetup(p, duration=4 * EX.period(p)), inputs=_inputs(p))
    events = ref.info["events"]
    kinds = {e[1] for e in events}
    assert kinds == {"stop", "break"} and len(ref.switch_times) >= 8
    for t, kind, mode, _s, theta, theta_dot, _x, x_dot in events:
        if kind == "stop":  # slip -> stick (or reversal): the base velocity is zero
            assert mode == "slip" and abs(x_dot) < 1e-9
        else:  # stick -> slip: the drive equals mu N
            drive, normal = _stick_drive_and_normal(p, theta, theta_dot, t)
            assert mode == "stick" and x_dot == 0.0
            assert abs(abs(drive) - p.mu * normal) < 1e-9 * p.mu * normal
    # The record's friction obeys Coulomb: |F| <= mu N, equality while slipping.
    ratio = np.abs(ref.friction) / (p.mu * ref.normal_force)
    assert np.all(ratio[ref.stick] <= 1 + 1e-9)
    np.testing.assert_allclose(ratio[~ref.stick], 1.0, rtol=1e-12)
    assert np.all(ref.x_dot[ref.stick] == 0.0)


def test_slip_from_rest_is_not_stopped_at_its_first_instant():
    """omega = 0.5: a slip ends and the base at once slips the other way, from rest. The stop
    event of the new slip must not fire at its own starting instant (it used to, and the
    run then gave up with 'switching does not settle' at t = 1.15 s)."""
    ex = Excitation(1.0, 0.5)
    ref = simulate_reference(RunSetup(P, duration=2.0), inputs=_inputs(P, ex))
    events = ref.info["events"]
    assert len(events) >= 3
    times = [e[0] for e in events]
    assert all(b > a for a, b in zip(times, times[1:]))  # no zero-length segments
    reversal = [(a, b) for a, b in zip(events, events[1:]) if a[1] == "stop" and b[1] == "stop" and a[3] != b[3]]
    assert reversal, "expected a slip reversing through rest"


def test_mirror_symmetry():
    p = P.replace(mu=0.05)
    d = 3 * EX.period(p)
    a = simulate_reference(RunSetup(p, duration=d, start=(-math.pi / 3, 0.0, 0.01, 0.0)), inputs=_inputs(p))
    b = simulate_reference(RunSetup(p, duration=d, start=(math.pi / 3, 0.0, -0.01, 0.0)), inputs=_inputs(p, sign=-1.0))
    for name in ("theta", "theta_dot", "x", "x_dot", "friction"):
        assert np.max(np.abs(getattr(a, name) + getattr(b, name))) <= 1e-9, name
    np.testing.assert_allclose(a.normal_force, b.normal_force, rtol=1e-9)
    np.testing.assert_array_equal(a.stick, b.stick)


def test_frictionless_centre_of_mass_stays_put():
    """mu = 0: no horizontal force, so (M + m) x - m l sin(theta) is constant."""
    p = P.replace(mu=0.0)
    ref = simulate_reference(RunSetup(p, duration=3.0), inputs=_inputs(p))
    com = (p.M + p.m) * ref.x - p.m * p.l * np.sin(ref.theta)
    assert np.max(np.abs(com - com[0])) < 1e-11
    assert ref.switch_times.size == 0 and not ref.stick.any()
    assert np.ptp(ref.x) > 1e-3


def test_stuck_base_is_a_fixed_pendulum():
    """mu large (the range's top), PDC, no input: the base never moves and the pendulum
    conserves its energy."""
    p = P.replace(mu=2.0)
    ref = simulate_reference(RunSetup(p, duration=3.0, system="pdc", start=(-2.5, 0.0, 0.0, 0.0)))
    assert ref.stick.all() and ref.switch_times.size == 0 and np.all(ref.x == 0)
    energy = 0.5 * p.m * p.l**2 * ref.theta_dot**2 + p.m * p.g * p.l * np.cos(ref.theta)
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * p.m * p.g * p.l
    assert np.ptp(ref.theta) > 1.0


def test_torque_law_equals_the_same_open_loop_torque():
    ex = Excitation(1.0, 1.7, mode="torque")
    p = P.replace(mu=0.2)
    d = 2 * ex.period(p)
    open_loop = simulate_reference(
        RunSetup(p, duration=d, system="pdc", start=(-2.0, 0.0, 0.0, 0.0)), inputs=_inputs(p, ex)
    )
    closed = simulate_reference(
        RunSetup(p, duration=d, system="pdc", start=(-2.0, 0.0, 0.0, 0.0)),
        torque_law=lambda s: float(ex.inputs(s.t, p)[0]),
    )
    np.testing.assert_allclose(closed.u, open_loop.u, atol=1e-12)
    assert np.max(np.abs(closed.theta - open_loop.theta)) < 1e-9
    # A law that reads the mode: extra torque only while stuck changes the run.
    mode_law = simulate_reference(
        RunSetup(p, duration=d, system="pdc", start=(-2.0, 0.0, 0.0, 0.0)),
        inputs=_inputs(p, ex),
        torque_law=lambda s: 0.02 if s.stick else 0.0,
    )
    extra = mode_law.u - np.array([ex.inputs(t, p)[0] for t in mode_law.t])
    np.testing.assert_allclose(extra, np.where(mode_law.stick, 0.02, 0.0), atol=1e-12)
    assert mode_law.stick.any() and np.max(np.abs(mode_law.theta - open_loop.theta)) > 1e-4


@pytest.mark.slow
def test_sampled_inputs_match_callable():
    p = P.replace(mu=0.1)
    d = 1.0
    ts = np.linspace(0, d, 20001)
    vals = np.column_stack(EX.inputs(ts, p))
    a = simulate_reference(RunSetup(p, duration=d), inputs=_inputs(p))
    b = simulate_reference(RunSetup(p, duration=d), inputs=(ts, vals))
    assert np.max(np.abs(a.theta - b.theta)) < 1e-5  # linear interpolation error, h^2 scale
    np.testing.assert_allclose(b.theta_m, np.interp(b.t, ts, vals[:, 1]), atol=1e-15)


@pytest.mark.slow
def test_negative_normal_force_stops_with_the_time():
    ex = Excitation(2.0, 1.7)  # at M = 10 m this swing lifts the base
    with pytest.raises(NegativeNormalForce, match=r"t = [0-9.]+ s") as info:
        simulate_reference(RunSetup(P, duration=10 * ex.period(P)), inputs=_inputs(P, ex))
    assert isinstance(info.value, ValueError)
    t_lift = info.value.time
    before = simulate_reference(RunSetup(P, duration=t_lift - 1e-4), inputs=_inputs(P, ex), sample_dt=1e-5)
    weight = (P.M + P.m) * P.g
    assert 0 < before.normal_force[-1] < 0.02 * weight
    assert before.normal_force.min() == before.normal_force[-1]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(duration=-1.0), "duration"),
        (dict(duration=float("nan")), "duration"),
        (dict(normal_force="hertz"), "normal_force"),
        (dict(system="cart"), "system"),
        (dict(sample_dt=0.0), "sample_dt"),
        (dict(start=(float("inf"), 0.0, 0.0, 0.0)), "start theta"),
        (dict(inputs=(np.linspace(0, 1, 5), np.zeros((4, 3)))), r"shape \(5, 3\)"),
        (dict(inputs=(np.linspace(0, 1, 5), np.array([[0, 0, 0]] * 4 + [[0, np.nan, 0]]))), "non-finite"),
        (dict(inputs=(np.linspace(0, 0.5, 5), np.zeros((5, 3)))), "does not contain"),
        (dict(inputs=(np.array([0, 0.5, 0.4, 1.0]), np.zeros((4, 3)))), "increasing"),
    ],
)
def test_bad_inputs_raise_value_error(kwargs, message):
    args = {"duration": 1.0, **kwargs}
    setup = {k: args.pop(k) for k in ("duration", "normal_force", "system", "start") if k in args}
    with pytest.raises(ValueError, match=message):
        simulate_reference(RunSetup(P, engine="exact", **setup), **args)
