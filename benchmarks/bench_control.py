"""The closed loop (tracking law + MuJoCo step) against bare `mj_step`, and the compiled
loop's equality with the Python controller.

Steps per second on the same model (the paper's, default contact, RK4), in rounds that
alternate: bare `mj_step` called from a compiled loop (numba, no Python per step: the
bound the compiled closed loop is held to) and from a Python loop; the compiled closed loop
(`run_cycles`' default path, `control_compiled.simulate_tracking`: the law, the step and
the record); the Python controller + `mj_step` (no record); the Python controller as
`mjcb_control`. Target: compiled closed loop >= 0.9 x bare. Then the largest difference
between `run_cycles` with the compiled and with the Python loop (angle, rate, position,
torque, normal force), on three cycles of the Eq. 8 profile (viscoelastic), of the default
spline gait (pdc) and two of a StartedGait with a torque bound and a motor: target <= 1e-12.

    .venv/bin/python benchmarks/bench_control.py [--steps 20000] [--rounds 5]
"""

import time

import mujoco
import numpy as np
from _common import alternate, conditions, figure, median, parser, ratios, report
from numba import njit, types

from pd_mujoco import Params, Robot
from pd_mujoco.control import MujocoTracking, TrackingLaw, control_callback, run_cycles
from pd_mujoco.control_compiled import law_vector, simulate_tracking, target_tables
from pd_mujoco.engines.mujoco import compiled_loop  # noqa: F401  (loads libmujoco for the bare loop)
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.motor import Motor
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.gait import Gait
from pd_mujoco.targets.started_gait import StartedGait

_mj_step = types.ExternalFunction("mj_step", types.void(types.intp, types.intp))


@njit(cache=True)
def _bare_steps(m, d, n):
    for _ in range(n):
        _mj_step(m, d)


def _equality() -> float:
    """Largest |compiled - Python| over the recorded columns of three runs."""
    params = Params.paper()
    gait = Gait.default("viscoelastic")
    runs = [
        (RunSetup(params, cycles=3, system="viscoelastic"), None),
        (RunSetup(params, cycles=3, system="pdc"), Gait.default("pdc", "spline")),
        (RunSetup(params, cycles=2, torque_limit_Nm=0.3, motor=Motor.micro_gearmotor()), StartedGait(gait, (gait,))),
    ]
    worst = 0.0
    for setup, target in runs:
        a, b = run_cycles(setup, target), run_cycles(setup, target, compiled=False)
        if len(a) != len(b):
            return float("inf")
        for col in ("t", "theta", "theta_dot", "x", "x_dot", "u", "normal_force", "friction"):
            worst = max(worst, float(np.max(np.abs(getattr(a, col) - getattr(b, col)))))
    return worst


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--steps", type=int, default=20000, help="steps per timed run")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds")
    args = ap.parse_args()
    cond = conditions()
    params = Params.paper()
    profile = Profile.designed_for(params)
    setup = RunSetup(params, duration=args.steps * 5e-4)
    model = setup.model()
    dt = model.opt.timestep
    n = args.steps
    law = TrackingLaw(setup, profile, hold=dt)
    ctl = MujocoTracking(law)
    vector = law_vector(law.params, law.kp, law.kd, law.hold, None, None, ctl.slip_speed)
    tables = target_tables(profile)
    assert tables is not None
    start = (-profile.theta0, 0.0, 0.0, 0.0)
    run_setup = setup.replace(start=start)

    def rate(loop) -> float:
        robot = Robot(model)
        robot.reset(theta=start[0])
        t0 = time.perf_counter()
        loop(robot.data)
        return n / (time.perf_counter() - t0)

    def bare_compiled(data):
        _bare_steps(model._address, data._address, n)

    def bare_python(data):
        for _ in range(n):
            mujoco.mj_step(model, data)

    def closed_compiled(data):
        simulate_tracking(run_setup, vector, *tables, model=model, reference=lambda: None)

    def closed_python(data):
        for _ in range(n):
            ctl(model, data)
            mujoco.mj_step(model, data)

    def callback(data):
        with control_callback(ctl):
            for _ in range(n):
                mujoco.mj_step(model, data)

    loops = {
        "bare_compiled": bare_compiled,
        "bare_python": bare_python,
        "closed_compiled": closed_compiled,
        "closed_python": closed_python,
        "callback": callback,
    }
    for loop in loops.values():  # compile, warm up
        rate(loop)
    got = alternate({k: (lambda f=f: rate(f)) for k, f in loops.items()}, args.rounds)
    base = got["bare_compiled"]
    rc = ratios(got["closed_compiled"], base)
    figures = [
        figure("bare mj_step, compiled loop", median(base), "steps/s"),
        figure("bare mj_step, Python loop", median(got["bare_python"]), "steps/s"),
        figure(
            "compiled closed loop (recorded) / bare compiled mj_step",
            median(rc),
            "x",
            target=0.9,
            note=f"rounds {min(rc):.2f}-{max(rc):.2f}",
        ),
        figure(
            "compiled closed loop / bare Python mj_step",
            median(ratios(got["closed_compiled"], got["bare_python"])),
            "x",
        ),
        figure("Python controller + mj_step / bare compiled", median(ratios(got["closed_python"], base)), "x"),
        figure("Python controller as mjcb_control / bare compiled", median(ratios(got["callback"], base)), "x"),
        figure("max |compiled - Python| trajectory difference", _equality(), "", target=1e-12, at_most=True),
    ]
    report("bench_control", figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
