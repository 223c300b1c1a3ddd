"""Gait optimisation (pd_mujoco.design.optimize, pd_mujoco.design.study) and scripts/optimize_gait.py
end to end, with the README's replay command (scripts/run_cycle.py --profile GAIT.json)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.design.batches import MARK_FITNESS, Evaluations
from pd_mujoco.design.constraints import CONTRACTION_LIMIT, MIN_NORMAL_FRACTION, THETA_MARGIN
from pd_mujoco.design.gait_eval import evaluate
from pd_mujoco.design.mujoco_check import check_setup, mujoco_check
from pd_mujoco.design.optimize import maximize_speed, speed_cot_front
from pd_mujoco.design.problem import (
    ROBUSTNESS_SET,
    SATURATION_TOLERANCE,
    TORQUE_SLACK,
    GaitProblem,
    ProblemSpec,
    member_params,
)
from pd_mujoco.motor import Motor
from pd_mujoco.params import Params
from pd_mujoco.targets.eq8 import THETA_MAX_LIMIT
from pd_mujoco.targets.gait import Gait

ROOT = Path(__file__).resolve().parents[2]
P = Params.paper()


def _feasible(result, bound, params=P, motor=Motor()):
    """The module's rules, restated at one floor and body: from rest on, the stall torque
    the motor's line needs within the bound, its slew limit, N, |theta| with their margins;
    a fixed point that attracts with margin."""
    weight = (params.M + params.m) * params.g
    return (
        result.from_rest_stall_torque_Nm <= bound
        and result.from_rest_peak_torque_rate_Nm_per_s <= motor.slew_limit(bound)
        and result.from_rest_min_normal_force_N >= MIN_NORMAL_FRACTION * weight
        and result.from_rest_max_abs_theta_rad <= THETA_MAX_LIMIT - THETA_MARGIN
        and result.converged
        and result.stability <= CONTRACTION_LIMIT
    )


def _robustly_feasible(gait, bound, motor=Motor()):
    return _feasible(evaluate(gait, P, motor=motor), bound, P, motor) and all(
        _feasible(evaluate(gait, member_params(P, m), motor=motor), bound, member_params(P, m), motor)
        for m in ROBUSTNESS_SET
    )


@pytest.mark.parametrize("design", ["pdc", "viscoelastic"])
def test_optimum_beats_the_default_and_keeps_the_bounds_from_rest(design):
    bound = 0.45  # the default profile (peak 0.18 / 0.38 N m) satisfies it
    default = evaluate(Gait.default(design), P, motor=Motor())
    assert _robustly_feasible(Gait.default(design), bound)
    rep = maximize_speed(
        GaitProblem(P, design=design, family="eq8", torque_limit_Nm=bound), budget=120, seed=3, periods=(0.9,)
    )
    assert rep.evaluations <= 120 and len(rep.searches) == 2
    assert rep.result.speed_m_per_s >= default.speed_m_per_s
    again = evaluate(rep.gait, P, motor=Motor(), max_cycles=60)  # the reported gait, evaluated afresh
    assert again == rep.result
    assert _robustly_feasible(rep.gait, bound)
    # the convergence flag is what it says: the two searches' bests within 1 %
    a, b = sorted((s.speed for s in rep.searches), reverse=True)
    assert rep.converged == (a - b <= 0.01 * a)


def test_converged_needs_agreement_from_different_starts():
    """Two searches that started from the same vector are one piece of evidence, not two."""
    from pd_mujoco.design.optimize import Search, combine

    problem = GaitProblem(P, design="viscoelastic", torque_limit_Nm=0.45)
    z, other = problem.start(), np.full(problem.dimension, 0.5)
    mark = problem.assess(z)
    assert mark.feasible
    same = combine(problem, [Search("a", 1, 1, z, mark, z0=z), Search("b", 2, 1, z, mark, z0=z.copy())])
    assert not same.converged
    apart = combine(problem, [Search("a", 1, 1, z, mark, z0=z), Search("b", 2, 1, z, mark, z0=other)])
    assert apart.converged and apart.spread == 0.0
    # a refinement from a search's best descends from that search's start
    refined = combine(
        problem, [Search("a", 1, 1, z, mark, z0=other, origin="a"), Search("refine a", 2, 1, z, mark, z0=z, origin="a")]
    )
    assert not refined.converged


def test_objectives_and_robustness():
    """from-rest maximises the first cycles' mean; robust the worst speed over the
    robustness set (the nominal floor and body and every member)."""
    gait = Gait.default("viscoelastic")
    z = GaitProblem(P, design="viscoelastic").encode(gait.vector())
    settled = GaitProblem(P, design="viscoelastic", objective="settled").assess(z)
    rest = GaitProblem(P, design="viscoelastic", objective="from-rest", cycles=3).assess(z)
    assert settled.speed == settled.result.speed_m_per_s
    assert rest.speed == pytest.approx(sum(rest.result.cycle_distances_m[:3]) / (3 * gait.period), rel=1e-12)
    robust = GaitProblem(P, design="viscoelastic", robust=True).assess(z)
    speeds = [
        evaluate(gait, pm, motor=Motor()).speed_m_per_s for pm in [P] + [member_params(P, m) for m in ROBUSTNESS_SET]
    ]
    assert robust.feasible and robust.speed == pytest.approx(min(speeds), rel=1e-12)
    with pytest.raises(ValueError, match="objective"):
        GaitProblem(P, design="pdc", objective="fastest")
    # the relaxed rules judge the settled cycle only: the same verdict as the margin rules'
    # relaxed flag
    relaxed = GaitProblem(P, design="viscoelastic", rules="relaxed").assess(z)
    assert relaxed.feasible == settled.relaxed_feasible


def test_acceleration_limit_and_box_limits_reported():
    problem = GaitProblem(P, design="pdc", max_motor_accel=1.0)  # far below any swing's
    a = problem.assess(problem.start())
    assert not a.feasible and a.constraints.motor_accel > 0
    z = problem.start().copy()
    z[6], z[2], z[5] = 0.0, 1.0, 0.0  # T2 at its floor of 0 (no hold), P1 at its maximum, T1 at its floor
    assert problem.at_box_limit(z) == ["P1=max", "T1=min"] and problem.at_zero(z) == ["T2"]


@pytest.mark.slow
def test_same_seed_same_result_whatever_the_workers():
    from pd_mujoco.executor import dask_client

    problem = GaitProblem(P, design="pdc", family="eq8", torque_limit_Nm=0.45)
    kw = dict(budget=150, periods=(0.9, 2.0))  # enough that a search moves off its start
    a = maximize_speed(problem, seed=7, **kw)
    Z = np.random.default_rng(3).random((11, problem.dimension))
    with dask_client(2, log=None) as client:
        b = maximize_speed(problem, seed=7, client=client, **kw)
        rows = Evaluations(problem, client)(list(Z))  # strided tasks, put back in input order
    np.testing.assert_array_equal(rows, Evaluations(problem)(list(Z)))
    assert rows[:, MARK_FITNESS].tolist() == [problem.assess(z).fitness for z in Z]
    c = maximize_speed(problem, seed=8, **kw)
    assert a.gait == b.gait and a.result == b.result
    assert [s.speed for s in a.searches] == [s.speed for s in b.searches]
    assert [s.speed for s in c.searches] != [s.speed for s in a.searches]


def test_front_is_feasible_and_non_dominated():
    front = speed_cot_front(
        GaitProblem(P, design="pdc", torque_limit_Nm=0.4, robust_set=()), budget=60, pop_size=20, seed=0
    )
    assert front
    speeds = [r.speed_m_per_s for _, r in front]
    assert speeds == sorted(speeds, reverse=True)
    for _, r in front:
        assert _feasible(r, 0.4)  # the nominal rules (this problem has no robustness members)
    pts = np.array([(r.speed_m_per_s, r.cost_of_transport) for _, r in front])
    for i, (v, c) in enumerate(pts):
        others = np.delete(pts, i, axis=0)
        assert not np.any((others[:, 0] >= v) & (others[:, 1] <= c) & ((others[:, 0] > v) | (others[:, 1] < c)))


@pytest.mark.slow
def test_mujoco_check_saturates_at_the_bound_without_changing_the_gait():
    """The bound as the actuator's ctrlrange: MuJoCo's peak stays within 1.005 x the bound
    from rest on, and the saturated run goes as far as the unsaturated one (0.5 %)."""
    gait = Gait.default("viscoelastic")
    r = evaluate(gait, P, from_rest_cycles=2)
    bound = r.from_rest_peak_torque_Nm  # the gait uses all of it
    check = mujoco_check(gait, r, check_setup(gait, P, bound, from_rest_cycles=2))
    assert check.saturated.peak_torque_Nm <= TORQUE_SLACK * bound
    assert check.unsaturated.peak_torque_Nm <= TORQUE_SLACK * bound  # the law itself keeps it
    assert abs(check.saturation_effect) <= SATURATION_TOLERANCE
    assert abs(check.rel_err_distance) <= 0.01


def _script(*args, cwd=None):
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "optimize_gait.py"), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
    )


@pytest.mark.slow
def test_script_end_to_end_and_the_readme_replay_reproduces(tmp_path):
    from pd_mujoco.design.study import REFINED, refine_budget

    out = tmp_path / "opt"
    done = _script(
        "--budget", "24", "--periods", "0.9", "--cycles", "2", "--workers", "1", "--no-library", "--quiet", "--out", out
    )
    assert done.returncode == 0, done.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["kind"] == "gait_study" and s["provenance"]["command"].startswith(
        "python scripts/optimize_gait.py --budget 24"
    )
    for design in ("pdc", "viscoelastic", "series"):
        level = s["designs"][design]["levels"][0]
        extra = sum(REFINED + r - 1 for r in range(2, level["refine_rounds"] + 1)) * refine_budget(24, design)
        assert level["torque_limit_Nm"] == 0.45 and level["family"] == "eq8" and level["evaluations"] <= 24 + extra
        assert len([x for x in level["searches"] if not x["start"].startswith("refine ")]) == 2
        assert isinstance(level["converged"], bool)
        best, check = level["best"], level["mujoco_check"]
        for key in (
            "speed_m_per_s",
            "from_rest_speed_m_per_s",
            "startup_loss_m",
            "spectral_radius",
            "observed_contraction",
            "cycles_to_99",
            "robust_speed_m_per_s",
            "robustness",
            "startup",
            "active_limits",
            "at_box_limit",
            "binding",
            "per_cycle_distance_m",
        ):
            assert key in best
        assert best["verdict"] and all(m["feasible"] for m in best["robustness"].values())
        assert not any(limit.startswith("box") for limit in best["binding"])  # no box floor decides an answer
        assert best["stall_torque_needed_Nm"] <= 0.45
        assert check["peak_torque_from_rest_Nm"] <= TORQUE_SLACK * 0.45
        assert check["saturated"] == (design != "series")
        gait_file = out / best["gait_file"]
        assert Gait.load(gait_file).parameters == best["parameters"]
        # the README's replay command: from the settled start state the gait file carries
        run = tmp_path / f"run_{design}"
        done = subprocess.run(
            [
                sys.executable,
                str(ROOT / "scripts" / "run_cycle.py"),
                "--profile",
                str(gait_file),
                "--cycles",
                "3",
                "--quiet",
                "--out",
                str(run),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        r = json.loads((run / "summary.json").read_text())
        assert list(r["systems"]) == [design] and r["start"] == "settled"
        for d in r["systems"][design]["distance_per_cycle_m"]:
            assert d == pytest.approx(best["distance_per_cycle_m"], rel=0.01)
        assert r["replay_vs_claim"]["max_abs_rel_err"] <= 0.01
    for name in ("front.csv", "front.png", "gaits.png"):
        assert (out / name).stat().st_size > 0


@pytest.mark.slow
def test_replay_from_rest_follows_the_claimed_cycles(tmp_path):
    """A gait file replayed --start rest goes the evaluator's distance cycle by cycle."""
    from pd_mujoco.design.optimize import combine, run_searches
    from pd_mujoco.design.search_jobs import search_jobs
    from pd_mujoco.design.study import Level
    from pd_mujoco.studies.gaits.files import claims

    problem = GaitProblem(P, design="viscoelastic", torque_limit_Nm=0.45)
    rep = combine(problem, run_searches(search_jobs(problem, 2, 0, periods=())))
    path = tmp_path / "g.json"
    rep.gait.save(path, claimed=claims(Level(problem, rep)))
    run = tmp_path / "run"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "run_cycle.py"),
            "--profile",
            str(path),
            "--start",
            "rest",
            "--cycles",
            "3",
            "--quiet",
            "--out",
            str(run),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    cmp = json.loads((run / "summary.json").read_text())["replay_vs_claim"]
    assert cmp["start"] == "rest" and cmp["max_abs_rel_err"] <= 0.01
    # an Eq. 8 profile carries no settled state
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "run_cycle.py"), "--start", "settled", "--out", str(tmp_path / "no")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "--start settled" in done.stderr and not (tmp_path / "no").exists()


@pytest.mark.slow
def test_study_continues_along_the_bound_both_ways():
    """Each bound's searches include the lower bound's optimum (and the higher one's, scaled
    down), and a faster lower answer is carried up: speed never falls with the bound."""
    from pd_mujoco.design.optimize import combine
    from pd_mujoco.design.study import REFINE_ROUNDS, REFINED, refine_budget, run_study

    study = run_study(ProblemSpec(P), ["pdc"], [0.45, 0.3], budget=30, seed=0, periods=(0.9,), check=False)
    low, high = study.levels["pdc"]
    assert (low.torque_limit_Nm, high.torque_limit_Nm) == (0.3, 0.45)
    assert high.result.speed_m_per_s >= low.result.speed_m_per_s
    labels = [s.label for s in high.report.searches]
    assert "from 0.3 N m" in labels
    assert any(s.label.startswith("from 0.45 N m scaled") for s in low.report.searches)
    for lv in (low, high):  # round r refines the fastest REFINED + r - 1 distinct starts, under their origins
        rounds: dict[int, list] = {}
        for s in lv.report.searches:
            if s.label.startswith("refine "):
                head, _, rest = s.label.removeprefix("refine ").partition(" ")
                r, origin = (int(head), rest) if head.isdigit() else (1, s.label.removeprefix("refine "))
                assert s.origin == origin
                rounds.setdefault(r, []).append(s)
        assert sorted(rounds) == list(range(1, lv.refine_rounds + 1)) and 1 <= lv.refine_rounds <= REFINE_ROUNDS
        for r, refined in rounds.items():
            assert 1 <= len(refined) <= REFINED + r - 1 and len({s.origin for s in refined}) == len(refined)
        if lv.refine_rounds > 1:  # more rounds only for an answer not converged by then
            later = {id(s) for r, v in rounds.items() if r > 1 for s in v}
            first = [s for s in lv.report.searches if s.independent and id(s) not in later]
            assert not combine(lv.problem, first).converged
        extra = sum(len(v) for r, v in rounds.items() if r > 1) * refine_budget(30, "pdc")
        assert sum(s.evaluations for s in lv.report.searches if s.independent) <= 30 + extra
    # every search's seed is one of the plan's (the default and period starts and two from the
    # lower bound up, two down, REFINED + r in round r), and no two searches share one
    from pd_mujoco.design.search_jobs import study_seeds

    plan = study_seeds(0, ["pdc"], [0.45, 0.3], explore=4, refine=[REFINED + r for r in range(REFINE_ROUNDS)])
    seeds = [s.seed for lv in (low, high) for s in lv.report.searches if s.independent]
    assert len(set(seeds)) == len(seeds) and set(seeds) <= {v for stage in plan.values() for v in stage}
