"""The series-elastic drive's cycle on the compiled kernel, in numba: a grid split at the
schedule's pieces with half-step error control, the settled cycle, the cycle map's Jacobian."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..engines.kernel import A_N, A_THDD, MODE_SIGN, MODE_STUCK, NMODE, NPAR, PAR_NU, PAR_RHO
from ..engines.kernel import accel_forced as _k_accel_forced
from ..engines.kernel import init_mode as _k_init_mode
from ..engines.kernel import step_forced as _k_step_forced
from ..targets.curves import TABLE_PERIOD, curve_point, n_pieces, piece_bounds, piece_point
from .cycles import (
    _NR,
    _R_BACK,
    _R_DIST,
    _R_ENERGY,
    _R_MAX_TH,
    _R_MIN_N,
    _R_MIN_V,
    _R_PEAK_SPEED,
    _R_PEAK_U,
    _R_POSWORK,
    _R_SLEW,
    _R_STALL,
    _R_STICK,
    _R_SWITCHES,
    _R_TH_END,
    _R_THD_END,
    _R_VEND,
    _fold,
    _start_extremes,
    stall_needed,
)

__all__ = [
    "SERIES_MAX_DTAU",
    "SERIES_STEP_TOL",
    "SERIES_DISTANCE_FLOOR",
    "SERIES_MAX_STEPS",
    "SERIES_MIN_PER_PIECE",
    "schedule_grid",
    "series_cycle",
    "series_steady",
    "series_map",
    "series_fixed_point",
    "series_evaluate",
]


#: Largest series step [tau]; more steps per cycle for long periods.
SERIES_MAX_DTAU = 0.3


#: Series error control: the settled cycle at half the steps must agree with it to this
#: share of the base's travel (|distance| + 2 x backward slide + SERIES_DISTANCE_FLOOR [m])
#: and of its peak torque, else the steps double.
SERIES_STEP_TOL = 1e-3


SERIES_DISTANCE_FLOOR = 1e-4


SERIES_MAX_STEPS = 16384


#: Fewest series steps per smooth piece of the schedule.
SERIES_MIN_PER_PIECE = 4


# The schedule's samples F (N + 1, NF) of `schedule_grid`, by named column (numba folds these
# module-level ints): F_THM theta_m, F_THMD theta_m', F_THMDD_L and F_THMDD_R theta_m'' from
# the left and from the right at the grid point, F_THM_MID and F_THMD_MID theta_m and
# theta_m' at the middle of the step that starts there.
F_THM, F_THMD, F_THMDD_L, F_THMDD_R, F_THM_MID, F_THMD_MID = range(6)
NF = 6


#: The motor record `mot` of the series kernels: MOT_INV_W0 1 / w0 [tau per rad], MOT_JR the
#: reflected rotor inertia / (m l^2) [-].
MOT_INV_W0, MOT_JR = range(2)


#: Forward-difference steps of the series cycle map's Jacobian (theta, theta', X'; non-dimensional).
_JACOBIAN_STEP = np.array([1e-6, 1e-6, 1e-6])


@njit(cache=True)
def schedule_grid(table, n, min_per_piece, times, F):
    """The series step grid of one cycle of the schedule `table` (in its own time unit):
    each smooth piece of the curve split evenly into max(min_per_piece, ceil(n L / T))
    steps (L its duration, T the period), so no step straddles a jump of theta_m''; a
    piece of zero duration (an eq8 phase of T = 0) gets none.
    Fills times (N + 1,) with the grid's times (0 .. T) and F (N + 1, NF) with theta_m,
    theta_m', theta_m'' from the left and from the right there, and theta_m, theta_m' at
    the middle of the step that starts there (the `F_*` columns); returns N (times and F need
    n + pieces (min_per_piece + 1) + 1 rows)."""
    period = table[TABLE_PERIOD]
    npc = n_pieces(table)
    last = npc - 1  # the last piece of positive length (an eq8 duration may be 0: no steps)
    while last > 0 and piece_bounds(table, last)[1] <= piece_bounds(table, last)[0]:
        last -= 1
    k = 0
    jp = last  # the piece before, of positive length
    for j in range(npc):
        b0, b1 = piece_bounds(table, j)
        L = b1 - b0
        if L <= 0.0:
            continue
        m = max(min_per_piece, int(math.ceil(n * L / period)))
        for i in range(m):
            a, w, acc = piece_point(table, j, L * i / m)
            times[k] = b0 + L * i / m
            F[k, F_THM] = a
            F[k, F_THMD] = w
            F[k, F_THMDD_L] = acc
            F[k, F_THMDD_R] = acc
            F[k, F_THM_MID], F[k, F_THMD_MID], _ = piece_point(table, j, L * (i + 0.5) / m)
            if i == 0:
                pb0, pb1 = piece_bounds(table, jp)
                F[k, F_THMDD_L] = piece_point(table, jp, pb1 - pb0)[2]
            k += 1
        jp = j
    b0, b1 = piece_bounds(table, last)
    a, w, acc = piece_point(table, last, b1 - b0)
    times[k] = period
    F[k, F_THM] = a
    F[k, F_THMD] = w
    F[k, F_THMDD_L] = acc
    F[k, F_THMDD_R] = F[0, F_THMDD_R]
    F[k, F_THM_MID] = F[0, F_THM_MID]
    F[k, F_THMD_MID] = F[0, F_THMD_MID]
    return k


@njit(cache=True)
def _hermite_max(f0, d0, f1, d1, h):
    """Largest value on [0, h] of the cubic through (0, f0) and (h, f1) with slopes d0, d1."""
    best = max(f0, f1)
    if not (d0 > 0.0 and d1 < 0.0):
        return best
    m0, m1 = h * d0, h * d1
    a = 2.0 * (f0 - f1) + m0 + m1
    b = 3.0 * (f1 - f0) - 2.0 * m0 - m1
    # f(s) = f0 + m0 s + b s^2 + a s^3; f'(0) = m0 > 0 > m1 = f'(1): one root of f' in (0, 1)
    if a == 0.0:
        r = -m0 / (2.0 * b)
    else:
        sq = math.sqrt(max(b * b - 3.0 * a * m0, 0.0))
        r = (-b - sq) / (3.0 * a)
        if not 0.0 <= r <= 1.0:
            r = (-b + sq) / (3.0 * a)
    r = min(max(r, 0.0), 1.0)
    return max(best, f0 + r * (m0 + r * (b + r * a)))


@njit(cache=True)
def _hermite_absmax(f0, d0, f1, d1, h):
    return max(_hermite_max(f0, d0, f1, d1, h), _hermite_max(-f0, -d0, -f1, -d1, h))


@njit(cache=True)
def _parabola_min(t0, f0, t1, f1, t2, f2):
    """Smallest value of the parabola through three points (t0 < t1 < t2), f1 the smallest."""
    h0, h1 = t1 - t0, t2 - t1
    s0, s1 = (f1 - f0) / h0, (f2 - f1) / h1
    a = (s1 - s0) / (h0 + h1)
    if a <= 0.0:
        return f1
    b = s0 + a * h0
    return f1 - b * b / (4.0 * a)


@njit(cache=True)
def series_cycle(y, mode, p, times, F, res, mot):
    """One cycle of the Eq. 7 system driven by the motor-angle schedule in p
    (`kernel.schedule_params`) in RK4 steps (`kernel.step_forced`) on the grid `times` (N + 1,)
    with the schedule's samples F (`schedule_grid`), from the state y (4,) and contact mode
    `mode` (3,), both advanced in place (X restarts at 0). Fills res (`_NR`,) in
    non-dimensional units (torque and energy in m g l, velocity in l / tau, time in tau,
    N in m g); the peaks of |torque|, |theta| and |theta_m'| are the maxima of the cubic
    Hermite interpolants of their samples and slopes, and the least N that of the parabola
    through three samples where no switch lies between them, so between the grid points too;
    the motor's torque is the spring's plus its rotor's, J_r theta_m'' (both sides of a
    sample where theta_m'' jumps); mot = (1 / w0 [tau per rad], J_r / (m l^2)) (`MOT_*`)
    gives the stall torque the motor's torque-speed line needs (`cycles.stall_needed`) and
    the rotor; the peak |d torque / d tau| is taken at the samples."""
    n = times.shape[0] - 1
    rho, nu = p[PAR_RHO], p[PAR_NU]
    res[:] = 0.0
    res[_R_MIN_N] = np.inf
    res[_R_MIN_V] = np.inf
    y[2] = 0.0
    tmp = np.empty(4)
    pu = pdu = pth = pthd = pw = pacc = pp = px = 0.0
    pstick = False
    n1 = n2 = 0.0  # N at the last two samples
    smooth = 0  # samples since the last switch
    for i in range(n + 1):
        thm, thmd = F[i, F_THM], F[i, F_THMD]
        stuck = mode[MODE_STUCK] != 0.0
        a0 = _k_accel_forced(y[0], y[1], 0.0, thm, thmd, stuck, mode[MODE_SIGN], p)
        thdd, nn = a0[A_THDD], a0[A_N]
        u = rho * (thm - y[0]) + nu * (thmd - y[1])
        u_left, u_right = u + mot[MOT_JR] * F[i, F_THMDD_L], u + mot[MOT_JR] * F[i, F_THMDD_R]
        power = u_left * thmd
        res[_R_STALL] = max(
            res[_R_STALL], stall_needed(u_left, thmd, mot[MOT_INV_W0]), stall_needed(u_right, thmd, mot[MOT_INV_W0])
        )
        if i == 0:
            res[_R_PEAK_U] = max(abs(u_left), abs(u_right))
            res[_R_MAX_TH] = abs(y[0])
            res[_R_PEAK_SPEED] = abs(thmd)
        else:
            dt = times[i] - times[i - 1]
            du = rho * (thmd - y[1]) + nu * (F[i, F_THMDD_L] - thdd)
            jerk = (F[i, F_THMDD_L] - F[i - 1, F_THMDD_R]) / dt  # the rate of theta_m'' within the step
            rotor = mot[MOT_JR] * abs(jerk)
            res[_R_SLEW] = max(res[_R_SLEW], abs(du) + rotor, abs(pdu) + rotor)
            res[_R_PEAK_U] = max(res[_R_PEAK_U], _hermite_absmax(pu, pdu, u, du, dt), abs(u_left), abs(u_right))
            res[_R_MAX_TH] = max(res[_R_MAX_TH], _hermite_absmax(pth, pthd, y[0], y[1], dt))
            res[_R_PEAK_SPEED] = max(res[_R_PEAK_SPEED], _hermite_absmax(pw, pacc, thmd, F[i, F_THMDD_L], dt))
            res[_R_ENERGY] += 0.5 * dt * (abs(power) + abs(pp))
            res[_R_POSWORK] += 0.5 * dt * (max(power, 0.0) + max(pp, 0.0))
            if y[2] < px:
                res[_R_BACK] += px - y[2]
            if pstick:
                res[_R_STICK] += dt
        res[_R_MIN_N] = min(res[_R_MIN_N], nn)
        if smooth >= 2 and n1 <= n2 and n1 <= nn:
            res[_R_MIN_N] = min(res[_R_MIN_N], _parabola_min(times[i - 2], n2, times[i - 1], n1, times[i], nn))
        n2, n1 = n1, nn
        smooth += 1
        res[_R_MIN_V] = min(res[_R_MIN_V], y[3])
        pu, pth, pthd, pw, pacc, pp, px, pstick = u, y[0], y[1], thmd, F[i, F_THMDD_R], power, y[2], stuck
        pdu = rho * (thmd - y[1]) + nu * (F[i, F_THMDD_R] - thdd)
        if i < n:
            was = mode[MODE_STUCK]
            f = ((0.0, thm, thmd), (0.0, F[i, F_THM_MID], F[i, F_THMD_MID]), (0.0, F[i + 1, F_THM], F[i + 1, F_THMD]))
            _k_step_forced(y, times[i], times[i + 1] - times[i], mode, p, tmp, f, a0)
            if mode[MODE_STUCK] != was:
                res[_R_SWITCHES] += 1
                smooth = 0
    res[_R_DIST] = y[2]
    res[_R_VEND] = y[3]
    res[_R_TH_END] = y[0]
    res[_R_THD_END] = y[1]


@njit(cache=True)
def series_steady(y0, p, times, F, tol, max_cycles, res, ext, hist, ystart, starts, mot):
    """Cycles of `series_cycle` from y0 (4,) until the cycle-start state repeats (theta,
    theta', X' each to tol (3,), non-dimensional) or max_cycles are run; res holds the last
    cycle, ystart its start state (X = 0), starts (max_cycles + 1, 3) the start state
    (theta, theta', X') of each cycle run and, after the last, its end; ext and hist as
    `prescribed_run` (in non-dimensional units). Returns (cycles run, converged)."""
    _start_extremes(ext)
    y = y0.copy()
    mode = np.empty(NMODE)
    _k_init_mode(y, 0.0, p, mode)
    for c in range(1, max_cycles + 1):
        ystart[:] = y
        ystart[2] = 0.0
        starts[c - 1, 0], starts[c - 1, 1], starts[c - 1, 2] = y[0], y[1], y[3]
        series_cycle(y, mode, p, times, F, res, mot)
        _fold(res, ext, hist, c)
        starts[c, 0], starts[c, 1], starts[c, 2] = y[0], y[1], y[3]
        if abs(y[0] - ystart[0]) <= tol[0] and abs(y[1] - ystart[1]) <= tol[1] and abs(y[3] - ystart[3]) <= tol[2]:
            return c, True
    return max_cycles, False


@njit(cache=True)
def _cycle_from(ystar, p, times, F, res, mot):
    """The state (4,) one cycle (`series_cycle` on the grid times, F) after ystar (4,), its
    contact mode found afresh; res the cycle's record."""
    mode = np.empty(NMODE)
    y = ystar.copy()
    _k_init_mode(y, 0.0, p, mode)
    series_cycle(y, mode, p, times, F, res, mot)
    return y


@njit(cache=True)
def series_map(ystar, p, times, F, h, res, J, mot):
    """The cycle map near ystar (4,): res the cycle from ystar (`series_cycle` on the grid
    times, F), J (3, 3) its Jacobian d(theta, theta', X')_end / d(theta, theta', X')_start
    by forward differences of steps h (3,) (non-dimensional)."""
    y = _cycle_from(ystar, p, times, F, res, mot)
    _jacobian(ystar, y, p, times, F, h, J, mot)


@njit(cache=True)
def _jacobian(ystar, y, p, times, F, h, J, mot):
    """J (3, 3) of `series_map` given y (4,), the state one cycle after ystar."""
    mode = np.empty(NMODE)
    scratch = np.empty(_NR)
    for j in range(3):
        z = ystar.copy()
        k = j if j < 2 else 3
        z[k] += h[j]
        _k_init_mode(z, 0.0, p, mode)
        series_cycle(z, mode, p, times, F, scratch, mot)
        J[0, j] = (z[0] - y[0]) / h[j]
        J[1, j] = (z[1] - y[1]) / h[j]
        J[2, j] = (z[3] - y[3]) / h[j]


@njit(cache=True)
def series_fixed_point(ystart, p, times, F, tol, res, J, mot):
    """Newton on the cycle map's fixed point from ystart (4,), updated in place: each step
    solves (J - I) dy = -(P(y) - y) with the forward-difference Jacobian of `series_map` on
    the grid (times, F), until the start state repeats to tol (3,). res holds the cycle from
    the last ystart, J its Jacobian. Returns whether it converged."""
    eye = np.eye(3)
    y = ystart.copy()
    end = np.empty(4)
    for _ in range(_NEWTON_ITERS):
        series_map(ystart, p, times, F, _JACOBIAN_STEP, res, J, mot)
        end[0], end[1], end[3] = res[_R_TH_END], res[_R_THD_END], res[_R_VEND]
        r = np.array([end[0] - ystart[0], end[1] - ystart[1], end[3] - ystart[3]])
        if abs(r[0]) <= tol[0] and abs(r[1]) <= tol[1] and abs(r[2]) <= tol[2]:
            return True
        dy = np.linalg.solve(J - eye, -r)
        y[:] = ystart
        y[0] += dy[0]
        y[1] += dy[1]
        y[3] += dy[2]
        ystart[:] = y
    return False


_NEWTON_ITERS = 12


@njit(cache=True)
def series_evaluate(p, n, tol, max_cycles, travel_floor, res, ext, hist, ystart, J, starts, mot):
    """The error-controlled series evaluation of the schedule in p (`kernel.schedule_params`)
    from n (even) steps per cycle: `series_steady` from rest on the `schedule_grid` of n
    steps (if it does not settle within max_cycles, `series_fixed_point` finds the fixed
    point from where it stopped), then `series_map` at the settled start state on the grid
    of n / 2 (the check cycle; the Jacobian J on the grid accepted); while the two settled cycles disagree by
    more than SERIES_STEP_TOL of the base's travel (|distance| + 2 x backward slide +
    travel_floor, in l) or of the peak torque, n doubles (up to SERIES_MAX_STEPS). res, ext,
    hist, ystart, starts as `series_steady`. Returns (cycles, fixed point found, grid steps
    per cycle)."""
    table = p[NPAR:]
    y0 = np.zeros(4)
    y0[0] = curve_point(table, 0.0)[0]
    check = np.empty(_NR)
    while True:
        rows = n + n_pieces(table) * (SERIES_MIN_PER_PIECE + 1) + 1
        times = np.empty(rows)
        F = np.empty((rows, NF))
        m = schedule_grid(table, n, SERIES_MIN_PER_PIECE, times, F)
        cycles, ok = series_steady(
            y0, p, times[: m + 1], F[: m + 1], tol, max_cycles, res, ext, hist, ystart, starts, mot
        )
        if not ok:
            ystart[0], ystart[1], ystart[3] = starts[cycles, 0], starts[cycles, 1], starts[cycles, 2]
            ok = series_fixed_point(ystart, p, times[: m + 1], F[: m + 1], tol, res, J, mot)
            _fold(res, ext, hist, max_cycles + 1)
        m2 = schedule_grid(table, n // 2, SERIES_MIN_PER_PIECE, times, F)
        y_check = _cycle_from(ystart, p, times[: m2 + 1], F[: m2 + 1], check, mot)
        travel = abs(res[_R_DIST]) + 2.0 * res[_R_BACK] + travel_floor
        if n >= SERIES_MAX_STEPS or (
            abs(check[_R_DIST] - res[_R_DIST]) <= SERIES_STEP_TOL * travel
            and abs(check[_R_PEAK_U] - res[_R_PEAK_U]) <= SERIES_STEP_TOL * res[_R_PEAK_U]
        ):
            # the Jacobian only for the grid accepted (a rejected check costs one cycle)
            _jacobian(ystart, y_check, p, times[: m2 + 1], F[: m2 + 1], _JACOBIAN_STEP, J, mot)
            return cycles, ok, m
        n *= 2
