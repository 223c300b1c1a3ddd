"""A target's curve as a compiled table: Eq. 8 pieces or a periodic spline as rows of numbers,
and its angle, velocity and acceleration at a time, evaluated in numba.

This is the one implementation of the Eq. 8 curve (SPEC "Synthesised locomotion profile"):
`pd_mujoco.targets.eq8.Profile` and the eq8 `pd_mujoco.targets.gait.Gait` both fill an
`eq8_table` and evaluate it here, from Python (`curve_values`, `curve_point`) and from the
numba kernels (`piece_point`). The Eq. 8 table is filled in plain Python (`eq8_closure`,
`eq8_table`: a few dozen floats, once a target), so that making a `Profile` loads no compiled
code: the numba cache loads on the first evaluation (about 0.5 s once a process)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

__all__ = [
    "curve_point",
    "curve_values",
    "eq8_boundaries",
    "eq8_closure",
    "eq8_durations",
    "eq8_phase",
    "eq8_table",
    "spline_table",
    "time_scaled",
    "peak_acceleration",
    "scaled_vector",
    "EQ8_FIELDS",
    "EQ8_TABLE_LEN",
    "FAMILY_EQ8",
    "FAMILY_SPLINE",
    "TABLE_FAMILY",
    "TABLE_PERIOD",
    "n_pieces",
    "piece_bounds",
    "piece_point",
]


FAMILY_EQ8, FAMILY_SPLINE = 0.0, 1.0


TABLE_FAMILY, TABLE_PERIOD = 0, 1


#: The Eq. 8 curve's free parameters, in the order of `eq8_table`'s x (and the optimiser's).
EQ8_FIELDS = ("theta0", "theta_max", "P1", "P2", "P3", "T1", "T2", "T3", "T5", "T7")


# eq8: rates P1..P3, durations T1..T7, the 8 phase boundaries, the 7 phase start angles
_E_P, _E_T, _E_B, _E_S, _E_LEN = 2, 5, 12, 20, 27
#: Length of an eq8 table.
EQ8_TABLE_LEN = _E_LEN


# spline
_S_K, _S_H, _S_Y = 2, 3, 4


def eq8_closure(x):
    """(rise13 [rad], T4 [s], T6 [s]) of x (`EQ8_FIELDS`, SI; P2, P3 > 0): the angle that
    phases I-III sweep, and the two solved durations, T4 so that the swing ends at
    theta_max and T6 so that the cycle closes at -theta0 (feasible: T4 > 0, T6 >= 0)."""
    theta0, theta_max, P1, P2, P3 = x[0], x[1], x[2], x[3], x[4]
    T1, T2, T3, T5, T7 = x[5], x[6], x[7], x[8], x[9]
    rise = theta_max + theta0
    rise13 = P1 * T1 * 2.0 / math.pi + P1 * T2 + P2 * T3 + (P1 - P2) * T3 * 2.0 / math.pi
    T4 = 2.0 * (rise - rise13) / P2
    T6 = rise / P3 - 0.5 * (T5 + T7)
    return rise13, T4, T6


def eq8_table(x, out):
    """Fill `out` (27,) with the eq8 table of x = (theta0, theta_max, P1, P2, P3, T1, T2,
    T3, T5, T7) (`EQ8_FIELDS`, SI). Returns 0.0 when feasible, else a positive measure of
    the structural violation (P2 >= P1, T4 <= 0 or T6 < 0), in seconds or rad/s."""
    theta0, P1, P2, P3 = x[0], x[2], x[3], x[4]
    T1, T2, T3, T5, T7 = x[5], x[6], x[7], x[8], x[9]
    _, T4, T6 = eq8_closure(x)
    bad = max(P2 - P1, 0.0) + max(-T4, 0.0) + max(-T6, 0.0)
    if P2 >= P1 or T4 <= 0.0 or T6 < 0.0:
        return bad if bad > 0.0 else 1e-9
    d = (T1, T2, T3, T4, T5, T6, T7)
    inc = (
        P1 * T1 * 2.0 / math.pi,
        P1 * T2,
        P2 * T3 + (P1 - P2) * T3 * 2.0 / math.pi,
        P2 * T4 / 2.0,
        -P3 * T5 / 2.0,
        -P3 * T6,
        -P3 * T7 / 2.0,
    )
    out[TABLE_FAMILY] = FAMILY_EQ8
    out[_E_P] = P1
    out[_E_P + 1] = P2
    out[_E_P + 2] = P3
    b = 0.0
    a = -theta0
    out[_E_B] = 0.0
    for k in range(7):
        out[_E_T + k] = d[k]
        out[_E_S + k] = a
        a += inc[k]
        b += d[k]
        out[_E_B + k + 1] = b
    out[TABLE_PERIOD] = b
    return 0.0


def eq8_durations(table: np.ndarray) -> tuple[float, ...]:
    """(T1, ..., T7) [s] of an eq8 table."""
    return tuple(float(v) for v in table[_E_T : _E_T + 7])


def eq8_boundaries(table: np.ndarray) -> np.ndarray:
    """(8,) phase start times of one cycle of an eq8 table, 0 .. period [s] (a copy)."""
    return np.array(table[_E_B : _E_B + 8])


def eq8_phase(table: np.ndarray, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(cycle index 0, 1, ..., phase index 1..7) at times t [s] (arrays of t's shape), the
    phase chosen as `curve_point` chooses its piece (right-continuous at the boundaries)."""
    t = np.asarray(t, dtype=float)
    period = table[TABLE_PERIOD]
    cycle = np.floor(t / period)
    r = t - cycle * period
    k = np.clip(np.searchsorted(table[_E_B : _E_B + 8], r, side="right") - 1, 0, 6)
    return cycle.astype(int), k + 1


@njit(cache=True)
def spline_table(period, knots, out):
    """Fill `out` (4 + 2K,) with the periodic cubic spline through `knots` (K,) over one
    cycle of `period` [s]: knot j at t = j period / K. The second derivatives M solve the
    cyclic system h/6 (M[j-1] + 4 M[j] + M[j+1]) = (y[j+1] - 2 y[j] + y[j-1]) / h."""
    K = knots.shape[0]
    h = period / K
    A = np.zeros((K, K))
    rhs = np.empty(K)
    for j in range(K):
        A[j, j] = 4.0 * h / 6.0
        A[j, (j - 1) % K] += h / 6.0
        A[j, (j + 1) % K] += h / 6.0
        rhs[j] = (knots[(j + 1) % K] - 2.0 * knots[j] + knots[(j - 1) % K]) / h
    M = np.linalg.solve(A, rhs)
    out[TABLE_FAMILY] = FAMILY_SPLINE
    out[TABLE_PERIOD] = period
    out[_S_K] = K
    out[_S_H] = h
    for j in range(K):
        out[_S_Y + j] = knots[j]
        out[_S_Y + K + j] = M[j]


@njit(cache=True)
def n_pieces(table):
    """How many smooth pieces one cycle has (7 phases, or K knot intervals)."""
    return 7 if table[TABLE_FAMILY] == FAMILY_EQ8 else int(table[_S_K])


@njit(cache=True)
def piece_bounds(table, j):
    """(start, end) [s] of piece j within the cycle."""
    if table[TABLE_FAMILY] == FAMILY_EQ8:
        return table[_E_B + j], table[_E_B + j + 1]
    h = table[_S_H]
    return j * h, (j + 1) * h


@njit(cache=True)
def piece_point(table, j, s):
    """(angle [rad], rate [rad/s], acceleration [rad/s^2]) at local time s of piece j
    (one-sided at the piece's ends: the eq8 acceleration jumps between phases)."""
    if table[TABLE_FAMILY] == FAMILY_SPLINE:
        K = int(table[_S_K])
        h = table[_S_H]
        y0 = table[_S_Y + j]
        y1 = table[_S_Y + (j + 1) % K]
        m0 = table[_S_Y + K + j]
        m1 = table[_S_Y + K + (j + 1) % K]
        a = (h - s) / h
        b = s / h
        th = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0
        w = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0
        acc = a * m0 + b * m1
        return th, w, acc
    P1, P2, P3 = table[_E_P], table[_E_P + 1], table[_E_P + 2]
    T = table[_E_T + j]
    a0 = table[_E_S + j]
    if j == 0:
        w1 = math.pi / (2.0 * T)
        return a0 + P1 / w1 * (1.0 - math.cos(w1 * s)), P1 * math.sin(w1 * s), P1 * w1 * math.cos(w1 * s)
    if j == 1:
        return a0 + P1 * s, P1, 0.0
    if j == 2:
        w3 = math.pi / (2.0 * T)
        return (
            a0 + P2 * s + (P1 - P2) / w3 * math.sin(w3 * s),
            P2 + (P1 - P2) * math.cos(w3 * s),
            -(P1 - P2) * w3 * math.sin(w3 * s),
        )
    if j == 3:
        return a0 + P2 * (s - s * s / (2.0 * T)), P2 * (1.0 - s / T), -P2 / T
    if j == 4:
        return a0 - P3 * s * s / (2.0 * T), -P3 * s / T, -P3 / T
    if j == 5:
        return a0 - P3 * s, -P3, 0.0
    return a0 - P3 * (s - s * s / (2.0 * T)), -P3 * (1.0 - s / T), P3 / T


@njit(cache=True)
def curve_point(table, t):
    """(angle, rate, acceleration) of the gait's curve at time t [s] (any t: periodic;
    right-continuous at the piece boundaries)."""
    period = table[TABLE_PERIOD]
    r = t - math.floor(t / period) * period
    n = n_pieces(table)
    j = n - 1
    for i in range(n):
        if r < piece_bounds(table, i)[1]:
            j = i
            break
    return piece_point(table, j, r - piece_bounds(table, j)[0])


@njit(cache=True)
def _curve_many(table, t, out):
    for i in range(t.shape[0]):
        a, w, acc = curve_point(table, t[i])
        out[0, i] = a
        out[1, i] = w
        out[2, i] = acc


def curve_values(table: np.ndarray, t: ArrayLike) -> tuple[Any, Any, Any]:
    """(angle [rad], rate [rad/s], acceleration [rad/s^2]) of the curve at times t [s]: floats
    for a scalar t, else arrays of t's shape (`curve_point` at each time)."""
    t = np.asarray(t, dtype=float)
    out = np.empty((3, t.size))
    _curve_many(table, t.ravel(), out)
    if t.ndim == 0:
        return float(out[0, 0]), float(out[1, 0]), float(out[2, 0])
    return tuple(out[i].reshape(t.shape) for i in range(3))


def time_scaled(table: np.ndarray, rate: float) -> np.ndarray:
    """The same curve in the time tau = rate t (e.g. rate = omega_n for Eq. 7's tau): angles
    kept, times times `rate`, rates divided by it, accelerations by its square."""
    out = np.array(table, dtype=float)
    out[TABLE_PERIOD] *= rate
    if out[TABLE_FAMILY] == FAMILY_EQ8:
        out[_E_P : _E_P + 3] /= rate
        out[_E_T : _E_T + 7] *= rate
        out[_E_B : _E_B + 8] *= rate
    else:
        K = int(out[_S_K])
        out[_S_H] *= rate
        out[_S_Y + K : _S_Y + 2 * K] /= rate**2
    return out


@njit(cache=True)
def peak_acceleration(table) -> float:
    """max |curve''| over a cycle [rad/s^2]: the motor's angular acceleration (theta'' for
    pdc and viscoelastic, theta_m'' for series). eq8: the largest of its phases' extreme
    accelerations (P1 w1, (P1 - P2) w3, P2 / T4, P3 / T5, P3 / T7, with w = pi / (2 T));
    spline: the largest |M_j| (the acceleration is linear between knots)."""
    if table[TABLE_FAMILY] == FAMILY_SPLINE:
        K = int(table[_S_K])
        peak = 0.0
        for j in range(K):
            peak = max(peak, abs(table[_S_Y + K + j]))
        return peak
    P1, P2, P3 = table[_E_P], table[_E_P + 1], table[_E_P + 2]
    T1, T3, T4, T5, T7 = table[_E_T], table[_E_T + 2], table[_E_T + 3], table[_E_T + 4], table[_E_T + 6]
    return max(P1 * math.pi / (2.0 * T1), (P1 - P2) * math.pi / (2.0 * T3), P2 / T4, P3 / T5, P3 / T7)


def scaled_vector(family: str, x: ArrayLike, *, time: float = 1.0, amplitude: float = 1.0) -> np.ndarray:
    """A gait's parameter vector (`Gait.vector` order) with its curve stretched in time by
    `time` (durations x time, rates / time: the same angles, period x time) and its angles
    scaled by `amplitude` (rates too; durations kept). The result may leave the family's
    bounds; the optimiser clips it into its box."""
    x = np.array(x, dtype=float)
    if family == "eq8":
        x[0:2] *= amplitude
        x[2:5] *= amplitude / time
        x[5:10] *= time
    else:
        x[0] *= time
        x[1:] *= amplitude
    return x
