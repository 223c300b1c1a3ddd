"""Optimal gaits under an actuator bound: CMA-ES (pycma, BIPOP restarts) and NSGA-II (pymoo)
on the fast evaluator, checked in MuJoCo under the same bound.

The question (SPEC "Gait design"): given the same actuator, what is the best each design
can do? A `GaitProblem` is one design, one gait family and one bound on the peak motor
torque. Its decision vector z lies in the unit box [0, 1]^d, mapped linearly onto the
family's bounds (`pd_mujoco.gait.EQ8_BOUNDS`, or the spline's period and knot bounds).

**Feasible** means feasible over the whole run a robot makes, from rest through the settled
cycle (`pd_mujoco.gait_eval.evaluate`'s from-rest figures):

- peak |motor torque| <= max_torque_Nm in every cycle from rest;
- N >= `MIN_NORMAL_FRACTION` (5 %) of the static weight (M + m) g throughout (no lift-off);
- |theta| < pi/2 throughout;
- |motor speed| <= max_motor_speed and |motor acceleration| <= max_motor_accel, if given
  (the motor is theta for pdc and viscoelastic, theta_m for series; the acceleration is
  the curve's, `gait.peak_acceleration`);
- the steady state is attracting with margin: the base settles within `settle_cycles`
  cycles (default `SETTLE_CYCLES`, half the evaluator's cap `OPT_MAX_CYCLES`), so that
  an optimum cannot live on the numerical edge of settling; the cycle map's multiplier is
  reported beside it;
- the curve is structurally valid (eq8: P2 < P1, T4 > 0, T6 >= 0).

`relaxed` feasibility is the rule set before these margins (constraints on the settled
cycle only, settling within the cap): each search also keeps the fastest gait it met under
it, so a family the margins exclude is still reported.

**Objectives.** "settled": the settled cycle's mean speed; "from-rest": the mean speed over
the first `cycles` cycles from rest (what a short run of a real robot sees). With
`robust`, the worst of that speed over mu x `ROBUST_MU_FACTORS`, each of which must be
feasible too. Fitness = -speed [m/s] for a feasible gait, 1 + the summed relative
violations otherwise (every feasible gait beats every infeasible one, and the violation
still points the way).

**Searches.** `maximize_speed` runs several independent searches (`run_searches`), each
`cma.fmin2` with BIPOP restarts (pycma's own restart machinery) from one start: the
design's default Eq. 8 gait, that gait stretched to each period of `START_PERIODS` (so
both the slow and the fast families are started near by design), and any extra starts
(continuation along the bound). Each search has its own seed and an equal share of the
evaluation budget; the answer is the best feasible gait any search found, and it is
`converged` when the best two searches agree within `CONVERGED_TOLERANCE` (1 % for pdc
and viscoelastic, 2 % for series). Searches run as tasks on `pd_mujoco.executor`
(a Dask local cluster or a scheduler): each task is a whole search, so the result does
not depend on the number of workers and the workers never wait on each other.
`speed_cot_front` runs NSGA-II on (-speed, cost of transport) under the same constraints,
its generations evaluated in batches of candidates per task.

`mujoco_check` re-runs a gait in MuJoCo from rest through its settling and ten settled
cycles, with the torque bound as the actuator's ctrlrange (saturation) and again without
it: closed-loop tracking (`pd_mujoco.control`, with its step-averaged feedforward) for pdc
and viscoelastic, the open-loop motor-angle schedule for series (whose motor torque
passes through the spring, so no actuator range can saturate it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import checks
from .gait import (DEFAULT_KNOTS, EQ8_BOUNDS, EQ8_FIELDS, SPLINE_KNOT_BOUNDS, SPLINE_PERIOD_BOUNDS, THETA0_MIN,
                   Gait, check_kind, eq8_table, holding_torque, peak_acceleration, scaled_vector, spline_table)
from .gait_eval import DEFAULT_GRID, DEFAULT_STEPS, GaitResult, evaluate_table
from .params import Params
from .profile import THETA_MAX_LIMIT

__all__ = ["GaitProblem", "Assessment", "Search", "OptimumReport", "maximize_speed", "run_searches",
           "speed_cot_front", "mujoco_check", "MujocoCheck", "check_bound", "start_points", "MIN_NORMAL_FRACTION",
           "MUJOCO_CHECK_CYCLES", "MUJOCO_CHECK_TOLERANCE", "SATURATION_TOLERANCE", "OPT_MAX_CYCLES",
           "SETTLE_CYCLES", "OBJECTIVES", "FROM_REST_CYCLES", "START_PERIODS", "CONVERGED_TOLERANCE",
           "ROBUST_MU_FACTORS", "MU_FACTORS", "DEFAULT_BUDGET", "TORQUE_SLACK", "CONSTRAINT_NAMES", "Evaluations",
           "SERVO_SPEED", "SERVO_ACCEL", "RULES", "warm_evaluator", "search_jobs", "combine", "rest_state"]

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
#: Periods [s] the default gait is stretched to, one search from each.
START_PERIODS = (0.5, 0.7, 1.2, 2.5)
#: Two best searches within this share of each other: converged.
CONVERGED_TOLERANCE = {"pdc": 0.01, "viscoelastic": 0.01, "series": 0.02}
#: Friction factors each optimum is re-evaluated at, and those `robust` maximises the worst over.
MU_FACTORS = (0.8, 1.2)
ROBUST_MU_FACTORS = (0.8, 1.0, 1.2)
#: Default evaluations per answer (design, bound), scaled to each evaluator's speed.
DEFAULT_BUDGET = {"pdc": 18_000, "viscoelastic": 18_000, "series": 3_600}
#: A hobby servo's limits, the defaults of `optimize_gait.py --servo`: no-load speed
#: 0.10 s per 60 degrees (a medium-fast 6 V servo's datasheet figure) = 10.5 rad/s; a servo
#: that turns 60 degrees from rest to rest in 0.10 s accelerates at least 4 (pi/3) / 0.1^2
#: = 419 rad/s^2 on average, so it meets 420 rad/s^2 (README, "The box").
SERVO_SPEED = 10.5
SERVO_ACCEL = 420.0
#: Names of the constraint values g (<= 0 feasible), in `Assessment.constraints` order.
CONSTRAINT_NAMES = ("torque", "normal_force", "theta", "motor_speed", "motor_accel", "settling")


def check_bound(params: Params, design: str, max_torque_Nm: float) -> float:
    """Refuse a torque bound no gait can meet (ValueError naming it): below the torque that
    holds the pendulum at rest at the smallest start angle the families allow (theta0 =
    `THETA0_MIN`) against gravity and, for the parallel joint, the spring."""
    if isinstance(max_torque_Nm, bool) or not isinstance(max_torque_Nm, (int, float)) \
            or not math.isfinite(max_torque_Nm) or max_torque_Nm <= 0:
        raise ValueError(f"max torque must be a positive number of N m, got {max_torque_Nm!r}")
    hold = holding_torque(params, design, -THETA0_MIN)
    if max_torque_Nm < hold:
        raise ValueError(f"max torque {max_torque_Nm!r} N m is infeasible for the {design} design: holding the "
                         f"pendulum at rest at theta = -{THETA0_MIN} rad alone takes {hold:.4g} N m")
    return float(max_torque_Nm)


def _optional_positive(name: str, value, unit: str):
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                              or not math.isfinite(value) or value <= 0):
        raise ValueError(f"{name} must be a positive number of {unit}, got {value!r}")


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
        max_torque_Nm: bound on |motor torque| [N m], from rest on.
        knots: spline knots K (spline family).
        max_motor_speed: bound on the motor's |angular speed| [rad/s], or None.
        max_motor_accel: bound on the motor's |angular acceleration| [rad/s^2], or None.
        objective: "settled" or "from-rest" (`OBJECTIVES`).
        cycles: cycles from rest the from-rest objective averages over.
        robust: maximise the worst speed over mu x `ROBUST_MU_FACTORS` (each feasible).
        settle_cycles: cycles from rest within which a feasible gait settles.
        rules: "margin" (module docstring) or "relaxed" (the rules before the margins: the
            constraints on the settled cycle only, settling within `OPT_MAX_CYCLES`).
        grid, steps: evaluator resolution (`pd_mujoco.gait_eval`).
    """

    params: Params
    design: str
    family: str = "eq8"
    max_torque_Nm: float = 0.4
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
        if isinstance(self.knots, bool) or not isinstance(self.knots, int) or not 4 <= self.knots <= 64:
            raise ValueError(f"knots must be an integer in [4, 64], got {self.knots!r}")
        check_bound(self.params, self.design, self.max_torque_Nm)
        _optional_positive("max motor speed", self.max_motor_speed, "rad/s")
        _optional_positive("max motor acceleration", self.max_motor_accel, "rad/s^2")
        if self.rules not in RULES:
            raise ValueError(f"rules must be one of {', '.join(RULES)}, got {self.rules!r}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        if isinstance(self.cycles, bool) or not isinstance(self.cycles, int) or not 1 <= self.cycles <= OPT_MAX_CYCLES:
            raise ValueError(f"cycles must be an integer in [1, {OPT_MAX_CYCLES}], got {self.cycles!r}")
        if isinstance(self.settle_cycles, bool) or not isinstance(self.settle_cycles, int) \
                or not 1 <= self.settle_cycles <= OPT_MAX_CYCLES:
            raise ValueError(f"settle cycles must be an integer in [1, {OPT_MAX_CYCLES}], got {self.settle_cycles!r}")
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

    def decode(self, z) -> np.ndarray:
        """Unit-box vector z (d,) -> the family's parameter vector (`Gait.vector` order)."""
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        return self.lower + z * (self.upper - self.lower)

    def encode(self, x) -> np.ndarray:
        """Inverse of `decode` (clipped into the box)."""
        return np.clip((np.asarray(x, dtype=float) - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def gait(self, z) -> Gait:
        """The gait of a unit-box vector."""
        return Gait.from_vector(self.family, self.design, self.decode(z))

    def start(self) -> np.ndarray:
        """The unit-box vector of the design's default Eq. 8 gait (spline: through it)."""
        return self.encode(Gait.default(self.design, self.family, self.knots).vector())

    def at_box_limit(self, z, tol: float = 1e-3) -> list[str]:
        """Names of the parameters of z within `tol` (unit-box units) of a box limit, with
        the side: ["T2=min", ...]."""
        z = np.asarray(z, dtype=float)
        return [f"{n}={'min' if v <= tol else 'max'}" for n, v in zip(self.names, z) if v <= tol or v >= 1 - tol]

    def evaluate(self, table, params: Params | None = None) -> GaitResult:
        """The evaluator's result for a compiled curve at `params` (the problem's if None)."""
        return evaluate_table(table, self.design, self.params if params is None else params, grid=self.grid,
                              steps=self.steps, max_cycles=OPT_MAX_CYCLES, from_rest_cycles=self.cycles)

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
            peak, normal, theta, speed = r.peak_torque_Nm, r.min_normal_force_N, r.max_abs_theta_rad, \
                r.peak_motor_speed_rad_per_s
        else:
            limit = self.settle_cycles
            peak, normal, theta, speed = r.from_rest_peak_torque_Nm, r.from_rest_min_normal_force_N, \
                r.from_rest_max_abs_theta_rad, r.from_rest_peak_motor_speed_rad_per_s
        settle = (r.cycles / limit - 1.0) if r.converged else 1.0 + OPT_MAX_CYCLES / limit
        return (peak / self.max_torque_Nm - 1.0,
                MIN_NORMAL_FRACTION - normal / weight,
                theta / THETA_MAX_LIMIT - 1.0,
                (speed / self.max_motor_speed - 1.0) if self.max_motor_speed else -1.0,
                (accel / self.max_motor_accel - 1.0) if self.max_motor_accel else -1.0,
                settle)

    def _relaxed(self, r: GaitResult, accel: float) -> bool:
        """The rules before the margins: settled-cycle constraints, settled within the cap."""
        weight = (self.params.M + self.params.m) * self.params.g
        return bool(r.converged and r.peak_torque_Nm <= self.max_torque_Nm
                    and r.min_normal_force_N >= MIN_NORMAL_FRACTION * weight
                    and r.max_abs_theta_rad < THETA_MAX_LIMIT
                    and (not self.max_motor_speed or r.peak_motor_speed_rad_per_s <= self.max_motor_speed)
                    and (not self.max_motor_accel or accel <= self.max_motor_accel))

    def objective_speed(self, r: GaitResult) -> float:
        """The speed the objective maximises [m/s] at one friction."""
        return r.speed_m_per_s if self.objective == "settled" else r.from_rest_speed_m_per_s

    def assess(self, z) -> Assessment:
        """Fitness and constraints of one candidate (module docstring)."""
        x = self.decode(z)
        table, bad = self._table(x)
        if bad > 0:
            return Assessment(2.0 + bad, False, 1.0 + bad, (math.inf,) * len(CONSTRAINT_NAMES), -math.inf, False,
                              None)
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
        return Assessment(float(fitness), feasible, violation, tuple(float(v) for v in g), float(speed),
                          self._relaxed(r, accel), r)


def warm_evaluator() -> None:
    """Load pycma and the evaluator's compiled kernels (numba cache) for every design, with a
    tiny search each: a Dask worker runs it once as it starts (`executor.warm_up`), so no
    search pays for it."""
    import cma  # noqa: F401  (its import takes about a second)

    from .gait import DESIGNS

    for d in DESIGNS:
        problem = GaitProblem(Params.paper(), d)
        _search(problem, problem.start(), 12, 1, "warm-up", 0.2)


def _assess_many(problem: GaitProblem, Z) -> list[Assessment]:
    return [problem.assess(z) for z in Z]


class Evaluations:
    """Evaluates batches of candidates on a Dask client (in the caller if None), in input
    order, so the result does not depend on the number of workers. A batch goes out in
    `tasks_per_worker` tasks per worker, each a chunk of candidates, so that a task's
    evaluation time dwarfs its scheduling and transfer."""

    def __init__(self, problem: GaitProblem, client=None, tasks_per_worker: int = 2):
        self.problem = problem
        self.client = client
        self.tasks_per_worker = tasks_per_worker
        self.workers = 1 if client is None else max(len(client.scheduler_info(n_workers=-1)["workers"]), 1)
        self._problem_future = None if client is None else client.scatter(problem, broadcast=True)

    def __call__(self, Z) -> list[Assessment]:
        Z = [np.asarray(z, dtype=float) for z in Z]
        if self.client is None or len(Z) < 2:
            return _assess_many(self.problem, Z)
        n = min(len(Z), self.workers * self.tasks_per_worker)
        bounds = np.linspace(0, len(Z), n + 1).astype(int)
        futures = [self.client.submit(_assess_many, self._problem_future, Z[a:b], pure=False)
                   for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        out = []
        for part in self.client.gather(futures):
            out.extend(part)
        return out


@dataclass(frozen=True)
class Search:
    """One independent search: where it started, its seed and evaluations, the best
    feasible unit-box vector and its assessment (None if none), and the fastest gait it met
    under the relaxed rules (`relaxed_z`, its settled speed `relaxed_speed`); `independent`
    is False for an entry that only carries another answer's gait over (not a search)."""

    label: str
    seed: int
    evaluations: int
    z: np.ndarray | None
    best: Assessment | None
    relaxed_z: np.ndarray | None = None
    relaxed_speed: float = -math.inf
    independent: bool = True

    @property
    def speed(self) -> float:
        """The best objective speed [m/s] (-inf if nothing feasible was found)."""
        return self.best.speed if self.best is not None else -math.inf


def _search(problem: GaitProblem, z0, budget: int, seed: int, label: str, sigma0: float,
            restarts: int = 9) -> Search:
    """One BIPOP-CMA-ES search from z0: `cma.fmin2` with up to `restarts` restarts (pycma's
    BIPOP: large-population runs interleaved with small local ones), `budget` evaluations
    in all."""
    import cma

    np.random.seed(seed)  # BIPOP draws its small runs' step sizes from numpy's global generator
    state = {"n": 0, "z": None, "best": None, "rz": None, "rv": -math.inf}

    def track(Z, marks):
        for z, a in zip(Z, marks):
            if a.feasible and a.speed > 0 and (state["best"] is None or a.fitness < state["best"].fitness):
                state["z"], state["best"] = np.array(z), a
            if a.relaxed_feasible and a.result.speed_m_per_s > state["rv"]:
                state["rz"], state["rv"] = np.array(z), a.result.speed_m_per_s

    def objective(Z):
        Z = [np.asarray(z, dtype=float) for z in Z]
        marks = _assess_many(problem, Z)
        state["n"] += len(Z)
        track(Z, marks)
        return [a.fitness for a in marks]

    z0 = np.clip(np.asarray(z0, dtype=float), 0.0, 1.0)
    first = problem.assess(z0)
    state["n"] = 1
    track([z0], [first])
    if budget > 1:
        opts = {"bounds": [0.0, 1.0], "seed": seed, "verbose": -9, "maxfevals": budget - 1,
                "verb_log": 0, "verb_disp": 0}
        cma.fmin2(None, z0, sigma0, opts, restarts={"maxrestarts": restarts, "maxfevals": budget - 1}, bipop=True,
                  parallel_objective=_Budgeted(objective, budget, state))
    return Search(label, seed, state["n"], state["z"], state["best"], state["rz"], state["rv"])


class _Budgeted:
    """The parallel objective pycma calls: evaluates a population, but never beyond the
    search's budget (pycma checks its own budget only between generations); the remainder
    of the last population gets the worst fitness seen."""

    def __init__(self, objective, budget, state):
        self.objective, self.budget, self.state = objective, budget, state

    def __call__(self, X, *args):
        left = self.budget - self.state["n"]
        if left <= 0:
            return [1e9] * len(X)
        fit = self.objective(X[:left])
        return fit + [max(fit)] * (len(X) - len(fit))


#: Amplitude factors tried, largest first, to fit a stretched start inside the constraints.
START_AMPLITUDES = (1.0, 0.8, 0.64, 0.5, 0.4, 0.32, 0.25)


def start_points(problem: GaitProblem, periods=START_PERIODS) -> list[tuple[str, np.ndarray]]:
    """[(label, unit-box vector)]: the default gait, and that gait stretched in time to each
    period of `periods` [s], each (the default too) with its angles scaled by the largest
    factor of `START_AMPLITUDES` that makes it feasible (the least violating one if none
    does), clipped into the box: a faster swing needs a smaller one under the same bound.
    Choosing costs up to len(START_AMPLITUDES) evaluations per start, outside the budget."""
    g = Gait.default(problem.design, problem.family, problem.knots)
    out = []
    for label, time in [("default", 1.0)] + [(f"period {T:g} s", T / g.period) for T in periods]:
        best = None
        for a in START_AMPLITUDES:
            z = problem.encode(scaled_vector(problem.family, g.vector(), time=time, amplitude=a))
            mark = problem.assess(z)
            if best is None or mark.violation < best[0]:
                best = (mark.violation, z, a)
            if mark.feasible:
                break
        out.append((label if best[2] == 1.0 else f"{label}, x {best[2]:g}", best[1]))
    return out


def run_searches(jobs, *, client=None, on_done=None) -> list[Search]:
    """Run independent searches, each job (problem, z0, budget, seed, label, sigma0,
    restarts) one task
    on the Dask `client` (in the caller, in order, if None); returns them in job order.
    on_done(k, n) is called as each finishes."""
    if client is None:
        out = []
        for k, job in enumerate(jobs):
            out.append(_search(*job))
            if on_done:
                on_done(k + 1, len(jobs))
        return out
    from distributed import as_completed

    futures = [client.submit(_search, *job, pure=False) for job in jobs]
    index = {f.key: i for i, f in enumerate(futures)}
    out = [None] * len(jobs)
    for k, f in enumerate(as_completed(futures)):
        out[index[f.key]] = f.result()
        if on_done:
            on_done(k + 1, len(jobs))
    return out


@dataclass(frozen=True)
class OptimumReport:
    """An answer: the best feasible gait of all searches (or None) with its assessment, the
    searches, whether the best two independent searches agree within
    `CONVERGED_TOLERANCE` and the best of them is the answer (`converged`), their spread
    (best - worst of the independent searches that found a feasible gait, over the best), the evaluations in all, the
    default gait's assessment, and the fastest relaxed-rules gait met (if faster)."""

    gait: Gait | None
    best: Assessment | None
    searches: tuple
    converged: bool
    spread: float
    evaluations: int
    start: Assessment
    start_gait: Gait
    relaxed_gait: Gait | None = None
    relaxed_speed: float = -math.inf

    @property
    def result(self) -> GaitResult | None:
        return None if self.best is None else self.best.result


def _check_run(budget, seed, workers):
    checks.integer(budget=budget, minimum=1)
    checks.integer(seed=seed, minimum=0)
    checks.integer(workers=workers, minimum=1)


def search_jobs(problem: GaitProblem, budget: int, seed: int, *, starts=(), periods=START_PERIODS,
                sigma0: float = 0.2, searches: int | None = None, restarts: int = 9):
    """The jobs of one answer for `run_searches`: one search from each `start_points` entry
    and each extra (label, z) of `starts`, sharing `budget` evaluations equally; search k's
    pycma seed is 1000 seed + k + 1 (pycma reads 0 as "unseeded"). `searches` keeps only
    that many of the start points (the extra starts are always kept); `restarts` is each
    search's BIPOP restart limit."""
    points = start_points(problem, periods)
    if searches is not None:
        points = points[:searches]
    points = points + [(label, np.clip(np.asarray(z, dtype=float), 0, 1)) for label, z in starts]
    share = max(budget // len(points), 1)
    return [(problem, z, share, 1000 * seed + k + 1, label, sigma0, restarts) for k, (label, z) in enumerate(points)]


def combine(problem: GaitProblem, searches) -> OptimumReport:
    """The answer of a set of searches of one problem (`OptimumReport`)."""
    searches = tuple(searches)
    found = sorted((s for s in searches if s.best is not None), key=lambda s: -s.speed)
    start_gait = problem.gait(problem.start())
    start = problem.assess(problem.start())
    n = sum(s.evaluations for s in searches)
    relaxed = max(searches, key=lambda s: s.relaxed_speed)
    rg = problem.gait(relaxed.relaxed_z) if relaxed.relaxed_z is not None else None
    if not found:
        return OptimumReport(None, None, searches, False, math.nan, n, start, start_gait, rg, relaxed.relaxed_speed)
    best = found[0]
    tol = CONVERGED_TOLERANCE[problem.design]
    own = [s for s in found if s.independent]
    converged = len(own) >= 2 and own[0].speed >= best.speed and (own[0].speed - own[1].speed) <= tol * own[0].speed
    spread = (own[0].speed - own[-1].speed) / own[0].speed if own else math.nan
    return OptimumReport(problem.gait(best.z), best.best, searches, bool(converged), float(spread), n, start,
                         start_gait, rg, relaxed.relaxed_speed)


def maximize_speed(problem: GaitProblem, *, budget: int = 4000, seed: int = 0, client=None, starts=(),
                   periods=START_PERIODS, sigma0: float = 0.2, searches: int | None = None, restarts: int = 9,
                   on_progress=None) -> OptimumReport:
    """The answer of one problem: independent BIPOP-CMA-ES searches (`search_jobs`) sharing
    `budget` evaluations, run on `client` (module docstring).

    Args:
        problem: the design, family, bound and objective.
        budget: evaluations in all.
        seed: the searches' seeds derive from it.
        client: a Dask client (`pd_mujoco.executor.dask_client`), or None (in the caller).
        starts: more (label, unit-box vector) starts, e.g. a lower bound's optimum.
        periods: the periods [s] the default gait is stretched to (one search each).
        sigma0: initial step size in unit-box units.
        searches: use only the first this many default / period starts.
        restarts: each search's BIPOP restart limit (pycma's `restarts`).
        on_progress: called with (searches done, searches) as they finish.
    """
    _check_run(budget, seed, 1)
    checks.integer(restarts=restarts, minimum=0)
    jobs = search_jobs(problem, budget, seed, starts=starts, periods=periods, sigma0=sigma0, searches=searches,
                       restarts=restarts)
    return combine(problem, run_searches(jobs, client=client, on_done=on_progress))


def speed_cot_front(problem: GaitProblem, *, budget: int = 3000, seed: int = 0, client=None,
                    pop_size: int = 40, on_progress=None) -> list[tuple[Gait, GaitResult]]:
    """NSGA-II Pareto front of (mean speed up, cost of transport down) under the problem's
    constraints: the feasible, non-dominated gaits, fastest first. Each generation is
    evaluated in batches on `client` (`Evaluations`)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    _check_run(budget, seed, 1)
    pool = Evaluations(problem, client)
    counter = [0]

    class _Front(Problem):
        def __init__(self):
            super().__init__(n_var=problem.dimension, n_obj=2, n_ieq_constr=len(CONSTRAINT_NAMES), xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *args, **kwargs):
            marks = pool(list(X))
            counter[0] += len(marks)
            if on_progress:
                on_progress(counter[0])
            F, G = [], []
            for a in marks:
                r = a.result
                if r is None:
                    F.append((1.0, 1e3))
                else:
                    cot = r.cost_of_transport if math.isfinite(r.cost_of_transport) else 1e3
                    F.append((-a.speed, min(cot, 1e3)))
                G.append([min(v, 1e3) for v in a.constraints])
            out["F"] = np.array(F)
            out["G"] = np.array(G)

    rng = np.random.default_rng(seed)
    first = np.vstack([problem.start(), rng.random((pop_size - 1, problem.dimension))])
    res = minimize(_Front(), NSGA2(pop_size=pop_size, sampling=first), ("n_evals", budget), seed=seed,
                   verbose=False)
    if res.X is None:
        return []
    front = []
    for z in np.atleast_2d(res.X):
        a = problem.assess(z)
        if a.feasible:
            front.append((problem.gait(z), a.result))
    front.sort(key=lambda gr: -gr[1].speed_m_per_s)
    return front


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
        return {"cycles_from_rest": self.cycles, "distance_per_cycle_m": self.distance_per_cycle_m,
                "from_rest_speed_m_per_s": self.from_rest_speed_m_per_s,
                "peak_torque_from_rest_Nm": self.peak_torque_Nm,
                "unsaturated_peak_torque_from_rest_Nm": self.unsaturated_peak_torque_Nm,
                "per_cycle_distance_m": list(self.distances_m),
                "unsaturated_per_cycle_distance_m": None if self.unsaturated_distances_m is None
                else list(self.unsaturated_distances_m),
                "rel_err_distance": self.rel_err_distance, "rel_err_from_rest_speed": self.rel_err_from_rest,
                "rel_err_peak_torque": self.rel_err_peak_torque,
                "saturated_vs_unsaturated_distance": self.saturation_effect,
                "saturated": self.unsaturated_distances_m is not None,
                "peak_within_bound": self.within_bound, "within_tolerance": self.agrees,
                "tolerance": MUJOCO_CHECK_TOLERANCE, "saturation_tolerance": SATURATION_TOLERANCE}


def rest_state(gait: Gait) -> tuple:
    """(theta, theta', x') at the start of a run from rest: the curve's start for a tracked
    gait, the pendulum at rest at the motor angle's start for a series gait."""
    a, w = gait.start
    return (a, 0.0, 0.0) if gait.design == "series" else (a, w, 0.0)


def _per_cycle(tr, gait: Gait, cycles: int) -> np.ndarray:
    edges = np.interp(np.arange(cycles + 1) * gait.period, tr.t - tr.t[0], tr.x)
    return np.diff(edges)


def mujoco_check(gait: Gait, result: GaitResult, params: Params, max_torque_Nm: float,
                 from_rest_cycles: int = FROM_REST_CYCLES) -> MujocoCheck:
    """Re-run `gait` in MuJoCo from rest for the evaluator's settling cycles plus
    `MUJOCO_CHECK_CYCLES` (`MujocoCheck`), saturated at `max_torque_Nm` and (tracked
    gaits) unsaturated, and compare it with the evaluator's `result`."""
    from .control import run_cycles
    from .metrics import motor_torque_and_speed

    system = "pdc" if gait.design == "pdc" else "viscoelastic"
    n = max(int(result.cycles), from_rest_cycles) + MUJOCO_CHECK_CYCLES
    start = rest_state(gait)
    limited = gait.design != "series"
    tr = run_cycles(params, gait, n, system=system, start_state=start,
                    torque_limit=max_torque_Nm if limited else None)
    torque = motor_torque_and_speed(tr, gait)[0]
    d = _per_cycle(tr, gait, n)
    peak = float(np.max(np.abs(torque)))
    free_d, free_peak, effect = None, None, None
    if limited:
        free = run_cycles(params, gait, n, system=system, start_state=start)
        free_d = _per_cycle(free, gait, n)
        free_peak = float(np.max(np.abs(motor_torque_and_speed(free, gait)[0])))
        effect = float((d.sum() - free_d.sum()) / abs(free_d.sum()))
    settled = float(np.mean(d[-MUJOCO_CHECK_CYCLES:]))
    from_rest = float(np.sum(d[:from_rest_cycles]) / (from_rest_cycles * gait.period))
    ed = (settled - result.distance_per_cycle_m) / abs(result.distance_per_cycle_m)
    er = (from_rest - result.from_rest_speed_m_per_s) / abs(result.from_rest_speed_m_per_s)
    eu = (peak - result.from_rest_peak_torque_Nm) / result.from_rest_peak_torque_Nm
    within = peak <= TORQUE_SLACK * max_torque_Nm
    ok = (abs(ed) <= MUJOCO_CHECK_TOLERANCE and abs(eu) <= MUJOCO_CHECK_TOLERANCE and within
          and (effect is None or abs(effect) <= SATURATION_TOLERANCE))
    return MujocoCheck(n, tuple(float(v) for v in d), peak, None if free_d is None else tuple(float(v) for v in free_d),
                       free_peak, settled, from_rest, float(ed), float(er), float(eu), effect, bool(within), bool(ok),
                       tr, torque)
