"""The atlas on Dask against itself and against direct kernel calls, side by side in one run.

Prints points per second over the same grid (h x omega, 100 + 100 periods, Lyapunov on,
reference kernel) for:
- direct `run_reference` calls in this process, one numba thread (no Dask, no store);
- the atlas on a local cluster of 1 worker and of 2 workers (store writes included, the
  cluster started and warmed beforehand), at the default chunk size and at others.
Targets: 2 workers >= 1.7 x 1 worker; the atlas per core >= 0.9 x direct kernel calls.

    python benchmarks/bench_atlas.py [--points 160] [--chunks 16,64,256]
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
    nh = max(2, int(round(np.sqrt(points * 2))))
    nw = max(1, points // nh)
    # period-1 orbits well inside the floor contact (h <= 1), the cost of a typical point
    return AtlasSpec(axes=[("h", tuple(np.linspace(0.3, 1.0, nh))), ("omega", tuple(np.linspace(1.6, 2.4, nw)))],
                     n_transient=100, n_periods=100, lyapunov=True)


def direct_rate(spec: AtlasSpec) -> float:
    warm_kernel()
    cases = [make_case({"h": h, "omega": w}) for h in spec.axes[0][1] for w in spec.axes[1][1]]
    t0 = time.perf_counter()
    run_reference(cases, spec.n_transient, spec.n_periods, lyapunov=True, workers=1)
    return len(cases) / (time.perf_counter() - t0)


def atlas_rate(spec: AtlasSpec, client, folder: Path) -> float:
    store = folder / f"a{time.perf_counter_ns()}.zarr"
    t0 = time.perf_counter()
    run_atlas(spec, store, client=client)
    return spec.size / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=160)
    ap.add_argument("--chunks", default=f"16,{DEFAULT_CHUNK_POINTS},256")
    args = ap.parse_args()
    spec = grid(args.points)
    chunks = [int(c) for c in args.chunks.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        direct = direct_rate(spec)
        rows.append(("direct run_reference, 1 thread", direct, 1))
        for n in (1, 2):
            with dask_client(workers=n, log=None) as client:
                atlas_rate(AtlasSpec(axes=[("h", (0.5, 0.6))], n_transient=2, n_periods=2), client, Path(tmp))
                for c in chunks:
                    s = dataclasses.replace(spec, chunk_points=c)
                    rows.append((f"atlas, {n} worker(s), chunk {c}", atlas_rate(s, client, Path(tmp)), n))
        direct_after = direct_rate(spec)
    print(f"grid {spec.shape[0]} x {spec.shape[1]} = {spec.size} points, {spec.n_transient} + {spec.n_periods} "
          f"periods, Lyapunov on; direct rate before / after the atlas runs: {direct:.1f} / {direct_after:.1f} pt/s")
    base = (direct + direct_after) / 2
    print(f"{'':36s}{'points/s':>10s}{'per core vs direct':>20s}")
    for name, rate, n in rows:
        print(f"{name:36s}{rate:10.1f}{rate / n / base:20.2f}")
    for c in chunks:
        one = next(r for nm, r, n in rows if n == 1 and nm.endswith(f"chunk {c}"))
        two = next(r for nm, r, n in rows if n == 2 and nm.endswith(f"chunk {c}"))
        print(f"chunk {c}: 2 workers / 1 worker = {two / one:.2f}   target >= 1.7")
    print("atlas per core / direct: target >= 0.90")


if __name__ == "__main__":
    main()
