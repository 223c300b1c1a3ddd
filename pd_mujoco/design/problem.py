"""The gait design problem: a unit-box vector to a gait, its assessment against the motor
and the feasibility rules (`pd_mujoco.design.constraints`: from rest through the settled
cycle, on every floor and body of the robustness set), its fitness.

`ProblemSpec` holds what every problem of a study shares (the robot, the gait family, the
motor, the objective, the rules, ...) and builds the `GaitProblem` of one design at one
torque bound (`ProblemSpec.build`): the one place a `GaitProblem` is put together from a
study's settings.

"relaxed" rules: the settled cycle alone at the nominal floor and body (no from-rest
extremes, no robustness set, stability only below 1): what the searches also keep, so that
a family the margins exclude is still reported."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..motor import Motor
from ..params import Params
from ..targets.curves import eq8_table, peak_acceleration, spline_table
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
from .constraints import CONTRACTION_LIMIT, Assessment, Constraints, motor_margins
from .gait_eval import DEFAULT_GRID, DEFAULT_STEPS, GaitResult, evaluate_table

__all__ = [
    "GaitProblem",
    "ProblemSpec",
    "check_bound",
    "ROBUSTNESS_SET",
    "member_params",
    "member_label",
    "MUJOCO_CHECK_CYCLES",
    "MUJOCO_CHECK_TOLERANCE",
    "SATURATION_TOLERANCE",
    "OPT_MAX_CYCLES",
    "OBJECTIVES",
    "FROM_REST_CYCLES",
    "START_PERIODS",
    "CONVERGED_TOLERANCE",
    "DEFAULT_BUDGET",
    "STUDY_BUDGET",
    "TORQUE_SLACK",
    "SERVO_SPEED",
    "SERVO_ACCEL",
    "RULES",
]


#: The floors and bodies every answer must be feasible on besides the nominal one:
#: ((field, factor), ...) on `Params` (mu the friction, M the base mass: a payload).
ROBUSTNESS_SET = (("mu", 0.8), ("mu", 1.2), ("M", 0.8), ("M", 1.2))


def member_params(params: Params, member: tuple) -> Params:
    """params with one robustness member's factor applied: member = (field, factor)."""
    name, factor = member
    return params.replace(**{name: getattr(params, name) * factor})


def member_label(member: tuple) -> str:
    """'mu x 0.8', 'M x 1.2', ..."""
    return f"{member[0]} x {member[1]:g}"


#: Settled cycles of the MuJoCo re-run, and its agreement bound with the evaluator
#: (distance per cycle, peak torque).
MUJOCO_CHECK_CYCLES = 5


MUJOCO_CHECK_TOLERANCE = 0.02


#: Saturated and unsaturated MuJoCo runs must agree this well in distance [-].
SATURATION_TOLERANCE = 0.005


#: What "within the bound" allows a re-run: peak torque <= TORQUE_SLACK x bound.
TORQUE_SLACK = 1.005


#: Cycles from rest the evaluator runs at most before it finds the fixed point by Newton
#: from where the approach stopped (the observed contraction is taken over these).
OPT_MAX_CYCLES = 60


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


#: Default evaluations per answer (design, bound): a polish of the library's optimum (the
#: default run warm-starts from it), within two minutes on two cores; and the budgets of the
#: five-bound study behind the results page (`optimize_gait.py --budget pdc=5000 ...`).
DEFAULT_BUDGET = {"pdc": 1_500, "viscoelastic": 1_500, "series": 400}
STUDY_BUDGET = {"pdc": 5_000, "viscoelastic": 5_000, "series": 1_500}


#: A hobby servo's limits, the defaults of `optimize_gait.py --servo`: no-load speed
#: 0.10 s per 60 degrees (a medium-fast 6 V servo's datasheet figure) = 10.5 rad/s; a servo
#: that turns 60 degrees from rest to rest in 0.10 s accelerates at least 4 (pi/3) / 0.1^2
#: = 419 rad/s^2 on average, so it meets 420 rad/s^2 (README, "The box").
SERVO_SPEED = 10.5


SERVO_ACCEL = 420.0


def check_bound(params: Params, design: str, torque_limit_Nm: float) -> float:
    """The torque bound [N m] as a float; refuses (ValueError naming it) a non-positive one
    and one no gait can meet: below the torque that holds the pendulum at rest at the
    smallest start angle the families allow (theta0 = `THETA0_MIN`) against gravity and,
    for the parallel joint, the spring (0 while theta0 may start upright, as the eq8 box
    allows: then every positive bound passes this check)."""
    limit = checks.positive(torque_limit_Nm=torque_limit_Nm)
    hold = holding_torque(params, design, -THETA0_MIN)
    if limit < hold:
        raise ValueError(
            f"torque_limit_Nm {torque_limit_Nm!r} N m is infeasible for the {design} design: holding "
            f"the pendulum at rest at theta = -{THETA0_MIN} rad alone takes {hold:.4g} N m"
        )
    return limit


@dataclass(frozen=True)
class ProblemSpec:
    """What every problem of a study shares: all of `GaitProblem` but the design and the
    torque bound. `build` is where a study, the check command and the warm-up put a
    `GaitProblem` together.

    Attributes:
        params: the robot (SI).
        family: "eq8" or "spline".
        knots: spline knots K (spline family).
        max_motor_speed: a servo's box on the motor's |angular speed| [rad/s], or None.
        max_motor_accel: a servo's box on the motor's |angular acceleration| [rad/s^2], or None.
        objective: "settled" or "from-rest" (`OBJECTIVES`).
        cycles: cycles from rest the from-rest objective averages over.
        robust: maximise the worst speed over the nominal floor and body and every member of
            `robust_set` (each must be feasible either way).
        motor: the motor's torque-speed line and slew limit (`pd_mujoco.motor.Motor`).
        robust_set: the members ((field, factor), ...) every feasible gait must also meet
            the rules on (`ROBUSTNESS_SET`; () for the nominal alone).
        rules: "margin" or "relaxed" (module docstring).
        grid, steps: evaluator resolution (`pd_mujoco.design.gait_eval`).
    """

    params: Params
    family: str = "eq8"
    knots: int = DEFAULT_KNOTS
    max_motor_speed: float | None = None
    max_motor_accel: float | None = None
    objective: str = "settled"
    cycles: int = FROM_REST_CYCLES
    robust: bool = False
    motor: Motor = Motor()
    robust_set: tuple = ROBUSTNESS_SET
    rules: str = "margin"
    grid: int = DEFAULT_GRID
    steps: int = DEFAULT_STEPS

    def __post_init__(self):
        object.__setattr__(self, "robust_set", tuple(self.robust_set))
        checks.integer(knots=self.knots, minimum=4, maximum=64)
        if self.max_motor_speed is not None:
            checks.positive(max_motor_speed=self.max_motor_speed)
        if self.max_motor_accel is not None:
            checks.positive(max_motor_accel=self.max_motor_accel)
        checks.instance(Motor, motor=self.motor)
        for member in self.robust_set:
            if not (isinstance(member, tuple) and len(member) == 2 and member[0] in ("mu", "M", "m", "l")):
                raise ValueError(f"robust_set members must be (field, factor) with field mu, M, m or l, got {member!r}")
            checks.positive(**{f"robust_set factor of {member[0]}": member[1]})
        checks.one_of(RULES, rules=self.rules)
        checks.one_of(OBJECTIVES, objective=self.objective)
        checks.integer(cycles=self.cycles, minimum=1, maximum=OPT_MAX_CYCLES)

    def build(self, design: str, torque_limit_Nm: float) -> GaitProblem:
        """The problem of `design` under the bound `torque_limit_Nm` [N m] (validated there:
        ValueError naming the bad setting)."""
        shared = {f.name: getattr(self, f.name) for f in fields(ProblemSpec)}
        return GaitProblem(design=design, torque_limit_Nm=torque_limit_Nm, **shared)


@dataclass(frozen=True, kw_only=True)
class GaitProblem(ProblemSpec):
    """Maximise one speed of one design's gait under a motor whose stall torque is the bound:
    a `ProblemSpec` (its fields mean the same here) for one design and bound.

    Attributes:
        design: "pdc", "viscoelastic" or "series".
        torque_limit_Nm: the motor's stall torque [N m], the bound on |motor torque| at
            zero speed, from rest on.
        max_start_velocity_m_per_s: the most base velocity [m/s] the settled cycle may
            start with (the `startable` constraint), or None: what a start-up can give the
            base in time (`pd_mujoco.design.startable`).
    """

    design: str
    torque_limit_Nm: float = 0.45
    max_start_velocity_m_per_s: float | None = None
    lower: np.ndarray = field(init=False, repr=False, compare=False)
    upper: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        super().__post_init__()
        check_kind(self.design, self.family)
        check_bound(self.params, self.design, self.torque_limit_Nm)
        if self.max_start_velocity_m_per_s is not None:
            checks.positive(max_start_velocity_m_per_s=self.max_start_velocity_m_per_s)
        if self.family == "eq8":
            lo, hi = zip(*(EQ8_BOUNDS[n] for n in EQ8_FIELDS))
        else:
            klo, khi = SPLINE_KNOT_BOUNDS[self.design]
            lo = (SPLINE_PERIOD_BOUNDS[0],) + (klo,) * self.knots
            hi = (SPLINE_PERIOD_BOUNDS[1],) + (khi,) * self.knots
        object.__setattr__(self, "lower", np.array(lo, dtype=float))
        object.__setattr__(self, "upper", np.array(hi, dtype=float))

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

    def at_box_limit(self, z: ArrayLike, tol: float = 1e-4) -> list[str]:
        """Names of the parameters of z within `tol` (unit-box units: 0.15 ms of T5's 1.5 s
        range) of a box limit, with the side: ["T1=min", ...]. A floor of 0 is no limit (a
        phase of zero length, a start at upright: `at_zero`)."""
        z = np.asarray(z, dtype=float)
        return [
            f"{n}={'min' if v <= tol else 'max'}"
            for n, v, lo in zip(self.names, z, self.lower)
            if (v <= tol and lo != 0.0) or v >= 1 - tol
        ]

    def at_zero(self, z: ArrayLike, tol: float = 1e-4) -> list[str]:
        """The parameters of z at their floor of 0 (eq8's T2: no hold; theta0: a start at
        upright): ["T2", ...]."""
        z = np.asarray(z, dtype=float)
        return [n for n, v, lo in zip(self.names, z, self.lower) if v <= tol and lo == 0.0]

    def evaluate(self, table: np.ndarray, params: Params | None = None) -> GaitResult:
        """The evaluator's result for a compiled curve at `params` (the problem's if None),
        with the problem's motor."""
        return evaluate_table(
            table,
            self.design,
            self.params if params is None else params,
            motor=self.motor,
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

    def constraint_values(
        self, r: GaitResult, accel: float, params: Params, relaxed: bool = False, nominal: bool = True
    ) -> Constraints:
        """The constraint values g (`Constraints`, <= 0 holds) of one result `r` at the
        floor and body `params`; accel is the curve's peak acceleration [rad/s^2]; relaxed
        (or the problem's relaxed rules): the settled cycle only; nominal: `params` is the
        problem's own floor and body (the start-up, and so `startable`, is designed there)."""
        rate: float | None
        cap = self.max_start_velocity_m_per_s
        startable = -1.0
        if relaxed or self.rules == "relaxed":  # the settled cycle only
            torque, rate, normal, theta = r.peak_torque_Nm, None, r.min_normal_force_N, r.max_abs_theta_rad
            speed, stability_limit = r.peak_motor_speed_rad_per_s, 1.0
        else:
            torque, rate = r.from_rest_stall_torque_Nm, r.from_rest_peak_torque_rate_Nm_per_s
            normal, theta = r.from_rest_min_normal_force_N, r.from_rest_max_abs_theta_rad
            speed, stability_limit = r.from_rest_peak_motor_speed_rad_per_s, CONTRACTION_LIMIT
            if cap is not None and nominal and r.converged:
                startable = float(abs(r.start_state[2]) / cap - 1.0)
        g_torque, g_rate, g_normal, g_theta = motor_margins(
            torque, rate, normal, theta, params, self.torque_limit_Nm, self.motor
        )
        return Constraints(
            torque=float(g_torque),
            torque_rate=float(g_rate),
            normal_force=float(g_normal),
            theta=float(g_theta),
            motor_speed=float(speed / self.max_motor_speed - 1.0) if self.max_motor_speed else -1.0,
            motor_accel=float(accel / self.max_motor_accel - 1.0) if self.max_motor_accel else -1.0,
            stability=float(min(r.stability / stability_limit - 1.0, 1.0)) if r.converged else 1.0,
            startable=startable,
            fixed_point=-1.0 if r.converged else 1.0,
        )

    def _relaxed(self, r: GaitResult, accel: float) -> bool:
        """The relaxed rules: the settled cycle at the nominal floor and body (module docstring)."""
        return self.constraint_values(r, accel, self.params, relaxed=True).feasible

    def objective_speed(self, r: GaitResult) -> float:
        """The speed the objective maximises [m/s] at one floor and body."""
        return r.speed_m_per_s if self.objective == "settled" else r.from_rest_speed_m_per_s

    def members(self) -> tuple:
        """The robustness set the rules apply to (() under the relaxed rules)."""
        return () if self.rules == "relaxed" else self.robust_set

    def assess(self, z: ArrayLike) -> Assessment:
        """Fitness and constraints of one candidate (module docstring). The robustness set's
        members are evaluated only for a candidate feasible at the nominal floor and body:
        an infeasible one's violation (and, with `robust`, its speed) is the nominal's. A run
        the evaluator cannot finish (non-finite, `numpy.linalg.LinAlgError`) is infeasible."""
        x = self.decode(z)
        table, bad = self._table(x)
        if bad > 0:
            return Assessment(2.0 + bad, False, 1.0 + bad, Constraints.invalid(), -math.inf, False, None)
        accel = float(peak_acceleration(table))
        diverged = Assessment(2.0, False, 1.0, Constraints.invalid(), -math.inf, False, None)
        try:
            r = self.evaluate(table)
        except np.linalg.LinAlgError:  # the series evaluator's run went non-finite (a joint too weak)
            return diverged
        g = self.constraint_values(r, accel, self.params)
        speed = self.objective_speed(r)
        if g.feasible:  # an infeasible candidate's violation is the nominal's
            for member in self.members():
                pm = member_params(self.params, member)
                try:
                    rm = self.evaluate(table, pm)
                except np.linalg.LinAlgError:
                    return diverged
                g = g.worst(self.constraint_values(rm, accel, pm, nominal=False))
                if self.robust:
                    speed = min(speed, self.objective_speed(rm))
        fitness = -speed if g.feasible else 1.0 + g.violation
        return Assessment(float(fitness), g.feasible, g.violation, g, float(speed), self._relaxed(r, accel), r)
