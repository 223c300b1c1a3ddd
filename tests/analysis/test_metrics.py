"""Closed-loop metrics: energy audit, per-cycle bookkeeping, the paper comparison."""

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.analysis.metrics import PAPER_SECTION_V, comparison_table, relative_improvements, run_metrics
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import Profile

PARAMS = Params.paper()
PROFILE = Profile.designed_for(Params.paper())


@pytest.fixture(scope="module")
def metrics():
    return {
        s: run_metrics(run_cycles(RunSetup(PARAMS, cycles=2, system=s), PROFILE), PROFILE)
        for s in ("viscoelastic", "pdc")
    }


@pytest.mark.parametrize("system", ["viscoelastic", "pdc"])
def test_energy_audit_residual_within_1_percent(metrics, system):
    m = metrics[system]
    assert abs(m.energy_audit_residual_J) <= 0.01 * m.total.energy_J


@pytest.mark.parametrize("system", ["viscoelastic", "pdc"])
def test_cycles_add_up_to_the_total(metrics, system):
    m = metrics[system]
    assert m.cycles == 2 and len(m.per_cycle) == 2
    assert sum(c.distance_m for c in m.per_cycle) == pytest.approx(m.total.distance_m, rel=1e-9)
    assert sum(c.energy_J for c in m.per_cycle) == pytest.approx(m.total.energy_J, rel=1e-3)
    assert m.total.max_abs_torque_Nm == pytest.approx(max(c.max_abs_torque_Nm for c in m.per_cycle))
    assert m.total.positive_work_J <= m.total.energy_J
    assert m.total.max_abs_angle_rad == pytest.approx(max(PROFILE.theta0, PROFILE.theta_max), abs=0.01)
    s = m.summary()
    for key in (
        "cycles",
        "distance_m",
        "distance_per_cycle_m",
        "max_abs_torque_Nm",
        "max_abs_angle_rad",
        "energy_J",
        "positive_work_J",
        "tracking_rms_rad_per_s",
        "max_abs_tracking_err_rad",
        "energy_audit_residual_J",
        "engine",
    ):
        assert key in s


def test_energy_positive_work_closed_forms():
    """Energy on a synthetic record with known power: |u theta'| and its positive part."""
    from pd_mujoco.trajectory import Trajectory

    t = np.linspace(0.0, PROFILE.period, 200001)
    w = PROFILE.velocity(t)
    u = np.ones_like(t)  # unit torque: energy = total swing, positive work = the rise
    z = np.zeros_like(t)
    tr = Trajectory(
        t=t,
        theta=PROFILE.angle(t),
        theta_dot=w,
        x=z,
        x_dot=z,
        u=u,
        theta_m=z,
        theta_m_dot=z,
        normal_force=z + 1,
        friction=z,
        stick=np.ones_like(t, bool),
        params=PARAMS,
    )
    m = run_metrics(tr, PROFILE)
    assert m.total.energy_J == pytest.approx(2 * PROFILE.rise, rel=1e-6)
    assert m.total.positive_work_J == pytest.approx(PROFILE.rise, rel=1e-6)
    assert m.total.max_abs_tracking_err_rad == pytest.approx(0.0, abs=1e-12)


def test_a_motor_angle_target_is_measured_at_the_joint():
    """A Target that drives the motor angle (Section IV's excitation): the motor's torque is
    the joint's k theta_m + c theta_m' (theta held at 0 here), its speed theta_m', so over one
    period the net work is the damper's, c h^2 Omega^2 T / 2 = pi c h^2 Omega (closed form),
    and the tracking error is measured on theta_m."""
    from pd_mujoco.targets.excitation import Excitation
    from pd_mujoco.trajectory import Trajectory

    exc = Excitation(h=0.7, omega=1.7)
    target = exc.target(PARAMS)
    t = np.linspace(0.0, target.period, 200001)
    z = np.zeros_like(t)
    tr = Trajectory(
        t=t,
        theta=z,
        theta_dot=z,
        x=z,
        x_dot=z,
        u=z,
        theta_m=target.angle(t),
        theta_m_dot=target.velocity(t),
        normal_force=z + 1,
        friction=z,
        stick=np.ones_like(t, bool),
        params=PARAMS,
    )
    m = run_metrics(tr, target).total
    torque = PARAMS.k * target.angle(t) + PARAMS.c * target.velocity(t)
    assert m.max_abs_torque_Nm == pytest.approx(np.max(np.abs(torque)), rel=1e-12)
    net = m.positive_work_J - (m.energy_J - m.positive_work_J)
    assert net == pytest.approx(np.pi * PARAMS.c * exc.h**2 * exc.frequency(PARAMS), rel=1e-6)
    assert m.max_abs_tracking_err_rad == pytest.approx(0.0, abs=1e-12)
    # the same record against a pendulum-angle target of the same period: the motor is u (zero here)
    from pd_mujoco.targets.gait import Gait

    still = Gait("spline", "viscoelastic", {"period": target.period, "knots": [0.0] * 4})
    m = run_metrics(tr, still).total
    assert m.max_abs_torque_Nm == 0.0 and m.energy_J == 0.0


def test_relative_improvements_reproduce_the_papers_ratios():
    """The paper's 15.88 % and 16.46 % follow from its own table with our formula."""
    pv, pp = PAPER_SECTION_V["viscoelastic"], PAPER_SECTION_V["pdc"]
    imp = relative_improvements(
        {"distance_m": pv["distance_10_cycles_m"], "energy_J": pv["energy_10_cycles_J"], "max_abs_torque_Nm": 1.0},
        {"distance_m": pp["distance_10_cycles_m"], "energy_J": pp["energy_10_cycles_J"], "max_abs_torque_Nm": 1.0},
    )
    assert 100 * imp["progression"] == pytest.approx(15.88, abs=0.005)
    assert 100 * imp["energy"] == pytest.approx(16.46, abs=0.02)


def test_comparison_table_labels_paper_columns(metrics):
    text = comparison_table({s: m.summary() for s, m in metrics.items()})
    assert "paper viscoel." in text and "ours viscoelastic" in text and "ours pdc" in text


def test_bad_cycle_count_refused(metrics):
    tr = run_cycles(RunSetup(PARAMS, cycles=1), PROFILE)
    with pytest.raises(ValueError, match="cycles"):
        run_metrics(tr, PROFILE, 3)


def test_a_ratio_against_a_robot_that_does_not_move_has_no_value():
    """run_cycle.py --engine exact --param l=0.01: the viscoelastic robot's distance is 0, so
    its progression ratio is None (was a ZeroDivisionError); the others are still ratios."""
    from pd_mujoco.analysis.metrics import relative_improvements

    still = {"distance_m": 0.0, "energy_J": 2.0, "max_abs_torque_Nm": 0.5}
    moving = {"distance_m": 0.01, "energy_J": 3.0, "max_abs_torque_Nm": 0.25}
    r = relative_improvements(still, moving)
    assert r["progression"] is None
    assert r["energy"] == pytest.approx(0.5) and r["max_torque"] == pytest.approx(-0.5)
