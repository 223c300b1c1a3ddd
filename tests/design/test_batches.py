"""Batches of candidates on a Dask cluster (`design.batches.Evaluations`): the rows come back
in input order, the same as in the caller, whatever the tasks; the number of tasks follows
the measured round trip and evaluation time."""

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.design.batches import Evaluations
from pd_mujoco.design.problem import GaitProblem

PROBLEM = GaitProblem(Params.paper(), design="pdc", family="eq8", torque_limit_Nm=0.45)


def test_tasks_keep_the_round_trip_within_its_share():
    pool = Evaluations(PROBLEM)
    pool.workers, pool.task_overhead_s = 2, 0.01
    assert pool.tasks_for(1000) == 2  # per_candidate_s not measured yet: one task per worker
    pool.per_candidate_s = 1e-4  # 0.1 s of work: a 10 ms round trip allows no more than one each
    assert pool.tasks_for(1000) == 2
    pool.per_candidate_s = 1e-2  # 10 s of work: 20 tasks would keep within 2 %, capped at 8 per worker
    assert pool.tasks_for(1000) == 16
    pool.per_candidate_s = 1.5e-3  # 1.5 s: 3 tasks' worth, rounded down to whole rounds of the workers
    assert pool.tasks_for(1000) == 2
    pool.per_candidate_s = 2e-3
    assert pool.tasks_for(1000) == 4
    assert pool.tasks_for(1) == 1  # never more tasks than candidates


def test_a_batch_smaller_than_a_round_trip_stays_in_the_caller():
    pool = Evaluations(PROBLEM)
    pool.workers, pool.task_overhead_s = 2, 0.05
    assert not pool.in_caller(100)  # not measured yet
    pool.per_candidate_s = 1e-4  # 100 candidates: 10 ms alone, 5 ms each on two plus 50 ms
    assert pool.in_caller(100)
    assert not pool.in_caller(10_000)  # 1 s alone, 0.55 s on two


@pytest.mark.slow
def test_a_cluster_batch_is_the_callers_rows_in_order():
    from pd_mujoco.executor import dask_client

    Z = list(np.random.default_rng(3).random((21, PROBLEM.dimension)))
    with dask_client(2, log=None) as client:
        pool = Evaluations(PROBLEM, client)
        assert pool.task_overhead_s > 0
        first = pool(Z)
        assert pool.per_candidate_s > 0
        pool.task_overhead_s = 0.0  # to the cluster whatever the batch
        pool.per_candidate_s = 10.0  # as many tasks as allowed: the rows still come back in order
        second = pool(Z)
    np.testing.assert_array_equal(first, Evaluations(PROBLEM)(Z))
    np.testing.assert_array_equal(second, first)


@pytest.mark.slow
def test_every_batch_spreads_its_tasks_over_both_workers():
    """Batch after batch, each worker runs one of the two tasks (a scattered problem once
    lost its spare replica to Dask's active memory manager, which runs every 2 s, and every
    later task went to the one worker that held it)."""
    import time

    from distributed import get_task_stream

    from pd_mujoco.executor import dask_client

    Z = np.random.default_rng(4).random((40, PROBLEM.dimension))
    with dask_client(2, log=None) as client:
        pool = Evaluations(PROBLEM, client)
        for _ in range(3):
            time.sleep(2.5)  # the memory manager's round
            pool.task_overhead_s, pool.per_candidate_s = 0.0, 1e-9  # two tasks, on the cluster
            with get_task_stream(client) as stream:
                pool(Z)
            tasks = [t for t in stream.data if t["key"].startswith("_timed_marks")]
            assert len(tasks) == 2
            assert len({t["worker"] for t in tasks}) == 2
