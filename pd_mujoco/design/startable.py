"""Gaits their start-up can reach in time: a settled optimum searched again under a cap on
the base velocity its cycle starts with.

A settled gait of a prescribed design (PDC, viscoelastic) starts each cycle with the base
already sliding, at v* (its cycle map's fixed point), and its pendulum at rest at -theta0.
Its start-up (`startup.design_startup`) is a few eq8 cycles at the same theta0, each aimed
at leaving the base at v*; where v* is beyond what one cycle can add, each one gives the
base as much velocity as the motor allows. The largest velocity a cycle can end with grows
with the velocity it starts with, so cycle after cycle the greedy start-up is the fastest,
and after `TARGET_CYCLES` - 1 cycles it leaves the base at v_r, what any start-up of that
length can reach (as far as its searches find: a lower bound). If v_r < v*, no start-up
brings the gait within 1 % of its settled distance per cycle by cycle `TARGET_CYCLES` (the
fastest settled gaits at 0.45-0.6 N m: v_r = 98-98.6 % of v*).

Such an answer is searched again (`capped_jobs`) with the `startable` constraint
v* <= (1 - `CAP_MARGIN`) v_r (`GaitProblem.max_start_velocity_m_per_s`), from the two
distinct searches' bests that decide its convergence (`optimize.best_two`), and its
start-up is designed anew; a new theta0 or period has another reach, so up to `CAP_ROUNDS`
rounds (`pd_mujoco.design.study`). The viscoelastic 0.45 N m optimum took two rounds
(theta0 0.51 -> 0.32 -> 0.58 rad) and 5.1 % of its speed: that is what starting it in
`TARGET_CYCLES` cycles costs. The margin leaves the last start-up cycle room to land
on v* to ~0.1 %, the precision the next cycle's distance needs (it moves ~5 x the relative
error of the velocity a start-up leaves)."""

from __future__ import annotations

import numpy as np

from ..motor import Motor
from ..params import Params
from ..targets.gait import Gait
from .optimize import OptimumReport, best_two
from .problem import GaitProblem
from .search_jobs import SearchJob, Stage, stage_jobs
from .startup import TARGET_CYCLES, StartUp, run_sequence

__all__ = ["reached_velocity", "start_velocity_cap", "capped_jobs", "CAP_MARGIN", "CAP_ROUNDS", "CAP_SIGMA"]


#: The cap is this share below the velocity the start-up reached [-].
CAP_MARGIN = 0.003


#: Rounds of capped searches at most, and their initial step (unit-box units).
CAP_ROUNDS = 4
CAP_SIGMA = 0.05


def reached_velocity(gait: Gait, startup: StartUp, params: Params, motor: Motor) -> float:
    """The base velocity [m/s] at the end of the first `TARGET_CYCLES` - 1 cycles from rest
    of `startup` (the gait's own cycles where it has fewer), on the fast evaluator."""
    n = TARGET_CYCLES - 1
    fig = run_sequence(startup.tables(gait, n), gait.design, params, motor)
    return float(fig.end_velocity_m_per_s[n - 1])


def start_velocity_cap(gait: Gait, startup: StartUp, figures: dict, params: Params, motor: Motor) -> float | None:
    """The cap [m/s] on an answer's settled start velocity (module docstring), or None where
    it needs none: its run from rest with its start-up (`figures`, `startup.startup_figures`)
    is within 1 % by cycle `TARGET_CYCLES`, or its design is series (whose pendulum state at
    a cycle's start is free too) or its family spline (no start-up)."""
    if gait.family != "eq8" or gait.design == "series" or figures["with"]["cycles_to_99"] <= TARGET_CYCLES:
        return None
    return (1.0 - CAP_MARGIN) * reached_velocity(gait, startup, params, motor)


def capped_jobs(
    problem: GaitProblem, report: OptimumReport, seed: int, budget: int, round: int, restarts: int = 9
) -> list[SearchJob]:
    """The searches of `problem` (an answer's problem with its cap set) from the bests of
    `report`'s two searches that decide its convergence, `budget` evaluations each, seeded
    by `Stage.STARTABLE` and `round`; each keeps its parent's origin, so the two stay
    distinct starts for `converged`."""
    pair = [s for s in best_two(report.searches) if s.z is not None]
    origins = [s.origin or s.label for s in pair]
    cap = problem.max_start_velocity_m_per_s
    starts = [(f"start-up cap {cap:.4g} m/s, round {round + 1}: {o}", np.asarray(s.z)) for s, o in zip(pair, origins)]
    return stage_jobs(
        problem,
        seed,
        Stage.STARTABLE,
        starts,
        budget,
        round=round,
        sigma0=CAP_SIGMA,
        restarts=restarts,
        origins=origins,
    )
