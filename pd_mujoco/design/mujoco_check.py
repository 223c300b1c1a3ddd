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

__all__ = ["mujoco_check", "check_setup", "MujocoCheck", "CheckRun", "Claimed", "rest_state"]


@dataclass(frozen=True)
class CheckRun:
    """One MuJoCo run of a check: per-cycle distances [m], the peak |motor torque| of the
    whole run [N m] and (the saturated run's only) the trajectory and the motor torque
    along it [N m]."""

    distances_m: tuple
    peak_torque_Nm: float
    trajectory: object | None = None
    torque: np.ndarray | None = None


@dataclass(frozen=True)
class Claimed:
    """The evaluator's figures a check compares with: the settled distance per cycle [m],
    the mean speed over the first cycles from rest [m/s] (after the start-up, if any) and
    the peak |motor torque| from rest [N m]."""

    distance_per_cycle_m: float
    from_rest_speed_m_per_s: float
    peak_torque_Nm: float


@dataclass(frozen=True)
class MujocoCheck:
    """A gait re-run in MuJoCo from rest, through its settling and `MUJOCO_CHECK_CYCLES`
    settled cycles, with the torque bound as the actuator's ctrlrange (`saturated`) and
    without (`unsaturated`: pdc, viscoelastic; None for a series gait), against the
    evaluator's figures (`claimed`). from_rest: the first cycles whose mean speed is
    compared, and their duration [s]; torque_limit_Nm: the bound [N m]. The properties give the
    settled distance per cycle (mean over the last `MUJOCO_CHECK_CYCLES`), the from-rest
    speed, their relative errors against the evaluator, the saturated/unsaturated distance
    difference and whether all agree (`agrees`)."""

    saturated: CheckRun
    unsaturated: CheckRun | None
    claimed: Claimed
    from_rest: tuple[int, float]
    torque_limit_Nm: float

    @property
    def distance_per_cycle_m(self) -> float:
        return float(np.mean(self.saturated.distances_m[-MUJOCO_CHECK_CYCLES:]))

    @property
    def from_rest_speed_m_per_s(self) -> float:
        k, duration = self.from_rest
        return float(np.sum(self.saturated.distances_m[:k]) / duration)

    @property
    def rel_err_distance(self) -> float:
        c = self.claimed.distance_per_cycle_m
        return float((self.distance_per_cycle_m - c) / abs(c))

    @property
    def rel_err_from_rest(self) -> float:
        c = self.claimed.from_rest_speed_m_per_s
        return float((self.from_rest_speed_m_per_s - c) / abs(c))

    @property
    def rel_err_peak_torque(self) -> float:
        return float((self.saturated.peak_torque_Nm - self.claimed.peak_torque_Nm) / self.claimed.peak_torque_Nm)

    @property
    def saturation_effect(self) -> float | None:
        if self.unsaturated is None:
            return None
        free = float(np.sum(self.unsaturated.distances_m))
        return float((float(np.sum(self.saturated.distances_m)) - free) / abs(free))

    @property
    def within_bound(self) -> bool:
        return bool(self.saturated.peak_torque_Nm <= TORQUE_SLACK * self.torque_limit_Nm)

    @property
    def agrees(self) -> bool:
        effect = self.saturation_effect
        return bool(
            abs(self.rel_err_distance) <= MUJOCO_CHECK_TOLERANCE
            and abs(self.rel_err_peak_torque) <= MUJOCO_CHECK_TOLERANCE
            and self.within_bound
            and (effect is None or abs(effect) <= SATURATION_TOLERANCE)
        )

    def as_dict(self) -> dict:
        free = self.unsaturated
        return {
            "cycles_from_rest": len(self.saturated.distances_m),
            "distance_per_cycle_m": self.distance_per_cycle_m,
            "from_rest_speed_m_per_s": self.from_rest_speed_m_per_s,
            "peak_torque_from_rest_Nm": self.saturated.peak_torque_Nm,
            "unsaturated_peak_torque_from_rest_Nm": None if free is None else free.peak_torque_Nm,
            "per_cycle_distance_m": list(self.saturated.distances_m),
            "unsaturated_per_cycle_distance_m": None if free is None else list(free.distances_m),
            "rel_err_distance": self.rel_err_distance,
            "rel_err_from_rest_speed": self.rel_err_from_rest,
            "rel_err_peak_torque": self.rel_err_peak_torque,
            "saturated_vs_unsaturated_distance": self.saturation_effect,
            "saturated": free is not None,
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


def _distances(tr, target: Gait | StartedGait, cycles: int) -> tuple:
    """The base's distance [m] in each of the first `cycles` cycles of the run `tr`."""
    times = target.cycle_edges(cycles) if isinstance(target, StartedGait) else np.arange(cycles + 1) * target.period
    return tuple(float(v) for v in np.diff(np.interp(times, tr.t - tr.t[0], tr.x)))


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
    saturated = CheckRun(_distances(tr, target, n), float(np.max(np.abs(torque))), tr, torque)
    unsaturated = None
    if limited:
        free_setup = setup.replace(cycles=n, torque_limit_Nm=None, motor=None)
        free = run_cycles(free_setup, target, model=without_torque_limit(model))
        unsaturated = CheckRun(_distances(free, target, n), float(np.max(np.abs(_motor_torque(free, gait, motor)))))
    if startup:
        fig = run_sequence(StartUp(tuple(startup)).tables(gait, from_rest_cycles), gait.design, params, motor)
        claimed_first = float(np.sum(fig.distance_m) / np.sum(fig.period_s))
        first_time = float(target.duration(from_rest_cycles)) if isinstance(target, StartedGait) else 0.0
        claimed_peak = max(result.from_rest_peak_torque_Nm, float(np.max(fig.peak_torque_Nm)))
    else:
        claimed_first = result.from_rest_speed_m_per_s
        first_time = from_rest_cycles * gait.period
        claimed_peak = result.from_rest_peak_torque_Nm
    claimed = Claimed(result.distance_per_cycle_m, claimed_first, claimed_peak)
    return MujocoCheck(saturated, unsaturated, claimed, (from_rest_cycles, first_time), torque_limit_Nm)
