"""Closed-loop steps per second (PFL tracking, ZOH loop and mjcb_control) against bare mj_step.

All three run on the same model in the same process, one after the other; prints the rates
and the ratios to bare mj_step.
"""

import time

import mujoco

from pd_mujoco import Params, Robot, build_model
from pd_mujoco.control import MujocoTracking, TrackingLaw, control_callback
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import Profile

STEPS = 20000


def _rate(model, step) -> float:
    robot = Robot(model)
    robot.reset(theta=-Profile().theta0)
    t0 = time.perf_counter()
    for _ in range(STEPS):
        step(robot.data)
    return STEPS / (time.perf_counter() - t0)


def main() -> None:
    params = Params.paper()
    model = build_model(params)
    ctl = MujocoTracking(TrackingLaw(RunSetup(params), Profile.designed_for(params)))

    def bare(data):
        mujoco.mj_step(model, data)

    def zoh(data):
        ctl(model, data)
        mujoco.mj_step(model, data)

    base = _rate(model, bare)
    loop = _rate(model, zoh)
    with control_callback(ctl):
        cb = _rate(model, bare)
    print(f"bare mj_step (RK4):            {base:10.0f} steps/s  1.00")
    print(f"closed loop, controller+step:  {loop:10.0f} steps/s  {loop / base:.2f}")
    print(f"closed loop, mjcb_control:     {cb:10.0f} steps/s  {cb / base:.2f}")


if __name__ == "__main__":
    main()
