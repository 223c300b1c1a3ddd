"""A study's search plan (pd_mujoco.design.search_jobs): seeds from one SeedSequence that no
two searches share, stable under adding a bound; typed jobs; constraints by name; the one
place a GaitProblem is built (ProblemSpec.build)."""

import dataclasses

import numpy as np
import pytest

from pd_mujoco.design.batches import MARK_CONSTRAINTS, Evaluations
from pd_mujoco.design.constraints import CONSTRAINT_NAMES, Constraints
from pd_mujoco.design.problem import OBJECTIVES, START_PERIODS, GaitProblem, ProblemSpec
from pd_mujoco.design.search_jobs import (
    SEED_MODULUS,
    SearchJob,
    Stage,
    search_jobs,
    stage_jobs,
    stage_seeds,
    study_seeds,
)
from pd_mujoco.design.startable import CAP_ROUNDS
from pd_mujoco.design.study import REFINE_ROUNDS, REFINED
from pd_mujoco.motor import Motor
from pd_mujoco.params import Params
from pd_mujoco.targets.gait import DESIGNS

P = Params.paper()
BOUNDS = [round(0.2 + 0.05 * k, 2) for k in range(12)]  # 0.2 .. 0.75 N m
RESTARTS = 9  # run_study's default: pycma runs restart r of a search on its seed + r

# the most searches a stage of run_study can hold: up the bound, the default and each period
# start, up to 3 library starts per library objective (at the bound, the nearest below and
# above; the library holds the two objectives and robust runs), and 2 from the lower bound;
# down the bound 2; refinement round r refines REFINED + r starts; each start-up cap round
# searches from the two bests that decide convergence
EXPLORE = len(START_PERIODS) + 1 + 3 * (len(OBJECTIVES) + 1) + 2
REFINE = [REFINED + r for r in range(REFINE_ROUNDS)]
STARTABLE = [2] * CAP_ROUNDS


def _plan(seed, bounds=BOUNDS):
    return study_seeds(seed, DESIGNS, bounds, explore=EXPLORE, down=2, refine=REFINE, startable=STARTABLE)


@pytest.mark.parametrize("seed", [0, 1, 12345])
def test_a_twelve_bound_three_design_study_shares_no_seed(seed):
    plan = _plan(seed)
    assert len(plan) == 3 * (12 * (1 + REFINE_ROUNDS + CAP_ROUNDS) + 11)  # every stage of every answer
    seeds = np.sort([s for stage in plan.values() for s in stage])
    assert seeds.size == 3 * (12 * (EXPLORE + sum(REFINE) + sum(STARTABLE)) + 11 * 2)
    assert 1 <= seeds[0] and seeds[-1] <= SEED_MODULUS
    # distinct, and so far apart that no two searches' restarts (seed .. seed + restarts) meet
    assert np.diff(seeds).min() > RESTARTS


def test_a_stages_seeds_do_not_depend_on_the_other_bounds_or_its_own_count():
    plan = _plan(0)
    more = _plan(0, BOUNDS + [0.8])
    for (d, u, stage, r), seeds in plan.items():
        if u == BOUNDS[-1] and stage is Stage.DOWN:
            continue
        assert more[(d, u, stage, r)] == seeds
    assert (DESIGNS[0], BOUNDS[-1], Stage.DOWN, 0) in more  # the old top bound now goes down
    assert stage_seeds(0, "pdc", 0.45, Stage.EXPLORE, 3) == stage_seeds(0, "pdc", 0.45, Stage.EXPLORE, 7)[:3]


def test_a_different_root_seed_draws_other_seeds_and_the_same_root_the_same():
    a = {s for stage in _plan(0).values() for s in stage}
    b = {s for stage in _plan(1).values() for s in stage}
    assert not a & b
    assert _plan(3) == _plan(3)


def test_same_seed_same_jobs():
    problem = GaitProblem(P, design="pdc", family="eq8", torque_limit_Nm=0.45)
    first = search_jobs(problem, 40, 5, periods=(0.9,), starts=[("extra", problem.start())])
    assert first == search_jobs(problem, 40, 5, periods=(0.9,), starts=[("extra", problem.start())])
    assert [j.label for j in first][::2] == ["default", "extra"]
    assert [j.seed for j in first] == list(stage_seeds(5, "pdc", 0.45, Stage.EXPLORE, 3))
    assert all(j.budget == 40 // 3 for j in first)
    other = search_jobs(problem, 40, 6, periods=(0.9,), starts=[("extra", problem.start())])
    assert [j.z0 for j in other] == [j.z0 for j in first] and not {j.seed for j in other} & {j.seed for j in first}


def test_stage_jobs_pair_each_start_with_its_seed_and_origin():
    problem = GaitProblem(P, design="viscoelastic", family="eq8", torque_limit_Nm=0.3)
    z = problem.start()
    jobs = stage_jobs(problem, 0, Stage.REFINE, [("a", z), ("b", 2 * z)], 30, round=1, origins=["x", None])
    assert [j.seed for j in jobs] == list(stage_seeds(0, "viscoelastic", 0.3, Stage.REFINE, 2, 1))
    assert jobs[1].z0 == tuple(np.clip(2 * z, 0, 1))  # clipped into the unit box
    assert [j.origin for j in jobs] == ["x", None]
    assert stage_seeds(0, "viscoelastic", 0.3, Stage.REFINE, 2, 0) != stage_seeds(
        0, "viscoelastic", 0.3, Stage.REFINE, 2, 1
    )


def test_bad_jobs_and_seeds_are_refused_by_name():
    problem = GaitProblem(P, design="pdc")
    with pytest.raises(ValueError, match="z0 of search 'short' has shape"):
        SearchJob(problem, "short", (0.5,), 10, 1)
    with pytest.raises(ValueError, match="seed"):
        SearchJob(problem, "zero seed", tuple(problem.start()), 10, 0)
    with pytest.raises(ValueError, match="design must be one of"):
        stage_seeds(0, "tripod", 0.45, Stage.EXPLORE, 1)
    with pytest.raises(ValueError, match="seed"):
        stage_seeds(-1, "pdc", 0.45, Stage.EXPLORE, 1)
    with pytest.raises(ValueError, match="bound"):
        stage_seeds(0, "pdc", -0.45, Stage.EXPLORE, 1)


def test_constraint_names_round_trip():
    values = np.linspace(-1.0, 0.5, len(CONSTRAINT_NAMES))
    g = Constraints(*values)
    assert tuple(g._asdict()) == CONSTRAINT_NAMES and Constraints(**g._asdict()) == g
    assert [getattr(g, n) for n in CONSTRAINT_NAMES] == list(values)
    assert g.violated(0.0) == [n for n, v in zip(CONSTRAINT_NAMES, values) if v > 0]
    assert g.violation == pytest.approx(sum(v for v in values if v > 0))
    assert g.worst(Constraints(*values[::-1])) == Constraints(*np.maximum(values, values[::-1]))
    # an assessment's values by name are those of the batch rows' constraint columns, in order
    problem = GaitProblem(P, design="pdc", torque_limit_Nm=0.3, motor=Motor.unlimited(), robust_set=())
    z = problem.start()
    a = problem.assess(z)
    assert list(Evaluations(problem)([z])[0, MARK_CONSTRAINTS]) == list(a.constraints)
    # the torque constraint is the peak |u| from rest (the unlimited motor's stall torque) over the bound
    assert a.constraints.torque == pytest.approx(a.result.from_rest_peak_torque_Nm / 0.3 - 1)
    assert a.constraints.fixed_point == -1.0 and a.active(1.0) == a.constraints.active(1.0)


def test_problem_spec_is_every_setting_of_a_problem_but_its_design_and_bound():
    problem_fields = {f.name for f in dataclasses.fields(GaitProblem) if f.init}
    own = {"design", "torque_limit_Nm", "max_start_velocity_m_per_s"}  # the last: a study's, after its start-ups
    assert problem_fields - own == {f.name for f in dataclasses.fields(ProblemSpec)}
    spec = ProblemSpec(P, "spline", knots=6, objective="from-rest", cycles=4, robust_set=[("mu", 0.9)])
    built = spec.build("series", 0.4)
    assert built == GaitProblem(
        P,
        design="series",
        family="spline",
        torque_limit_Nm=0.4,
        knots=6,
        objective="from-rest",
        cycles=4,
        robust_set=(("mu", 0.9),),
    )
    with pytest.raises(ValueError, match="torque_limit_Nm"):
        spec.build("series", -1.0)
