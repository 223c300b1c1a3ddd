"""pd_mujoco.runs: a run folder written by save_run reads back as the same records."""

import json

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.params import SYSTEMS
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.runs import load_run, save_run, trajectory_file


def test_save_then_load_gives_back_the_records_and_the_profile(tmp_path):
    params, profile = Params.paper(), Profile(P3=1.1)
    inputs = lambda t: (0.0, *profile.reference(t)[:2])
    trajs = {s: simulate_reference(params.for_system(s), 0.2, system=s, inputs=inputs, sample_dt=0.01)
             for s in SYSTEMS}
    summary = {"params": params.as_dict(), "profile": {s: profile.to_dict() for s in SYSTEMS}}
    save_run(tmp_path, summary, trajs, {s: profile for s in SYSTEMS})
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    loaded, back = load_run(tmp_path)
    assert back == profile
    for s in SYSTEMS:
        assert loaded[s].params == params.for_system(s) and loaded[s].system == s
        for name in ("t", "theta", "theta_dot", "x", "x_dot", "u", "theta_m"):
            np.testing.assert_allclose(getattr(loaded[s], name), getattr(trajs[s], name), rtol=0, atol=1e-10)  # CSV: 12 significant digits
        header = (tmp_path / trajectory_file(s)).read_text().splitlines()[0]
        assert "theta_d_rad" in header
    (tmp_path / trajectory_file("pdc")).unlink()
    with pytest.raises(ValueError, match="trajectory_pdc.csv"):
        load_run(tmp_path)
    with pytest.raises(ValueError, match="'series'"):
        load_run(tmp_path, ("series",))
