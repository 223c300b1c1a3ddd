"""Energy audit: closed forms on synthetic records, and the balance on both engines' runs."""

import math

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.analysis.energy import energy_audit
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.trajectory import Trajectory

P = Params.paper()


def _gross_work(a):
    """Scale of the actuators' work: net, or gross torque work where the net nearly cancels."""
    return max(abs(a.actuator_work_J), a.absolute_work_J)


def test_synthetic_record_closed_forms():
    """theta = w t, constant u and theta_m' : every integral is exact for the trapezoid rule."""
    t = np.linspace(0.0, 2.0, 401)
    w, u0, r = 0.7, 0.05, 0.3
    n = t.size
    traj = Trajectory(
        t=t,
        theta=w * t,
        theta_dot=np.full(n, w),
        x=np.zeros(n),
        x_dot=np.zeros(n),
        u=np.full(n, u0),
        theta_m=r * t,
        theta_m_dot=np.full(n, r),
        normal_force=np.ones(n),
        friction=np.zeros(n),
        stick=np.ones(n, bool),
        params=P,
    )
    a = energy_audit(traj)
    T = t[-1]
    assert a.work_torque_J == pytest.approx(u0 * w * T, rel=1e-12)
    assert a.absolute_work_J == pytest.approx(u0 * w * T, rel=1e-12)
    # motor torque on the joint k (theta_m - theta) + c (theta_m' - theta'), times theta_m'
    exact_motor = P.k * (r - w) * r * T**2 / 2 + P.c * (r - w) * r * T
    assert a.work_motor_J == pytest.approx(exact_motor, rel=1e-9)
    assert a.damper_dissipation_J == pytest.approx(P.c * (w - r) ** 2 * T, rel=1e-12)
    assert a.spring_change_J == pytest.approx(0.5 * P.k * ((w - r) * T) ** 2, rel=1e-12)
    assert a.gravity_change_J == pytest.approx(P.m * P.g * P.l * (math.cos(w * T) - 1), rel=1e-12)
    assert a.kinetic_change_J == pytest.approx(0.0, abs=1e-15)


def test_reference_balance_closes():
    ex = Excitation(1.0, 1.7)
    p = P.replace(mu=0.2)
    ref = simulate_reference(RunSetup(p, duration=10 * ex.period(p)), inputs=lambda t: ex.inputs(t, p))
    a = energy_audit(ref)
    assert a.work_torque_J == 0 and a.work_motor_J > 0
    assert a.damper_dissipation_J > 0 and a.friction_dissipation_J > 0
    assert abs(a.residual_J) < 1e-6 * _gross_work(a)


def test_reference_balance_closes_for_pdc_torque():
    ex = Excitation(1.0, 1.7, mode="torque")
    ref = simulate_reference(
        RunSetup(P, duration=10 * ex.period(P), system="pdc", start=(-2.0, 0.0, 0.0, 0.0)),
        inputs=lambda t: ex.inputs(t, P),
    )
    a = energy_audit(ref)
    assert a.work_motor_J == 0 and a.damper_dissipation_J == 0 and a.spring_change_J == 0
    assert a.positive_work_J >= a.work_torque_J and a.absolute_work_J >= a.positive_work_J > 0
    assert abs(a.residual_J) < 1e-6 * _gross_work(a)


@pytest.mark.parametrize("system, mode", [("viscoelastic", "motor_angle"), ("pdc", "torque")])
def test_mujoco_balance_within_one_percent(system, mode):
    ex = Excitation(1.0, 1.7, mode=mode)
    traj = simulate_mujoco(
        RunSetup(P, duration=10 * ex.period(P), system=system, start=(-2.0, 0.0, 0.0, 0.0)),
        inputs=lambda t: ex.inputs(t, P),
    )
    a = energy_audit(traj)
    assert a.friction_dissipation_J > 0
    assert abs(a.residual_J) < 0.01 * _gross_work(a)


def test_too_short_record_is_refused():
    ref = simulate_reference(RunSetup(P, duration=0.0))
    with pytest.raises(ValueError, match="two samples"):
        energy_audit(ref)
