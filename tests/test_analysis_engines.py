"""The MuJoCo rollout engine and the compiled reference kernel agree on small sweeps, in h
and in omega, under both readings of the excitation (SPEC Eq. 5 / Eq. 7)."""

import numpy as np
import pytest

from pd_mujoco.analysis import orbit_diagram
from pd_mujoco.analysis.classify import DEFAULT_DRIFT_TOL


@pytest.mark.parametrize("param, values, excitation_mode", [
    ("h", [0.4, 0.8, 1.2], "motor_angle"),
    ("omega", [0.6, 1.2, 2.4], "motor_angle"),
    ("h", [0.4, 1.0, 1.8], "torque"),
    ("omega", [0.8, 1.6, 2.6], "torque"),
])
def test_engines_agree_on_period_and_progression(param, values, excitation_mode):
    # the paper's parameters; the value not swept stays at h = 1 or omega = 1.7
    kw = dict(n_transient=20, n_periods=8, workers=2, excitation_mode=excitation_mode)
    ref = orbit_diagram(param, values, engine="reference", **kw)
    muj = orbit_diagram(param, values, engine="mujoco", **kw)
    assert [c["class"] for c in ref.classes] == [c["class"] for c in muj.classes]
    assert ref.periods == muj.periods
    # 2 % of the progression's range over the sweep (floored at the drift tolerance: below
    # it a run counts as oscillating in place)
    span = max(np.ptp(ref.progression), DEFAULT_DRIFT_TOL)
    assert np.all(np.abs(ref.progression - muj.progression) <= 0.02 * span)
    np.testing.assert_allclose(muj.sections[:, -1, 0], ref.sections[:, -1, 0], atol=0.01)


def test_engines_agree_on_the_largest_lyapunov_exponent():
    kw = dict(n_transient=30, n_periods=30, lyapunov=True, workers=2)
    values = [0.5, 1.0]
    ref = orbit_diagram("h", values, engine="reference", **kw)
    muj = orbit_diagram("h", values, engine="mujoco", **kw)
    assert np.all(ref.lyapunov < 0)  # stable period-one orbits
    np.testing.assert_allclose(muj.lyapunov, ref.lyapunov, rtol=0.1)
