"""The gait evaluator against MuJoCo's closed loop and against the series evaluator it
replaced, and the optimiser's parallel speed-up.

1. One-cycle eq8 evaluations per second on one core (the default Eq. 8 gait, which ends at
   rest: one cycle from rest), against one MuJoCo closed-loop cycle of the same gait
   (`run_cycles`, 0.5 ms RK4 steps): ratio = MuJoCo seconds per cycle / evaluator seconds per
   evaluation. Rounds alternate the two, so both see the same machine load.
2. Series evaluations per second on one core, on candidates around the default series
   gait (like CMA-ES's first generations), against the evaluator it replaced (`_old_series`
   below: RK4 at 1024 fixed steps per cycle with the schedule computed at every stage, cycle
   after cycle until the start state repeats, at most the optimiser's 60 cycles; kept here
   only as the baseline), rounds alternating the two; and the error of each in settled
   distance and peak torque against the new evaluator at 16 x its default steps. Times are
   process CPU times (the machine is shared).
3. Parallel speed-up on `pd_mujoco.executor`'s local Dask cluster, 2 workers against 1
   (in the caller), on work of the size the five-bound study runs per task at its budgets
   (`optimize.STUDY_BUDGET`): one bound's searches of the study's up pass as tasks
   (`optimize.run_searches`, the default and period starts and the lower bound's optimum,
   each an equal share of the answer's budget), for eq8 (viscoelastic) and series;
   and a batch of candidates around the default gait (like an NSGA-II generation), four
   search tasks' worth, in chunks per task (`batches.Evaluations`). The two run in turn,
   `ROUNDS` times (the machine's speed drifts by tens of percent within minutes): each
   round's ratio of wall times, and their median, with the load averages (the machine is
   shared). Target: the eq8 batch >= 1.7 x.

Series target: >= 1,000 evaluations/s per core, the error column unchanged.

    .venv/bin/python benchmarks/bench_gait.py [--part eq8 series parallel] [--rounds 3] [--spread 0.1]
"""

import time

import numpy as np
from _common import conditions, figure, load, median, parser, report
from numba import njit

from pd_mujoco import Params
from pd_mujoco.control import run_cycles
from pd_mujoco.design.batches import Evaluations
from pd_mujoco.design.cycles import VELOCITY_TOL
from pd_mujoco.design.gait_eval import DEFAULT_STEPS, evaluate, evaluate_table
from pd_mujoco.design.optimize import run_searches, warm_evaluator
from pd_mujoco.design.problem import OPT_MAX_CYCLES, START_PERIODS, STUDY_BUDGET, GaitProblem
from pd_mujoco.design.search_jobs import search_jobs
from pd_mujoco.design.study import REFINED, refine_budget
from pd_mujoco.engines import kernel as K
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.executor import dask_client, warm_up
from pd_mujoco.targets.curves import curve_point, time_scaled
from pd_mujoco.targets.gait import Gait

OLD_STEPS = 1024
FINE_STEPS = 16 * DEFAULT_STEPS


@njit(cache=True)
def _old_series_cycles(y0, p, steps, tol_th, tol_thd, tol_xd, max_cycles, out):
    """The replaced series evaluator's loop: per cycle `steps` steps of `kernel.step`, the
    torque, N and motor speed sampled at every step; out = (distance, peak |torque|) of the
    last cycle (non-dimensional). Returns the cycles run."""
    period = p[K.NPAR + 1]
    dt = period / steps
    rho, nu = p[K.PAR_RHO], p[K.PAR_NU]
    table = p[K.NPAR :]
    y = y0.copy()
    start = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(3)
    K.init_mode(y, 0.0, p, mode)
    for n in range(1, max_cycles + 1):
        start[:] = y
        peak = 0.0
        min_n = np.inf
        for i in range(steps + 1):
            t = i * dt
            thm, thmd, _ = curve_point(table, t)
            peak = max(peak, abs(rho * (thm - y[0]) + nu * (thmd - y[1])))
            _, _, nn, _ = K.accel(y[0], y[1], t, mode[0] != 0.0, mode[1], p)
            min_n = min(min_n, nn)
            if i < steps:
                K.step(y, t, dt, mode, p, tmp)
        out[0] = y[2] - start[2]
        out[1] = peak
        y[2] = 0.0
        if abs(y[0] - start[0]) <= tol_th and abs(y[1] - start[1]) <= tol_thd and abs(y[3] - start[3]) <= tol_xd:
            return n
    return max_cycles


def _old_series(table, params, out) -> int:
    nd = params.nondimensional()
    wn, l = nd.omega_n, nd.length_m
    p = K.schedule_params(nd, time_scaled(table, wn))
    y0 = np.array([curve_point(table, 0.0)[0], 0.0, 0.0, 0.0])
    n = _old_series_cycles(
        y0, p, OLD_STEPS, VELOCITY_TOL, VELOCITY_TOL / wn, VELOCITY_TOL / (l * wn), OPT_MAX_CYCLES, out
    )
    out[0] *= l
    out[1] *= nd.torque_Nm
    return n


def _per_call(fn, n) -> float:
    t0 = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t0) / n


def _side_by_side(one, two) -> float:
    """Wall time of one() over that of two(), run one after the other."""
    t0 = time.perf_counter()
    one()
    t1 = time.perf_counter()
    two()
    return (t1 - t0) / (time.perf_counter() - t1)


def _series_candidates(params, count, seed, spread):
    """`count` valid series eq8 curves around the default (unit-box spread `spread`)."""
    problem = GaitProblem(params, design="series", family="eq8", torque_limit_Nm=0.4)
    rng = np.random.default_rng(seed)
    tables = []
    while len(tables) < count:
        z = np.clip(problem.start() + spread * rng.standard_normal(problem.dimension), 0, 1)
        try:
            tables.append(problem.gait(z).table)
        except ValueError:
            continue
    return tables


def eq8_part(params, rounds) -> list[dict]:
    gait = Gait.default("viscoelastic")
    evaluate(gait, params)
    run_cycles(RunSetup(params, cycles=1), gait)
    ev, mj = [], []
    for _ in range(rounds):
        ev.append(_per_call(lambda: evaluate(gait, params), 2000))
        mj.append(_per_call(lambda: run_cycles(RunSetup(params, cycles=1), gait), 2))
    ratios = np.array(mj) / np.array(ev)
    return [
        figure("eq8 evaluator, one cycle, per core", 1 / min(ev), "evaluations/s", note=f"{1e6 * min(ev):.0f} us each"),
        figure(
            "eq8 evaluator / one MuJoCo closed-loop cycle",
            float(np.median(ratios)),
            "x",
            note=f"rounds {ratios.min():.0f}-{ratios.max():.0f}; MuJoCo cycle {min(mj):.3f} s CPU",
        ),
    ]


def series_part(params, rounds, spread) -> list[dict]:
    tables = _series_candidates(params, 40, 1, spread)
    out = np.empty(2)
    worst = {"new": 0.0, "replaced": 0.0}
    for t in tables:  # both against the new evaluator at 16x its default steps
        fine = evaluate_table(t, "series", params, steps=FINE_STEPS, max_cycles=OPT_MAX_CYCLES)
        if not fine.converged:
            continue
        _old_series(t, params, out)
        r = evaluate_table(t, "series", params, max_cycles=OPT_MAX_CYCLES)
        travel = abs(fine.distance_per_cycle_m) + 2 * fine.backward_slide_m + 1e-4
        for name, (d, peak) in (("new", (r.distance_per_cycle_m, r.peak_torque_Nm)), ("replaced", out)):
            worst[name] = max(
                worst[name],
                abs(d - fine.distance_per_cycle_m) / travel,
                abs(peak - fine.peak_torque_Nm) / fine.peak_torque_Nm,
            )
    old, new = [], []
    for _ in range(rounds):
        old.append(_per_call(lambda: [_old_series(t, params, out) for t in tables], 1) / len(tables))
        new.append(
            _per_call(lambda: [evaluate_table(t, "series", params, max_cycles=OPT_MAX_CYCLES) for t in tables], 1)
            / len(tables)
        )
    ratios = np.array(old) / np.array(new)
    periods = sorted(float(t[1]) for t in tables)
    # the evaluator's work grows with the period (steps of at most SERIES_MAX_DTAU): the
    # candidates of periods under 10 s, as many, from the same draw continued
    short = [t for t in _series_candidates(params, 400, 1, spread) if t[1] < 10.0][: len(tables)]
    quick = []
    for _ in range(rounds):
        quick.append(
            _per_call(lambda: [evaluate_table(t, "series", params, max_cycles=OPT_MAX_CYCLES) for t in short], 1)
            / len(short)
        )
    return [
        figure(
            "series evaluator (from rest, settled cycle, multipliers), per core",
            1 / float(np.median(new)),
            "evaluations/s",
            target=1000,
            note=f"{len(tables)} candidates, unit-box spread {spread}, periods {periods[0]:.1f}-{periods[-1]:.0f} s "
            f"(median {periods[len(periods) // 2]:.1f} s); best round {1 / min(new):.0f}/s",
        ),
        figure(
            "series evaluator on candidates of periods under 10 s, per core",
            1 / float(np.median(quick)),
            "evaluations/s",
            note=f"{len(short)} candidates",
        ),
        figure("replaced series evaluator (1024 steps/cycle), per core", 1 / float(np.median(old)), "evaluations/s"),
        figure("series evaluator / replaced", float(np.median(ratios)), "x"),
        figure(
            f"series error in settled distance or peak torque against {FINE_STEPS} steps/cycle",
            worst["new"],
            "",
            note=f"replaced: {worst['replaced']:.1e}",
        ),
    ]


def parallel_part(params, rounds) -> list[dict]:
    """The study's own tasks at its default budgets (one bound's searches of the up pass:
    default and period starts and the lower bound's optimum twice, each an equal share),
    and a generation-like batch, 2 workers against 1 in turn."""
    rng = np.random.default_rng(0)
    n_starts = len(START_PERIODS) + 1
    batches, jobs = {}, {}
    for label, design in (("eq8", "viscoelastic"), ("series", "series")):
        problem = GaitProblem(params, design=design, family="eq8", torque_limit_Nm=0.45)
        explore = STUDY_BUDGET[design] - REFINED * refine_budget(STUDY_BUDGET, design)
        budget = explore * (n_starts + 2) // (n_starts + 4)
        below = [("from below", problem.start()), ("from below, sped up", problem.start())]
        jobs[label] = search_jobs(problem, budget, 0, starts=below)
        per_task = budget // (n_starts + 2)
        # a generation-like batch (NSGA-II's path) as large as four search tasks' evaluations
        batches[label] = (
            problem,
            list(np.clip(problem.start() + 0.1 * rng.standard_normal((4 * per_task, problem.dimension)), 0, 1)),
        )
    # 1 worker (in the caller) and 2 (a local cluster) in turn, round after round: the
    # machine's speed drifts by tens of percent within minutes, so only a ratio of two
    # runs taken side by side means anything
    warm_evaluator()
    ratios: dict[tuple[str, str], list[float]] = {}
    loads: dict[tuple[str, str], list[float]] = {}
    with dask_client(2, log=None) as client:
        warm_up(client, warm_evaluator, "pd_mujoco-gait-evaluator")
        client.wait_for_workers(2)
        pools = {label: (Evaluations(problem), Evaluations(problem, client)) for label, (problem, _) in batches.items()}
        for label, (one, two) in pools.items():
            one(batches[label][1][:8])
            two(batches[label][1])  # untimed: the problem on every worker, the evaluation time measured
        for _ in range(rounds):
            for label, (one, two) in pools.items():
                Z, work = batches[label][1], jobs[label]
                ratios.setdefault(("batch", label), []).append(_side_by_side(lambda: one(Z), lambda: two(Z)))
                loads[("batch", label)] = load()
                ratios.setdefault(("searches", label), []).append(
                    _side_by_side(lambda: run_searches(work), lambda: run_searches(work, client=client))
                )
                loads[("searches", label)] = load()
        tasks = {label: two.tasks_for(len(batches[label][1])) for label, (_, two) in pools.items()}
        overhead = pools["eq8"][1].task_overhead_s
    figures = []
    for (kind, label), r in ratios.items():
        what = (
            f"{label} batch of {len(batches[label][1])} candidates"
            if kind == "batch"
            else f"{label}: {len(jobs[label])} searches of one bound (the study's tasks)"
        )
        note = f"rounds {', '.join(f'{v:.2f}' for v in r)}"
        if kind == "batch":
            note += f"; {tasks[label]} tasks (round trip {1e3 * overhead:.0f} ms)"
        figures.append(
            figure(
                f"{what}, 2 workers / 1",
                median(r),
                "x",
                target=1.7 if (kind, label) == ("batch", "eq8") else None,
                note=note,
                load_at=loads[(kind, label)],
            )
        )
    return figures


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--part", nargs="+", choices=("eq8", "series", "parallel"), default=["eq8", "series", "parallel"])
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds")
    ap.add_argument("--spread", type=float, default=0.1, help="unit-box spread of the series candidates")
    args = ap.parse_args()
    cond = conditions()
    params = Params.paper()
    figures = []
    if "eq8" in args.part:
        figures += eq8_part(params, args.rounds)
    if "series" in args.part:
        figures += series_part(params, args.rounds, args.spread)
    if "parallel" in args.part:
        figures += parallel_part(params, args.rounds)
    parts = [p for p in ("eq8", "series", "parallel") if p in args.part]
    name = "bench_gait" if len(parts) == 3 else "_".join(["bench_gait", *parts])  # a part run keeps the whole's
    report(name, figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
