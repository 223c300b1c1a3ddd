"""The shipped gait library (gaits/): every optimum keeps its verdict under round-off-sized
nudges, holds on every floor and body of the robustness set, replays in MuJoCo within the
bound, and warm-starts a short run onto the study's answer; `optimize_gait.py check`."""

import json
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.design import cycles
from pd_mujoco.design.gait_check import check_gait
from pd_mujoco.design.gait_eval import DEFAULT_GRID, mechanics
from pd_mujoco.design.library import library
from pd_mujoco.design.mujoco_check import check_setup, mujoco_check
from pd_mujoco.design.problem import (
    MUJOCO_CHECK_TOLERANCE,
    ROBUSTNESS_SET,
    GaitProblem,
    ProblemSpec,
    member_label,
    member_params,
)
from pd_mujoco.design.study import run_study
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.motor import Motor
from pd_mujoco.params import Params
from pd_mujoco.targets.gait import Gait

ROOT = Path(__file__).resolve().parents[2]
P = Params.paper()
LIBRARY = library()


def _motor(entry) -> Motor:
    return Motor.from_dict(json.loads(entry.path.read_text())["claimed"]["motor"])


def test_the_library_holds_every_design_at_the_five_bounds():
    bounds = {(e.gait.design, e.torque_limit_Nm) for e in LIBRARY if e.objective == "settled"}
    for design in ("pdc", "viscoelastic", "series"):
        assert {u for d, u in bounds if d == design} >= {0.2, 0.3, 0.45, 0.6}, design


@pytest.mark.slow
@pytest.mark.parametrize("entry", LIBRARY, ids=lambda e: e.path.stem)
def test_a_1e9_nudge_keeps_every_optimums_verdict_and_speed(entry):
    """50 random relative perturbations of 1e-9 of the saved parameters: the same verdict
    (feasible, under the study's rules on every robustness member) and speeds within 1e-6."""
    g = entry.gait
    p = GaitProblem(
        P,
        design=g.design,
        family=g.family,
        torque_limit_Nm=entry.torque_limit_Nm,
        motor=_motor(entry),
        robust=entry.objective == "robust",
    )
    x = g.vector()
    a0 = p.assess(p.encode(x))
    assert a0.verdict
    rng = np.random.default_rng(zlib.crc32(entry.path.name.encode()))  # the same nudges every run
    for _ in range(50):
        a = p.assess(p.encode(x * (1 + 1e-9 * rng.uniform(-1, 1, x.size))))
        assert a.verdict
        assert a.speed == pytest.approx(a0.speed, rel=1e-6)
        assert a.result.from_rest_speed_m_per_s == pytest.approx(a0.result.from_rest_speed_m_per_s, rel=1e-6)


@pytest.mark.parametrize("entry", LIBRARY, ids=lambda e: e.path.stem)
def test_every_optimum_is_feasible_on_every_floor_and_body(entry):
    report = check_gait(entry.gait, P, entry.torque_limit_Nm, _motor(entry), ROBUSTNESS_SET, entry.startup)
    assert report["feasible"], {k: m["violated"] for k, m in report["members"].items()}
    assert set(report["members"]) == {"nominal", *(member_label(m) for m in ROBUSTNESS_SET)}
    json.dumps(report, allow_nan=False)


@pytest.mark.slow
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
def test_the_045_optimum_replays_in_mujoco_within_the_bound_at_every_member(design):
    (entry,) = [
        e for e in LIBRARY if e.gait.design == design and e.objective == "settled" and e.torque_limit_Nm == 0.45
    ]
    p = GaitProblem(P, design=design, torque_limit_Nm=0.45, motor=_motor(entry))
    for member in ROBUSTNESS_SET:
        pm = member_params(P, member)
        result = p.evaluate(entry.gait.table, pm)
        check = mujoco_check(
            entry.gait, result, check_setup(entry.gait, pm, 0.45, _motor(entry), None, 10), entry.startup
        )
        assert check.saturated.peak_torque_Nm <= 1.005 * 0.45, member
        # the package's stated MuJoCo agreement (the fastest viscoelastic gait: 1.2 % at mu x 0.8)
        assert abs(check.rel_err_distance) <= MUJOCO_CHECK_TOLERANCE, member


@pytest.mark.slow
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
def test_a_short_run_warm_started_from_the_library_lands_on_the_studys_answer(design):
    (entry,) = [
        e for e in LIBRARY if e.gait.design == design and e.objective == "settled" and e.torque_limit_Nm == 0.45
    ]
    spec = ProblemSpec(P, "eq8", motor=_motor(entry))
    study = run_study(spec, (design,), [0.45], budget=60, periods=(0.6,), check=False, library=LIBRARY)
    (level,) = study.levels[design]
    assert level.report.best.speed >= 0.99 * entry.speed_m_per_s


def _check(*args):
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "optimize_gait.py"), "check", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_the_check_command_exit_codes_and_report(tmp_path):
    entry = next(e for e in LIBRARY if e.gait.design == "viscoelastic" and e.objective == "settled")
    done = _check(entry.path, "--json", "--mu-scale", "0.9")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["feasible"] and "mu x 0.9" in report["members"]
    for key in ("speed_m_per_s", "spectral_radius", "observed_contraction", "cycles_to_99", "peak_torque_Nm"):
        assert key in report["members"]["nominal"]
    # the same file nudged by 1e-9: the same verdict
    d = json.loads(entry.path.read_text())
    d["parameters"] = {k: v * (1 + 1e-9) for k, v in d["parameters"].items()}
    nudged = tmp_path / "nudged.json"
    nudged.write_text(json.dumps(d))
    assert _check(nudged, "--json").returncode == 0
    # under a motor with half the stall torque it is infeasible: exit 1, with the table
    weak = _check(entry.path, "--torque-limit", 0.5 * entry.torque_limit_Nm)
    assert weak.returncode == 1 and "INFEASIBLE" in weak.stdout
    for bad in (("--mu-scale", "-1"), ("--torque-limit", "nan"), ("--no-load-speed", "0")):
        done = _check(entry.path, *bad)
        assert done.returncode == 2 and done.stderr.count("\n") == 1, (bad, done.stderr)
    done = _check(tmp_path / "missing.json")
    assert done.returncode == 2 and "missing.json" in done.stderr


def test_library_gaits_carry_their_start_up_and_provenance():
    for e in LIBRARY:
        d = json.loads(e.path.read_text())
        assert d["provenance"]["commit"] and d["provenance"]["study"]["objective"] in ("settled", "from-rest")
        assert isinstance(d["startup"], list)
        for cycle in e.startup:
            assert isinstance(cycle, Gait) and cycle.start[0] == pytest.approx(e.gait.start[0])


@pytest.mark.parametrize("objective", ["settled", "from-rest", "robust"])
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
def test_each_045_optimums_start_up_brings_it_within_1_percent_by_cycle_5(design, objective):
    """Each 0.45 N m optimum of the library with its start-up, run from rest on the fast
    evaluator (`startup.run_sequence`, not the file's claim): from cycle 5 on (start-up
    cycles included) every cycle is within 1 % of the settled distance per cycle."""
    from pd_mujoco.design.gait_eval import evaluate
    from pd_mujoco.design.startup import StartUp, run_sequence

    (entry,) = [
        e for e in LIBRARY if e.gait.design == design and e.objective == objective and e.torque_limit_Nm == 0.45
    ]
    motor = _motor(entry)
    settled = evaluate(entry.gait, P, motor=motor).distance_per_cycle_m
    d = run_sequence(StartUp(entry.startup).tables(entry.gait, 16), design, P, motor).distance_m
    assert np.all(np.abs(d[4:] - settled) <= 0.01 * abs(settled)), d / settled


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["settled", "from-rest", "robust"])
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
def test_each_045_optimum_with_its_start_up_settles_in_mujoco_when_the_evaluator_says(design, objective):
    """Each 0.45 N m optimum of the library (the settled, from-rest and robust objectives')
    with its start-up, replayed in MuJoCo from rest: from the cycle the evaluator claims
    (start-up cycles included; 5 or fewer) every cycle is within 1 %
    of the settled distance per cycle (MuJoCo's own, the mean of cycles 11-14), and that
    settled distance is the evaluator's to 1 %."""
    from pd_mujoco.control import run_cycles
    from pd_mujoco.design.mujoco_check import rest_state
    from pd_mujoco.targets.gait import design_system
    from pd_mujoco.targets.started_gait import StartedGait

    (entry,) = [
        e for e in LIBRARY if e.gait.design == design and e.objective == objective and e.torque_limit_Nm == 0.45
    ]
    target = StartedGait(entry.gait, entry.startup)
    motor = _motor(entry)
    limited = entry.gait.drives == "pendulum"
    tr = run_cycles(
        RunSetup(
            P,
            cycles=14,
            system=design_system(design),
            torque_limit_Nm=0.45 if limited else None,
            motor=motor if limited else None,
            start=rest_state(entry.gait),
        ),
        target,
    )
    d = np.diff(np.interp(target.cycle_edges(14), tr.t - tr.t[0], tr.x))
    settled = float(np.mean(d[10:]))
    claimed = json.loads(entry.path.read_text())["claimed"]["settled"]["distance_per_cycle_m"]
    assert settled == pytest.approx(claimed, rel=0.01)
    by = json.loads(entry.path.read_text())["claimed"]["from_rest_with_startup"]["cycles_to_99"]
    assert by <= 5
    assert np.all(np.abs(d[by - 1 :] - settled) <= 0.01 * settled), (by, d / settled)


@pytest.mark.parametrize("entry", [e for e in LIBRARY if e.gait.design != "series"], ids=lambda e: e.path.stem)
def test_the_cycle_map_is_smooth_about_every_prescribed_optimums_fixed_point(entry):
    """P(v) - v at 41 start velocities across 1e-7 m/s about v* lies on a line to 1e-12 m/s.
    (A slip's stop was once placed at the root finder's bracket end, ~1e-9 s off whenever
    |g| < 1e-15 ended the search on the other side: P jumped by 1.7e-8 m/s at random.)"""
    g = entry.gait
    mech = mechanics(P, g.design, _motor(entry))
    v_star = GaitProblem(P, design=g.design, family=g.family, motor=_motor(entry)).evaluate(g.table).start_state[2]
    out = np.empty(cycles._NR)
    dv = np.linspace(-5e-8, 5e-8, 41)
    r = []
    for v in v_star + dv:
        cycles.prescribed_cycle(g.table, mech, DEFAULT_GRID, v, out)
        r.append(out[cycles._R_VEND] - v)
    line = np.polyval(np.polyfit(dv, r, 1), dv)
    assert np.max(np.abs(np.array(r) - line)) < 1e-12
