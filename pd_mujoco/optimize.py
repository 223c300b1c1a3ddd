"""Optimal gaits under an actuator bound: CMA-ES (pycma) and NSGA-II (pymoo) on the fast
evaluator, checked in MuJoCo.

The question (SPEC "Gait design"): given the same actuator, what is the best each design
can do? A `GaitProblem` is one design, one gait family and one bound on the peak motor
torque. Its decision vector z lies in the unit box [0, 1]^d, mapped linearly onto the
family's bounds (`pd_mujoco.gait.EQ8_BOUNDS`, or the spline's period and knot bounds).
A gait is feasible when, in its periodic steady state (`pd_mujoco.gait_eval.evaluate`):

- peak |motor torque| <= max_torque_Nm;
- N >= `MIN_NORMAL_FRACTION` (5 %) of the static weight (M + m) g throughout (no lift-off);
- |theta| < pi/2 throughout;
- |motor speed| <= max_motor_speed (series design, if given);
- the steady state exists (the cycle-start state repeats), and the gait's curve is
  structurally valid (eq8: P2 < P1, T4 > 0, T6 >= 0).

`maximize_speed` runs CMA-ES (`cma.CMAEvolutionStrategy`, ask/tell, box bounds,
optional restarts) on fitness = -mean speed [m/s] for a feasible gait, and 1 + the summed
relative violations otherwise (so every feasible gait beats every infeasible one, and the
violation still points the way). It starts from the design's default Eq. 8 profile
(`Gait.default`), which is evaluated first, and reports the best feasible gait ever
evaluated that moves the base forward (None if there is none), so it never reports a gait
slower than that start when the start is feasible. `speed_cot_front` runs NSGA-II
(`pymoo`) on (-speed, cost of transport) under the same constraints, its first population
holding the same start. Both are seeded (same seed, same result, whatever the number of
workers) and evaluate each generation over `workers` processes. A candidate whose base
has not settled within `OPT_MAX_CYCLES` cycles counts as not periodic (infeasible).

`mujoco_check` re-runs a gait in MuJoCo for 10 cycles from its steady start state:
closed-loop tracking (`pd_mujoco.control.TrackingLaw`) for pdc and viscoelastic, the
open-loop motor-angle schedule for series.
"""

from __future__ import annotations

import math
import os
import signal
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from . import checks
from .gait import (DEFAULT_KNOTS, EQ8_BOUNDS, EQ8_FIELDS, SPLINE_KNOT_BOUNDS,
                   SPLINE_PERIOD_BOUNDS, THETA0_MIN, Gait, check_kind, eq8_table, holding_torque,
                   spline_table)
from .gait_eval import DEFAULT_GRID, DEFAULT_STEPS, GaitResult, evaluate_table
from .metrics import motor_torque_and_speed
from .params import Params
from .profile import THETA_MAX_LIMIT

__all__ = ["GaitProblem", "Assessment", "OptimumReport", "maximize_speed", "speed_cot_front", "mujoco_check",
           "MIN_NORMAL_FRACTION", "check_bound", "MujocoCheck", "MUJOCO_CHECK_CYCLES",
           "MUJOCO_CHECK_TOLERANCE", "OPT_MAX_CYCLES"]

#: Smallest normal force allowed, as a share of the static weight (M + m) g [-].
MIN_NORMAL_FRACTION = 0.05
#: Cycles of the MuJoCo re-run and its agreement bound (distance per cycle, peak torque).
MUJOCO_CHECK_CYCLES = 10
MUJOCO_CHECK_TOLERANCE = 0.02
#: Cycles the evaluator may run while waiting for a candidate's steady state.
OPT_MAX_CYCLES = 60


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


@dataclass(frozen=True)
class Assessment:
    """One evaluated candidate: its fitness (lower is better), feasibility, the summed
    relative constraint violation, the constraint values g (<= 0 feasible: torque, lift-off,
    angle, motor speed, steady state) and the evaluator's result (None if the curve itself
    is invalid)."""

    fitness: float
    feasible: bool
    violation: float
    constraints: tuple
    result: GaitResult | None


@dataclass(frozen=True)
class GaitProblem:
    """Maximise the mean speed of one design's gait under a peak-torque bound.

    Attributes:
        params: the robot (SI).
        design: "pdc", "viscoelastic" or "series".
        family: "eq8" or "spline".
        max_torque_Nm: bound on |motor torque| [N m].
        knots: spline knots K (spline family).
        max_motor_speed: bound on |theta_m'| [rad/s] for series, or None.
        grid, steps: evaluator resolution (`pd_mujoco.gait_eval`).
    """

    params: Params
    design: str
    family: str = "eq8"
    max_torque_Nm: float = 0.4
    knots: int = DEFAULT_KNOTS
    max_motor_speed: float | None = None
    grid: int = DEFAULT_GRID
    steps: int = DEFAULT_STEPS
    lower: np.ndarray = field(init=False, repr=False, compare=False)
    upper: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_kind(self.design, self.family)
        if isinstance(self.knots, bool) or not isinstance(self.knots, int) or not 4 <= self.knots <= 64:
            raise ValueError(f"knots must be an integer in [4, 64], got {self.knots!r}")
        check_bound(self.params, self.design, self.max_torque_Nm)
        if self.max_motor_speed is not None and not (
                isinstance(self.max_motor_speed, (int, float)) and math.isfinite(self.max_motor_speed)
                and self.max_motor_speed > 0):
            raise ValueError(f"max motor speed must be a positive number of rad/s, got {self.max_motor_speed!r}")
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

    def assess(self, z) -> Assessment:
        """Fitness and constraints of one candidate (module docstring)."""
        x = self.decode(z)
        if self.family == "eq8":
            table = np.zeros(27)
            bad = eq8_table(x, table)
            if bad > 0:
                return Assessment(2.0 + bad, False, 1.0 + bad, (math.inf,) * 5, None)
        else:
            table = np.zeros(4 + 2 * self.knots)
            spline_table(x[0], x[1:], table)
        r = evaluate_table(table, self.design, self.params, grid=self.grid, steps=self.steps,
                           max_cycles=OPT_MAX_CYCLES)
        weight = (self.params.M + self.params.m) * self.params.g
        g = (r.peak_torque_Nm / self.max_torque_Nm - 1.0,
             MIN_NORMAL_FRACTION - r.min_normal_force_N / weight,
             r.max_abs_theta_rad / THETA_MAX_LIMIT - 1.0,
             (r.peak_motor_speed_rad_per_s / self.max_motor_speed - 1.0) if self.max_motor_speed else -1.0,
             -1.0 if r.converged else 1.0)
        violation = float(sum(max(v, 0.0) for v in g))
        feasible = all(v < 0.0 for v in g[:3]) and g[3] <= 0.0 and g[4] < 0.0
        fitness = -r.speed_m_per_s if feasible else 1.0 + violation
        return Assessment(float(fitness), feasible, violation, tuple(float(v) for v in g), r)


def _assess_many(problem: GaitProblem, Z) -> list[Assessment]:
    return [problem.assess(z) for z in Z]


def _leave_sigint_to_the_parent(parent: int):
    """In a worker: ignore Ctrl-C, which the terminal sends to the whole process group; the
    parent stops the pool and reports the interruption in one line. The worker dies with
    its parent, pid `parent` (`executor.die_with_parent`)."""
    from .executor import die_with_parent

    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Evaluations:
    """Evaluates batches of candidates over `workers` processes (in the caller if 1), in
    input order, so the result does not depend on the number of workers."""

    def __init__(self, problem: GaitProblem, workers: int):
        self.problem = problem
        self.workers = workers
        self.pool = ProcessPoolExecutor(workers, initializer=_leave_sigint_to_the_parent,
                                        initargs=(os.getpid(),)) if workers > 1 else None

    def __call__(self, Z) -> list[Assessment]:
        Z = [np.asarray(z, dtype=float) for z in Z]
        if self.pool is None:
            return _assess_many(self.problem, Z)
        chunks = [Z[i::self.workers] for i in range(self.workers)]
        parts = list(self.pool.map(_assess_many, [self.problem] * self.workers, chunks))
        out = [None] * len(Z)
        for i, part in enumerate(parts):
            out[i::self.workers] = part
        return out

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


@dataclass(frozen=True)
class OptimumReport:
    """The best feasible gait an optimisation found (or None), how many evaluations it
    took, and the start (default Eq. 8) gait's assessment."""

    gait: Gait | None
    result: GaitResult | None
    evaluations: int
    start: Assessment
    start_gait: Gait


def _check_run(budget, seed, workers):
    checks.integer(budget=budget, minimum=1)
    checks.integer(seed=seed, minimum=0)
    checks.integer(workers=workers, minimum=1)


def maximize_speed(problem: GaitProblem, *, budget: int = 4000, seed: int = 0, workers: int = 1,
                   restarts: int = 1, ipop: bool = True, sigma0: float = 0.25, starts=(),
                   on_progress=None) -> OptimumReport:
    """CMA-ES on the unit box from the default gait, at most `budget` evaluations.

    With `restarts` > 1 the budget is split over independent runs from the same origin, each
    with its own seed (and, with `ipop`, twice the last one's population); the best of all is
    reported. On this landscape one long run did better than several short ones
    (viscoelastic, 0.4 N m, 8000 evaluations: 8.07 and 8.01 cm/s with one run, 6.99 and
    7.51 cm/s with four; pdc 4.89 against 4.87-4.89), hence one run by default.

    Args:
        problem: the design, family and bound.
        budget: evaluations in all, the start included.
        seed: run k's pycma seed is 1000 seed + k + 1 (pycma reads 0 as "unseeded").
        workers: processes evaluating each generation.
        restarts: independent CMA-ES runs (>= 1).
        ipop: double the population at each restart (IPOP-CMA-ES), from pycma's default
            4 + 3 ln(d).
        sigma0: initial step size in unit-box units.
        starts: more unit-box vectors to start from (e.g. the optimum at a lower bound):
            each is evaluated after the default gait, and CMA-ES starts from the fastest
            feasible of them all (the default gait if none is).
        on_progress: called with the evaluations done so far.
    """
    import cma

    _check_run(budget, seed, workers)
    if isinstance(restarts, bool) or not isinstance(restarts, int) or restarts < 1:
        raise ValueError(f"restarts must be an integer >= 1, got {restarts!r}")
    z0 = problem.start()
    first = [z0] + [np.clip(np.asarray(z, dtype=float), 0.0, 1.0) for z in starts][:max(budget - 1, 0)]
    pool = _Evaluations(problem, workers)
    try:
        marks = pool(first)
        start = marks[0]
        done = len(first)
        best_z, best = None, None
        for z, a in zip(first, marks):
            if a.feasible and a.fitness < 0 and (best is None or a.fitness < best.fitness):
                best_z, best = z, a
        origin = z0 if best_z is None else best_z
        if on_progress:
            on_progress(done)
        for k in range(restarts):
            until = 1 + (budget - 1) * (k + 1) // restarts
            opts = {"bounds": [0.0, 1.0], "seed": 1000 * seed + k + 1, "verbose": -9,
                    "maxfevals": max(until - done, 1)}
            if ipop:
                opts["popsize"] = (4 + int(3 * math.log(problem.dimension))) * 2 ** k
            es = cma.CMAEvolutionStrategy(origin, sigma0, opts)
            while done < until and not es.stop():
                Z = es.ask()[:until - done]
                marks = pool(Z)
                done += len(Z)
                for z, a in zip(Z, marks):
                    if a.feasible and a.fitness < 0 and (best is None or a.fitness < best.fitness):
                        best_z, best = np.array(z), a
                if len(Z) == es.popsize:
                    es.tell(Z, [a.fitness for a in marks])
                if on_progress:
                    on_progress(done)
    finally:
        pool.close()
    start_gait = problem.gait(z0)
    if best is None:
        return OptimumReport(None, None, done, start, start_gait)
    return OptimumReport(problem.gait(best_z), best.result, done, start, start_gait)


def speed_cot_front(problem: GaitProblem, *, budget: int = 3000, seed: int = 0, workers: int = 1,
                    pop_size: int = 40, on_progress=None) -> list[tuple[Gait, GaitResult]]:
    """NSGA-II Pareto front of (mean speed up, cost of transport down) under the problem's
    constraints: the feasible, non-dominated gaits, fastest first."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    _check_run(budget, seed, workers)
    pool = _Evaluations(problem, workers)
    counter = [0]

    class _Front(Problem):
        def __init__(self):
            super().__init__(n_var=problem.dimension, n_obj=2, n_ieq_constr=5, xl=0.0, xu=1.0)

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
                    F.append((-r.speed_m_per_s, min(cot, 1e3)))
                G.append([min(v, 1e3) for v in a.constraints])
            out["F"] = np.array(F)
            out["G"] = np.array(G)

    rng = np.random.default_rng(seed)
    first = np.vstack([problem.start(), rng.random((pop_size - 1, problem.dimension))])
    try:
        res = minimize(_Front(), NSGA2(pop_size=pop_size, sampling=first), ("n_evals", budget), seed=seed,
                       verbose=False)
    finally:
        pool.close()
    if res.X is None:
        return []
    X = np.atleast_2d(res.X)
    front = []
    for z in X:
        a = problem.assess(z)
        if a.feasible:
            front.append((problem.gait(z), a.result))
    front.sort(key=lambda gr: -gr[1].speed_m_per_s)
    return front


@dataclass(frozen=True)
class MujocoCheck:
    """A gait re-run in MuJoCo: distance per cycle and peak motor torque, their relative
    errors against the evaluator, whether both are within `MUJOCO_CHECK_TOLERANCE`, and
    the trajectory (motor torque in `torque`)."""

    distance_per_cycle_m: float
    peak_torque_Nm: float
    rel_err_distance: float
    rel_err_peak_torque: float
    agrees: bool
    trajectory: object
    torque: np.ndarray

    def as_dict(self) -> dict:
        return {"distance_per_cycle_m": self.distance_per_cycle_m, "peak_torque_Nm": self.peak_torque_Nm,
                "rel_err_distance": self.rel_err_distance, "rel_err_peak_torque": self.rel_err_peak_torque,
                "within_tolerance": self.agrees, "tolerance": MUJOCO_CHECK_TOLERANCE,
                "cycles": MUJOCO_CHECK_CYCLES}


def mujoco_check(gait: Gait, result: GaitResult, params: Params) -> MujocoCheck:
    """Re-run `gait` for `MUJOCO_CHECK_CYCLES` cycles in MuJoCo from the evaluator's steady
    start state and compare the mean distance per cycle and the peak motor torque."""
    from .control import run_cycles

    system = "pdc" if gait.design == "pdc" else "viscoelastic"
    tr = run_cycles(params, gait, MUJOCO_CHECK_CYCLES, system=system, start_state=result.start_state)
    torque = motor_torque_and_speed(tr, gait)[0]
    d = float(tr.x[-1] - tr.x[0]) / MUJOCO_CHECK_CYCLES
    peak = float(np.max(np.abs(torque)))
    ed = (d - result.distance_per_cycle_m) / abs(result.distance_per_cycle_m)
    eu = (peak - result.peak_torque_Nm) / result.peak_torque_Nm
    ok = abs(ed) <= MUJOCO_CHECK_TOLERANCE and abs(eu) <= MUJOCO_CHECK_TOLERANCE
    return MujocoCheck(d, peak, float(ed), float(eu), bool(ok), tr, torque)
