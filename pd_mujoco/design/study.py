"""The design comparison behind `scripts/optimize_gait.py`: optimise every design at every
torque bound with converged, continued searches, and check each optimum in MuJoCo under
the bound.

`run_study` returns a `Study`; `pd_mujoco.studies.gaits` makes its summary record
(`assembly.study_record`) and writes its result folder (`files.write_study`).

Continuation (speed never falls as the bound rises): the bounds are first run in
increasing order, each answer's searches including two from the design's optimum at the
next lower bound lo: as it is, and sped up by sqrt(lo / u) in time; then in decreasing
order, two more from the next higher bound's optimum: its angles scaled down by the ratio
of the bounds, and slowed down by sqrt(hi / u) in time. The time scalings keep a gait's
inertial torque (about m l^2 x its angle / its period^2) in proportion to the bound, and
carry a fast family's optimum from one bound to the next, whose period falls about as
1 / sqrt(u) (the studies page). Then each answer's
`REFINED` fastest searches from distinct starts are refined (a local search from each
one's best, so that two basins that are one are seen to agree, while two different ones
stay apart), and an answer that has not converged then gets up to `REFINE_ROUNDS` - 1
more rounds, each refining one more distinct start; last, a lower bound's answer that is
faster than a higher one's is carried up (it is feasible there too). Last, each answer
gets its start-up from rest (`startup.design_startup`), and one that its start-up cannot
bring within 1 % of its settled distance per cycle by cycle `startup.TARGET_CYCLES` is
searched again under a cap on its settled start velocity (`pd_mujoco.design.startable`)."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..engines.mujoco.model import ContactSettings
from ..params import Params
from ..targets.curves import scaled_vector
from ..targets.gait import Gait
from .constraints import CONTRACTION_LIMIT, MIN_NORMAL_FRACTION, THETA_MARGIN, VERDICT_TOLERANCE
from .gait_eval import GaitResult, evaluate
from .library import library_starts
from .mujoco_check import MujocoCheck, check_setup, mujoco_check
from .optimize import OptimumReport, Search, combine, run_searches, speed_cot_front
from .problem import (
    DEFAULT_BUDGET,
    START_PERIODS,
    GaitProblem,
    ProblemSpec,
    member_label,
    member_params,
)
from .search_jobs import SearchJob, Stage, search_jobs, stage_jobs
from .startable import CAP_MARGIN, CAP_ROUNDS, capped_jobs, start_velocity_cap
from .startup import TARGET_CYCLES, StartUp, design_startup, startup_figures

__all__ = [
    "Study",
    "Level",
    "run_study",
    "refine_budget",
    "REFINED",
    "REFINE_SHARE",
    "REFINE_ROUNDS",
    "REFINE_SIGMA",
]


#: Searches refined at the end of a study (one more search from each of the fastest this
#: many starts' bests, step 0.05; a refinement counts as its parent's start for `converged`),
#: and the share of each answer's budget the refinements get together.
REFINED = 2
REFINE_SHARE = 0.4


#: Rounds of refinement at most: an answer not converged after round r gets round r + 1,
#: which refines one more distinct start than the round before (from each start's best so
#: far), each search with `refine_budget` evaluations (beyond the answer's budget, which
#: pays for the first round); and the refinements' initial step (unit-box units).
REFINE_ROUNDS = 3
REFINE_SIGMA = 0.05


@dataclass
class Level:
    """One design at one torque bound: its problem and answer (`OptimumReport`), the
    optimum's result at each member of the robustness set ({label: GaitResult}), its
    MuJoCo check, the Pareto front (speed, cost of transport) if asked, the refinement
    rounds it ran, and the objective speed [m/s] of its answer before its settled start
    velocity was capped (`pd_mujoco.design.startable`; None if it was not)."""

    problem: GaitProblem
    report: OptimumReport
    members: dict = field(default_factory=dict)
    startup: StartUp = StartUp()
    startup_figures: dict = field(default_factory=dict)
    check: MujocoCheck | None = None
    member_checks: dict = field(default_factory=dict)
    front: list = field(default_factory=list)
    refine_rounds: int = 0
    uncapped_speed: float | None = None

    @property
    def design(self) -> str:
        return self.problem.design

    @property
    def torque_limit_Nm(self) -> float:
        """The level's bound on |motor torque| [N m]."""
        return self.problem.torque_limit_Nm

    @property
    def gait(self) -> Gait | None:
        return self.report.gait

    @property
    def result(self) -> GaitResult | None:
        return self.report.result

    @property
    def speed(self) -> float:
        return self.report.best.speed if self.report.best is not None else -math.inf


@dataclass
class Study:
    """Every design's levels (increasing bound), the default Eq. 8 gait of each design with
    its result, and the settings."""

    params: Params
    levels: dict
    defaults: dict
    settings: dict


def _budget(budget, design: str) -> int:
    if isinstance(budget, dict):
        return int(budget.get(design, DEFAULT_BUDGET[design]))
    return int(DEFAULT_BUDGET[design] if budget is None else budget)


def refine_budget(budget: int | dict | None, design: str) -> int:
    """Evaluations of each refinement of one answer."""
    return int(REFINE_SHARE * _budget(budget, design)) // REFINED


def run_study(
    spec: ProblemSpec,
    designs: Iterable[str],
    bounds: Iterable[float],
    *,
    budget: int | dict | None = None,
    seed: int = 0,
    client: Any = None,
    front: bool = False,
    periods: Sequence[float] = START_PERIODS,
    restarts: int = 9,
    check: bool = True,
    check_members: bool = False,
    library: Sequence = (),
    progress: Callable[[str, int], Callable[[int], object]] | None = None,
    contact: ContactSettings | None = None,
    journal: Callable[[str, Callable[[], list[Search]]], list[Search]] | None = None,
) -> Study:
    """Optimise each design at each bound (module docstring), then re-run each optimum in
    MuJoCo from rest under the bound.

    Args:
        spec: what every problem shares (robot, family, motor, objective, rules, robustness
            set, ...; `ProblemSpec`), built at each design and bound.
        designs: names from `DESIGNS`.
        bounds: torque bounds [N m] (duplicates dropped).
        budget: evaluations per answer (design, bound): one number, {design: number} (the
            others at `DEFAULT_BUDGET`), or None for `DEFAULT_BUDGET`.
        seed: the root of every search's seed (`search_jobs`: one `SeedSequence` child per
            design, bound and stage; adding a bound leaves the other stages' seeds alone).
        client: a Dask client (`pd_mujoco.executor.dask_client`) or None (in the caller).
        front: also compute the NSGA-II front at each bound (a tenth of the budget).
        periods: the periods [s] the default gait is stretched to, one search each.
        restarts: each search's BIPOP restart limit.
        check: re-run each optimum in MuJoCo (from rest, after its start-up).
        check_members: re-run each optimum in MuJoCo at every member of the robustness set too.
        library: `pd_mujoco.design.library.LibraryGait`s to warm-start from (`library_starts`:
            the shipped optimum at each bound, and its neighbours scaled in time).
        progress: a callable(label, total) returning a callable(done), or None.
        contact: the MuJoCo checks' contact settings (`ContactSettings()` if None).
        journal: called as journal(stage, compute) for each stage of searches (stage: "NN
            label", NN its place in the study's order), returns compute()'s searches, or the
            stage's searches kept from an interrupted run of the same study
            (`pd_mujoco.cli.resume`: optimize_gait.py --resume); None: compute() itself.
    """
    params, family, motor, cycles = spec.params, spec.family, spec.motor, spec.cycles
    bounds = sorted({float(u) for u in bounds})
    designs = tuple(designs)
    problems = {(d, u): spec.build(d, u) for d in designs for u in bounds}  # validates every bound before any work
    searches: dict[tuple[str, float], list[Search]] = {key: [] for key in problems}
    answers: dict[tuple[str, float], OptimumReport] = {}
    n_starts = len(periods) + 1
    explore = {d: _budget(budget, d) - REFINED * refine_budget(budget, d) for d in designs}
    # the period starts share the exploration with two continuation starts from each
    # neighbouring bound
    share = {d: explore[d] * n_starts // (n_starts + 4) for d in designs}
    step = {d: explore[d] // (n_starts + 4) for d in designs}

    stages = itertools.count()

    def run(jobs_of: dict[tuple[str, float], list[SearchJob]], label: str, pool: dict | None = None) -> None:
        """Run one stage's searches, add them to `pool` (the study's if None) and combine
        each answer from its pool."""
        pool = searches if pool is None else pool
        jobs, owners = [], []
        for key, jobs_k in jobs_of.items():
            jobs += jobs_k
            owners += [key] * len(jobs_k)
        tick = progress(label, len(jobs)) if progress else None

        def compute() -> list[Search]:
            return run_searches(jobs, client=client, on_done=(lambda k, n: tick(k)) if tick else None)

        done = journal(f"{next(stages):02d} {label}", compute) if journal else compute()
        for key, s in zip(owners, done):
            pool[key].append(s)
        for key in jobs_of:
            answers[key] = combine(problems[key], pool[key])

    # up the bound: the default and period starts, and the next lower bound's optimum
    for i, u in enumerate(bounds):
        jobs_of = {}
        for d in designs:
            p = problems[(d, u)]
            below = answers.get((d, bounds[i - 1])) if i else None
            extra = library_starts(p, list(library)) if library else []
            if below and below.gait:
                lo, x = bounds[i - 1], below.gait.vector()
                extra += [
                    (f"from {lo:g} N m", p.encode(x)),
                    (
                        f"from {lo:g} N m, time x {math.sqrt(lo / u):.3g}",
                        p.encode(scaled_vector(family, x, time=math.sqrt(lo / u))),
                    ),
                ]
            jobs_of[(d, u)] = search_jobs(
                p, share[d] + step[d] * len(extra), seed, starts=extra, periods=periods, restarts=restarts
            )
        run(jobs_of, f"{u:g} N m")
    # down the bound: the next higher bound's optimum, its angles scaled by the bounds' ratio
    for i in range(len(bounds) - 2, -1, -1):
        u, hi = bounds[i], bounds[i + 1]
        jobs_of = {}
        for d in designs:
            above = answers[(d, hi)]
            if above.gait is None:
                continue
            p = problems[(d, u)]
            x = above.gait.vector()
            starts = [
                (f"from {hi:g} N m scaled x {u / hi:.3g}", scaled_vector(family, x, amplitude=u / hi)),
                (f"from {hi:g} N m, time x {math.sqrt(hi / u):.3g}", scaled_vector(family, x, time=math.sqrt(hi / u))),
            ]
            starts = [(label, p.encode(z)) for label, z in starts]
            jobs_of[(d, u)] = stage_jobs(p, seed, Stage.DOWN, starts, step[d], sigma0=0.1, restarts=restarts)
        if jobs_of:
            run(jobs_of, f"{u:g} N m (from {hi:g})")
    # refine, in rounds: a local search from the best of each of the fastest distinct starts
    # (REFINED of them, one more each round); an answer converged after a round stops there
    rounds = dict.fromkeys(problems, 0)
    for k_round in range(REFINE_ROUNDS):
        jobs_of = {}
        for key, found in searches.items():
            if k_round and answers[key].converged:
                continue
            tops: list[Search] = []
            for s in sorted((s for s in found if s.independent and s.best is not None), key=lambda s: -s.speed):
                if len(tops) < REFINED + k_round and all(s.origin != t.origin for t in tops):
                    tops.append(s)
            if tops:
                rounds[key] = k_round + 1
                head = "refine" if k_round == 0 else f"refine {k_round + 1}"
                bests = [(f"{head} {s.origin}", s.z) for s in tops if s.z is not None]  # all: each found a gait
                jobs_of[key] = stage_jobs(
                    problems[key],
                    seed,
                    Stage.REFINE,
                    bests,
                    refine_budget(budget, key[0]),
                    round=k_round,
                    sigma0=REFINE_SIGMA,
                    restarts=restarts,
                    origins=[s.origin for s in tops if s.z is not None],
                )
        if not jobs_of:
            break
        run(jobs_of, "refine" if k_round == 0 else f"refine, round {k_round + 1}")
    # carry a faster lower answer up: it is feasible at the higher bound
    for d in designs:
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            a, b = answers[(d, lo)], answers[(d, hi)]
            # a report's gait and best are None together (combine)
            if (
                a.gait is not None
                and a.best is not None
                and (b.gait is None or b.best is None or a.best.speed > b.best.speed)
            ):
                p = problems[(d, hi)]
                z = p.encode(a.gait.vector())
                mark = p.assess(z)
                if mark.feasible:
                    searches[(d, hi)].append(Search(f"carried from {lo:g} N m", -1, 1, z, mark, independent=False))
                    answers[(d, hi)] = combine(p, searches[(d, hi)])
    levels: dict[str, list[Level]] = {d: [] for d in designs}
    answered = {key: rep for key, rep in answers.items() if rep.gait is not None and rep.result is not None}
    startups = _map(
        client,
        progress,
        "start-ups",
        {key: (design_startup, rep.gait, rep.result, params, key[1], motor) for key, rep in answered.items()},
    )
    # an answer its start-up cannot bring within 1 % in time: searched again under a cap
    # on its settled start velocity (`startable`), in rounds
    uncapped: dict[tuple[str, float], float] = {}
    previous: dict[tuple[str, float], GaitProblem] = {}
    for k_round in range(CAP_ROUNDS):
        jobs_of = {}
        for key, rep in answered.items():
            assert rep.gait is not None and rep.result is not None  # answered
            figs = startup_figures(rep.gait, rep.result, params, key[1], motor, startups[key], cycles)
            cap = start_velocity_cap(rep.gait, startups[key], figs, params, motor)
            if cap is not None:
                uncapped.setdefault(key, rep.best.speed if rep.best is not None else math.nan)
                previous[key] = problems[key]
                problems[key] = dataclasses.replace(problems[key], max_start_velocity_m_per_s=cap)
                jobs_of[key] = capped_jobs(problems[key], rep, seed, refine_budget(budget, key[0]), k_round, restarts)
        if not jobs_of:
            break
        before = {key: (answers[key], previous[key]) for key in jobs_of}
        run(jobs_of, f"start-up cap, round {k_round + 1}", {key: [] for key in jobs_of})
        for key, (old, old_problem) in list(before.items()):
            new = answers[key]
            if new.gait is None:  # nothing met the cap: the answer stays, with its slow start
                answers[key], problems[key] = old, old_problem
                del before[key]
                continue
            answers[key] = answered[key] = dataclasses.replace(new, evaluations=new.evaluations + old.evaluations)
        startups.update(
            _map(
                client,
                progress,
                f"start-ups, round {k_round + 2}",
                {
                    key: (design_startup, answers[key].gait, answers[key].result, params, key[1], motor)
                    for key in before
                },
            )
        )
    # each answer evaluated on every member of its robustness set, once: for its figures and
    # for the members' MuJoCo re-runs
    member_results = {
        key: {m: problems[key].evaluate(rep.gait.table, member_params(params, m)) for m in problems[key].robust_set}
        for key, rep in answered.items()
        if rep.gait is not None
    }
    runs: dict[tuple, tuple] = {}
    for key, rep in answered.items():
        su = startups[key].cycles
        assert rep.gait is not None  # answered
        if check:
            setup = check_setup(rep.gait, params, key[1], motor, contact, cycles)
            runs[key] = (mujoco_check, rep.gait, rep.result, setup, su)
        if check and check_members:
            for m, result in member_results[key].items():
                setup = check_setup(rep.gait, member_params(params, m), key[1], motor, contact, cycles)
                runs[(*key, m)] = (mujoco_check, rep.gait, result, setup, su)
    checks = _map(client, progress, "MuJoCo checks", runs)
    for (d, u), rep in answers.items():
        lv = Level(problems[(d, u)], rep, refine_rounds=rounds[(d, u)], uncapped_speed=uncapped.get((d, u)))
        if (d, u) in answered:
            assert rep.gait is not None and rep.result is not None  # answered
            lv.members = {member_label(m): result for m, result in member_results[(d, u)].items()}
            lv.startup = startups[(d, u)]
            lv.startup_figures = startup_figures(rep.gait, rep.result, params, u, motor, lv.startup, cycles)
            lv.check = checks.get((d, u))
            lv.member_checks = {
                member_label(m): checks[(d, u, m)] for m in lv.problem.robust_set if (d, u, m) in checks
            }
        if front:
            lv.front = speed_cot_front(lv.problem, budget=max(_budget(budget, d) // 10, 40), seed=seed, client=client)
        levels[d].append(lv)
    defaults = {}
    for d in designs:
        g = Gait.default(d)
        defaults[d] = (g, evaluate(g, params, from_rest_cycles=cycles))
    settings = {
        "family": family,
        "budget_per_answer": {d: _budget(budget, d) for d in designs},
        "seed": seed,
        "objective": spec.objective,
        "rules": spec.rules,
        "from_rest_cycles": cycles,
        "robust": spec.robust,
        "front": front,
        "knots": spec.knots,
        "max_motor_speed_rad_per_s": spec.max_motor_speed,
        "max_motor_accel_rad_per_s2": spec.max_motor_accel,
        "start_periods_s": list(periods),
        "restarts": restarts,
        "refine_rounds_at_most": REFINE_ROUNDS,
        "start_velocity_cap": {"margin": CAP_MARGIN, "rounds_at_most": CAP_ROUNDS, "target_cycles": TARGET_CYCLES},
        "bounds_Nm": [float(u) for u in bounds],
        "motor": motor.as_dict(),
        "robustness_set": [member_label(m) for m in spec.robust_set],
        "contraction_limit": CONTRACTION_LIMIT,
        "min_normal_fraction": MIN_NORMAL_FRACTION,
        "theta_margin_rad": THETA_MARGIN,
        "verdict_tolerance": VERDICT_TOLERANCE,
    }
    return Study(params, levels, defaults, settings)


def _map(client: Any, progress, label: str, calls: dict) -> dict:
    """{key: f(*args)} of calls {key: (f, *args)}: as tasks on the Dask client (in the
    caller if None), with progress."""
    tick = progress(label, len(calls)) if progress and calls else None
    out = {}
    if client is None:
        for k, (key, (f, *args)) in enumerate(calls.items()):
            out[key] = f(*args)
            if tick:
                tick(k + 1)
        return out
    futures = {key: client.submit(f, *args, pure=False) for key, (f, *args) in calls.items()}
    for k, (key, fut) in enumerate(futures.items()):
        out[key] = fut.result()
        if tick:
            tick(k + 1)
    return out
