"""The MuJoCo rollout engine and the compiled reference kernel agree on small sweeps, in h
and in omega, under both readings of the excitation (SPEC Eq. 5 / Eq. 7), and on where the
base leaves the floor; the MuJoCo engine's Benettin exponent matches MuJoCo's own Floquet
multiplier."""

import math

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from pd_mujoco.analysis import make_case, orbit_diagram
from pd_mujoco.analysis.classify import DEFAULT_DRIFT_TOL
from pd_mujoco.analysis.crossval import CREEP_BOUND_L
from pd_mujoco.engines.mujoco import rollouts as E
from pd_mujoco.engines.mujoco.model import Robot, build_model
from pd_mujoco.engines.mujoco.run import step_times


@pytest.mark.parametrize(
    "param, values, excitation_mode",
    [
        ("h", [0.4, 0.8, 1.2], "motor_angle"),
        ("omega", [0.6, 1.2, 2.4], "motor_angle"),
        ("h", [0.4, 1.0, 1.8], "torque"),
        ("omega", [0.8, 1.6, 2.6], "torque"),
    ],
)
@pytest.mark.slow
def test_engines_agree_on_period_and_progression(param, values, excitation_mode):
    # the paper's parameters; the value not swept stays at h = 1 or omega = 1.7; 50 periods
    # settle every orbit
    kw = dict(n_transient=50, n_periods=8, workers=2, excitation_mode=excitation_mode)
    ref = orbit_diagram(param, values, engine="kernel", **kw)
    muj = orbit_diagram(param, values, engine="mujoco", **kw)
    assert [c["class"] for c in ref.classes] == [c["class"] for c in muj.classes]
    assert ref.periods == muj.periods
    # 2 % of the progression's range over the sweep (floored at the drift tolerance: below
    # it a run counts as oscillating in place), or the default contact's creep: on slip
    # orbits that the exact model holds in place MuJoCo's friction breaks the mirror
    # symmetry, by up to CREEP_BOUND_L per period (models/README.md, the known limit)
    span = max(np.ptp(ref.progression), DEFAULT_DRIFT_TOL)
    assert np.all(np.abs(ref.progression - muj.progression) <= max(0.02 * span, CREEP_BOUND_L))
    np.testing.assert_allclose(muj.sections[:, -1, 0], ref.sections[:, -1, 0], atol=0.01)


@pytest.mark.slow
def test_engines_agree_where_the_base_leaves_the_floor():
    """The exact model's N first reaches zero between h = 1.42 and 1.44 (omega = 1.7); MuJoCo's
    contact then carries nothing at some step. Both engines mark the same values."""
    values = [1.40, 1.42, 1.44, 1.46]
    kw = dict(n_transient=30, n_periods=4, workers=2)
    ref = orbit_diagram("h", values, engine="kernel", **kw)
    muj = orbit_diagram("h", values, engine="mujoco", **kw)
    classes = [c["class"] for c in ref.classes]
    assert classes == ["periodic", "periodic", "left-floor", "left-floor"]
    assert [c["class"] for c in muj.classes] == classes


def _mujoco_floquet_exponent(h: float) -> float:
    """log|largest multiplier| / T [1/tau] of MuJoCo's own period map at (h, omega = 1.7):
    finite differences over (theta, z, theta', z', x') about the settled orbit."""
    case = make_case({"h": h})
    p = case.physical
    model = build_model(case.params, case.system)
    T = case.excitation.period(p)
    n = E.mujoco_steps_per_period(T, model.opt.timestep)
    model.opt.timestep = T / n  # as the engine does: whole steps per period
    data = mujoco.MjData(model)
    ctrl = case.excitation.controls(step_times(0, n, T / n), p)

    def period_map(states):
        out, _ = mujoco.rollout.rollout(model, data, states, np.repeat(ctrl[None], len(states), 0))
        return out[:, -1, :]

    settle = 200  # periods, in one rollout
    out, _ = mujoco.rollout.rollout(
        model, data, E.initial_state(model, -math.pi / 3)[None], np.tile(ctrl, (settle, 1))[None]
    )
    state = out[:, -1, :].copy()
    state[0, 0] = 0.0  # time: the forcing repeats every period
    idx = [1 + Robot.QPOS_THETA, 1 + Robot.QPOS_Z, 4 + Robot.QVEL_THETA, 4 + Robot.QVEL_Z, 4 + Robot.QVEL_X]
    eps = 1e-7
    pushed = []
    for a in idx:
        for sign in (1, -1):
            y = state[0].copy()
            y[a] += sign * eps
            pushed.append(y)
    out = period_map(np.array(pushed))
    jac = np.column_stack([(out[2 * j, idx] - out[2 * j + 1, idx]) / (2 * eps) for j in range(len(idx))])
    return math.log(max(abs(np.linalg.eigvals(jac)))) / (T * p.omega_n)


@pytest.mark.slow
def test_mujoco_engine_exponent_equals_its_floquet_multiplier():
    """The MuJoCo engine's Benettin exponent against the known answer for MuJoCo's own
    dynamics (150 periods leave a few per cent of start-up bias). At the 0.5 ms step the
    overdamped contact's leading multiplier at h = 0.5 moved with the step count per period
    (0.613 at 1293 steps, 0.722 at 1294); at 0.25 ms it was 0.684, the exact model's 0.686."""
    muj = orbit_diagram("h", [0.5], engine="mujoco", n_transient=30, n_periods=150, lyapunov=True, workers=2)
    floquet = _mujoco_floquet_exponent(0.5)
    assert floquet < 0  # a stable period-one orbit
    assert muj.lyapunov[0] == pytest.approx(floquet, rel=0.1)
