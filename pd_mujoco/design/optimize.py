"""Optimal gaits under an actuator bound: CMA-ES (pycma, BIPOP restarts) and NSGA-II (pymoo)
on the fast evaluator, checked in MuJoCo under the same bound.

The question (SPEC "Gait design"): given the same actuator, what is the best each design
can do? A `GaitProblem` is one design, one gait family and one bound on the peak motor
torque. Its decision vector z lies in the unit box [0, 1]^d, mapped linearly onto the
family's bounds (`pd_mujoco.targets.gait.EQ8_BOUNDS`, or the spline's period and knot bounds).

**Feasible** is `GaitProblem`'s rules (`pd_mujoco.design.problem`, module docstring):
continuous margins over the whole run from rest through the settled cycle (the stall
torque the motor's torque-speed line needs within the bound, the torque's rate, N,
|theta|, the cycle map's stability, the fixed point found; the optional servo boxes), on
the nominal floor and body and on every member of the robustness set. No rule counts
cycles. `relaxed` feasibility (the settled cycle only, nominal): each search also keeps
the fastest gait it met under it, so a family the margins exclude is still reported.

**Objectives.** "settled": the settled cycle's mean speed; "from-rest": the mean speed over
the first `cycles` cycles from rest (what a short run of a real robot sees). With
`robust`, the worst of that speed over the nominal floor and body and the robustness set.
Fitness = -speed [m/s] for a feasible gait, 1 + the summed relative violations otherwise
(every feasible gait beats every infeasible one, and the violation still points the way).

**Searches.** `maximize_speed` runs several independent searches (`run_searches`), each
`cma.fmin2` with BIPOP restarts (pycma's own restart machinery) from one start: the
design's default Eq. 8 gait, that gait stretched to each period of `START_PERIODS` (so
both the slow and the fast families are started near by design), and any extra starts
(continuation along the bound). Each search (`search_jobs.SearchJob`) has its own seed, a
`SeedSequence` child of the run's seed that no other search shares, and an equal share of
the evaluation budget; the answer is the best feasible gait any search found, and it is
`converged` when the best search and the best one from a different start agree within
`CONVERGED_TOLERANCE` (1 % for pdc and viscoelastic, 2 % for series). Searches run as tasks on `pd_mujoco.executor`
(a Dask local cluster or a scheduler): each task is a whole search, so the result does
not depend on the number of workers and the workers never wait on each other.
`speed_cot_front` runs NSGA-II on (-speed, cost of transport) under the same constraints,
its generations evaluated in batches of candidates per task.

`mujoco_check` re-runs a gait in MuJoCo from rest through its settling and ten settled
cycles, with the torque bound as the actuator's ctrlrange (saturation) and again without
it: closed-loop tracking (`pd_mujoco.control`, with its step-averaged feedforward) for pdc
and viscoelastic, the open-loop motor-angle schedule for series (whose motor torque
passes through the spring, so no actuator range can saturate it)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import checks
from ..params import Params
from ..targets.gait import Gait
from .batches import MARK_CONSTRAINTS, MARK_COT, MARK_SPEED, Evaluations
from .constraints import CONSTRAINT_NAMES, Assessment
from .gait_eval import GaitResult
from .problem import CONVERGED_TOLERANCE, START_PERIODS, GaitProblem, ProblemSpec
from .search_jobs import SearchJob, search_jobs

__all__ = [
    "Search",
    "OptimumReport",
    "maximize_speed",
    "run_searches",
    "speed_cot_front",
    "warm_evaluator",
    "combine",
    "best_two",
]


def warm_evaluator() -> None:
    """Load pycma and the evaluator's compiled kernels (numba cache) for every design, with a
    tiny search each: a Dask worker runs it once as it starts (`executor.warm_up`), so no
    search pays for it."""
    import cma  # noqa: F401

    from ..targets.gait import DESIGNS

    for d in DESIGNS:
        problem = ProblemSpec(Params.paper()).build(d, 0.45)
        _search(SearchJob(problem, "warm-up", tuple(problem.start()), 12, 1, 0.2))


def _assess_many(problem: GaitProblem, Z) -> list[Assessment]:
    return [problem.assess(z) for z in Z]


@dataclass(frozen=True)
class Search:
    """One independent search: where it started, its seed and evaluations, the best
    feasible unit-box vector and its assessment (None if none), and the fastest gait it met
    under the relaxed rules (`relaxed_z`, its settled speed `relaxed_speed`); `independent`
    is False for an entry that only carries another answer's gait over (not a search);
    `z0` is the unit-box vector it started from, `origin` the label of the start it
    descends from (a refinement of another search's best carries that search's origin)."""

    label: str
    seed: int
    evaluations: int
    z: np.ndarray | None
    best: Assessment | None
    relaxed_z: np.ndarray | None = None
    relaxed_speed: float = -math.inf
    independent: bool = True
    z0: np.ndarray | None = None
    origin: str | None = None

    @property
    def speed(self) -> float:
        """The best objective speed [m/s] (-inf if nothing feasible was found)."""
        return self.best.speed if self.best is not None else -math.inf


def _search(job: SearchJob) -> Search:
    """One BIPOP-CMA-ES search (`SearchJob`) from its z0: `cma.fmin2` with up to
    `job.restarts` restarts (pycma's BIPOP: large-population runs interleaved with small
    local ones, restart r on seed + r), `job.budget` evaluations in all."""
    import cma

    problem, budget, seed = job.problem, job.budget, job.seed
    np.random.seed(seed)  # BIPOP draws its small runs' step sizes from numpy's global generator
    state: dict[str, Any] = {"n": 0, "z": None, "best": None, "rz": None, "rv": -math.inf}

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

    z0 = np.array(job.z0)
    first = problem.assess(z0)
    state["n"] = 1
    track([z0], [first])
    if budget > 1:
        opts = {
            "bounds": [0.0, 1.0],
            "seed": seed,
            "verbose": -9,
            "maxfevals": budget - 1,
            "verb_log": 0,
            "verb_disp": 0,
        }
        cma.fmin2(
            None,
            z0,
            job.sigma0,
            opts,
            restarts={"maxrestarts": job.restarts, "maxfevals": budget - 1},
            bipop=True,
            parallel_objective=_Budgeted(objective, budget, state),
        )
    return Search(
        job.label,
        seed,
        state["n"],
        state["z"],
        state["best"],
        state["rz"],
        state["rv"],
        z0=z0,
        origin=job.label if job.origin is None else job.origin,
    )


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


def run_searches(
    jobs: Sequence[SearchJob], *, client: Any = None, on_done: Callable[[int, int], object] | None = None
) -> list[Search]:
    """Run independent searches, each `SearchJob` one task on the Dask `client` (in the
    caller, in order, if None; on a client the largest budgets start first); returns them
    in job order. on_done(k, n) is called as each finishes."""
    if client is None:
        out: list[Any] = []
        for k, job in enumerate(jobs):
            out.append(_search(job))
            if on_done:
                on_done(k + 1, len(jobs))
        return out
    from distributed import as_completed

    # the largest budgets first (their cost is about proportional to it), so that the
    # workers do not wait on one long search at the end
    futures = [client.submit(_search, job, pure=False, priority=job.budget) for job in jobs]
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
    searches, whether the best independent search and the best one from a different start
    agree within `CONVERGED_TOLERANCE` and the best of them is the answer (`converged`), their spread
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


def _same_start(a: Search, b: Search) -> bool:
    """Whether two searches descend from the same start (a refinement and its parent) or
    started from the same unit-box vector (e.g. two stretched starts clipped onto the same
    box corner): their agreement is no evidence of convergence."""
    if a.origin is not None and a.origin == b.origin:
        return True
    return a.z0 is not None and b.z0 is not None and bool(np.allclose(a.z0, b.z0, rtol=0.0, atol=1e-9))


def best_two(searches: Sequence[Search]) -> list[Search]:
    """The fastest independent search that found a feasible gait and the fastest one from
    a different start (`_same_start`), as far as they exist: what `converged` compares."""
    own = sorted((s for s in searches if s.independent and s.best is not None), key=lambda s: -s.speed)
    return own[:1] + [s for s in own[1:] if not _same_start(s, own[0])][:1]


def combine(problem: GaitProblem, searches: Sequence[Search]) -> OptimumReport:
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
    assert best.z is not None  # a search that found a gait has its vector
    tol = CONVERGED_TOLERANCE[problem.design]
    own = [s for s in found if s.independent]
    pair = best_two(searches)
    converged = (
        len(pair) == 2 and pair[0].speed >= best.speed and (pair[0].speed - pair[1].speed) <= tol * pair[0].speed
    )
    spread = (own[0].speed - own[-1].speed) / own[0].speed if own else math.nan
    return OptimumReport(
        problem.gait(best.z),
        best.best,
        searches,
        bool(converged),
        float(spread),
        n,
        start,
        start_gait,
        rg,
        relaxed.relaxed_speed,
    )


def maximize_speed(
    problem: GaitProblem,
    *,
    budget: int = 4000,
    seed: int = 0,
    client: Any = None,
    starts: Sequence[tuple[str, np.ndarray]] = (),
    periods: Sequence[float] = START_PERIODS,
    sigma0: float = 0.2,
    searches: int | None = None,
    restarts: int = 9,
    on_progress: Callable[[int, int], object] | None = None,
) -> OptimumReport:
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
    jobs = search_jobs(
        problem, budget, seed, starts=starts, periods=periods, sigma0=sigma0, searches=searches, restarts=restarts
    )
    return combine(problem, run_searches(jobs, client=client, on_done=on_progress))


def speed_cot_front(
    problem: GaitProblem,
    *,
    budget: int = 3000,
    seed: int = 0,
    client: Any = None,
    pop_size: int = 40,
    on_progress: Callable[[int], object] | None = None,
) -> list[tuple[Gait, GaitResult]]:
    """NSGA-II Pareto front of (mean speed up, cost of transport down) under the problem's
    constraints: the feasible, non-dominated gaits, fastest first. Each generation is
    evaluated in batches on `client` (`batches.Evaluations`)."""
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
            rows = pool(list(X))
            counter[0] += len(rows)
            if on_progress:
                on_progress(counter[0])
            speed, cot = rows[:, MARK_SPEED], rows[:, MARK_COT]
            out["F"] = np.column_stack(
                [np.where(np.isfinite(speed), -speed, 1.0), np.where(np.isfinite(cot), np.minimum(cot, 1e3), 1e3)]
            )
            out["G"] = np.minimum(rows[:, MARK_CONSTRAINTS], 1e3)

    rng = np.random.default_rng(seed)
    first = np.vstack([problem.start(), rng.random((pop_size - 1, problem.dimension))])
    res = minimize(_Front(), NSGA2(pop_size=pop_size, sampling=first), ("n_evals", budget), seed=seed, verbose=False)
    if res.X is None:
        return []
    front = []
    for z in np.atleast_2d(res.X):
        a = problem.assess(z)
        if a.feasible:
            assert a.result is not None  # a feasible assessment has a result
            front.append((problem.gait(z), a.result))
    front.sort(key=lambda gr: -gr[1].speed_m_per_s)
    return front
