"""The atlas on Dask against itself and against direct kernel calls, side by side in one run.

Prints points per second over the same grid (h x omega, the kernel, exponents on) for:
- direct `run_kernel` calls in this process, one numba thread, 100 + 100 periods (no
  Dask, no store, no decision);
- the atlas at the former defaults (100 transient periods, then one block of 100: the same
  kernel work as the former fixed-count rule) and at the settle-then-decide defaults
  (`AtlasSpec()`: blocks until decided), each on a local cluster of 1 worker and of 2
  workers (store writes included, the cluster started and warmed beforehand), with tasks of
  at most `atlas.TASK_POINTS` points (a chunk split into strided shares) or of the sizes
  given by --task-points (the chunk size: one task per chunk);
- the mean periods per point of each (from the store's `periods_used`), and the balance
  bound of the 2-worker runs (`balance_bound`: the speed-up the tasks' spread of periods
  allows, whatever the machine's load).
Each rate is also given per CPU second (the workers' and the client's), which other jobs
on a shared machine change less than wall time; the contenders run in interleaved rounds
and the best round of each is kept. Targets: 2 workers >= 1.7 x 1 worker; the atlas per
core >= 0.9 x direct kernel calls (former defaults: the same work).

    python benchmarks/bench_atlas.py [--points 1024] [--chunks 64] [--task-points 8] [--rho 0.5 --nu 0.6]

The grid is the paper's (h, omega) box at (rho, nu) (default 0.5, 0.6: period-1, period-k
and chaos, as an atlas meets them). It must hold many tasks per worker, or the last ones
leave a worker idle and the 2-worker ratio measures that: a point runs until it is decided,
so chunks differ in cost (those over chaos take the longest); compare --task-points 64,8.
"""

import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import parser, tee_output

from pd_mujoco.analysis import make_case
from pd_mujoco.analysis.bifurcation import PAPER_RANGES
from pd_mujoco.atlas.compute import warm_kernel
from pd_mujoco.atlas.spec import DEFAULT_CHUNK_POINTS, TASK_POINTS, AtlasSpec
from pd_mujoco.atlas.store import open_atlas, run_atlas
from pd_mujoco.engines.sweeps import SweepOptions, run_kernel
from pd_mujoco.executor import dask_client


def grid(points: int, rho: float, nu: float) -> AtlasSpec:
    """The paper's (h, omega) box at (rho, nu), about `points` points, the new defaults."""
    nh = max(2, int(round(np.sqrt(points))))
    nw = max(1, points // nh)
    return AtlasSpec(
        axes=[
            ("h", tuple(np.linspace(*PAPER_RANGES["h"], nh))),
            ("omega", tuple(np.linspace(*PAPER_RANGES["omega"], nw))),
        ],
        fixed={"rho": rho, "nu": nu},
    )


def former(spec: AtlasSpec) -> AtlasSpec:
    """The former defaults' work: 100 transient periods, one block of 100 (with exponents)."""
    return dataclasses.replace(spec, n_transient=100, n_periods=100, max_periods=100)


def direct_rate(spec: AtlasSpec) -> tuple[float, float]:
    """(points per wall second, points per CPU second) of direct kernel calls, one thread,
    100 + 100 periods."""
    warm_kernel()
    cases = [make_case({"h": h, "omega": w, **spec.fixed}) for h in spec.axes[0][1] for w in spec.axes[1][1]]
    t0, c0 = time.perf_counter(), time.process_time()
    run_kernel(cases, SweepOptions(100, 100, lyapunov=True, workers=1))
    return len(cases) / (time.perf_counter() - t0), len(cases) / (time.process_time() - c0)


def _cpu(client) -> float:
    """CPU seconds used so far by the workers and by this (the client's) process."""
    return sum(client.run(time.process_time).values()) + time.process_time()


def atlas_rate(spec: AtlasSpec, client, folder: Path, task_points: int = TASK_POINTS) -> tuple:
    """(points per wall second, points per CPU second of workers + client, mean periods per
    point, `balance_bound` on 2 workers), store writes included, tasks of at most
    `task_points` points."""
    store = folder / f"a{time.perf_counter_ns()}.zarr"
    t0, c0 = time.perf_counter(), _cpu(client)
    run_atlas(spec, store, client=client, task_points=task_points)
    rates = spec.size / (time.perf_counter() - t0), spec.size / (_cpu(client) - c0)
    periods = open_atlas(store)["periods_used"].values
    return rates + (float(periods.mean()), balance_bound(spec, periods, task_points))


def balance_bound(spec: AtlasSpec, periods: np.ndarray, task_points: int, workers: int = 2) -> float:
    """The speed-up `workers` workers could reach over one if a point cost its periods run and
    nothing else: the tasks (`run_atlas`'s, in its order) handed to whichever worker is free
    first; total cost / the last worker's finish. Independent of the machine's load.
    periods: (spec.shape) periods per point (the store's `periods_used`)."""
    free = [0.0] * workers
    for i in range(spec.n_chunks):
        block = periods[tuple(spec.chunk_region(i).values())].ravel()
        parts = -(-block.size // task_points)
        for j in range(parts):
            k = int(np.argmin(free))
            free[k] += float(block[j::parts].sum())
    return float(periods.sum()) / max(free)


def main():
    ap = parser(__doc__)
    ap.add_argument("--points", type=int, default=1024)
    ap.add_argument("--chunks", default=f"{DEFAULT_CHUNK_POINTS}")
    ap.add_argument("--task-points", default=f"{TASK_POINTS}", help="points per task at most (comma list)")
    ap.add_argument("--rho", type=float, default=0.5)
    ap.add_argument("--nu", type=float, default=0.6)
    ap.add_argument("--repeats", type=int, default=2, help="interleaved rounds; the best of each is kept")
    args = ap.parse_args()
    tee_output("bench_atlas", not args.no_save)
    spec = grid(args.points, args.rho, args.nu)
    chunks = [int(c) for c in args.chunks.split(",")]
    tasks = [int(t) for t in args.task_points.split(",")]
    best = {}

    def keep(name, n, rates):
        old = best.get(name, (0.0, 0.0, n, 200.0, None))
        rest = rates[2:] if len(rates) > 2 else (200.0, None)
        best[name] = (max(old[0], rates[0]), max(old[1], rates[1]), n, *rest)

    with (
        tempfile.TemporaryDirectory() as tmp,
        dask_client(workers=1, log=None) as one,
        dask_client(workers=2, log=None) as two,
    ):
        for client in (one, two):  # start the workers' kernels before timing
            atlas_rate(
                AtlasSpec(axes=[("h", (0.5, 0.6))], n_transient=2, n_periods=8, max_periods=8), client, Path(tmp)
            )
        # rounds interleave the contenders, so that other jobs on the machine hit them alike
        for _ in range(args.repeats):
            keep("direct run_kernel, 1 thread", 1, direct_rate(spec))
            for c in chunks:
                for t in tasks:
                    for kind, s in (("former", former(spec)), ("new", spec)):
                        s = dataclasses.replace(s, chunk_points=c)
                        for n, client in ((1, one), (2, two)):
                            keep(
                                f"atlas {kind}, {n} worker(s), chunk {c}, task {t}",
                                n,
                                atlas_rate(s, client, Path(tmp), t),
                            )
    wall0, cpu0 = best["direct run_kernel, 1 thread"][:2]
    print(
        f"grid {spec.shape[0]} x {spec.shape[1]} = {spec.size} points over the paper's (h, omega) box at rho "
        f"{args.rho:g}, nu {args.nu:g}, exponents on; former: 100 + 100 periods; new: {spec.n_transient} transient, "
        f"blocks of {spec.n_periods} up to {spec.max_periods}; best of {args.repeats} interleaved rounds"
    )
    print(
        f"{'':48s}{'pt/s wall':>10s}{'per core / direct':>19s}{'pt per CPU s':>14s}{'/ direct':>10s}"
        f"{'ms CPU / pt':>13s}{'periods / pt':>14s}"
    )
    for name, (wall, cpu, n, used, _) in best.items():
        print(
            f"{name:48s}{wall:10.1f}{wall / n / wall0:19.2f}{cpu:14.1f}{cpu / cpu0:10.2f}{1e3 / cpu:13.1f}{used:14.0f}"
        )
    for c in chunks:
        for t in tasks:
            at = f"chunk {c}, task {t}"
            for kind in ("former", "new"):
                ratio = best[f"atlas {kind}, 2 worker(s), {at}"][0] / best[f"atlas {kind}, 1 worker(s), {at}"][0]
                bound = best[f"atlas {kind}, 2 worker(s), {at}"][4]
                print(
                    f"{kind} defaults, {at}: 2 workers / 1 worker = {ratio:.2f} (wall)   target >= 1.7   "
                    f"(balance bound from the periods per point: {bound:.2f})"
                )
            cost = best[f"atlas former, 1 worker(s), {at}"][1] / best[f"atlas new, 1 worker(s), {at}"][1]
            print(f"{at}: cost per point, new / former defaults = {cost:.2f} (CPU, 1 worker)")
    print(
        "atlas per core / direct: target >= 0.90 for the former defaults (wall, idle machine; the CPU column is "
        "load-independent)"
    )


if __name__ == "__main__":
    main()
