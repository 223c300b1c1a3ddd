"""The co-design study (pd_mujoco.studies.codesign, scripts/codesign.py): bad flags refused
in one line before any work, the saved run's record read back and paged, and the shipped
co-designed optimum at 0.45 N m replayed in MuJoCo from rest with its start-up: distance
per settled cycle within 1 % of the evaluator, peak motor torque within 1.005 x the bound."""

import json
import math
from pathlib import Path

import pytest

from pd_mujoco.cli.codesign import main
from pd_mujoco.design.gait_eval import evaluate
from pd_mujoco.design.mujoco_check import check_setup, mujoco_check
from pd_mujoco.design.problem import OPT_MAX_CYCLES, TORQUE_SLACK
from pd_mujoco.motor import Motor
from pd_mujoco.params import Params
from pd_mujoco.studies.codesign import MUJOCO_TOLERANCE, CodesignStudy
from pd_mujoco.studies.record import load
from pd_mujoco.studies.report import build_pages
from pd_mujoco.targets.gait import Gait

RUN = Path(__file__).resolve().parents[2] / "docs" / "runs" / "codesign"
saved = pytest.mark.skipif(not (RUN / "summary.json").is_file(), reason="no saved codesign run")


def _status(argv: list[str]) -> int:
    """The exit status of the command (argparse's refusals exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as e:
        return int(e.code or 0)


@pytest.mark.parametrize(
    "flags, match",
    [
        (["--grid", "1"], "--grid"),
        (["--budget", "3"], "--budget"),
        (["--span", "0.5"], "span"),
        (["--torque-limit", "-0.2"], "--torque-limit"),
        (["--mass-factors", "0"], "--mass-factors"),
        (["--map-seconds", "0"], "--map-seconds"),
        (["--designs", "pdc"], "--designs"),
        (["--resume"], "--resume"),
        (["--workers", "999"], "--workers"),
    ],
)
def test_bad_flags_are_refused_in_one_line(flags, match, tmp_path, capsys):
    out = tmp_path / "run"
    assert _status(["--out", str(out), *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    assert not out.exists()


def test_an_existing_folder_is_refused_without_force(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "mine.txt").write_text("keep")
    assert _status(["--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err, err
    assert (tmp_path / "run" / "mine.txt").read_text() == "keep"


@saved
def test_saved_run_reads_back_and_pages(tmp_path):
    run = load(RUN)
    assert isinstance(run.record, CodesignStudy)
    d = json.loads((RUN / "summary.json").read_text())
    assert json.loads(json.dumps(run.record.to_dict(), allow_nan=False)) == d
    page = build_pages([RUN], tmp_path)[0].read_text()
    assert "Co-designed joints" in page and "map.png" in page
    # the co-designed speed is at least the paper's joint's (the co-design starts there)
    for a in run.record.answers:
        if a["tag"] == "" and a.get("speed_m_per_s") is not None and a.get("paper_joint_start_speed_m_per_s"):
            assert a["speed_m_per_s"] >= a["paper_joint_start_speed_m_per_s"]


def _shipped(design: str, bound: float = 0.45) -> tuple[Gait, Params, dict]:
    path = RUN / f"gait_{design}_{bound:.4g}Nm_codesigned.json"
    d = json.loads(path.read_text())
    return Gait.load(path), Params(**d["joint"]["params"]), d


@saved
@pytest.mark.slow
@pytest.mark.parametrize("design", ["viscoelastic", "series"])
def test_shipped_optimum_replays_in_mujoco(design):
    gait, params, d = _shipped(design)
    assert math.isclose(params.k, d["joint"]["k"]) and math.isclose(params.c, d["joint"]["c"])
    bound = d["joint"]["torque_limit_Nm"]
    result = evaluate(gait, params, motor=Motor(), max_cycles=OPT_MAX_CYCLES)
    check = mujoco_check(gait, result, check_setup(gait, params, bound, Motor()), gait.startup_of(d))
    assert abs(check.rel_err_distance) <= MUJOCO_TOLERANCE, check.rel_err_distance
    assert check.saturated.peak_torque_Nm <= TORQUE_SLACK * bound, check.saturated.peak_torque_Nm
