"""`--contact` (or `contact=`) reaches every door that runs MuJoCo: run_cycle, render_video,
crossval, bifurcation, the gait study's MuJoCo check (optimize_gait), atlas check, the
dm_control suite and the Gymnasium env. Each door's run takes the settings it is given (a
coarser timestep shows in the record's rows or the model's opt.timestep), and a bad one is
refused with one line naming it. Also: the MuJoCo check builds its model once, and the run
functions take the setup record with at most 6 parameters beside it."""

import csv
import inspect
import json
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.model import ContactSettings

P = Params.paper()
ROOT = Path(__file__).resolve().parents[2]
#: A coarser step than the default's 0.5 ms (its normal row's time constant at 2 steps).
COARSE = ("--contact", "timestep=0.001", "--contact", "solref_timeconst=0.002")
COARSE_SETTINGS = ContactSettings(timestep=0.001, solref_timeconst=0.002)
BAD = ("--contact", "timestep=fast")
BAD_LINE = "--contact 'timestep=fast': 'fast' is not a float"


class _Reached(Exception):
    """Raised by a spy once the door has handed the settings on (the rest is not run)."""


def _refused(main, argv, capsys, prog):
    assert main(list(argv)) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == f"{prog}: error: {BAD_LINE}"


def _steps(t) -> set:
    return set(np.round(np.diff(t), 12))


def test_run_cycle_takes_contact(tmp_path, capsys):
    from pd_mujoco.cli import run_cycle

    out = tmp_path / "coarse"
    assert run_cycle.main(["--cycles", "1", "--system", "pdc", "--quiet", "--out", str(out), *COARSE]) == 0
    with (out / "trajectory_pdc.csv").open() as f:
        t = [float(row["t_s"]) for row in csv.DictReader(f)]
    assert _steps(t) == {0.001}  # the default's rows are 0.5 ms apart
    _refused(run_cycle.main, ["--out", str(tmp_path / "bad"), *BAD], capsys, "run_cycle.py")
    assert not (tmp_path / "bad").exists()


def test_render_video_takes_contact_for_a_fresh_run(tmp_path, monkeypatch, capsys):
    from pd_mujoco.cli import render_video

    seen = {}

    def write(trajectories, path, **kw):
        seen.update({s: _steps(tr.t) for s, tr in trajectories.items()})
        raise _Reached

    monkeypatch.setattr(render_video.video, "write_run_video", write)
    with pytest.raises(_Reached):
        render_video.main.__wrapped__(["--cycles", "1", "--out", str(tmp_path / "v.mp4"), *COARSE])
    assert seen == {"viscoelastic": {0.001}, "pdc": {0.001}}
    _refused(render_video.main, ["--cycles", "1", "--out", str(tmp_path / "b.mp4"), *BAD], capsys, "render_video.py")
    assert render_video.main(["--run", str(tmp_path), "--out", str(tmp_path / "r.mp4"), *COARSE]) == 2
    assert "--contact sets the contact of a fresh run (--cycles)" in capsys.readouterr().err


def test_crossval_takes_contact(tmp_path, monkeypatch, capsys):
    from pd_mujoco.analysis import crossval
    from pd_mujoco.cli import crossval as cli

    def run_scenario(scenario, periods, contact, model):
        assert contact == COARSE_SETTINGS and model.opt.timestep == 0.001
        raise _Reached

    monkeypatch.setattr(crossval, "run_scenario", run_scenario)
    with pytest.raises(_Reached):
        cli.main.__wrapped__(["--out", str(tmp_path / "c"), "--periods", "1", *COARSE])
    _refused(cli.main, ["--out", str(tmp_path / "bad"), *BAD], capsys, "crossval.py")


def test_bifurcation_takes_contact(tmp_path, capsys):
    from pd_mujoco.cli import bifurcation

    out = tmp_path / "b"
    sweep = ["--param", "h", "--start", "0.5", "--stop", "0.5", "--num", "1", "--transient", "2", "--periods", "2"]
    assert bifurcation.main(["--engine", "mujoco", *COARSE, *sweep, "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["settings"]["contact"]["timestep"] == 0.001
    _refused(
        bifurcation.main, ["--engine", "mujoco", *BAD, *sweep, "--out", str(tmp_path / "x")], capsys, "bifurcation.py"
    )


def test_the_gait_studys_mujoco_check_takes_contact(tmp_path, monkeypatch, capsys):
    from pd_mujoco.cli import optimize_gait

    def run_study(*args, contact=None, **kw):
        assert contact == COARSE_SETTINGS
        raise _Reached

    monkeypatch.setattr(optimize_gait, "run_study", run_study)
    argv = ["--design", "pdc", "--torque-limit", "0.45", "--budget", "100", "--workers", "1", "--quiet"]
    with pytest.raises(_Reached):
        optimize_gait.main.__wrapped__([*argv, "--out", str(tmp_path / "s"), *COARSE])
    _refused(optimize_gait.main, [*argv, "--out", str(tmp_path / "bad"), *BAD], capsys, "optimize_gait.py")


def test_the_mujoco_check_runs_on_the_setups_contact_and_builds_its_model_once(monkeypatch):
    """The check of a tracked gait runs twice (saturated, and unsaturated on the same model
    with the limit lifted), from one `build_model` call, at the contact's timestep."""
    import pd_mujoco.engines.setup as setup_module
    from pd_mujoco.design.gait_eval import evaluate
    from pd_mujoco.design.mujoco_check import check_setup, mujoco_check
    from pd_mujoco.targets.gait import Gait

    gait = Gait.load(ROOT / "gaits" / "gait_pdc_0.45Nm_settled.json")
    result = evaluate(gait, P)
    builds = []
    real = setup_module.build_model
    monkeypatch.setattr(setup_module, "build_model", lambda *a, **k: builds.append(k) or real(*a, **k))
    check = mujoco_check(gait, result, check_setup(gait, P, 0.45, contact=COARSE_SETTINGS, from_rest_cycles=1))
    assert len(builds) == 1 and builds[0]["contact"] == COARSE_SETTINGS
    assert _steps(check.saturated.trajectory.t) == {0.001}
    assert check.unsaturated is not None  # the second run happened, on the same model


def test_atlas_check_takes_contact(monkeypatch, capsys):
    from pd_mujoco.cli import atlas

    def engine_check(point, *, contact=None, **kw):
        assert contact == COARSE_SETTINGS
        raise _Reached

    monkeypatch.setattr(atlas, "engine_check", engine_check)
    with pytest.raises(_Reached):
        atlas.main.__wrapped__(["check", "--at", "h=1.0", "--engines", "mujoco", *COARSE])
    _refused(atlas.main, ["check", "--engines", "mujoco", *BAD], capsys, "atlas.py")
    assert atlas.main(["check", "--engines", "kernel", *COARSE]) == 2
    assert "--engines has no mujoco" in capsys.readouterr().err


def test_atlas_engine_check_hands_the_contact_to_the_mujoco_engine(monkeypatch):
    from pd_mujoco.atlas import compute

    seen = []
    monkeypatch.setattr(compute, "block_advance", lambda cases, engine, **kw: seen.append(kw["contact"]) or _stop())
    with pytest.raises(_Reached):
        compute.engine_check({"h": 1.0}, engines=("mujoco",), contact=COARSE_SETTINGS)
    assert seen == [COARSE_SETTINGS]


def _stop():
    raise _Reached


def test_the_suite_takes_contact():
    from pd_mujoco.envs import suite

    env = suite.load("locomote", contact=COARSE_SETTINGS, task_kwargs={"random": 0})
    assert env.physics.model.opt.timestep == 0.001
    assert suite.load("locomote", task_kwargs={"random": 0}).physics.model.opt.timestep == 0.0005
    with pytest.raises(ValueError, match="^contact must be a ContactSettings, got str$"):
        suite.load("locomote", contact="timestep=0.001")


def test_the_gymnasium_ids_take_contact():
    gymnasium = pytest.importorskip("gymnasium")
    import pd_mujoco  # noqa: F401 (registers the ids)

    env = gymnasium.make("pd_mujoco/Locomote-v0", contact=COARSE_SETTINGS)
    try:
        assert env.unwrapped.dm_env.physics.model.opt.timestep == 0.001
    finally:
        env.close()
    with pytest.raises(ValueError, match="^contact must be a ContactSettings, got str$"):
        gymnasium.make("pd_mujoco/Locomote-v0", contact="timestep=0.001")


def test_the_run_functions_take_the_setup_and_at_most_six_more_parameters():
    from pd_mujoco.control import TrackingLaw, run_cycles
    from pd_mujoco.design import mujoco_check
    from pd_mujoco.engines.exact import simulate_reference
    from pd_mujoco.engines.mujoco.run import simulate_mujoco

    functions = [run_cycles, simulate_mujoco, simulate_reference, TrackingLaw.__init__, mujoco_check.mujoco_check]
    functions += [mujoco_check.check_setup, mujoco_check._motor_torque, mujoco_check._distances]
    functions += [mujoco_check.MujocoCheck, mujoco_check.CheckRun, mujoco_check.Claimed]  # the records it builds
    for fn in functions:
        names = [n for n in inspect.signature(fn).parameters if n not in ("self", "setup")]
        assert len(names) <= 6, (fn.__qualname__, names)
    for fn in (run_cycles, simulate_mujoco, simulate_reference, mujoco_check.mujoco_check):
        assert "setup" in inspect.signature(fn).parameters, fn.__qualname__
