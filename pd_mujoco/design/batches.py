"""Batches of gait candidates evaluated on a Dask cluster: the rows a batch sends back
(`MARK_*`), and `Evaluations`, which splits a batch into tasks sized from the measured
round trip of a task and the measured time of an evaluation (NSGA-II's generations,
`optimize.speed_cot_front`)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .constraints import CONSTRAINT_NAMES
from .problem import GaitProblem

__all__ = [
    "Evaluations",
    "MARK_FITNESS",
    "MARK_FEASIBLE",
    "MARK_SPEED",
    "MARK_COT",
    "MARK_CONSTRAINTS",
    "MARK_COLUMNS",
]

#: Columns of a `_marks` row: fitness, feasible (0/1), objective speed [m/s], cost of
#: transport (inf if none), then the slice `MARK_CONSTRAINTS` of the constraint values g
#: (`constraints.Constraints` order); `MARK_COLUMNS` in all.
MARK_FITNESS, MARK_FEASIBLE, MARK_SPEED, MARK_COT = range(4)
MARK_CONSTRAINTS = slice(4, 4 + len(CONSTRAINT_NAMES))
MARK_COLUMNS = MARK_CONSTRAINTS.stop


def _marks(problem: GaitProblem, Z: np.ndarray) -> np.ndarray:
    """(n, MARK_COLUMNS) float rows (`MARK_*`) of the candidates Z (n, d):
    what a batch of candidates sends back, a few numbers each rather than an `Assessment`
    with its `GaitResult` (whose pickling cost more than an evaluation)."""
    out = np.empty((len(Z), MARK_COLUMNS))
    for i, z in enumerate(Z):
        a = problem.assess(z)
        cot = a.result.cost_of_transport if a.result is not None else math.inf
        out[i, [MARK_FITNESS, MARK_FEASIBLE, MARK_SPEED, MARK_COT]] = a.fitness, a.feasible, a.speed, cot
        out[i, MARK_CONSTRAINTS] = a.constraints
    return out


class Evaluations:
    """Evaluates batches of candidates on a Dask client (in the caller if None), in input
    order, so the result does not depend on the number of workers: each call returns the
    (n, MARK_COLUMNS) rows of `_marks` (columns `MARK_*`). A batch goes out in tasks, each
    every n-th candidate, travelling as one (n, d) array and coming back as one array of
    rows. How many tasks follows from two measured times (`task_overhead_s`, a task's round
    trip with nothing to evaluate, measured when the pool is made; `per_candidate_s`, one
    evaluation on a worker, measured on every batch): as many as keep the overhead within
    `OVERHEAD_SHARE` of a task's evaluation time (more tasks absorb uneven candidates and
    workers), at most `MAX_TASKS_PER_WORKER` per worker and at least one per worker, a
    multiple of the workers. A batch whose work is less than a round trip's worth more than
    its share among the workers (`in_caller`) is evaluated in the caller.

    The problem (about 1 kB pickled) travels inside every task rather than scattered once:
    a scattered copy is a dependency, and once Dask's active memory manager has dropped its
    spare replicas every task of a batch goes to the one worker that still holds it (the
    2-worker eq8 batch ran at 1.0 x one worker)."""

    #: The most of a task's time its round trip may take.
    OVERHEAD_SHARE = 0.02
    MAX_TASKS_PER_WORKER = 8

    def __init__(self, problem: GaitProblem, client: Any = None):
        self.problem = problem
        self.client = client
        self.workers = 1 if client is None else max(len(client.scheduler_info(n_workers=-1)["workers"]), 1)
        self.task_overhead_s = 0.0
        self.per_candidate_s = math.nan  # until the first batch
        if client is not None:
            empty = np.empty((0, problem.dimension))
            client.gather(client.submit(_timed_marks, problem, empty, pure=False))  # warm
            trips = []
            for _ in range(3):
                t0 = time.perf_counter()
                client.gather([client.submit(_timed_marks, problem, empty, pure=False)])
                trips.append(time.perf_counter() - t0)
            self.task_overhead_s = sorted(trips)[1]

    def in_caller(self, n: int) -> bool:
        """Whether a batch of n candidates is done sooner in the caller: its measured work
        on one core no longer than shared among the workers plus a task's round trip."""
        work = self.per_candidate_s * n
        return math.isfinite(work) and work <= work / self.workers + self.task_overhead_s

    def tasks_for(self, n: int) -> int:
        """How many tasks a batch of n candidates goes out in (class docstring)."""
        if not math.isfinite(self.per_candidate_s):
            return min(n, self.workers)
        most = self.workers * self.MAX_TASKS_PER_WORKER
        share = self.per_candidate_s * n * self.OVERHEAD_SHARE / max(self.task_overhead_s, 1e-9)
        tasks = max(self.workers, min(most, int(share) // self.workers * self.workers))
        return min(n, tasks)

    def __call__(self, Z: Sequence[ArrayLike]) -> np.ndarray:
        X = np.array([np.asarray(z, dtype=float) for z in Z]).reshape(len(Z), self.problem.dimension)
        if self.client is None or len(X) < 2:
            return _marks(self.problem, X)
        if self.in_caller(len(X)):
            rows, seconds = _timed_marks(self.problem, X)
            self.per_candidate_s = seconds / len(X)
            return rows
        n = self.tasks_for(len(X))
        # task j takes every n-th candidate from j, so that a run of costly neighbours is
        # spread over the tasks
        futures = [self.client.submit(_timed_marks, self.problem, X[j::n], pure=False) for j in range(n)]
        out = np.empty((len(X), MARK_COLUMNS))
        busy = 0.0
        for j, (rows, seconds) in enumerate(self.client.gather(futures)):
            out[j::n] = rows
            busy += seconds
        self.per_candidate_s = busy / len(X)
        return out


def _timed_marks(problem: GaitProblem, Z: np.ndarray) -> tuple[np.ndarray, float]:
    """(`_marks`, the seconds they took on the worker)."""
    t0 = time.perf_counter()
    rows = _marks(problem, Z)
    return rows, time.perf_counter() - t0
