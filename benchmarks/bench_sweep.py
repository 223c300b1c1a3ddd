"""Sweep engines against bare MuJoCo, side by side in one run.

Prints: the bare single-thread `mj_step` rate on this model (open-loop excitation
controls), the MuJoCo sweep rate per thread (`run_mujoco`, mujoco.rollout), the reference
kernel rate per core (`run_kernel`), and the wall time of the default diagram (200
values of h, 100 transient + 100 sampled periods, kernel). Rates are in steps/s
and in simulated seconds per wall second (the kernel's step is 2 pi / (256 omega omega_n),
5x MuJoCo's 0.5 ms at omega = 1.7). Targets: MuJoCo sweep >= 80 % of bare per thread;
kernel >= 20x bare per core (in simulated time); default diagram < 120 s on two cores.

    python benchmarks/bench_sweep.py [--threads 2]
"""

import time

import mujoco
import numpy as np
from _common import parser, tee_output

from pd_mujoco import Params
from pd_mujoco.analysis import make_case, orbit_diagram
from pd_mujoco.engines.mujoco.model import Robot, build_model
from pd_mujoco.engines.mujoco.rollouts import mujoco_steps_per_period
from pd_mujoco.engines.sweeps import SweepOptions, run_kernel, run_mujoco
from pd_mujoco.targets.excitation import Excitation


def bare_rate(nsteps=20000):
    params = Params.paper()
    model = build_model(params)
    robot = Robot(model)
    robot.reset()
    ctrl = Excitation().controls(np.arange(nsteps) * model.opt.timestep, params)
    data = robot.data
    t0 = time.perf_counter()
    for i in range(nsteps):
        data.ctrl[:] = ctrl[i]
        mujoco.mj_step(model, data)
    return nsteps / (time.perf_counter() - t0), model.opt.timestep


def main():
    ap = parser(__doc__)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    tee_output("bench_sweep", not args.no_save)
    nth = args.threads
    bare, dt = bare_rate()
    params = Params.paper()
    period = Excitation().period(params)

    cases = [make_case({"h": h}) for h in np.linspace(0.3, 1.2, 4 * nth)]
    n_tr, n_per = 5, 10
    t0 = time.perf_counter()
    run_mujoco(cases, SweepOptions(n_tr, n_per, workers=nth))
    wall = time.perf_counter() - t0
    mj_steps = len(cases) * (n_tr + n_per) * mujoco_steps_per_period(period, dt)  # as run_mujoco steps
    mj_rate = mj_steps / wall / nth

    run_kernel(cases[:2], SweepOptions(1, 2, workers=1))  # compile
    rcases = [make_case({"h": h}) for h in np.linspace(0.3, 1.2, 64)]
    t0 = time.perf_counter()
    run_kernel(rcases, SweepOptions(100, 100, workers=1))
    wall_r = time.perf_counter() - t0
    k_rate = len(rcases) * 200 * 256 / wall_r
    k_dt = period / 256

    t0 = time.perf_counter()
    orbit_diagram("h", np.linspace(0.15, 2.1, 200), n_transient=100, n_periods=100, workers=2)
    wall_d = time.perf_counter() - t0

    print(f"{'':34s}{'steps/s':>12s}{'sim s / s':>12s}{'vs bare':>10s}")
    print(f"{'bare mj_step, 1 thread':34s}{bare:12.0f}{bare * dt:12.1f}{1.0:10.2f}")
    print(
        f"{f'MuJoCo sweep, per thread ({nth})':34s}{mj_rate:12.0f}{mj_rate * dt:12.1f}{mj_rate / bare:10.2f}"
        f"   target >= 0.80"
    )
    print(
        f"{'reference kernel, 1 core':34s}{k_rate:12.0f}{k_rate * k_dt:12.1f}{k_rate * k_dt / (bare * dt):10.1f}"
        f"   target >= 20 (simulated time)"
    )
    print(f"default diagram (200 h x 200 periods, reference, 2 threads): {wall_d:.1f} s   target < 120 s")


if __name__ == "__main__":
    main()
