"""The MuJoCo rollout engine and the compiled reference kernel agree on a small sweep."""

import numpy as np

from pd_mujoco.analysis import orbit_diagram
from pd_mujoco.analysis.classify import DEFAULT_DRIFT_TOL


def test_engines_agree_on_period_and_progression():
    kw = dict(n_transient=20, n_periods=8, workers=2)  # the paper's parameters, omega = 1.7
    values = [0.4, 0.8, 1.2]
    ref = orbit_diagram("h", values, engine="reference", **kw)
    muj = orbit_diagram("h", values, engine="mujoco", **kw)
    assert [c["class"] for c in ref.classes] == [c["class"] for c in muj.classes]
    assert ref.periods == muj.periods
    # 2 % of the progression's range over the sweep (floored at the drift tolerance: below
    # it a run counts as oscillating in place)
    span = max(np.ptp(ref.progression), DEFAULT_DRIFT_TOL)
    assert np.all(np.abs(ref.progression - muj.progression) <= 0.02 * span)
    np.testing.assert_allclose(muj.sections[:, -1, 0], ref.sections[:, -1, 0], atol=0.01)
