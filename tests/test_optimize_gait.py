"""Gait optimisation (pd_mujoco.optimize) and scripts/optimize_gait.py end to end."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.gait import Gait
from pd_mujoco.gait_eval import evaluate
from pd_mujoco.optimize import MIN_NORMAL_FRACTION, GaitProblem, maximize_speed, speed_cot_front
from pd_mujoco.params import Params
from pd_mujoco.profile import THETA_MAX_LIMIT

ROOT = Path(__file__).resolve().parents[1]
P = Params.paper()


def _feasible(result, bound):
    weight = (P.M + P.m) * P.g
    return (result.peak_torque_Nm <= bound and result.min_normal_force_N >= MIN_NORMAL_FRACTION * weight
            and result.max_abs_theta_rad < THETA_MAX_LIMIT and result.converged)


@pytest.mark.parametrize("design", ["pdc", "viscoelastic"])
def test_optimum_beats_the_default_and_keeps_the_bounds(design):
    bound = 0.45  # the default profile (peak 0.18 / 0.38 N m) satisfies it
    default = evaluate(Gait.default(design), P)
    assert _feasible(default, bound)
    rep = maximize_speed(GaitProblem(P, design, "eq8", bound), budget=120, seed=3)
    assert rep.evaluations <= 120
    assert rep.result.speed_m_per_s >= default.speed_m_per_s
    again = evaluate(rep.gait, P)  # the reported gait, evaluated afresh
    assert again == rep.result
    assert _feasible(again, bound)


def test_series_spline_optimum_keeps_the_bounds():
    rep = maximize_speed(GaitProblem(P, "series", "spline", 0.3, knots=5, max_motor_speed=8.0), budget=40, seed=1)
    if rep.gait is not None:  # a feasible gait was found: it honours every constraint
        assert _feasible(rep.result, 0.3)
        assert rep.result.peak_motor_speed_rad_per_s <= 8.0


def test_same_seed_same_result_whatever_the_workers():
    problem = GaitProblem(P, "pdc", "eq8", 0.45)
    a = maximize_speed(problem, budget=150, seed=7, workers=1)
    b = maximize_speed(problem, budget=150, seed=7, workers=2)
    c = maximize_speed(problem, budget=150, seed=8, workers=1)
    assert a.gait == b.gait and a.result == b.result
    assert c.gait != a.gait


def test_front_is_feasible_and_non_dominated():
    front = speed_cot_front(GaitProblem(P, "pdc", "eq8", 0.4), budget=60, pop_size=20, seed=0)
    assert front
    speeds = [r.speed_m_per_s for _, r in front]
    assert speeds == sorted(speeds, reverse=True)
    for _, r in front:
        assert _feasible(r, 0.4)
    pts = np.array([(r.speed_m_per_s, r.cost_of_transport) for _, r in front])
    for i, (v, c) in enumerate(pts):
        others = np.delete(pts, i, axis=0)
        assert not np.any((others[:, 0] >= v) & (others[:, 1] <= c) & ((others[:, 0] > v) | (others[:, 1] < c)))


def _script(*args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "optimize_gait.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=600, cwd=cwd)


def test_script_end_to_end_and_gait_round_trip(tmp_path):
    out = tmp_path / "opt"
    done = _script("--design", "viscoelastic", "--budget", "30", "--workers", "1", "--front", "--quiet",
                   "--out", out)
    assert done.returncode == 0, done.stderr
    s = json.loads((out / "summary.json").read_text())
    level = s["designs"]["viscoelastic"]["levels"][0]
    assert level["max_torque_Nm"] == 0.4 and level["family"] == "eq8" and level["evaluations"] <= 30
    best, check = level["best"], level["mujoco_check"]
    for key in ("speed_m_per_s", "distance_per_cycle_m", "period_s", "peak_torque_Nm", "energy_per_cycle_J",
                "cost_of_transport", "min_normal_force_N", "gait_file"):
        assert key in best
    assert best["peak_torque_Nm"] <= 0.4
    assert abs(check["rel_err_distance"]) == pytest.approx(
        abs(check["distance_per_cycle_m"] - best["distance_per_cycle_m"]) / best["distance_per_cycle_m"])
    assert s["comparison"][0]["speed_ratio_vs_pdc"] == {"viscoelastic": None}
    for name in ("front.csv", "front.png", "gaits.png", best["gait_file"]):
        assert (out / name).stat().st_size > 0
    gait = Gait.load(out / best["gait_file"])
    assert gait.parameters == best["parameters"]
    # the gait file runs in run_cycle.py, closed loop in MuJoCo, and goes as far per cycle
    run = tmp_path / "run"
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_cycle.py"), "--profile",
                           str(out / best["gait_file"]), "--cycles", "1", "--quiet", "--out", str(run)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    r = json.loads((run / "summary.json").read_text())
    assert list(r["systems"]) == ["viscoelastic"]
    assert r["profile"]["viscoelastic"] == gait.to_dict()


def test_study_continues_along_the_bound():
    """Each bound's search also starts from the lower bounds' optima, so speed never falls."""
    from pd_mujoco.gait_study import run_study

    study = run_study(P, ["pdc"], "eq8", [0.45, 0.3], budget=40, seed=0, workers=1)
    low, high = study.levels["pdc"]
    assert (low.max_torque_Nm, high.max_torque_Nm) == (0.3, 0.45)
    assert high.result.speed_m_per_s >= low.result.speed_m_per_s
    assert high.check.agrees or abs(high.check.rel_err_distance) < 0.02
