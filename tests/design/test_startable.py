"""The `startable` constraint (pd_mujoco.design.startable): a settled gait's start velocity
against what its start-up can give the base in time, and the start-up's own period bound."""

import dataclasses

import numpy as np
import pytest

from pd_mujoco.design.library import library
from pd_mujoco.design.problem import ProblemSpec
from pd_mujoco.design.startable import CAP_MARGIN, reached_velocity, start_velocity_cap
from pd_mujoco.design.startup import PERIOD_FACTOR, TARGET_CYCLES, StartUp, run_sequence, startup_figures
from pd_mujoco.params import Params

P = Params.paper()
LIBRARY = library()


def _entry(design, objective, bound=0.45):
    (e,) = [x for x in LIBRARY if x.gait.design == design and x.objective == objective and x.torque_limit_Nm == bound]
    return e


def test_the_startable_constraint_is_the_start_velocity_against_the_cap():
    e = _entry("viscoelastic", "settled")
    problem = ProblemSpec(P).build("viscoelastic", 0.45)
    z = problem.encode(e.gait.vector())
    free = problem.assess(z)
    v_star = free.result.start_state[2]
    assert free.constraints.startable == -1.0  # no cap, no constraint
    for cap, g in ((v_star, 0.0), (2.0 * v_star, -0.5), (0.5 * v_star, 1.0)):
        a = dataclasses.replace(problem, max_start_velocity_m_per_s=cap).assess(z)
        assert a.constraints.startable == pytest.approx(g, abs=1e-12)
        assert a.feasible == (g <= 0.0) and a.speed == free.speed  # the cap changes nothing else
    relaxed = dataclasses.replace(problem, max_start_velocity_m_per_s=0.5 * v_star, rules="relaxed").assess(z)
    assert relaxed.constraints.startable == -1.0
    with pytest.raises(ValueError, match="max_start_velocity_m_per_s"):
        dataclasses.replace(problem, max_start_velocity_m_per_s=-1.0)


def test_the_cap_is_what_the_start_up_reaches_and_none_for_a_gait_that_starts_in_time():
    e = _entry("pdc", "from-rest")  # settles alone, or with its start-up, by cycle TARGET_CYCLES
    problem = ProblemSpec(P, objective="from-rest").build("pdc", 0.45)
    r = problem.assess(problem.encode(e.gait.vector())).result
    su = StartUp(e.startup)
    figs = startup_figures(e.gait, r, P, 0.45, problem.motor, su)
    assert figs["with"]["cycles_to_99"] <= TARGET_CYCLES
    assert start_velocity_cap(e.gait, su, figs, P, problem.motor) is None
    # a gait that is not within 1 % in time gets (1 - margin) x the velocity reached
    slow = {**figs, "with": {**figs["with"], "cycles_to_99": TARGET_CYCLES + 1}}
    cap = start_velocity_cap(e.gait, su, slow, P, problem.motor)
    fig = run_sequence(su.tables(e.gait, TARGET_CYCLES - 1), "pdc", P, problem.motor)
    assert cap == pytest.approx((1.0 - CAP_MARGIN) * fig.end_velocity_m_per_s[-1], rel=1e-12)
    assert reached_velocity(e.gait, su, P, problem.motor) == fig.end_velocity_m_per_s[-1]


def test_every_library_start_up_cycle_is_at_most_period_factor_gait_periods():
    longest = max((c.period / e.gait.period for e in LIBRARY for c in e.startup), default=0.0)
    assert np.isfinite(longest) and longest <= PERIOD_FACTOR + 1e-12
