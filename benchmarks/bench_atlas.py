"""The atlas on Dask against itself and against direct kernel calls, side by side in one run.

Prints points per second over the same grid (h x omega, 100 + 100 periods, Lyapunov on,
reference kernel) for:
- direct `run_reference` calls in this process, one numba thread (no Dask, no store);
- the atlas on a local cluster of 1 worker and of 2 workers (store writes included, the
  cluster started and warmed beforehand), at the default chunk size and at others.
Each rate is also given per CPU second (the workers' and the client's), which other jobs
on a shared machine change less than wall time; the contenders run in interleaved rounds
and the best round of each is kept. Targets: 2 workers >= 1.7 x 1 worker; the atlas per
core >= 0.9 x direct kernel calls.

    python benchmarks/bench_atlas.py [--points 1024] [--chunks 16,64]

The grid must hold many chunks per worker (1024 points: 16 chunks of 64), or the last
chunks leave a worker idle and the 2-worker ratio measures that instead.
"""

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from pd_mujoco.analysis import make_case
from pd_mujoco.analysis.engines import run_reference
from pd_mujoco.atlas import DEFAULT_CHUNK_POINTS, AtlasSpec, run_atlas, warm_kernel
from pd_mujoco.executor import dask_client


def grid(points: int) -> AtlasSpec:
    nh = max(2, int(round(np.sqrt(points))))
    nw = max(1, points // nh)
    # period-1 orbits well inside the floor contact (h <= 1), the cost of a typical point
    return AtlasSpec(axes=[("h", tuple(np.linspace(0.3, 1.0, nh))), ("omega", tuple(np.linspace(1.6, 2.4, nw)))],
                     n_transient=100, n_periods=100, lyapunov=True)


def direct_rate(spec: AtlasSpec) -> tuple[float, float]:
    """(points per wall second, points per CPU second) of direct kernel calls, one thread."""
    warm_kernel()
    cases = [make_case({"h": h, "omega": w}) for h in spec.axes[0][1] for w in spec.axes[1][1]]
    t0, c0 = time.perf_counter(), time.process_time()
    run_reference(cases, spec.n_transient, spec.n_periods, lyapunov=True, workers=1)
    return len(cases) / (time.perf_counter() - t0), len(cases) / (time.process_time() - c0)


def _cpu(client) -> float:
    """CPU seconds used so far by the workers and by this (the client's) process."""
    return sum(client.run(time.process_time).values()) + time.process_time()


def atlas_rate(spec: AtlasSpec, client, folder: Path) -> tuple[float, float]:
    """(points per wall second, points per CPU second of workers + client), store writes included."""
    store = folder / f"a{time.perf_counter_ns()}.zarr"
    t0, c0 = time.perf_counter(), _cpu(client)
    run_atlas(spec, store, client=client)
    return spec.size / (time.perf_counter() - t0), spec.size / (_cpu(client) - c0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1024)
    ap.add_argument("--chunks", default=f"16,{DEFAULT_CHUNK_POINTS}")
    ap.add_argument("--repeats", type=int, default=2, help="interleaved rounds; the best of each is kept")
    args = ap.parse_args()
    spec = grid(args.points)
    chunks = [int(c) for c in args.chunks.split(",")]
    best = {}

    def keep(name, n, rates):
        old = best.get(name, (0.0, 0.0, n))
        best[name] = (max(old[0], rates[0]), max(old[1], rates[1]), n)

    with tempfile.TemporaryDirectory() as tmp, dask_client(workers=1, log=None) as one, \
            dask_client(workers=2, log=None) as two:
        for client in (one, two):  # start the workers' kernels before timing
            atlas_rate(AtlasSpec(axes=[("h", (0.5, 0.6))], n_transient=2, n_periods=2), client, Path(tmp))
        # rounds interleave the contenders, so that other jobs on the machine hit them alike
        for _ in range(args.repeats):
            keep("direct run_reference, 1 thread", 1, direct_rate(spec))
            for c in chunks:
                s = dataclasses.replace(spec, chunk_points=c)
                for n, client in ((1, one), (2, two)):
                    keep(f"atlas, {n} worker(s), chunk {c}", n, atlas_rate(s, client, Path(tmp)))
    wall0, cpu0, _ = best["direct run_reference, 1 thread"]
    print(f"grid {spec.shape[0]} x {spec.shape[1]} = {spec.size} points, {spec.n_transient} + {spec.n_periods} "
          f"periods, Lyapunov on; best of {args.repeats} interleaved rounds")
    print(f"{'':34s}{'pt/s wall':>10s}{'per core / direct':>19s}{'pt per CPU s':>14s}{'/ direct':>10s}")
    for name, (wall, cpu, n) in best.items():
        print(f"{name:34s}{wall:10.1f}{wall / n / wall0:19.2f}{cpu:14.1f}{cpu / cpu0:10.2f}")
    for c in chunks:
        ratio = best[f"atlas, 2 worker(s), chunk {c}"][0] / best[f"atlas, 1 worker(s), chunk {c}"][0]
        print(f"chunk {c}: 2 workers / 1 worker = {ratio:.2f} (wall)   target >= 1.7")
    print("atlas per core / direct: target >= 0.90 (wall, idle machine; the CPU column is load-independent)")


if __name__ == "__main__":
    main()
