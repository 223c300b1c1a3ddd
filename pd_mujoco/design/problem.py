"""The gait design problem: a unit-box vector to a gait, its assessment against the torque
bound and the feasibility rules (from rest through the settled cycle), its fitness."""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..params import Params
from ..renames import TORQUE_LIMIT, renamed_keyword
from ..targets.curves import eq8_table, peak_acceleration, spline_table
from ..targets.eq8 import THETA_MAX_LIMIT
from ..targets.gait import (
    DEFAULT_KNOTS,
    EQ8_BOUNDS,
    EQ8_FIELDS,
    SPLINE_KNOT_BOUNDS,
    SPLINE_PERIOD_BOUNDS,
    THETA0_MIN,
    Gait,
    check_kind,
    holding_torque,
)
from .gait_eval import DEFAULT_GRID, DEFAULT_STEPS, GaitResult, evaluate_table

__all__ = [
    "GaitProblem",
    "Assessment",
    "check_bound",
    "MIN_NORMAL_FRACTION",
    "MUJOCO_CHECK_CYCLES",
    "MUJOCO_CHECK_TOLERANCE",
    "SATURATION_TOLERANCE",
    "OPT_MAX_CYCLES",
    "SETTLE_CYCLES",
    "OBJECTIVES",
    "FROM_REST_CYCLES",
    "START_PERIODS",
    "CONVERGED_TOLERANCE",
    "ROBUST_MU_FACTORS",
    "MU_FACTORS",
    "DEFAULT_BUDGET",
    "STUDY_BUDGET",
    "TORQUE_SLACK",
    "CONSTRAINT_NAMES",
    "SERVO_SPEED",
    "SERVO_ACCEL",
    "RULES",
]


#: Smallest normal force allowed, as a share of the static weight (M + m) g [-].
MIN_NORMAL_FRACTION = 0.05


#: Settled cycles of the MuJoCo re-run, and its agreement bound with the evaluator
#: (distance per cycle, peak torque).
MUJOCO_CHECK_CYCLES = 5


MUJOCO_CHECK_TOLERANCE = 0.02


#: Saturated and unsaturated MuJoCo runs must agree this well in distance [-].
SATURATION_TOLERANCE = 0.005


#: What "within the bound" allows a re-run: peak torque <= TORQUE_SLACK x bound.
TORQUE_SLACK = 1.005


#: Cycles the evaluator may run while waiting for a candidate's steady state (the cap) and
#: the cycles within which a feasible gait must settle (half the cap: a margin).
OPT_MAX_CYCLES = 60


SETTLE_CYCLES = 30


#: The objectives, and the from-rest objective's default number of cycles.
OBJECTIVES = ("settled", "from-rest")


FROM_REST_CYCLES = 10


#: The feasibility rule sets (module docstring).
RULES = ("margin", "relaxed")


#: Periods [s] the default gait is stretched to, one search from each: the spread reaches
#: the slow (1-3 s) and the narrow fast viscoelastic family by design (its optima's periods
#: fall from about 0.93 s at 0.2 N m to 0.55 s at 0.6 N m).
START_PERIODS = (0.5, 0.55, 0.6, 0.62, 0.65, 0.7, 0.8, 0.95, 1.2, 2.5)


#: Two best searches from different starts within this share of each other: converged.
CONVERGED_TOLERANCE = {"pdc": 0.01, "viscoelastic": 0.01, "series": 0.02}


#: Friction factors each optimum is re-evaluated at, and those `robust` maximises the worst over.
MU_FACTORS = (0.8, 1.2)


ROBUST_MU_FACTORS = (0.8, 1.0, 1.2)


#: Default evaluations per answer (design, bound), scaled to each evaluator's speed so that
#: the default one-bound run takes a minute or two on two cores; and the budgets of the
#: five-bound study behind the results page (`optimize_gait.py --budget pdc=100000 ...`).
DEFAULT_BUDGET = {"pdc": 20_000, "viscoelastic": 20_000, "series": 6_000}
STUDY_BUDGET = {"pdc": 100_000, "viscoelastic": 100_000, "series": 20_000}


#: A hobby servo's limits, the defaults of `optimize_gait.py --servo`: no-load speed
#: 0.10 s per 60 degrees (a medium-fast 6 V servo's datasheet figure) = 10.5 rad/s; a servo
#: that turns 60 degrees from rest to rest in 0.10 s accelerates at least 4 (pi/3) / 0.1^2
#: = 419 rad/s^2 on average, so it meets 420 rad/s^2 (README, "The box").
SERVO_SPEED = 10.5


SERVO_ACCEL = 420.0


#: Names of the constraint values g (<= 0 feasible), in `Assessment.constraints` order.
CONSTRAINT_NAMES = ("torque", "normal_force", "theta", "motor_speed", "motor_accel", "settling")


def check_bound(params: Params, design: str, torque_limit_Nm: float) -> float:
    """The torque bound [N m] as a float; refuses (ValueError naming it) a non-positive one
    and one no gait can meet: below the torque that holds the pendulum at rest at the
    smallest start angle the families allow (theta0 = `THETA0_MIN`) against gravity and,
    for the parallel joint, the spring."""
    limit = checks.positive(torque_limit_Nm=torque_limit_Nm)
    hold = holding_torque(params, design, -THETA0_MIN)
    if limit < hold:
        raise ValueError(
            f"torque_limit_Nm {torque_limit_Nm!r} N m is infeasible for the {design} design: holding "
            f"the pendulum at rest at theta = -{THETA0_MIN} rad alone takes {hold:.4g} N m"
        )
    return limit


@dataclass(frozen=True)
class Assessment:
    """One evaluated candidate: its fitness (lower is better), feasibility (module
    docstring), the summed relative constraint violation, the constraint values g (<= 0
    feasible; `CONSTRAINT_NAMES`), the objective's speed [m/s] (the worst over mu with
    `robust`), feasibility under the relaxed rules and the settled speed there, and the
    evaluator's result (None if the curve itself is invalid)."""

    fitness: float
    feasible: bool
    violation: float
    constraints: tuple
    speed: float
    relaxed_feasible: bool
    result: GaitResult | None


@dataclass(frozen=True)
class GaitProblem:
    """Maximise one speed of one design's gait under a peak-torque bound.

    Attributes:
        params: the robot (SI).
        design: "pdc", "viscoelastic" or "series".
        family: "eq8" or "spline".
        torque_limit_Nm: bound on |motor torque| [N m], from rest on (`max_torque_Nm=`: its old
            name, DeprecationWarning; `problem.max_torque_Nm` reads it too).
        knots: spline knots K (spline family).
        max_motor_speed: bound on the motor's |angular speed| [rad/s], or None.
        max_motor_accel: bound on the motor's |angular acceleration| [rad/s^2], or None.
        objective: "settled" or "from-rest" (`OBJECTIVES`).
        cycles: cycles from rest the from-rest objective averages over.
        robust: maximise the worst speed over mu x `ROBUST_MU_FACTORS` (each feasible).
        settle_cycles: cycles from rest within which a feasible gait settles.
        rules: "margin" (module docstring) or "relaxed" (the rules before the margins: the
            constraints on the settled cycle only, settling within `OPT_MAX_CYCLES`).
        grid, steps: evaluator resolution (`pd_mujoco.design.gait_eval`).
    """

    params: Params
    design: str
    family: str = "eq8"
    torque_limit_Nm: float = 0.4
    knots: int = DEFAULT_KNOTS
    max_motor_speed: float | None = None
    max_motor_accel: float | None = None
    objective: str = "settled"
    cycles: int = FROM_REST_CYCLES
    robust: bool = False
    settle_cycles: int = SETTLE_CYCLES
    rules: str = "margin"
    grid: int = DEFAULT_GRID
    steps: int = DEFAULT_STEPS
    lower: np.ndarray = field(init=False, repr=False, compare=False)
    upper: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_kind(self.design, self.family)
        checks.integer(knots=self.knots, minimum=4, maximum=64)
        check_bound(self.params, self.design, self.torque_limit_Nm)
        if self.max_motor_speed is not None:
            checks.positive(max_motor_speed=self.max_motor_speed)
        if self.max_motor_accel is not None:
            checks.positive(max_motor_accel=self.max_motor_accel)
        checks.one_of(RULES, rules=self.rules)
        checks.one_of(OBJECTIVES, objective=self.objective)
        checks.integer(cycles=self.cycles, minimum=1, maximum=OPT_MAX_CYCLES)
        checks.integer(settle_cycles=self.settle_cycles, minimum=1, maximum=OPT_MAX_CYCLES)
        if self.family == "eq8":
            lo, hi = zip(*(EQ8_BOUNDS[n] for n in EQ8_FIELDS))
        else:
            klo, khi = SPLINE_KNOT_BOUNDS[self.design]
            lo = (SPLINE_PERIOD_BOUNDS[0],) + (klo,) * self.knots
            hi = (SPLINE_PERIOD_BOUNDS[1],) + (khi,) * self.knots
        object.__setattr__(self, "lower", np.array(lo, dtype=float))
        object.__setattr__(self, "upper", np.array(hi, dtype=float))

    @property
    def max_torque_Nm(self) -> float:
        """The old name of `torque_limit_Nm` (DeprecationWarning)."""
        warnings.warn("GaitProblem.max_torque_Nm is deprecated, use torque_limit_Nm", DeprecationWarning, stacklevel=2)
        return self.torque_limit_Nm

    @property
    def dimension(self) -> int:
        return self.lower.size

    @property
    def names(self) -> tuple:
        """The decision variables' names (`Gait.vector` order)."""
        if self.family == "eq8":
            return EQ8_FIELDS
        return ("period",) + tuple(f"knot{j}" for j in range(self.knots))

    def decode(self, z: ArrayLike) -> np.ndarray:
        """Unit-box vector z (d,) -> the family's parameter vector (`Gait.vector` order)."""
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        return self.lower + z * (self.upper - self.lower)

    def encode(self, x: ArrayLike) -> np.ndarray:
        """Inverse of `decode` (clipped into the box)."""
        return np.clip((np.asarray(x, dtype=float) - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def gait(self, z: ArrayLike) -> Gait:
        """The gait of a unit-box vector."""
        return Gait.from_vector(self.family, self.design, self.decode(z))

    def start(self) -> np.ndarray:
        """The unit-box vector of the design's default Eq. 8 gait (spline: through it)."""
        return self.encode(Gait.default(self.design, self.family, self.knots).vector())

    def at_box_limit(self, z: ArrayLike, tol: float = 1e-3) -> list[str]:
        """Names of the parameters of z within `tol` (unit-box units) of a box limit, with
        the side: ["T2=min", ...]."""
        z = np.asarray(z, dtype=float)
        return [f"{n}={'min' if v <= tol else 'max'}" for n, v in zip(self.names, z) if v <= tol or v >= 1 - tol]

    def evaluate(self, table: np.ndarray, params: Params | None = None) -> GaitResult:
        """The evaluator's result for a compiled curve at `params` (the problem's if None)."""
        return evaluate_table(
            table,
            self.design,
            self.params if params is None else params,
            grid=self.grid,
            steps=self.steps,
            max_cycles=OPT_MAX_CYCLES,
            from_rest_cycles=self.cycles,
        )

    def _table(self, x):
        if self.family == "eq8":
            table = np.zeros(27)
            return table, eq8_table(x, table)
        table = np.zeros(4 + 2 * self.knots)
        spline_table(x[0], x[1:], table)
        return table, 0.0

    def _constraints(self, r: GaitResult, accel: float) -> tuple:
        weight = (self.params.M + self.params.m) * self.params.g
        if self.rules == "relaxed":  # the settled cycle only, settled within the cap
            limit = OPT_MAX_CYCLES
            peak, normal, theta, speed = (
                r.peak_torque_Nm,
                r.min_normal_force_N,
                r.max_abs_theta_rad,
                r.peak_motor_speed_rad_per_s,
            )
        else:
            limit = self.settle_cycles
            peak, normal, theta, speed = (
                r.from_rest_peak_torque_Nm,
                r.from_rest_min_normal_force_N,
                r.from_rest_max_abs_theta_rad,
                r.from_rest_peak_motor_speed_rad_per_s,
            )
        settle = (r.cycles / limit - 1.0) if r.converged else 1.0 + OPT_MAX_CYCLES / limit
        return (
            peak / self.torque_limit_Nm - 1.0,
            MIN_NORMAL_FRACTION - normal / weight,
            theta / THETA_MAX_LIMIT - 1.0,
            (speed / self.max_motor_speed - 1.0) if self.max_motor_speed else -1.0,
            (accel / self.max_motor_accel - 1.0) if self.max_motor_accel else -1.0,
            settle,
        )

    def _relaxed(self, r: GaitResult, accel: float) -> bool:
        """The rules before the margins: settled-cycle constraints, settled within the cap."""
        weight = (self.params.M + self.params.m) * self.params.g
        return bool(
            r.converged
            and r.peak_torque_Nm <= self.torque_limit_Nm
            and r.min_normal_force_N >= MIN_NORMAL_FRACTION * weight
            and r.max_abs_theta_rad < THETA_MAX_LIMIT
            and (not self.max_motor_speed or r.peak_motor_speed_rad_per_s <= self.max_motor_speed)
            and (not self.max_motor_accel or accel <= self.max_motor_accel)
        )

    def objective_speed(self, r: GaitResult) -> float:
        """The speed the objective maximises [m/s] at one friction."""
        return r.speed_m_per_s if self.objective == "settled" else r.from_rest_speed_m_per_s

    def assess(self, z: ArrayLike) -> Assessment:
        """Fitness and constraints of one candidate (module docstring)."""
        x = self.decode(z)
        table, bad = self._table(x)
        if bad > 0:
            return Assessment(2.0 + bad, False, 1.0 + bad, (math.inf,) * len(CONSTRAINT_NAMES), -math.inf, False, None)
        accel = float(peak_acceleration(table))
        r = self.evaluate(table)
        g = self._constraints(r, accel)
        speed = self.objective_speed(r)
        if self.robust:
            for f in ROBUST_MU_FACTORS:
                if f == 1.0:
                    continue
                rf = self.evaluate(table, self.params.replace(mu=self.params.mu * f))
                g = tuple(max(a, b) for a, b in zip(g, self._constraints(rf, accel)))
                speed = min(speed, self.objective_speed(rf))
        violation = float(sum(max(v, 0.0) for v in g))
        feasible = all(v <= 0.0 for v in g[3:5]) and all(v < 0.0 for v in g[:3]) and g[5] <= 0.0
        fitness = -speed if feasible else 1.0 + violation
        return Assessment(
            float(fitness), feasible, violation, tuple(float(v) for v in g), float(speed), self._relaxed(r, accel), r
        )


_dataclass_init = GaitProblem.__init__


@functools.wraps(_dataclass_init)
def _init(self, *args, **kwargs):
    _dataclass_init(self, *args, **renamed_keyword(kwargs, "max_torque_Nm", TORQUE_LIMIT, "GaitProblem"))


GaitProblem.__init__ = _init  # type: ignore[method-assign]  # the old keyword, for one release
