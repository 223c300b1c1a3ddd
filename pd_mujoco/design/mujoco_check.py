"""An optimised gait re-run in MuJoCo's closed loop from rest, with the torque bound as the
actuator's ctrlrange: distance, peak torque and the agreement with the evaluator.

    setup = check_setup(gait, params, torque_limit_Nm=0.45, motor=motor, contact=contact)
    check = mujoco_check(gait, result, setup, startup)

The check's model is built once (`setup.model()`, the bound as its ctrlrange) and run twice:
saturated, and (tracked gaits) unsaturated on the same model with the limit lifted."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..engines.mujoco.model import ContactSettings, without_torque_limit
from ..engines.setup import RunSetup
from ..motor import Motor
from ..params import Params
from ..targets.gait import Gait, design_system
from ..targets.started_gait import StartedGait
from ..targets.target import MOTOR, PENDULUM
from .gait_eval import GaitResult
from .problem import FROM_REST_CYCLES, MUJOCO_CHECK_CYCLES, MUJOCO_CHECK_TOLERANCE, SATURATION_TOLERANCE, TORQUE_SLACK

__all__ = ["mujoco_check", "check_setup", "MujocoCheck", "rest_state"]


@dataclass(frozen=True)
class MujocoCheck:
    """A gait re-run in MuJoCo from rest, through its settling and `MUJOCO_CHECK_CYCLES`
    settled cycles, with the torque bound as the actuator's ctrlrange (saturated) and
    without (pdc, viscoelastic): per-cycle distances [m] and the peak |motor torque| [N m]
    of the whole run for each; the settled distance per cycle (mean over the last
    `MUJOCO_CHECK_CYCLES`) and the from-rest mean speed over the first cycles; their
    relative errors against the evaluator; the saturated/unsaturated distance difference;
    whether all agree (`agrees`); and the saturated run's trajectory and torque."""

    cycles: int
    distances_m: tuple
    peak_torque_Nm: float
    unsaturated_distances_m: tuple | None
    unsaturated_peak_torque_Nm: float | None
    distance_per_cycle_m: float
    from_rest_speed_m_per_s: float
    rel_err_distance: float
    rel_err_from_rest: float
    rel_err_peak_torque: float
    saturation_effect: float | None
    within_bound: bool
    agrees: bool
    trajectory: object
    torque: np.ndarray

    def as_dict(self) -> dict:
        return {
            "cycles_from_rest": self.cycles,
            "distance_per_cycle_m": self.distance_per_cycle_m,
            "from_rest_speed_m_per_s": self.from_rest_speed_m_per_s,
            "peak_torque_from_rest_Nm": self.peak_torque_Nm,
            "unsaturated_peak_torque_from_rest_Nm": self.unsaturated_peak_torque_Nm,
            "per_cycle_distance_m": list(self.distances_m),
            "unsaturated_per_cycle_distance_m": None
            if self.unsaturated_distances_m is None
            else list(self.unsaturated_distances_m),
            "rel_err_distance": self.rel_err_distance,
            "rel_err_from_rest_speed": self.rel_err_from_rest,
            "rel_err_peak_torque": self.rel_err_peak_torque,
            "saturated_vs_unsaturated_distance": self.saturation_effect,
            "saturated": self.unsaturated_distances_m is not None,
            "peak_within_bound": self.within_bound,
            "within_tolerance": self.agrees,
            "tolerance": MUJOCO_CHECK_TOLERANCE,
            "saturation_tolerance": SATURATION_TOLERANCE,
        }


def rest_state(gait: Gait) -> tuple:
    """(theta, theta', x, x') at the start of a run from rest (`RunSetup.start`): the curve's
    start for a tracked gait, the pendulum at rest at the motor angle's start for a series
    gait; the base at rest at x = 0."""
    a, w = gait.start
    return (a, 0.0, 0.0, 0.0) if gait.drives == MOTOR else (a, w, 0.0, 0.0)


def check_setup(
    gait: Gait,
    params: Params,
    torque_limit_Nm: float,
    motor: Motor | None = None,
    contact: ContactSettings | None = None,
    from_rest_cycles: int = FROM_REST_CYCLES,
) -> RunSetup:
    """The `RunSetup` of `mujoco_check` for `gait` at `params`: its design's system, from rest
    (`rest_state`), the bound `torque_limit_Nm` [N m] (with `motor`, its stall torque),
    `contact` (`ContactSettings()` if None) and cycles = `from_rest_cycles`, the first cycles
    whose mean speed is compared with the evaluator's."""
    return RunSetup(
        params,
        cycles=from_rest_cycles,
        system=design_system(gait.design),
        contact=ContactSettings() if contact is None else contact,
        torque_limit_Nm=torque_limit_Nm,
        motor=motor,
        start=rest_state(gait),
    )


def _motor_torque(tr, gait: Gait, motor: Motor | None) -> np.ndarray:
    """The motor's torque along a run [N m]: the one it gives the pendulum (u) or the series
    spring, plus its rotor's, J_r times the motor's acceleration (a difference quotient)."""
    from ..analysis.metrics import motor_torque_and_speed

    torque, speed = motor_torque_and_speed(tr, gait)
    if motor is None or motor.rotor_inertia_kg_m2 == 0:
        return torque
    return torque + motor.rotor_inertia_kg_m2 * np.gradient(speed, tr.t)


def _per_cycle(tr, target: Gait | StartedGait, cycles: int) -> np.ndarray:
    times = target.cycle_edges(cycles) if isinstance(target, StartedGait) else np.arange(cycles + 1) * target.period
    return np.diff(np.interp(times, tr.t - tr.t[0], tr.x))


def mujoco_check(gait: Gait, result: GaitResult, setup: RunSetup, startup: tuple = ()) -> MujocoCheck:
    """Re-run `gait` in MuJoCo from rest (after its `startup` cycles, if any) for the
    evaluator's approach cycles plus `MUJOCO_CHECK_CYCLES` (`MujocoCheck`), saturated at
    setup.torque_limit_Nm [N m] (with setup.motor, on its torque-speed line and slew limit)
    and (tracked gaits) unsaturated, and compare it with the evaluator's `result` at
    setup.params; with a start-up, the from-rest figures are compared with the evaluator's run
    of the start-up (`startup.run_sequence`). `setup`: `check_setup`'s (its cycles are the
    from-rest cycles compared). The model is built once, from the setup."""
    from ..control import run_cycles
    from .startup import StartUp, run_sequence

    if setup.torque_limit_Nm is None or setup.cycles is None:
        raise ValueError(
            "mujoco_check: the setup needs torque_limit_Nm (the bound the gait was optimised for) and "
            "cycles (the from-rest cycles compared); build it with check_setup"
        )
    torque_limit_Nm, motor, params, from_rest_cycles = setup.torque_limit_Nm, setup.motor, setup.params, setup.cycles
    target: Gait | StartedGait = StartedGait(gait, tuple(startup)) if startup else gait
    n = max(int(result.cycles), from_rest_cycles) + len(startup) + MUJOCO_CHECK_CYCLES
    model = setup.model()
    limited = gait.drives == PENDULUM  # a motor-angle schedule runs open loop, u = 0
    tr = run_cycles(setup.replace(cycles=n), target, model=model)
    torque = _motor_torque(tr, gait, motor)
    d = _per_cycle(tr, target, n)
    peak = float(np.max(np.abs(torque)))
    free_d, free_peak, effect = None, None, None
    if limited:
        free_setup = setup.replace(cycles=n, torque_limit_Nm=None, motor=None)
        free = run_cycles(free_setup, target, model=without_torque_limit(model))
        free_d = _per_cycle(free, target, n)
        free_peak = float(np.max(np.abs(_motor_torque(free, gait, motor))))
        effect = float((d.sum() - free_d.sum()) / abs(free_d.sum()))
    settled = float(np.mean(d[-MUJOCO_CHECK_CYCLES:]))
    if startup:
        fig = run_sequence(StartUp(tuple(startup)).tables(gait, from_rest_cycles), gait.design, params, motor)
        claimed_first = float(np.sum(fig.distance_m) / np.sum(fig.period_s))
        first_time = float(target.duration(from_rest_cycles)) if isinstance(target, StartedGait) else 0.0
    else:
        claimed_first = result.from_rest_speed_m_per_s
        first_time = from_rest_cycles * gait.period
    from_rest = float(np.sum(d[:from_rest_cycles]) / first_time)
    ed = (settled - result.distance_per_cycle_m) / abs(result.distance_per_cycle_m)
    er = (from_rest - claimed_first) / abs(claimed_first)
    claimed_peak = (
        max(result.from_rest_peak_torque_Nm, float(np.max(fig.peak_torque_Nm)))
        if startup
        else result.from_rest_peak_torque_Nm
    )
    eu = (peak - claimed_peak) / claimed_peak
    within = peak <= TORQUE_SLACK * torque_limit_Nm
    ok = (
        abs(ed) <= MUJOCO_CHECK_TOLERANCE
        and abs(eu) <= MUJOCO_CHECK_TOLERANCE
        and within
        and (effect is None or abs(effect) <= SATURATION_TOLERANCE)
    )
    return MujocoCheck(
        n,
        tuple(float(v) for v in d),
        peak,
        None if free_d is None else tuple(float(v) for v in free_d),
        free_peak,
        settled,
        from_rest,
        float(ed),
        float(er),
        float(eu),
        effect,
        bool(within),
        bool(ok),
        tr,
        torque,
    )
