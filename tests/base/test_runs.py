"""pd_mujoco.runs: a run folder written by save_run reads back as the same records."""

import json

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.params import SYSTEMS
from pd_mujoco.runs import load_run, save_run, trajectory_file
from pd_mujoco.targets.eq8 import Profile


def test_save_then_load_gives_back_the_records_and_the_profile(tmp_path):
    params, profile = Params.paper(), Profile(P3=1.1)
    inputs = lambda t: (0.0, *profile.reference(t)[:2])
    trajs = {
        s: simulate_reference(RunSetup(params.for_system(s), duration=0.2, system=s), inputs=inputs, sample_dt=0.01)
        for s in SYSTEMS
    }
    summary = {"params": params.as_dict(), "profile": {s: profile.to_dict() for s in SYSTEMS}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))  # the command's record: params and profile
    save_run(tmp_path, trajs, {s: profile for s in SYSTEMS})
    loaded, back = load_run(tmp_path)
    assert back == profile
    for s in SYSTEMS:
        assert loaded[s].params == params.for_system(s) and loaded[s].system == s
        for name in ("t", "theta", "theta_dot", "x", "x_dot", "u", "theta_m"):
            np.testing.assert_allclose(
                getattr(loaded[s], name), getattr(trajs[s], name), rtol=0, atol=1e-10
            )  # CSV: 12 significant digits
        header = (tmp_path / trajectory_file(s)).read_text().splitlines()[0]
        assert "theta_d_rad" in header
    (tmp_path / trajectory_file("pdc")).unlink()
    with pytest.raises(ValueError, match="trajectory_pdc.csv"):
        load_run(tmp_path)
    with pytest.raises(ValueError, match="trajectory_series.csv"):  # a label it does not hold
        load_run(tmp_path, ("series",))
    with pytest.raises(ValueError, match="'cart'"):
        load_run(tmp_path, ("cart",))


def test_a_series_gait_run_reads_back_as_it_was_saved(tmp_path):
    """save_run and load_run agree on the labels (RUN_LABELS): the "series" run of a series
    gait, on the viscoelastic model, reads back with its gait."""
    from pd_mujoco.targets.gait import Gait

    params, gait = Params.paper(), Gait.default("series")
    inputs = lambda t: (0.0, *gait.reference(float(t))[:2])  # noqa: E731
    traj = simulate_reference(
        RunSetup(params, duration=0.2, start=(gait.start[0], 0.0, 0.0, 0.0)), inputs=inputs, sample_dt=0.01
    )
    summary = {"params": params.as_dict(), "profile": {"series": gait.to_dict()}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    save_run(tmp_path, {"series": traj}, {"series": gait})
    loaded, back = load_run(tmp_path, ("series",))
    assert back == gait and back.drives == "motor" and list(loaded) == ["series"]
    assert loaded["series"].system == "viscoelastic" and loaded["series"].params == params
    np.testing.assert_allclose(loaded["series"].theta_m, traj.theta_m, rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    "label, system, match",
    [("cart", "viscoelastic", "'cart'"), ("series", "pdc", "viscoelastic"), ("pdc", "viscoelastic", "pdc")],
)
def test_save_run_refuses_a_label_load_run_would_refuse_before_writing(tmp_path, label, system, match):
    params, profile = Params.paper(), Profile(P3=1.1)
    traj = simulate_reference(RunSetup(params.for_system(system), duration=0.05, system=system), sample_dt=0.01)
    with pytest.raises(ValueError, match=match):
        save_run(tmp_path, {label: traj}, {label: profile})
    assert list(tmp_path.iterdir()) == []
