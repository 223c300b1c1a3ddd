"""The fast gait evaluator: a gait's periodic steady state, with exact Coulomb stick-slip.

`evaluate(gait, params)` returns a `GaitResult` (distance per cycle, speed, peak motor
torque, energy, cost of transport, smallest normal force, ...) for one gait of one design
(`pd_mujoco.gait`), with the newtonian normal force.

**Prescribed theta(t) (pdc, viscoelastic).** The base's motion depends on theta(t) alone
(SPEC), and with theta(t) known in closed form it is itself closed form between the
stick-slip switches. The pendulum's drive on the base and the normal force are time
derivatives,

    D = m l (cos(theta) theta'' - sin(theta) theta'^2) = m l d/dt [cos(theta) theta']
    N = (M + m) g - m l d/dt [sin(theta) theta'],

so in slip (direction s) from an anchor (t_a, v_a, x_a), (M + m) x'' = D - mu s N
integrates to

    (M + m) (v - v_a) = m l [cos(theta) theta']_a^t - mu s ((M + m) g (t - t_a) - m l [sin(theta) theta']_a^t)
    (M + m) (x - x_a - v_a dt) = m l ([sin(theta)]_a^t - cos(theta_a) theta'_a dt)
                                 - mu s ((M + m) g dt^2 / 2 + m l [cos(theta)]_a^t + m l sin(theta_a) theta'_a dt)

with dt = t - t_a. In stick x'' = 0 while |D| <= mu N (SPEC Eq. 1). The switches (slip
velocity reaching zero, |D| reaching mu N) are bracketed on a grid of about `grid` points
per cycle, split at the curve's piece boundaries (where the eq8 acceleration jumps), and
found by Illinois regula falsi on these closed forms to ~1e-13 s. The motor torque is
Eq. 3 solved for u: u = m l^2 theta'' - m l cos(theta) x'' - m g l sin(theta)
(+ k theta + c theta' for the parallel joint), evaluated at every grid point and on both
sides of every switch (x'' jumps there); energy and positive work are trapezoidal over
those points. A cycle's end velocity is the next cycle's start: cycles repeat from rest
until the base's velocity at the cycle start repeats to `velocity_tol` (1e-9 m/s), which
for an eq8 gait that ends at rest is after one cycle.

**Series-elastic (theta_m(t) prescribed).** theta(t) follows the dynamics, so the Eq. 7
system is integrated by the analysis kernel (`pd_mujoco.analysis.kernel`, RK4 with the
switches located inside the step) driven by the gait's schedule, `steps` steps per cycle,
cycle after cycle until the state at the cycle start (theta, theta', x') repeats to the
same tolerances (1e-9 in rad, rad/s and m/s), or `max_cycles` is reached (then
`converged` is False). The motor torque is the joint's, k (theta_m - theta) + c
(theta_m' - theta'), the motor speed theta_m'.

Held to the exact reference (`simulate_reference`) on random gaits of every design and
family by tests/test_gait_eval.py (0.1 % in distance and peak torque).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from .analysis import kernel as K
from .analysis.kernel import NPAR, PAR_NU, PAR_RHO
from .analysis.kernel import accel_forced as _k_accel_forced, init_mode as _k_init_mode
from .analysis.kernel import step_forced as _k_step_forced
from .gait import Gait, curve_point, design_params, n_pieces, piece_bounds, piece_point, time_scaled
from .params import Params

__all__ = ["GaitResult", "evaluate", "evaluate_table", "DEFAULT_GRID", "DEFAULT_STEPS", "VELOCITY_TOL",
           "MAX_CYCLES", "FROM_REST_CYCLES", "mechanics"]

#: Grid points per cycle of the prescribed-theta evaluator (switches are located between them).
DEFAULT_GRID = 512
#: RK4 steps per cycle the series evaluator starts from (at most SERIES_MAX_DTAU apart).
DEFAULT_STEPS = 256
#: Largest series step [tau]; more steps per cycle for long periods.
SERIES_MAX_DTAU = 0.05
#: Series error control: the settled cycle at half the steps must agree with it to this
#: share of its distance (+ SERIES_DISTANCE_FLOOR [m]) and of its peak torque, else the steps double.
SERIES_STEP_TOL = 2e-4
SERIES_DISTANCE_FLOOR = 1e-5
SERIES_MAX_STEPS = 16384
#: Fewest series steps per smooth piece of the schedule.
SERIES_MIN_PER_PIECE = 4
#: Forward-difference steps of the series cycle map's Jacobian (theta, theta', X'; non-dimensional).
_JACOBIAN_STEP = np.array([1e-6, 1e-6, 1e-6])
#: Cycles from rest of the from-rest figures.
FROM_REST_CYCLES = 10
#: Periodicity tolerance of the cycle-start state [m/s, and rad, rad/s for series].
VELOCITY_TOL = 1e-9
#: Most cycles run while waiting for the steady state.
MAX_CYCLES = 200

# The result vector of one cycle (`_R_*` indices).
(_R_DIST, _R_VEND, _R_PEAK_U, _R_ENERGY, _R_POSWORK, _R_MIN_N, _R_MAX_TH, _R_PEAK_SPEED, _R_BACK, _R_MIN_V,
 _R_STICK, _R_SWITCHES, _R_TH_END, _R_THD_END, _R_SENS) = range(15)
_NR = 15
# The extremes over a whole run from rest (`_F_*` indices): peak |u|, min N, max |theta|, peak motor speed.
_F_PEAK_U, _F_MIN_N, _F_MAX_TH, _F_PEAK_SPEED = range(4)
_NF = 4
_MAX_PASSES = 8


@njit(cache=True)
def _point(table, j, s_loc, mech):
    """(t, theta, theta', theta'', sin, cos, D, N) at local time s_loc of piece j."""
    th, w, acc = piece_point(table, j, s_loc)
    sn, cs = math.sin(th), math.cos(th)
    ml = mech[1]
    d = ml * (cs * acc - sn * w * w)
    n = mech[0] * mech[5] - ml * (sn * acc + cs * w * w)
    return piece_bounds(table, j)[0] + s_loc, th, w, acc, sn, cs, d, n


@njit(cache=True)
def _slip_state(pt, mech, anc):
    """(v, x) at the point pt in a slip anchored at anc =
    (t_a, v_a, x_a, cos(theta_a) theta'_a, sin(theta_a) theta'_a, sin(theta_a), cos(theta_a), s)."""
    Mt, ml, mu, g = mech[0], mech[1], mech[4], mech[5]
    t, w, sn, cs = pt[0], pt[2], pt[4], pt[5]
    dt = t - anc[0]
    s = anc[7]
    v = anc[1] + (ml * (cs * w - anc[3]) - mu * s * (Mt * g * dt - ml * (sn * w - anc[4]))) / Mt
    x = anc[2] + anc[1] * dt + (ml * (sn - anc[5] - anc[3] * dt)
                                - mu * s * (0.5 * Mt * g * dt * dt + ml * (cs - anc[6]) + ml * anc[4] * dt)) / Mt
    return v, x


@njit(cache=True)
def _anchor(pt, v, x, s, anc):
    anc[0] = pt[0]
    anc[1] = v
    anc[2] = x
    anc[3] = pt[5] * pt[2]
    anc[4] = pt[4] * pt[2]
    anc[5] = pt[4]
    anc[6] = pt[5]
    anc[7] = s


@njit(cache=True)
def _g(pt, mech, stuck, anc):
    """Positive while the mode holds: s v in slip, mu N - |D| in stick."""
    if stuck:
        return mech[4] * pt[7] - abs(pt[6])
    return anc[7] * _slip_state(pt, mech, anc)[0]


@njit(cache=True)
def _at_rest(pt, mech):
    """(stuck, s) of a base at rest: stick if |D| <= mu N, else slip along D."""
    if mech[4] > 0.0 and abs(pt[6]) <= mech[4] * pt[7]:
        return True, 0.0
    return False, 1.0 if pt[6] >= 0.0 else -1.0


@njit(cache=True)
def _switch(pt, mech, stuck, v, x, anc):
    """Leave the current mode at pt: a stick breaks away along D; a slip stops and the base,
    at rest, sticks or slips on along D. Re-anchors anc; returns (stuck, s, v)."""
    if stuck:
        stuck, s = False, 1.0 if pt[6] >= 0.0 else -1.0
    else:
        v = 0.0
        stuck, s = _at_rest(pt, mech)
    _anchor(pt, v, x, s, anc)
    return stuck, s, v


@njit(cache=True)
def _stop_gain(pt, mech, s_old, stuck, s):
    """Factor on d v / d v0 across a slip (direction s_old) that stops at pt and goes on in
    mode (stuck, s): 0 if it sticks; else a_after / a_before, the ratio of the base's
    accelerations on the two sides (the stop time moves by -dv / a_before, and the slip
    after it starts from rest then)."""
    if stuck:
        return 0.0
    before = pt[6] - mech[4] * s_old * pt[7]
    return (pt[6] - mech[4] * s * pt[7]) / before if before != 0.0 else 0.0


@njit(cache=True)
def _record(pt, mech, stuck, s, v, x, acc_state, res):
    """Account one point (in the given mode) into res; acc_state = [t, power, x, started]."""
    t, th, w, acc, sn, cs, d, n = pt
    Mt, ml, ml2, mgl, mu, k, c = mech[0], mech[1], mech[2], mech[3], mech[4], mech[6], mech[7]
    xdd = 0.0 if stuck else (d - mu * s * n) / Mt
    u = ml2 * acc - ml * cs * xdd - mgl * sn + k * th + c * w
    power = u * w
    if acc_state[3] != 0.0:
        dt = t - acc_state[0]
        res[_R_ENERGY] += 0.5 * dt * (abs(power) + abs(acc_state[1]))
        res[_R_POSWORK] += 0.5 * dt * (max(power, 0.0) + max(acc_state[1], 0.0))
        dx = x - acc_state[2]
        if dx < 0.0:
            res[_R_BACK] -= dx
        if stuck:
            res[_R_STICK] += dt
    acc_state[0] = t
    acc_state[1] = power
    acc_state[2] = x
    acc_state[3] = 1.0
    res[_R_PEAK_U] = max(res[_R_PEAK_U], abs(u))
    res[_R_MIN_N] = min(res[_R_MIN_N], n)
    res[_R_MAX_TH] = max(res[_R_MAX_TH], abs(th))
    res[_R_PEAK_SPEED] = max(res[_R_PEAK_SPEED], abs(w))
    res[_R_MIN_V] = min(res[_R_MIN_V], v)


@njit(cache=True)
def _root(table, j, lo, glo, hi, ghi, mech, stuck, anc):
    """Illinois regula falsi for the first g < 0 in (lo, hi] (local times of piece j);
    returns the point there."""
    side = 0
    for _ in range(100):
        a = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < a < hi):
            a = 0.5 * (lo + hi)
        ga = _g(_point(table, j, a, mech), mech, stuck, anc)
        if ga > 0.0:
            lo, glo = a, ga
            if side == 1:
                ghi *= 0.5
            side = 1
        else:
            hi, ghi = a, ga
            if side == -1:
                glo *= 0.5
            side = -1
        if hi - lo < 1e-13 or abs(ga) < 1e-15:
            break
    return _point(table, j, hi, mech)


@njit(cache=True)
def prescribed_cycle(table, mech, grid, v0, res):
    """One cycle of the base under the prescribed curve `table`, from base velocity v0 [m/s]
    at t = 0 (x = 0). Fills res (`_NR`,): distance, end velocity, peak |u|, energy, positive
    work, min N, max |theta|, peak |theta'|, backward slide [m], min velocity, time stuck [s],
    switches, theta and theta' at the end, and d(end velocity) / d v0 (the cycle map's
    derivative: 1 through a slip, changed by `_stop_gain` at every stop, 0 once it sticks)."""
    res[:] = 0.0
    res[_R_MIN_N] = np.inf
    res[_R_MIN_V] = np.inf
    period = table[1]
    anc = np.zeros(8)
    acc_state = np.zeros(4)
    v, x = v0, 0.0
    pt = _point(table, 0, 0.0, mech)
    if v0 == 0.0:
        stuck, s = _at_rest(pt, mech)
    else:
        stuck, s = False, 1.0 if v0 > 0 else -1.0
    sens = 0.0 if stuck else 1.0
    _anchor(pt, v, x, s, anc)
    for j in range(n_pieces(table)):
        b0, b1 = piece_bounds(table, j)
        L = b1 - b0
        m = max(4, int(math.ceil(grid * L / period)))
        cur = 0.0  # local time reached in this piece
        pt = _point(table, j, 0.0, mech)
        for i in range(m + 1):
            target = L * i / m
            for _ in range(_MAX_PASSES):
                gcur = (mech[4] * pt[7] - abs(pt[6])) if stuck else s * v
                if gcur < 0.0 and mech[4] > 0.0:  # already violated here (an acceleration jump at a piece start)
                    was, s_old = stuck, s
                    stuck, s, v = _switch(pt, mech, stuck, v, x, anc)
                    if not was:
                        sens *= _stop_gain(pt, mech, s_old, stuck, s)
                    res[_R_SWITCHES] += 1
                    continue
                if target <= cur:
                    break
                hi = target
                pt_hi = _point(table, j, hi, mech)
                ghi = _g(pt_hi, mech, stuck, anc)
                if ghi >= 0.0 or mech[4] == 0.0:
                    if not stuck:
                        v, x = _slip_state(pt_hi, mech, anc)
                    cur, pt = target, pt_hi
                    break
                lo, glo = cur, gcur
                if not stuck and v == 0.0:  # slip from rest (g = 0 here): bracket from where s v > 0
                    found = False
                    for _ in range(40):
                        a = cur + 0.5 * (hi - cur)
                        ga = _g(_point(table, j, a, mech), mech, stuck, anc)
                        if ga > 0.0:
                            lo, glo = a, ga
                            found = True
                            break
                        hi, ghi = a, ga
                    if not found:  # it reverses at once (|D| = mu N to rounding): it sticks
                        stuck, s, sens = True, 0.0, 0.0
                        _anchor(pt, 0.0, x, s, anc)
                        continue
                pe = _root(table, j, lo, glo, hi, ghi, mech, stuck, anc)
                if not stuck:
                    v, x = _slip_state(pe, mech, anc)
                _record(pe, mech, stuck, s, v, x, acc_state, res)  # the limit from before
                was, s_old = stuck, s
                stuck, s, v = _switch(pe, mech, stuck, v, x, anc)
                if not was:
                    sens *= _stop_gain(pe, mech, s_old, stuck, s)
                _record(pe, mech, stuck, s, v, x, acc_state, res)  # and from after
                res[_R_SWITCHES] += 1
                cur, pt = pe[0] - b0, pe
            _record(pt, mech, stuck, s, v, x, acc_state, res)
    res[_R_DIST] = x
    res[_R_VEND] = v
    res[_R_TH_END] = pt[1]
    res[_R_THD_END] = pt[2]
    res[_R_SENS] = sens


@njit(cache=True)
def _fold(res, ext, hist, c):
    """Fold cycle c's (1-based) figures res into the run's extremes ext (`_NF`,) and, while
    c <= len(hist), its distance and peak |u| into hist[c - 1]."""
    ext[_F_PEAK_U] = max(ext[_F_PEAK_U], res[_R_PEAK_U])
    ext[_F_MIN_N] = min(ext[_F_MIN_N], res[_R_MIN_N])
    ext[_F_MAX_TH] = max(ext[_F_MAX_TH], res[_R_MAX_TH])
    ext[_F_PEAK_SPEED] = max(ext[_F_PEAK_SPEED], res[_R_PEAK_SPEED])
    if c <= hist.shape[0]:
        hist[c - 1, 0] = res[_R_DIST]
        hist[c - 1, 1] = res[_R_PEAK_U]


@njit(cache=True)
def _start_extremes(ext):
    ext[:] = 0.0
    ext[_F_MIN_N] = np.inf


@njit(cache=True)
def prescribed_steady(table, mech, grid, tol, max_cycles, res, ext, hist):
    """Cycles from rest until the start velocity repeats to tol [m/s]; res holds the last
    cycle, ext (`_NF`,) the extremes over every cycle run, hist (K, 2) the distance [m] and
    peak |u| [N m] of the first K cycles. Returns (cycles run, start velocity of the last
    cycle, converged)."""
    _start_extremes(ext)
    v0 = 0.0
    for n in range(1, max_cycles + 1):
        prescribed_cycle(table, mech, grid, v0, res)
        _fold(res, ext, hist, n)
        if abs(res[_R_VEND] - v0) <= tol:
            return n, v0, True
        v0 = res[_R_VEND]
    return max_cycles, v0, False


@njit(cache=True)
def schedule_grid(table, n, min_per_piece, times, F):
    """The series step grid of one cycle of the schedule `table` (in its own time unit):
    each smooth piece of the curve split evenly into max(min_per_piece, ceil(n L / T))
    steps (L its duration, T the period), so no step straddles a jump of theta_m''.
    Fills times (N + 1,) with the grid's times (0 .. T) and F (N + 1, 6) with theta_m,
    theta_m', theta_m'' from the left and from the right there, and theta_m, theta_m' at
    the middle of the step that starts there; returns N (times and F need
    n + pieces (min_per_piece + 1) + 1 rows)."""
    period = table[1]
    npc = n_pieces(table)
    k = 0
    for j in range(npc):
        b0, b1 = piece_bounds(table, j)
        L = b1 - b0
        m = max(min_per_piece, int(math.ceil(n * L / period)))
        for i in range(m):
            a, w, acc = piece_point(table, j, L * i / m)
            times[k] = b0 + L * i / m
            F[k, 0] = a
            F[k, 1] = w
            F[k, 2] = acc
            F[k, 3] = acc
            F[k, 4], F[k, 5], _ = piece_point(table, j, L * (i + 0.5) / m)
            if i == 0:
                jp = (j - 1) % npc
                pb0, pb1 = piece_bounds(table, jp)
                F[k, 2] = piece_point(table, jp, pb1 - pb0)[2]
            k += 1
    b0, b1 = piece_bounds(table, npc - 1)
    a, w, acc = piece_point(table, npc - 1, b1 - b0)
    times[k] = period
    F[k, 0] = a
    F[k, 1] = w
    F[k, 2] = acc
    F[k, 3] = F[0, 3]
    F[k, 4] = F[0, 4]
    F[k, 5] = F[0, 5]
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
def series_cycle(y, mode, p, times, F, res):
    """One cycle of the Eq. 7 system driven by the motor-angle schedule in p
    (`kernel.schedule_params`) in RK4 steps (`kernel.step_forced`) on the grid `times` (N + 1,)
    with the schedule's samples F (`schedule_grid`), from the state y (4,) and contact mode
    `mode` (3,), both advanced in place (X restarts at 0). Fills res (`_NR`,) in
    non-dimensional units (torque and energy in m g l, velocity in l / tau, time in tau,
    N in m g); the peaks of |torque|, |theta| and |theta_m'| are the maxima of the cubic
    Hermite interpolants of their samples and slopes, and the least N that of the parabola
    through three samples where no switch lies between them, so between the grid points too."""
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
        thm, thmd = F[i, 0], F[i, 1]
        stuck = mode[0] != 0.0
        thdd, _, nn, _ = _k_accel_forced(y[0], y[1], 0.0, thm, thmd, stuck, mode[1], p)
        u = rho * (thm - y[0]) + nu * (thmd - y[1])
        power = u * thmd
        if i == 0:
            res[_R_PEAK_U] = abs(u)
            res[_R_MAX_TH] = abs(y[0])
            res[_R_PEAK_SPEED] = abs(thmd)
        else:
            dt = times[i] - times[i - 1]
            du = rho * (thmd - y[1]) + nu * (F[i, 2] - thdd)
            res[_R_PEAK_U] = max(res[_R_PEAK_U], _hermite_absmax(pu, pdu, u, du, dt))
            res[_R_MAX_TH] = max(res[_R_MAX_TH], _hermite_absmax(pth, pthd, y[0], y[1], dt))
            res[_R_PEAK_SPEED] = max(res[_R_PEAK_SPEED], _hermite_absmax(pw, pacc, thmd, F[i, 2], dt))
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
        pu, pth, pthd, pw, pacc, pp, px, pstick = u, y[0], y[1], thmd, F[i, 3], power, y[2], stuck
        pdu = rho * (thmd - y[1]) + nu * (F[i, 3] - thdd)
        if i < n:
            was = mode[0]
            f = ((0.0, thm, thmd), (0.0, F[i, 4], F[i, 5]), (0.0, F[i + 1, 0], F[i + 1, 1]))
            _k_step_forced(y, times[i], times[i + 1] - times[i], mode, p, tmp, f)
            if mode[0] != was:
                res[_R_SWITCHES] += 1
                smooth = 0
    res[_R_DIST] = y[2]
    res[_R_VEND] = y[3]
    res[_R_TH_END] = y[0]
    res[_R_THD_END] = y[1]


@njit(cache=True)
def series_steady(y0, p, times, F, tol, max_cycles, res, ext, hist, ystart):
    """Cycles of `series_cycle` from y0 (4,) until the cycle-start state repeats (theta,
    theta', X' each to tol (3,), non-dimensional) or max_cycles are run; res holds the last
    cycle, ystart its start state (X = 0), ext and hist as `prescribed_steady` (in
    non-dimensional units). Returns (cycles run, converged)."""
    _start_extremes(ext)
    y = y0.copy()
    mode = np.empty(3)
    _k_init_mode(y, 0.0, p, mode)
    for c in range(1, max_cycles + 1):
        ystart[:] = y
        ystart[2] = 0.0
        series_cycle(y, mode, p, times, F, res)
        _fold(res, ext, hist, c)
        if abs(y[0] - ystart[0]) <= tol[0] and abs(y[1] - ystart[1]) <= tol[1] and abs(y[3] - ystart[3]) <= tol[2]:
            return c, True
    return max_cycles, False


@njit(cache=True)
def series_map(ystar, p, times, F, h, res, J):
    """The cycle map near ystar (4,): res the cycle from ystar (`series_cycle` on the grid
    times, F), J (3, 3) its Jacobian d(theta, theta', X')_end / d(theta, theta', X')_start
    by forward differences of steps h (3,) (non-dimensional)."""
    mode = np.empty(3)
    y = ystar.copy()
    _k_init_mode(y, 0.0, p, mode)
    series_cycle(y, mode, p, times, F, res)
    scratch = np.empty(_NR)
    for j in range(3):
        z = ystar.copy()
        k = j if j < 2 else 3
        z[k] += h[j]
        _k_init_mode(z, 0.0, p, mode)
        series_cycle(z, mode, p, times, F, scratch)
        J[0, j] = (z[0] - y[0]) / h[j]
        J[1, j] = (z[1] - y[1]) / h[j]
        J[2, j] = (z[3] - y[3]) / h[j]


def mechanics(params: Params, design: str) -> np.ndarray:
    """(9,) [M + m, m l, m l^2, m g l, mu, g, k, c, (M + m) g] of a design (SI); mu is
    params.mu (so `params.replace(mu=...)` evaluates on another floor)."""
    p = design_params(params, design)
    Mt = p.M + p.m
    return np.array([Mt, p.m * p.l, p.m * p.l ** 2, p.m * p.g * p.l, p.mu, p.g, p.k, p.c, Mt * p.g])


@dataclass(frozen=True)
class GaitResult:
    """One gait run from rest into its periodic steady state (SI units).

    The settled cycle (the last one run):
        speed_m_per_s: mean speed, distance per cycle / period.
        distance_per_cycle_m, period_s.
        peak_torque_Nm: max |motor torque| (u, or the series joint's torque).
        energy_per_cycle_J: integral |motor torque x motor speed| dt.
        positive_work_J: integral max(motor torque x motor speed, 0) dt.
        cost_of_transport: energy / ((M + m) g distance) [-]; inf if distance <= 0.
        min_normal_force_N: smallest N (< 0: the base would leave the floor).
        max_abs_theta_rad: largest |theta|.
        peak_motor_speed_rad_per_s: max |theta'| (pdc, viscoelastic) or |theta_m'| (series).
        backward_slide_m: distance slid backwards within the cycle (>= 0).
        min_base_velocity_m_per_s: smallest base velocity (< 0: it slid back).
        stick_fraction: share of the cycle the base sticks.
        switches: stick-slip switches in the cycle.
        start_state: the settled start state (theta [rad], theta' [rad/s], x' [m/s]) at the
            settled cycle's start (t = 0 of the gait's curve).
        velocity_multiplier: d x'_{n+1} / d x'_n, the cycle-to-cycle map's derivative for the
            base velocity at the settled cycle [-] (signed; 0 when the base sticks in the cycle).
        dominant_multiplier: the largest |eigenvalue| of the cycle map's Jacobian [-]: of
            the map x' -> x' (= |velocity_multiplier|) for pdc / viscoelastic, of the map
            (theta, theta', x') for series. < 1: the settled cycle attracts.
    The run from rest (t = 0 at rest at the curve's start angle; cycles past the settled
    one repeat it; if the run did not settle, cycles past `cycles` repeat the last one run):
        converged: whether the steady state was reached (start state repeats to the tolerances).
        cycles: cycles from rest to settle (cycle `cycles` is the first whose start state
            repeats at its end), or max_cycles if it did not.
        from_rest_peak_torque_Nm: max |motor torque| over every cycle from rest through the
            settled cycle; from_rest_min_normal_force_N [N], from_rest_max_abs_theta_rad
            [rad], from_rest_peak_motor_speed_rad_per_s [rad/s]: the same for N, |theta| and
            the motor speed.
        from_rest_cycles: K, the cycles of the from-rest figures below.
        from_rest_speed_m_per_s: distance covered in the first K cycles from rest / (K period).
        startup_loss_m: K x distance_per_cycle_m - the distance covered in those K cycles [m].
        cycle_distances_m: (K,) distance of each of the first K cycles from rest [m].
        cycle_peak_torques_Nm: (K,) peak |motor torque| of each of them [N m].
        steps_per_cycle: RK4 steps per cycle the series error control settled on (the grid
            for pdc / viscoelastic).
    """

    speed_m_per_s: float
    distance_per_cycle_m: float
    period_s: float
    peak_torque_Nm: float
    energy_per_cycle_J: float
    positive_work_J: float
    cost_of_transport: float
    min_normal_force_N: float
    max_abs_theta_rad: float
    peak_motor_speed_rad_per_s: float
    backward_slide_m: float
    min_base_velocity_m_per_s: float
    stick_fraction: float
    switches: int
    converged: bool
    cycles: int
    start_state: tuple
    velocity_multiplier: float
    dominant_multiplier: float
    from_rest_peak_torque_Nm: float
    from_rest_min_normal_force_N: float
    from_rest_max_abs_theta_rad: float
    from_rest_peak_motor_speed_rad_per_s: float
    from_rest_cycles: int
    from_rest_speed_m_per_s: float
    startup_loss_m: float
    cycle_distances_m: tuple
    cycle_peak_torques_Nm: tuple
    steps_per_cycle: int

    def as_dict(self) -> dict:
        """Strict-JSON dict: tuples become lists; a non-finite number (an infinite cost of
        transport, the figures of a run that blew up) becomes None."""
        def clean(v):
            if isinstance(v, (list, tuple)):
                return [clean(w) for w in v]
            return None if isinstance(v, float) and not math.isfinite(v) else v
        return {k: clean(v) for k, v in asdict(self).items()}


def _result(res, ext, hist, period, start, cycles, converged, weight, multipliers, from_rest_cycles,
            steps) -> GaitResult:
    """A GaitResult from the SI figures: res (`_NR`,) of the settled cycle, ext (`_NF`,) over
    the run, hist (>= min(cycles, K), 2) of its first cycles."""
    d = float(res[_R_DIST])
    e = float(res[_R_ENERGY])
    k = int(from_rest_cycles)
    ran = min(int(cycles), k)
    dist = [float(v) for v in hist[:ran, 0]] + [d] * (k - ran)
    peaks = [float(v) for v in hist[:ran, 1]] + [float(res[_R_PEAK_U])] * (k - ran)
    covered = math.fsum(dist)
    return GaitResult(
        speed_m_per_s=d / period, distance_per_cycle_m=d, period_s=period, peak_torque_Nm=float(res[_R_PEAK_U]),
        energy_per_cycle_J=e, positive_work_J=float(res[_R_POSWORK]),
        cost_of_transport=e / (weight * d) if d > 0 else math.inf, min_normal_force_N=float(res[_R_MIN_N]),
        max_abs_theta_rad=float(res[_R_MAX_TH]), peak_motor_speed_rad_per_s=float(res[_R_PEAK_SPEED]),
        backward_slide_m=float(res[_R_BACK]), min_base_velocity_m_per_s=float(res[_R_MIN_V]),
        stick_fraction=float(res[_R_STICK]) / period, switches=int(res[_R_SWITCHES]), converged=bool(converged),
        cycles=int(cycles), start_state=tuple(float(v) for v in start),
        velocity_multiplier=float(multipliers[0]), dominant_multiplier=float(multipliers[1]),
        from_rest_peak_torque_Nm=float(ext[_F_PEAK_U]), from_rest_min_normal_force_N=float(ext[_F_MIN_N]),
        from_rest_max_abs_theta_rad=float(ext[_F_MAX_TH]),
        from_rest_peak_motor_speed_rad_per_s=float(ext[_F_PEAK_SPEED]), from_rest_cycles=k,
        from_rest_speed_m_per_s=covered / (k * period), startup_loss_m=k * d - covered,
        cycle_distances_m=tuple(dist), cycle_peak_torques_Nm=tuple(peaks), steps_per_cycle=int(steps))


def _check_cycles(max_cycles, from_rest_cycles):
    for name, v in (("max_cycles", max_cycles), ("from_rest_cycles", from_rest_cycles)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")


def evaluate_table(table: np.ndarray, design: str, params: Params, *, grid: int = DEFAULT_GRID,
                   steps: int = DEFAULT_STEPS, max_cycles: int = MAX_CYCLES,
                   from_rest_cycles: int = FROM_REST_CYCLES) -> GaitResult:
    """`evaluate` on a compiled curve table (`Gait.table`), skipping the Gait object."""
    _check_cycles(max_cycles, from_rest_cycles)
    res = np.empty(_NR)
    ext = np.empty(_NF)
    hist = np.zeros((from_rest_cycles, 2))
    period = float(table[1])
    if design != "series":
        mech = mechanics(params, design)
        n, v0, ok = prescribed_steady(table, mech, grid, VELOCITY_TOL, max_cycles, res, ext, hist)
        th, w, _ = curve_point(table, 0.0)
        sens = float(res[_R_SENS])
        return _result(res, ext, hist, period, (th, w, v0), n, ok, mech[8], (sens, abs(sens)), from_rest_cycles,
                       grid)
    return _series(table, params, steps, max_cycles, from_rest_cycles, res, ext, hist)


def _series(table, params, steps, max_cycles, from_rest_cycles, res, ext, hist) -> GaitResult:
    """The series path of `evaluate_table` (module docstring: error control, multipliers)."""
    nd = params.nondimensional()
    wn, l = nd.omega_n, nd.length_m
    period = float(table[1])
    table_tau = time_scaled(table, wn)
    p = K.schedule_params(nd, table_tau)
    tol = np.array([VELOCITY_TOL, VELOCITY_TOL / wn, VELOCITY_TOL / (l * wn)])
    thm, _, _ = curve_point(table, 0.0)
    y0 = np.array([thm, 0.0, 0.0, 0.0])
    ystart = np.empty(4)
    check = np.empty(_NR)
    J = np.empty((3, 3))
    n = max(int(steps), 2 * math.ceil(table_tau[1] / (2 * SERIES_MAX_DTAU)))
    n += n % 2
    rows = n + n_pieces(table_tau) * (SERIES_MIN_PER_PIECE + 1) + 1
    while True:
        times, F = np.empty(rows), np.empty((rows, 6))
        m = schedule_grid(table_tau, n, SERIES_MIN_PER_PIECE, times, F)
        cycles, ok = series_steady(y0, p, times[:m + 1], F[:m + 1], tol, max_cycles, res, ext, hist, ystart)
        m2 = schedule_grid(table_tau, n // 2, SERIES_MIN_PER_PIECE, times, F)
        series_map(ystart, p, times[:m2 + 1], F[:m2 + 1], _JACOBIAN_STEP, check, J)
        scale = abs(res[_R_DIST]) + SERIES_DISTANCE_FLOOR / l
        if n >= SERIES_MAX_STEPS or (abs(check[_R_DIST] - res[_R_DIST]) <= SERIES_STEP_TOL * scale and
                                     abs(check[_R_PEAK_U] - res[_R_PEAK_U]) <= SERIES_STEP_TOL * res[_R_PEAK_U]):
            break
        n *= 2
        rows += n // 2
    torque, force = nd.torque_Nm, nd.force_N
    for a, i, f in ((res, _R_DIST, l), (res, _R_PEAK_U, torque), (res, _R_ENERGY, torque),
                    (res, _R_POSWORK, torque), (res, _R_MIN_N, force), (res, _R_PEAK_SPEED, wn),
                    (res, _R_BACK, l), (res, _R_MIN_V, l * wn), (res, _R_STICK, 1.0 / wn),
                    (ext, _F_PEAK_U, torque), (ext, _F_MIN_N, force), (ext, _F_PEAK_SPEED, wn)):
        a[i] *= f
    hist[:, 0] *= l
    hist[:, 1] *= torque
    multipliers = (float(J[2, 2]), float(np.max(np.abs(np.linalg.eigvals(J)))) if np.isfinite(J).all() else math.nan)
    return _result(res, ext, hist, period, (ystart[0], ystart[1] * wn, ystart[3] * l * wn), cycles, ok,
                   (params.M + params.m) * params.g, multipliers, from_rest_cycles, m)


def evaluate(gait: Gait, params: Params, **kwargs) -> GaitResult:
    """`gait` at `params`, run from rest into its periodic steady state (module docstring).

    Args:
        gait: the gait (its design picks the model: k = c = 0 for pdc).
        params: the robot's parameters (SI); `params.replace(mu=...)` for another floor.
        grid: points per cycle of the prescribed-theta evaluator.
        steps: RK4 steps per cycle the series evaluator starts from (its error control
            doubles them as needed).
        max_cycles: cycles run at most while waiting for the steady state.
        from_rest_cycles: K, the cycles from rest of the from-rest speed, start-up loss and
            per-cycle figures.
    """
    if not isinstance(gait, Gait):
        raise ValueError(f"gait must be a pd_mujoco.gait.Gait, got {type(gait).__name__}")
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pd_mujoco.Params, got {type(params).__name__}")
    return evaluate_table(gait.table, gait.design, params, **kwargs)
