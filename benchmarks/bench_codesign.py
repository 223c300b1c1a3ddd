"""The joint map's throughput on 2 Dask workers against 1, side by side in one run.

Prints map cells per second (wall, and per CPU second of the workers and the client, which
other jobs on a shared machine change less) of the same map (`JointMapSpec`: both designs
at 0.45 N m, --grid x --grid cells, --budget evaluations per search, store writes included)
on a local cluster of 1 worker and of 2 (started and warmed beforehand), in interleaved
rounds, the best round of each kept; and the dependency bound: the speed-up the map's
warm-start order allows on 2 workers (cells / the most cells 2 workers can run in its
rounds of ready cells, cells costing alike). Target: 2 workers >= 1.7 x 1 worker.

    python benchmarks/bench_codesign.py [--grid 7] [--budget 40] [--repeats 2]
"""

import tempfile
import time
from pathlib import Path

from _common import conditions, figure, parser, report

from pd_mujoco.design.joint_map import JointMapSpec, compute_map, create_store
from pd_mujoco.executor import dask_client


def _cpu(client) -> float:
    """CPU seconds used so far by the workers and by this (the client's) process."""
    return sum(client.run(time.process_time).values()) + time.process_time()


def map_rate(spec: JointMapSpec, client, folder: Path) -> tuple[float, float]:
    """(cells per wall second, cells per CPU second) of one map, store writes included."""
    store = folder / f"m{time.perf_counter_ns()}.zarr"
    create_store(store, spec)
    t0, c0 = time.perf_counter(), _cpu(client)
    compute_map(spec, store, client=client)
    n = len(spec.designs) * spec.cells**2
    return n / (time.perf_counter() - t0), n / (_cpu(client) - c0)


def dependency_bound(spec: JointMapSpec, workers: int = 2) -> float:
    """The speed-up on `workers` the warm-start order allows: the cells at Manhattan
    distance r from the centre (of every design) form round r; round r takes
    ceil(n_r / workers) cell times."""
    c0 = spec.centre
    rounds: dict[int, int] = {}
    for i in range(spec.cells):
        for j in range(spec.cells):
            r = abs(i - c0) + abs(j - c0)
            rounds[r] = rounds.get(r, 0) + len(spec.designs)
    total = sum(rounds.values())
    return total / sum(-(-n // workers) for n in rounds.values())


def main():
    ap = parser(__doc__)
    ap.add_argument("--grid", type=int, default=7, help="cells per axis (default 7)")
    ap.add_argument("--budget", type=int, default=40, help="evaluations per cell search (default 40)")
    ap.add_argument("--repeats", type=int, default=2, help="interleaved rounds; the best of each is kept")
    args = ap.parse_args()
    cond = conditions()
    spec = JointMapSpec(cells=args.grid, budget=args.budget)
    best: dict[int, tuple[float, float]] = {}
    with (
        tempfile.TemporaryDirectory() as tmp,
        dask_client(workers=1, log=None) as one,
        dask_client(workers=2, log=None) as two,
    ):
        for client in (one, two):  # warm the workers' evaluator before timing
            map_rate(JointMapSpec(cells=2, budget=10), client, Path(tmp))
        for _ in range(args.repeats):
            for n, client in ((1, one), (2, two)):
                wall, cpu = map_rate(spec, client, Path(tmp))
                old = best.get(n, (0.0, 0.0))
                best[n] = (max(old[0], wall), max(old[1], cpu))
    ratio = best[2][0] / best[1][0]
    bound = dependency_bound(spec)
    print(f"map {args.grid} x {args.grid} x {len(spec.designs)} designs, {args.budget} evaluations per search")
    for n, (wall, cpu) in best.items():
        print(f"  {n} worker(s): {wall:.3f} cells/s wall, {cpu:.3f} cells per CPU s")
    print(f"2 workers / 1 worker = {ratio:.2f} (wall), target >= 1.7; dependency bound {bound:.2f}")
    figures = [
        figure("map cells per second, 1 worker", best[1][0], "cells/s"),
        figure("map cells per second, 2 workers", best[2][0], "cells/s"),
        figure("map throughput, 2 workers / 1", ratio, "x", target=1.7, note=f"dependency bound {bound:.2f}"),
    ]
    report("bench_codesign", figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
