"""Simulated seconds per wall second: the reference ODE beside MuJoCo, on the paper scenario.

    python benchmarks/bench_reference.py [--periods N] [--repeats R]

Both engines run the Eq. 7 excitation at the paper's values for N periods in the same
process, interleaved, best of R; the ratio is reference over MuJoCo. MuJoCo records every
0.5 ms step (as `simulate_mujoco` does); the reference records at the same interval.
"""

from __future__ import annotations

import time

from _common import parser, tee_output

from pd_mujoco import Params
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.mujoco.model import build_model
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--periods", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    tee_output("bench_reference", not args.no_save)
    p, ex = Params.paper(), Excitation(1.0, 1.7)
    duration = args.periods * ex.period(p)
    model = build_model(p)
    dt = model.opt.timestep

    def inputs(t):
        return ex.inputs(t, p)

    runs = {
        "reference (DOP853, rtol 1e-10)": lambda: simulate_reference(
            RunSetup(p, duration=duration), inputs=inputs, sample_dt=dt
        ),
        "reference (DOP853, rtol 1e-7)": lambda: simulate_reference(
            RunSetup(p, duration=duration), inputs=inputs, sample_dt=dt, rtol=1e-7, atol=1e-9
        ),
        "mujoco (RK4, 0.5 ms)": lambda: simulate_mujoco(RunSetup(p, duration=duration), inputs=inputs, model=model),
    }
    best = {name: float("inf") for name in runs}
    for _ in range(args.repeats):
        for name, run in runs.items():
            t0 = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - t0)
    base = duration / best["mujoco (RK4, 0.5 ms)"]
    print(f"paper scenario, {duration:.3f} s simulated, best of {args.repeats}")
    for name, wall in best.items():
        rate = duration / wall
        print(f"  {name:32s} {rate:8.1f} sim s / wall s   x{rate / base:5.2f} vs MuJoCo")


if __name__ == "__main__":
    main()
