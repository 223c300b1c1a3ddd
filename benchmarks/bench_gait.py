"""The gait evaluator against MuJoCo's closed loop, and the optimiser's parallel speed-up.

1. One-cycle eq8 evaluations per second on one core (the default Eq. 8 gait, which ends at
   rest: one cycle from rest), against one MuJoCo closed-loop cycle of the same gait
   (`run_cycles`, 0.5 ms RK4 steps): ratio = MuJoCo seconds per cycle / evaluator seconds per
   evaluation. Rounds alternate the two, so both see the same machine load; the series
   evaluator (RK4 on the kernel until the cycle repeats) is timed beside them.
2. Parallel speed-up on `pd_mujoco.executor`'s local Dask cluster, 2 workers against 1
   (in the caller): a batch of candidates around the default gait (like an NSGA-II
   generation) in chunks per task (`optimize.Evaluations`), and whole independent searches
   as tasks (`optimize.run_searches`, what `optimize_gait.py` runs), for eq8 and series.
"""

import contextlib
import time

import numpy as np

from pd_mujoco import Params
from pd_mujoco.control import run_cycles
from pd_mujoco.gait import Gait
from pd_mujoco.gait_eval import evaluate
from pd_mujoco.executor import dask_client, warm_up
from pd_mujoco.optimize import Evaluations, GaitProblem, run_searches, search_jobs, warm_evaluator

ROUNDS = 3


def _per_call(fn, n) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main() -> None:
    params = Params.paper()
    gait = Gait.default("viscoelastic")
    series = Gait.default("series")
    evaluate(gait, params)
    evaluate(series, params)
    run_cycles(params, gait, 1)
    ev, mj, se = [], [], []
    for _ in range(ROUNDS):
        ev.append(_per_call(lambda: evaluate(gait, params), 2000))
        mj.append(_per_call(lambda: run_cycles(params, gait, 1), 2))
        se.append(_per_call(lambda: evaluate(series, params), 20))
    ratios = np.array(mj) / np.array(ev)
    print(f"eq8 evaluator, one cycle:        {1 / min(ev):9.0f} evaluations/s per core "
          f"({1e6 * min(ev):.0f} us each)")
    print(f"MuJoCo closed loop, one cycle:   {min(mj):9.3f} s  ({gait.period:.2f} s simulated)")
    print(f"evaluator / MuJoCo speed:        {ratios.min():9.0f} - {ratios.max():.0f} x  (per round)")
    print(f"series evaluator (to periodic):  {1 / min(se):9.0f} evaluations/s per core "
          f"({evaluate(series, params).cycles} cycles each)")

    rng = np.random.default_rng(0)
    batches, searches = {}, {}
    for design, n, budget in (("viscoelastic", 4000, 4000), ("series", 160, 700)):
        problem = GaitProblem(params, design, "eq8", 0.4)
        # candidates like a generation's: around the default gait
        batches[design] = list(np.clip(problem.start() + 0.1 * rng.standard_normal((n, problem.dimension)), 0, 1))
        searches[design] = search_jobs(problem, budget, 0)
    times = {}
    for workers in (1, 2):
        with (dask_client(workers, log=None) if workers > 1 else contextlib.nullcontext()) as client:
            if client is not None:
                warm_up(client, warm_evaluator, "pd_mujoco-gait-evaluator")
            for design, Z in batches.items():
                pool = Evaluations(GaitProblem(params, design, "eq8", 0.4), client)
                pool(Z)  # untimed: every process warm
                run_searches(searches[design][:2 * workers], client=client)
                t0 = time.perf_counter()
                pool(Z)
                times[("batch", design, workers)] = time.perf_counter() - t0
                t0 = time.perf_counter()
                run_searches(searches[design], client=client)
                times[("searches", design, workers)] = time.perf_counter() - t0
    for kind in ("batch", "searches"):
        for design in batches:
            t1, t2 = times[(kind, design, 1)], times[(kind, design, 2)]
            what = f"batch of {len(batches[design])}" if kind == "batch" else f"{len(searches[design])} searches"
            print(f"{design} {what}, 2 workers vs 1: {t1 / t2:.2f} x ({t1:.2f} s vs {t2:.2f} s)")


if __name__ == "__main__":
    main()
