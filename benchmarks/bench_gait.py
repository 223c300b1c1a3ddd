"""The gait evaluator against MuJoCo's closed loop, and the optimiser's parallel speed-up.

1. One-cycle eq8 evaluations per second on one core (the default Eq. 8 gait, which ends at
   rest: one cycle from rest), against one MuJoCo closed-loop cycle of the same gait
   (`run_cycles`, 0.5 ms RK4 steps): ratio = MuJoCo seconds per cycle / evaluator seconds per
   evaluation. Rounds alternate the two, so both see the same machine load; the series
   evaluator (RK4 on the kernel until the cycle repeats) is timed beside them.
2. A batch of candidates around the default gait (like CMA-ES's first generations) evaluated over 2 worker processes against 1.
"""

import time

import numpy as np

from pd_mujoco import Params
from pd_mujoco.control import run_cycles
from pd_mujoco.gait import Gait
from pd_mujoco.gait_eval import evaluate
from pd_mujoco.optimize import GaitProblem, _Evaluations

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
    for design, n in (("viscoelastic", 4000), ("series", 120)):
        problem = GaitProblem(params, design, "eq8", 0.4)
        # candidates like a CMA-ES generation's: around the default gait
        Z = list(np.clip(problem.start() + 0.1 * rng.standard_normal((n, problem.dimension)), 0, 1))
        times = {}
        for workers in (1, 2):
            pool = _Evaluations(problem, workers)
            pool(Z[:4])  # start the processes
            t0 = time.perf_counter()
            pool(Z)
            times[workers] = time.perf_counter() - t0
            pool.close()
        print(f"{design} batch of {n}, 2 workers vs 1: {times[1] / times[2]:.2f} x "
              f"({n / times[1]:.0f} vs {n / times[2]:.0f} evaluations/s)")


if __name__ == "__main__":
    main()
