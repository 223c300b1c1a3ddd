"""How the cost of the two long jobs grows: the atlas with its points, the optimiser with its
evaluation budget, each at three sizes on local clusters of 1 and of 2 workers.

For each job, worker count and size: the wall time, the time per unit of work (seconds per
atlas point, per optimiser evaluation) and, over the three sizes, the exponent b of
wall = a size^b (least squares in log-log; b = 1: the cost per unit does not change with
the size, so a cluster run's time is its size times the figure per unit, divided by the
workers' speed-up given beside it; a job with a fixed part, such as the optimiser's MuJoCo
check of its answer, has b < 1: the linear fit wall = fixed + slope size gives both). The
atlas is the paper's (h, omega) box at rho 0.5, nu 0.6 at the settle-then-decide defaults
(`AtlasSpec()`); the optimiser is `maximize_speed` on the PDC eq8 problem at 0.45 N m with
two searches. The sizes run
smallest first, 1 worker then 2 at each, so both see the same drift of the machine.

    .venv/bin/python benchmarks/bench_cost.py [--points 32 64 128] [--budgets 200 400 800]
"""

import math
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import conditions, figure, load, parser, report

from pd_mujoco import Params
from pd_mujoco.analysis.bifurcation import PAPER_RANGES
from pd_mujoco.atlas.compute import warm_kernel
from pd_mujoco.atlas.spec import AtlasSpec
from pd_mujoco.atlas.store import run_atlas
from pd_mujoco.design.optimize import maximize_speed, warm_evaluator
from pd_mujoco.design.problem import GaitProblem
from pd_mujoco.executor import dask_client, warm_up


def atlas_spec(points: int) -> AtlasSpec:
    """The paper's (h, omega) box at rho 0.5, nu 0.6, about `points` points."""
    nh = max(2, int(round(math.sqrt(points))))
    nw = max(1, points // nh)
    return AtlasSpec(
        axes=[
            ("h", tuple(np.linspace(*PAPER_RANGES["h"], nh))),
            ("omega", tuple(np.linspace(*PAPER_RANGES["omega"], nw))),
        ],
        fixed={"rho": 0.5, "nu": 0.6},
    )


def exponent(sizes: list[int], walls: list[float]) -> float:
    """b of wall = a size^b, least squares in log-log."""
    return float(np.polyfit(np.log(sizes), np.log(walls), 1)[0])


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--points", type=int, nargs=3, default=[32, 64, 128], help="atlas sizes [points]")
    ap.add_argument("--budgets", type=int, nargs=3, default=[200, 400, 800], help="optimiser budgets [evaluations]")
    args = ap.parse_args()
    cond = conditions()
    problem = GaitProblem(Params.paper(), design="pdc", family="eq8", torque_limit_Nm=0.45)
    warm_kernel()
    warm_evaluator()
    walls: dict[tuple[str, int], list[float]] = {}
    loads: dict[tuple[str, int], list[list[float]]] = {}
    with dask_client(1, log=None) as one, dask_client(2, log=None) as two:
        for client in (one, two):
            warm_up(client, warm_kernel, "pd_mujoco-kernel")
            warm_up(client, warm_evaluator, "pd_mujoco-gait-evaluator")
        clients = {1: one, 2: two}
        with tempfile.TemporaryDirectory() as tmp:
            for points in args.points:
                for workers, client in clients.items():
                    store = Path(tmp) / f"atlas_{points}_{workers}.zarr"
                    t0 = time.perf_counter()
                    run_atlas(atlas_spec(points), store, client=client)
                    walls.setdefault(("atlas", workers), []).append(time.perf_counter() - t0)
                    loads.setdefault(("atlas", workers), []).append(load())
        for budget in args.budgets:
            for workers, client in clients.items():
                t0 = time.perf_counter()
                maximize_speed(problem, budget=budget, seed=0, client=client, searches=2)
                walls.setdefault(("optimiser", workers), []).append(time.perf_counter() - t0)
                loads.setdefault(("optimiser", workers), []).append(load())
    figures = []
    for job, sizes, unit in (("atlas", args.points, "point"), ("optimiser", args.budgets, "evaluation")):
        for workers in (1, 2):
            w, at = walls[(job, workers)], loads[(job, workers)]
            who = f"{workers} worker{'s' if workers > 1 else ''}"
            for size, wall, la in zip(sizes, w, at):
                name = f"{job}, {size} {unit}s, {who}: time per {unit}"
                figures.append(figure(name, wall / size, f"s/{unit}", note=f"wall {wall:.1f} s", load_at=la))
            slope, fixed = np.polyfit(sizes, w, 1)
            b = exponent(sizes, w)
            figures.append(figure(f"{job}, {who}: exponent b of wall = a size^b", b, "", load_at=at[-1]))
            figures.append(
                figure(
                    f"{job}, {who}: marginal time per {unit} (wall = fixed + slope size)",
                    float(slope),
                    f"s/{unit}",
                    note=f"fixed {fixed:.1f} s",
                    load_at=at[-1],
                )
            )
        speedups = [a / b for a, b in zip(walls[(job, 1)], walls[(job, 2)])]
        figures.append(
            figure(
                f"{job}: 2 workers / 1 at the largest size",
                speedups[-1],
                "x",
                note="per size " + ", ".join(f"{s:.2f}" for s in speedups),
                load_at=loads[(job, 2)][-1],
            )
        )
    report("bench_cost", figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
