"""A start-up from rest, as part of a gait: a few cycles of their own before the gait repeats.

A fast gait repeated from rest approaches its settled cycle slowly: the cycle map of the
base velocity contracts by only ~0.8 per cycle away from its fixed point (PDC and
viscoelastic at 0.3-0.6 N m: 12-29 cycles to within 1 % of the settled distance). The
settled cycle starts with the base already sliding (the viscoelastic optimum at 0.45 N m
starts each cycle at 9.0 cm/s), and under the same torque bound one cycle from rest can give
the base only part of that momentum (the best single cycle from rest ends at 7.8 cm/s), so
the start-up is built cycle by cycle (greedy). Cycle i is an eq8 cycle with its own
parameters but the gait's start angle theta0 (every cycle starts and ends at rest at
-theta0, so the joins are continuous in angle and rate). It is chosen by CMA-ES
(`STARTUP_BUDGET` evaluations: searches from the gait's own parameters and from the cycle
before, then polishing the best) to leave the robot as close to the settled cycle's start
state as one cycle can: the objective is the relative error of the base velocity at the
cycle's end against the settled start's (the pendulum's state there is the settled one by
construction; for the series design, whose pendulum is not prescribed, it is the largest
relative distance error of the `FOLLOW_CYCLES` gait cycles that follow), under the same
motor and margins as the gait (the stall torque of the torque-speed line, the slew limit,
N, |theta|), no longer than `PERIOD_FACTOR` gait periods, any feasible cycle ranking above
any infeasible one. Cycles are added until
the run is within 1 % of the settled distance per cycle by cycle `TARGET_CYCLES` (start-up
cycles included). Where `TARGET_CYCLES` - 1 cycles cannot give the base that momentum (the
fastest settled gaits, at 0.45-0.6 N m: after 4 cycles the base starts at 96-98.6 % of v*),
more are added, up to `MAX_STARTUP_CYCLES`, and the start-up that settles soonest is kept. A gait
whose own approach is within 1 % by cycle `TARGET_CYCLES` gets no start-up (an empty one).

`run_sequence` runs any list of curve tables cycle after cycle from rest on the fast
evaluator (the prescribed-angle closed form, or the series RK4 kernel) and returns each
cycle's figures; `startup_figures` compares a gait's first cycles with and without its
start-up. A spline gait gets no start-up (its cycles do not start at rest).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..engines import kernel as K
from ..motor import Motor
from ..params import Params
from ..targets.curves import EQ8_FIELDS, EQ8_TABLE_LEN, TABLE_PERIOD, curve_point, eq8_table, n_pieces, time_scaled
from ..targets.gait import EQ8_BOUNDS, Gait
from . import cycles as C
from . import series_cycles as S
from .constraints import motor_margins
from .gait_eval import (
    DEFAULT_GRID,
    DEFAULT_STEPS,
    SETTLED_SHARE,
    GaitResult,
    cycles_to_settle,
    mechanics,
)
from .series_eval import motor_record

__all__ = [
    "StartUp",
    "CycleFigures",
    "run_sequence",
    "design_startup",
    "startup_figures",
    "TARGET_CYCLES",
    "MAX_STARTUP_CYCLES",
    "STARTUP_BUDGET",
    "FOLLOW_CYCLES",
    "PERIOD_FACTOR",
]


#: The cycle (1-based, start-up cycles included) by which a run from rest should be within
#: 1 % of the settled distance per cycle, and the most cycles a start-up may have (more than
#: TARGET_CYCLES - 1 only where fewer cannot give the base the settled cycle's momentum).
TARGET_CYCLES = 5


MAX_STARTUP_CYCLES = 8


#: Evaluations of the search for one start-up cycle (over its restarts), and the gait
#: cycles after it that its objective sees.
STARTUP_BUDGET = 5000


FOLLOW_CYCLES = 8


#: A start-up cycle lasts at most this many times the gait's period: left free, the
#: searches found first cycles of 7.5-328 s (slow phases at the rates' floor of 0.01 rad/s)
#: that a robot would spend standing nearly still. The first cycle gains from being long
#: (the viscoelastic 0.45 N m optimum's 4-cycle start-up reaches 98.3 % of v* at 3 periods,
#: 96.3 % at 2; its first cycle takes 2.25 and 1.92 periods).
PERIOD_FACTOR = 3.0


@dataclass(frozen=True)
class CycleFigures:
    """Per cycle of a run from rest (SI): distance [m], period [s], peak |motor torque|
    [N m], the stall torque the motor's line needs [N m], peak |du/dt| [N m/s], least N [N],
    largest |theta| [rad], the base velocity at the cycle's end [m/s]; arrays (n,)."""

    distance_m: np.ndarray
    period_s: np.ndarray
    peak_torque_Nm: np.ndarray
    stall_torque_Nm: np.ndarray
    torque_rate_Nm_per_s: np.ndarray
    min_normal_force_N: np.ndarray
    max_abs_theta_rad: np.ndarray
    end_velocity_m_per_s: np.ndarray


def run_sequence(
    tables: Sequence[np.ndarray],
    design: str,
    params: Params,
    motor: Motor | None = None,
    *,
    grid: int = DEFAULT_GRID,
    steps: int = DEFAULT_STEPS,
) -> CycleFigures:
    """Run the curve tables (`Gait.table`) one cycle each, in order, from rest (the first
    curve's start angle, every velocity zero), on the fast evaluator of `design`."""
    rows = np.empty((len(tables), 8))
    res = np.empty(C._NR)
    if design != "series":
        mech = mechanics(params, design, motor)
        v = 0.0
        for i, table in enumerate(tables):
            C.prescribed_cycle(table, mech, grid, v, res)
            v = res[C._R_VEND]
            rows[i] = _row(res, table[TABLE_PERIOD])
    else:
        nd = params.nondimensional()
        mot = motor_record(params, motor)
        y = np.zeros(4)
        y[0] = curve_point(tables[0], 0.0)[0]
        mode = np.empty(K.NMODE)
        for i, table in enumerate(tables):
            table_tau = time_scaled(table, nd.omega_n)
            p = K.schedule_params(nd, table_tau)
            n = max(int(steps), 2 * math.ceil(table_tau[TABLE_PERIOD] / (2 * S.SERIES_MAX_DTAU)))
            size = n + n_pieces(table_tau) * (S.SERIES_MIN_PER_PIECE + 1) + 1
            times, F = np.empty(size), np.empty((size, S.NF))
            m = S.schedule_grid(table_tau, n, S.SERIES_MIN_PER_PIECE, times, F)
            if i == 0:
                K.init_mode(y, 0.0, p, mode)
            S.series_cycle(y, mode, p, times[: m + 1], F[: m + 1], res, mot)
            for idx, f in (
                (C._R_DIST, nd.length_m),
                (C._R_PEAK_U, nd.torque_Nm),
                (C._R_STALL, nd.torque_Nm),
                (C._R_SLEW, nd.torque_Nm * nd.omega_n),
                (C._R_MIN_N, nd.force_N),
                (C._R_VEND, nd.length_m / nd.time_s),
            ):
                res[idx] *= f
            rows[i] = _row(res, table[TABLE_PERIOD])
    return CycleFigures(*(rows[:, j].copy() for j in range(8)))


def _row(res, period):
    return (
        res[C._R_DIST],
        period,
        res[C._R_PEAK_U],
        res[C._R_STALL],
        res[C._R_SLEW],
        res[C._R_MIN_N],
        res[C._R_MAX_TH],
        res[C._R_VEND],
    )


@dataclass(frozen=True)
class StartUp:
    """The cycles a gait runs from rest before it repeats (`Gait`s of its design and family,
    each starting at the gait's start angle); () for none."""

    cycles: tuple = ()

    def to_dict(self) -> list:
        """[cycle parameters, ...] (JSON-able)."""
        return [g.parameters for g in self.cycles]

    @classmethod
    def from_dict(cls, gait: Gait, d: object) -> StartUp:
        """Inverse of `to_dict` for `gait`; a cycle that does not start at the gait's start
        angle is refused (ValueError)."""
        if not isinstance(d, list):
            raise ValueError(f"gait field 'startup' must be a list of cycle parameters, got {type(d).__name__}")
        cycles = tuple(Gait(gait.family, gait.design, p) for p in d)
        for k, g in enumerate(cycles):
            if abs(g.start[0] - gait.start[0]) > 1e-12:
                raise ValueError(
                    f"start-up cycle {k + 1} starts at {g.start[0]!r} rad, not at the gait's {gait.start[0]!r} rad"
                )
        return cls(cycles)

    def tables(self, gait: Gait, total: int) -> list[np.ndarray]:
        """The curve tables of a run of `total` cycles: the start-up's, then the gait's."""
        n = len(self.cycles)
        return [g.table for g in self.cycles[:total]] + [gait.table] * max(total - n, 0)


def _violation(fig: CycleFigures, params: Params, motor: Motor, bound: float, period: float) -> float:
    """The summed violation of the gait's motor and body margins (`constraints.motor_margins`)
    and of the cycles' periods against `PERIOD_FACTOR` x the gait's `period` [s] over a
    sequence's cycles (0: all hold)."""
    g = (float(np.max(fig.period_s)) / (PERIOD_FACTOR * period) - 1.0,) + motor_margins(
        float(np.max(fig.stall_torque_Nm)),
        float(np.max(fig.torque_rate_Nm_per_s)),
        float(np.min(fig.min_normal_force_N)),
        float(np.max(fig.max_abs_theta_rad)),
        params,
        bound,
        motor,
    )
    return float(sum(max(v, 0.0) for v in g))


def design_startup(
    gait: Gait,
    result: GaitResult,
    params: Params,
    torque_limit_Nm: float,
    motor: Motor = Motor(),
    *,
    budget: int = STARTUP_BUDGET,
    seed: int = 1,
) -> StartUp:
    """The start-up of `gait` (module docstring): empty if the gait alone is within 1 % of
    its settled distance per cycle (`result`, its evaluation) by cycle `TARGET_CYCLES`, or
    if it is not an eq8 gait; else cycles found one at a time by CMA-ES (seeds from `seed`,
    `budget` evaluations per cycle), until the run reaches 1 % by cycle `TARGET_CYCLES` or
    has `MAX_STARTUP_CYCLES` of them; of those the one that keeps the rules and reaches 1 %
    soonest (fewest cycles on a tie), if sooner than the gait alone."""
    if gait.family != "eq8" or result.cycles_to_99 <= TARGET_CYCLES:
        return StartUp()
    import cma

    free = [n for n in EQ8_FIELDS if n != "theta0"]
    lo = np.array([EQ8_BOUNDS[n][0] for n in free])
    hi = np.array([EQ8_BOUNDS[n][1] for n in free])
    z0 = (np.array([gait.parameters[n] for n in free]) - lo) / (hi - lo)
    d_star = result.distance_per_cycle_m
    v_star = result.start_state[2]
    prescribed = gait.design != "series" and v_star != 0.0

    def cycle(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        x = np.concatenate([[gait.parameters["theta0"]], lo + np.clip(z, 0.0, 1.0) * (hi - lo)])
        table = np.zeros(EQ8_TABLE_LEN)
        return x, table, eq8_table(x, table)

    chosen: list[np.ndarray] = []  # the start-up's cycles so far, as parameter vectors
    zs: list[np.ndarray] = []  # ... and as unit-box vectors
    tables: list[np.ndarray] = []
    best_su, best_to_99 = StartUp(), result.cycles_to_99
    for k in range(MAX_STARTUP_CYCLES):

        def fitness(z: np.ndarray) -> float:
            _, table, bad = cycle(z)
            if bad > 0:  # structurally invalid (P2 >= P1, T4 <= 0 or T6 < 0): graded, so CMA finds its way back
                return 1e3 + bad
            if prescribed:  # the cycle map's state is the base velocity alone: aim at v*
                fig = run_sequence([*tables, table], gait.design, params, motor)
                err = abs(float(fig.end_velocity_m_per_s[-1]) - v_star) / abs(v_star)
            else:
                fig = run_sequence([*tables, table] + [gait.table] * FOLLOW_CYCLES, gait.design, params, motor)
                err = float(np.max(np.abs(fig.distance_m[k + 1 :] - d_star))) / abs(d_star)
            bad = _violation(fig, params, motor, torque_limit_Nm, gait.period)
            return err + (1.0 + 1e3 * bad if bad > 0 else 0.0)  # any feasible cycle beats any infeasible one

        best = min(((fitness(z), z) for z in [z0, *zs[-1:]]), key=lambda fz: fz[0])  # the gait, the cycle before
        # wide and narrow (0.3 of the unit box is 0.3 s of T1's range) from the gait's own
        # parameters and from the cycle before (one that gave the base much momentum from
        # less speed), then polishing the best: the next cycle's distance moves ~5 x the
        # relative error of the velocity a start-up leaves, so the last must hit v* to ~0.1 %
        starts = [(z0, 0.3), (z0, 0.1)] + [(z, 0.1) for z in zs[-1:]] + [(None, 0.02), (None, 0.004)]
        for r, (start, sigma) in enumerate(starts):
            opts = {
                "bounds": [0.0, 1.0],
                "seed": seed + 100 * k + r,
                "maxfevals": max(budget // len(starts), 1),
                "verbose": -9,
                "verb_log": 0,
                "verb_disp": 0,
            }
            res = cma.fmin2(fitness, best[1] if start is None else start, sigma, opts)[1].result
            if res.fbest < best[0]:
                best = (float(res.fbest), np.asarray(res.xbest))
        x, table, _ = cycle(best[1])
        zs.append(np.clip(best[1], 0.0, 1.0))
        chosen.append(x)
        tables.append(table)
        startup = StartUp(tuple(Gait.from_vector("eq8", gait.design, v) for v in chosen))
        with_it = startup_figures(gait, result, params, torque_limit_Nm, motor, startup)
        if with_it["feasible"] and with_it["with"]["cycles_to_99"] < best_to_99:
            best_su, best_to_99 = startup, with_it["with"]["cycles_to_99"]
        if best_to_99 <= TARGET_CYCLES:
            break
    return best_su


def startup_figures(
    gait: Gait,
    result: GaitResult,
    params: Params,
    torque_limit_Nm: float,
    motor: Motor,
    startup: StartUp,
    cycles: int = 10,
) -> dict:
    """The first cycles from rest with and without the start-up: cycles to 99 % of the
    settled distance per cycle, the distance [m] and mean speed [m/s] of the first `cycles`
    cycles, and whether the start-up run keeps the rules (`feasible`)."""
    horizon = max(cycles, len(startup.cycles) + FOLLOW_CYCLES, result.cycles_to_99 + 2)
    d_star = result.distance_per_cycle_m
    out: dict[str, Any] = {"startup_cycles": len(startup.cycles)}
    for key, su in (("without", StartUp()), ("with", startup)):
        fig = run_sequence(su.tables(gait, horizon), gait.design, params, motor)
        out[key] = {
            "cycles_to_99": cycles_to_settle(fig.distance_m, d_star, SETTLED_SHARE),
            "distance_first_cycles_m": float(np.sum(fig.distance_m[:cycles])),
            "speed_first_cycles_m_per_s": float(np.sum(fig.distance_m[:cycles]) / np.sum(fig.period_s[:cycles])),
            "per_cycle_distance_m": [float(v) for v in fig.distance_m[:cycles]],
            "peak_stall_torque_Nm": float(np.max(fig.stall_torque_Nm)),
        }
        if key == "with":
            out["feasible"] = _violation(fig, params, motor, torque_limit_Nm, gait.period) <= 0.0
    out["first_cycles"] = cycles
    return out
