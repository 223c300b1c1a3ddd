"""The feasibility rules of a gait, by name: their limits, the continuous constraint values
g (<= 0 holds) of one run, and the assessment of one candidate.

**The rules** ("margin", the default; SPEC "Gaits a robot can use"). Each constraint is a
continuous value g (<= 0 holds; a field of `Constraints`), taken over the whole run from
rest through the settled cycle and, with the robustness set, the worst over its members:

- torque: the stall torque the motor's torque-speed line needs (`Motor`; the peak |u|
  with `Motor.unlimited()`) against the bound, which is the motor's stall torque;
- torque_rate: the peak |du/dt| on the smooth stretches against the motor's slew limit
  (bound / rise time);
- normal_force: N >= `MIN_NORMAL_FRACTION` of the static weight (no lift-off);
- theta: |theta| <= pi/2 - `THETA_MARGIN`;
- motor_speed, motor_accel: the optional servo boxes (`max_motor_speed`, `max_motor_accel`);
- stability: the larger of the cycle map's spectral radius at its fixed point and the
  contraction observed on the approach from rest (`gait_eval.GaitResult.stability`)
  against `CONTRACTION_LIMIT`;
- startable: the settled cycle's start velocity v* against what a start-up of
  `startup.TARGET_CYCLES` - 1 cycles can give the base from rest (the problem's
  `max_start_velocity_m_per_s`; -1 without one): the study sets it where a gait's start-up
  cannot reach v* in time (`pd_mujoco.design.startable`);
- fixed_point: the settled cycle was found (-1) or not (+1).

A search counts a candidate feasible when every g <= 0 (`Constraints.feasible`); a reported
gait's **verdict** (`Constraints.verdict`) allows `VERDICT_TOLERANCE` on top, so that the
search's optimum, which sits on its binding constraints, keeps its verdict under a
perturbation of 1e-9 (the constraints are continuous, so such a change moves them by
~1e-9). No constraint counts cycles: the cycles to settle are a figure (`cycles_to_99`),
never a rule.

"relaxed": the settled cycle alone at the nominal floor and body (no from-rest extremes,
no robustness set, stability only below 1): what the searches also keep, so that a
family the margins exclude is still reported (`pd_mujoco.design.problem`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ..motor import Motor
from ..params import Params
from ..targets.eq8 import THETA_MAX_LIMIT
from .gait_eval import GaitResult

__all__ = [
    "Constraints",
    "CONSTRAINT_NAMES",
    "Assessment",
    "motor_margins",
    "MIN_NORMAL_FRACTION",
    "THETA_MARGIN",
    "CONTRACTION_LIMIT",
    "VERDICT_TOLERANCE",
]


#: Smallest normal force allowed, as a share of the static weight (M + m) g [-].
MIN_NORMAL_FRACTION = 0.05


#: |theta| stays below pi/2 by this margin [rad] (the lever cos(theta) stays >= 0.05).
THETA_MARGIN = 0.05


#: The cycle map must contract at least this fast, spectral radius and observed contraction
#: alike [-]: within 1 % of the settled state in log(0.01) / log(0.9) = 44 cycles at worst.
CONTRACTION_LIMIT = 0.9


#: What a reported gait's verdict allows beyond the search's limits (each g <= this).
VERDICT_TOLERANCE = 1e-5


class Constraints(NamedTuple):
    """The constraint values g of one candidate (<= 0 holds; module docstring), each by
    name (`g.torque`); a tuple in this order, so `np.asarray(g)` is the (9,) vector."""

    torque: float
    torque_rate: float
    normal_force: float
    theta: float
    motor_speed: float
    motor_accel: float
    stability: float
    startable: float
    fixed_point: float

    @classmethod
    def invalid(cls) -> Constraints:
        """Every constraint violated without bound: a curve that is itself invalid."""
        return cls(*(math.inf,) * len(cls._fields))

    def worst(self, other: Constraints) -> Constraints:
        """The larger of each pair of values: both runs must hold every constraint."""
        return Constraints(*(max(a, b) for a, b in zip(self, other)))

    @property
    def feasible(self) -> bool:
        """What a search counts feasible: every g <= 0."""
        return all(v <= 0.0 for v in self)

    @property
    def verdict(self) -> bool:
        """A reported gait's verdict: every g within `VERDICT_TOLERANCE`."""
        return all(v <= VERDICT_TOLERANCE for v in self)

    @property
    def violation(self) -> float:
        """The summed violation, sum of max(g, 0) [-]."""
        return float(sum(max(v, 0.0) for v in self))

    def violated(self, tolerance: float = VERDICT_TOLERANCE) -> list[str]:
        """The names of the constraints above `tolerance` (NaN counts as violated)."""
        return [n for n, v in self._asdict().items() if not v <= tolerance]

    def active(self, within: float = 0.01) -> list[str]:
        """The constraints within `within` of their limits (g > -within), by name: what
        binds (the fixed point is a yes / no, never binding)."""
        return [n for n, v in self._asdict().items() if n != "fixed_point" and v > -within]


#: The constraints' names, in `Constraints` order.
CONSTRAINT_NAMES: tuple[str, ...] = Constraints._fields


def motor_margins(
    torque: float, rate: float | None, normal: float, theta: float, params: Params, bound: float, motor: Motor
) -> tuple[float, float, float, float]:
    """The torque, torque_rate, normal_force and theta constraint values (<= 0 holds) of a
    run's extremes at the floor and body `params`: torque, the stall torque the motor's line
    needs [N m], against the bound (the stall torque); rate, the peak |du/dt| [N m/s],
    against the slew limit (None or no slew limit: -1); normal, the least N [N], against
    `MIN_NORMAL_FRACTION` of the weight; theta, the largest |theta| [rad], against
    pi/2 - `THETA_MARGIN`."""
    slew = motor.slew_limit(bound)
    return (
        torque / bound - 1.0,
        rate / slew - 1.0 if rate is not None and math.isfinite(slew) else -1.0,
        MIN_NORMAL_FRACTION - normal / ((params.M + params.m) * params.g),
        theta / (THETA_MAX_LIMIT - THETA_MARGIN) - 1.0,
    )


@dataclass(frozen=True)
class Assessment:
    """One evaluated candidate: its fitness (lower is better), feasibility for the search
    (every g <= 0), the summed relative constraint violation, the constraint values
    (`Constraints`, by name; the worst over the robustness set), the objective's speed
    [m/s] (the worst over the set with `robust`), feasibility under the relaxed rules, and
    the evaluator's result at the nominal floor and body (None if the curve itself is
    invalid)."""

    fitness: float
    feasible: bool
    violation: float
    constraints: Constraints
    speed: float
    relaxed_feasible: bool
    result: GaitResult | None

    @property
    def verdict(self) -> bool:
        """A reported gait's verdict: every constraint within `VERDICT_TOLERANCE`."""
        return self.constraints.verdict

    def active(self, within: float = 0.01) -> list[str]:
        """The constraints within `within` of their limits, by name (`Constraints.active`)."""
        return self.constraints.active(within)
