"""The atlas on Dask against itself and against direct kernel calls, side by side in one run.

Prints points per second over the same grid (h x omega, 100 + 100 periods, Lyapunov on,
reference kernel) for:
- direct `run_reference` calls in this process, one numba thread (no Dask, no store);
- the atlas on a local cluster of 1 worker and of 2 workers (store writes included, the
  cluster started and warmed beforehand), at the default chunk size and at others.
Targets: 2 workers >= 1.7 x 1 worker; the atlas per core >= 0.9 x direct kernel calls.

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
    args = ap.parse_args()
    spec = grid(args.points)
    chunks = [int(c) for c in args.chunks.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        direct = direct_rate(spec)
        rows.append(("direct run_reference, 1 thread", *direct, 1))
        for n in (1, 2):
            with dask_client(workers=n, log=None) as client:
                atlas_rate(AtlasSpec(axes=[("h", (0.5, 0.6))], n_transient=2, n_periods=2), client, Path(tmp))
                for c in chunks:
                    s = dataclasses.replace(spec, chunk_points=c)
                    rows.append((f"atlas, {n} worker(s), chunk {c}", *atlas_rate(s, client, Path(tmp)), n))
        direct_after = direct_rate(spec)
    print(f"grid {spec.shape[0]} x {spec.shape[1]} = {spec.size} points, {spec.n_transient} + {spec.n_periods} "
          f"periods, Lyapunov on; direct rate before / after: {direct[0]:.1f} / {direct_after[0]:.1f} pt/s "
          f"(wall), {direct[1]:.1f} / {direct_after[1]:.1f} pt/s (CPU)")
    wall0 = (direct[0] + direct_after[0]) / 2
    cpu0 = (direct[1] + direct_after[1]) / 2
    print(f"{'':34s}{'pt/s wall':>10s}{'per core / direct':>19s}{'pt per CPU s':>14s}{'/ direct':>10s}")
    for name, wall, cpu, n in rows:
        print(f"{name:34s}{wall:10.1f}{wall / n / wall0:19.2f}{cpu:14.1f}{cpu / cpu0:10.2f}")
    for c in chunks:
        one = next(r for r in rows if r[3] == 1 and r[0].endswith(f"chunk {c}"))
        two = next(r for r in rows if r[3] == 2 and r[0].endswith(f"chunk {c}"))
        print(f"chunk {c}: 2 workers / 1 worker = {two[1] / one[1]:.2f} (wall)   target >= 1.7")
    print("atlas per core / direct: target >= 0.90 (wall on an idle machine; the CPU column is load-independent)")


if __name__ == "__main__":
    main()
