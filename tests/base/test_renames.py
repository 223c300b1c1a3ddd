"""The torque bound's one name (torque_limit_Nm) and one home (the actuator's ctrlrange); the
old names still work for one release with a DeprecationWarning, old files still read."""

import json
from pathlib import Path

import pytest

from pd_mujoco import Params, build_model
from pd_mujoco.control import TrackingLaw
from pd_mujoco.design.problem import GaitProblem
from pd_mujoco.envs import suite
from pd_mujoco.envs.physics import Physics, default_torque_limit
from pd_mujoco.renames import torque_limit_of

P = Params.paper()
ROOT = Path(__file__).resolve().parents[2]


def test_build_model_writes_the_bound_as_the_torque_actuators_ctrlrange():
    model = build_model(P, torque_limit_Nm=0.3)
    i = model.actuator("torque").id
    assert model.actuator_ctrllimited[i] == 1 and model.actuator_ctrlrange[i].tolist() == [-0.3, 0.3]
    assert build_model(P).actuator_ctrllimited[i] == 0
    with pytest.warns(DeprecationWarning, match="torque_limit= is deprecated, use torque_limit_Nm="):
        old = build_model(P, torque_limit=0.3)
    assert old.actuator_ctrlrange[i].tolist() == [-0.3, 0.3]
    with pytest.raises(TypeError, match="give torque_limit_Nm= only"):
        build_model(P, torque_limit_Nm=0.3, torque_limit=0.3)


@pytest.mark.parametrize("bad", [True, 0.0, -1.0, float("nan"), "1"])
def test_a_bound_that_is_not_a_positive_number_is_refused_everywhere(bad):
    for make in (
        lambda: TrackingLaw(P, torque_limit_Nm=bad),
        lambda: build_model(P, torque_limit_Nm=bad),
        lambda: GaitProblem(P, "pdc", torque_limit_Nm=bad),
        lambda: suite.Locomote(torque_limit_Nm=bad),
    ):
        with pytest.raises(ValueError, match=r"^torque_limit_Nm must be"):
            make()


def test_old_keywords_and_attributes_still_work_with_a_warning():
    with pytest.warns(DeprecationWarning, match="torque_limit= is deprecated"):
        assert TrackingLaw(P, torque_limit=0.2).torque_limit_Nm == 0.2
    with pytest.warns(DeprecationWarning, match="max_torque_Nm= is deprecated"):
        problem = GaitProblem(P, "pdc", max_torque_Nm=0.45)
    assert problem == GaitProblem(P, "pdc", torque_limit_Nm=0.45)
    with pytest.warns(DeprecationWarning, match="max_torque_Nm is deprecated"):
        assert problem.max_torque_Nm == 0.45
    with pytest.warns(DeprecationWarning):
        assert suite.Locomote(torque_limit=0.1)._limit == 0.1


def test_files_written_before_the_rename_are_still_read():
    assert torque_limit_of({"torque_limit_Nm": 0.4}) == torque_limit_of({"max_torque_Nm": 0.4}) == 0.4
    assert torque_limit_of({}, None) is None
    with pytest.raises(KeyError, match="torque_limit_Nm"):
        torque_limit_of({})
    old = json.loads((ROOT / "docs" / "runs" / "gait_study" / "summary.json").read_text())  # written before
    bounds = [torque_limit_of(c) for c in old["comparison"]]
    assert bounds == old["settings"]["bounds_Nm"]


def test_the_suite_reads_its_action_bounds_from_the_models_ctrlrange():
    env = suite.load("locomote", task_kwargs={"random": 0, "torque_limit_Nm": 0.25})
    torque = env.physics.model.name2id("torque", "actuator")
    assert env.physics.model.actuator_ctrlrange[torque].tolist() == [-0.25, 0.25]  # built so, before any reset
    assert env.action_spec().maximum.tolist() == [0.25]
    default = suite.load("locomote", task_kwargs={"random": 0})
    assert default.action_spec().maximum[0] == default_torque_limit(P) == pytest.approx(5 * P.m * P.g * P.l)
    bare = Physics.from_model(Physics.from_params(P).model)  # a model with a range: read as it is
    assert suite.Locomote().action_range(bare) == (-default_torque_limit(P), default_torque_limit(P))


def test_the_old_flag_names_still_work_with_a_warning_line(tmp_path, capsys):
    from pd_mujoco.cli import bifurcation, optimize_gait

    assert optimize_gait.main(["--max-torque", "-1", "--out", str(tmp_path / "o")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert warning == "optimize_gait.py: warning: --max-torque is deprecated; use --torque-limit"
    assert error.startswith("optimize_gait.py: error: --torque-limit = -1.0")
    assert bifurcation.main(["--workers", "0", "--out", str(tmp_path / "b")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert "--workers is deprecated here (it sets threads, not processes); use --threads" in warning
    assert error == "bifurcation.py: error: --threads must be an integer >= 1, got 0"
    assert not list(tmp_path.iterdir())
