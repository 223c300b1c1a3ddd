"""A start-up from rest, as part of a gait: a few cycles of their own before the gait repeats.

A fast gait repeated from rest approaches its settled cycle slowly: the cycle map of the
base velocity contracts by only ~0.8 per cycle away from its fixed point (PDC and
viscoelastic at 0.3-0.6 N m: 20 cycles to within 1 % of the settled distance). The
start-up is `STARTUP_CYCLES` eq8 cycles, each with its own parameters but the gait's start
angle theta0 (so every cycle starts and ends at rest at -theta0 and the joins are
continuous in angle and rate), optimised (CMA-ES, `STARTUP_BUDGET` evaluations) to leave
the robot in the settled cycle's start state: the objective is the largest relative
distance error of the gait's cycles that follow, under the same motor and margins as the
gait (the stall torque of the torque-speed line, the slew limit, N, |theta|). A gait whose
own approach is within 1 % by cycle `TARGET_CYCLES` gets no start-up (an empty one).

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
    "STARTUP_CYCLES",
    "TARGET_CYCLES",
    "STARTUP_BUDGET",
    "FOLLOW_CYCLES",
]


#: Cycles of a start-up, and the cycle by which the run should be within 1 % of settled.
STARTUP_CYCLES = 2


TARGET_CYCLES = 5


#: Evaluations of a start-up's search, and the gait cycles after it that its objective sees.
STARTUP_BUDGET = 1500


FOLLOW_CYCLES = 8


#: The start-up search's initial step (unit-box units: 0.02 of T1's 1 s range is 20 ms).
STARTUP_SIGMA = 0.02


@dataclass(frozen=True)
class CycleFigures:
    """Per cycle of a run from rest (SI): distance [m], period [s], peak |motor torque|
    [N m], the stall torque the motor's line needs [N m], peak |du/dt| [N m/s], least N [N],
    largest |theta| [rad]; arrays (n,)."""

    distance_m: np.ndarray
    period_s: np.ndarray
    peak_torque_Nm: np.ndarray
    stall_torque_Nm: np.ndarray
    torque_rate_Nm_per_s: np.ndarray
    min_normal_force_N: np.ndarray
    max_abs_theta_rad: np.ndarray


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
    rows = np.empty((len(tables), 7))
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
            ):
                res[idx] *= f
            rows[i] = _row(res, table[TABLE_PERIOD])
    return CycleFigures(*(rows[:, j].copy() for j in range(7)))


def _row(res, period):
    return (
        res[C._R_DIST],
        period,
        res[C._R_PEAK_U],
        res[C._R_STALL],
        res[C._R_SLEW],
        res[C._R_MIN_N],
        res[C._R_MAX_TH],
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


def _violation(fig: CycleFigures, params: Params, motor: Motor, bound: float) -> float:
    """The summed violation of the gait's motor and body margins (`constraints.motor_margins`)
    over a sequence's cycles (0: all hold)."""
    g = motor_margins(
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
    if it is not an eq8 gait; else the best `STARTUP_CYCLES` cycles found by CMA-ES (seed
    `seed`), kept only if they reach 1 % sooner than the gait alone."""
    if gait.family != "eq8" or result.cycles_to_99 <= TARGET_CYCLES:
        return StartUp()
    import cma

    free = [n for n in EQ8_FIELDS if n != "theta0"]
    lo = np.array([EQ8_BOUNDS[n][0] for n in free])
    hi = np.array([EQ8_BOUNDS[n][1] for n in free])
    base = np.array([gait.parameters[n] for n in free])
    d_star = result.distance_per_cycle_m

    def vectors(z: np.ndarray) -> list[np.ndarray]:
        n = len(free)
        return [
            np.concatenate([[gait.parameters["theta0"]], lo + np.clip(z[k * n : (k + 1) * n], 0, 1) * (hi - lo)])
            for k in range(STARTUP_CYCLES)
        ]

    def fitness(z: np.ndarray) -> float:
        tables, bad = [], 0.0
        for x in vectors(z):
            table = np.zeros(EQ8_TABLE_LEN)
            bad += eq8_table(x, table)
            tables.append(table)
        if bad > 0:  # structurally invalid (P2 >= P1, T4 <= 0 or T6 < 0): graded, so CMA finds its way back
            return 1e3 + bad
        fig = run_sequence(tables + [gait.table] * FOLLOW_CYCLES, gait.design, params, motor)
        err = float(np.max(np.abs(fig.distance_m[STARTUP_CYCLES:] - d_star))) / abs(d_star)
        return err + 10.0 * _violation(fig, params, motor, torque_limit_Nm)

    z0 = np.tile((base - lo) / (hi - lo), STARTUP_CYCLES)
    best = cma.fmin2(
        fitness,
        z0,
        STARTUP_SIGMA,
        {"bounds": [0.0, 1.0], "seed": seed, "maxfevals": budget, "verbose": -9, "verb_log": 0, "verb_disp": 0},
    )[1].result.xbest
    startup = StartUp(tuple(Gait.from_vector("eq8", gait.design, x) for x in vectors(np.asarray(best))))
    with_it = startup_figures(gait, result, params, torque_limit_Nm, motor, startup)
    if not with_it["feasible"] or with_it["with"]["cycles_to_99"] >= result.cycles_to_99:
        return StartUp()
    return startup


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
            out["feasible"] = _violation(fig, params, motor, torque_limit_Nm) <= 0.0
    out["first_cycles"] = cycles
    return out
