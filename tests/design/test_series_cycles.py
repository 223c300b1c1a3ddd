"""The series evaluator's cycle (`design.series_cycles`): a phase of zero duration, which the
eq8 box allows (T2 = 0: no hold), is a curve like any other (its grid gives it no steps, the
result is the limit of a short phase), and the multipliers come from the grid the error
control accepted (the Jacobian `series_map` gives there)."""

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.design.cycles import _NF, _NR
from pd_mujoco.design.gait_eval import evaluate_table
from pd_mujoco.design.series_cycles import NF, SERIES_MIN_PER_PIECE, schedule_grid, series_map
from pd_mujoco.design.series_eval import series_run
from pd_mujoco.engines import kernel as K
from pd_mujoco.targets.curves import EQ8_FIELDS, n_pieces, time_scaled
from pd_mujoco.targets.gait import Gait

PARAMS = Params.paper()


def _series_table(**change):
    x = dict(zip(EQ8_FIELDS, Gait.default("series").vector()))
    x.update(change)
    return Gait.from_vector("eq8", "series", [x[n] for n in EQ8_FIELDS]).table


def test_a_zero_hold_has_no_steps_and_a_strictly_increasing_grid():
    table = _series_table(T2=0.0)
    rows = 200 + n_pieces(table) * (SERIES_MIN_PER_PIECE + 1) + 1
    times, F = np.empty(rows), np.empty((rows, NF))
    m = schedule_grid(table, 200, SERIES_MIN_PER_PIECE, times, F)
    assert np.all(np.diff(times[: m + 1]) > 0)
    assert times[m] == pytest.approx(table[1])


def test_a_zero_hold_is_the_limit_of_a_short_one():
    zero = evaluate_table(_series_table(T2=0.0), "series", PARAMS)
    short = evaluate_table(_series_table(T2=1e-7), "series", PARAMS)
    assert zero.distance_per_cycle_m == pytest.approx(short.distance_per_cycle_m, rel=1e-4, abs=1e-7)
    assert zero.peak_torque_Nm == pytest.approx(short.peak_torque_Nm, rel=1e-4)


def test_multipliers_are_those_of_the_accepted_grid():
    table = Gait.default("series").table
    res, ext, hist = np.empty(_NR), np.empty(_NF), np.zeros((60, 2))
    run = series_run(table, PARAMS, None, 192, 60, res, ext, hist)
    nd = PARAMS.nondimensional()
    table_tau = time_scaled(table, nd.omega_n)
    p = K.schedule_params(nd, table_tau)
    rows = run.steps + n_pieces(table_tau) * (SERIES_MIN_PER_PIECE + 1) + 1
    times, F = np.empty(rows), np.empty((rows, NF))
    for n in range(2, run.steps + 2, 2):  # the n of the accepted grid; its check grid has n / 2
        if schedule_grid(table_tau, n, SERIES_MIN_PER_PIECE, times, F) == run.steps:
            break
    m2 = schedule_grid(table_tau, n // 2, SERIES_MIN_PER_PIECE, times, F)
    ystar = np.array(nd.state_to_tau(run.start[0], run.start[1], 0.0, run.start[2]))
    J = np.empty((3, 3))
    series_map(ystar, p, times[: m2 + 1], F[: m2 + 1], np.array([1e-6, 1e-6, 1e-6]), np.empty(_NR), J, np.zeros(2))
    assert run.multipliers[0] == pytest.approx(J[2, 2], rel=1e-6, abs=1e-9)
