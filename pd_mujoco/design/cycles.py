"""One gait cycle of a prescribed angle on the compiled kernel, in numba: the cycle with its
stick-slip switches (located by regula falsi), the run from rest, and the settled cycle as
the fixed point of the cycle map v0 -> v_end (Newton on P(v) - v with the map's exact
derivative), reduced to one record row."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..engines.regula_falsi import illinois
from ..targets.curves import TABLE_PERIOD, n_pieces, piece_bounds, piece_point

__all__ = [
    "VELOCITY_TOL",
    "MAX_CYCLES",
    "NMECH",
    "MECH_MTOT",
    "MECH_ML",
    "MECH_ML2",
    "MECH_MGL",
    "MECH_MU",
    "MECH_G",
    "MECH_K",
    "MECH_C",
    "MECH_WEIGHT",
    "MECH_INV_W0",
    "MECH_JR",
    "HIST_DIST",
    "HIST_PEAK_U",
    "FIXED_POINT_TOL",
    "prescribed_cycle",
    "prescribed_run",
]


#: Periodicity tolerance of the cycle-start state [m/s, and rad, rad/s for series].
VELOCITY_TOL = 1e-9


#: Most cycles run while waiting for the steady state.
MAX_CYCLES = 200


#: The fixed point v* of the cycle map is accepted when |P(v*) - v*| <= this [m/s] (plus
#: 1e-8 of |v*|: above the round-off of one cycle, ~1e-9 of v* on fast gaits).
FIXED_POINT_TOL = 1e-12


_NEWTON_ITERS = 40


# The result vector of one cycle (`_R_*` indices).
(
    _R_DIST,
    _R_VEND,
    _R_PEAK_U,
    _R_ENERGY,
    _R_POSWORK,
    _R_MIN_N,
    _R_MAX_TH,
    _R_PEAK_SPEED,
    _R_BACK,
    _R_MIN_V,
    _R_STICK,
    _R_SWITCHES,
    _R_TH_END,
    _R_THD_END,
    _R_SENS,
    _R_STALL,
    _R_SLEW,
) = range(17)


_NR = 17


# The extremes over a whole run from rest (`_F_*` indices): peak |u|, min N, max |theta|,
# peak motor speed, the stall torque the motor's torque-speed line needs, peak |du/dt|.
_F_PEAK_U, _F_MIN_N, _F_MAX_TH, _F_PEAK_SPEED, _F_STALL, _F_SLEW = range(6)


_NF = 6


_MAX_PASSES = 8

# The numba records of this module, by named field (numba folds these module-level ints):
#
#   mech (11,)  `mechanics` (design.gait_eval), SI:
#       MECH_MTOT M + m [kg]     MECH_ML m l [kg m]      MECH_ML2 m l^2 [kg m^2]
#       MECH_MGL m g l [N m]     MECH_MU mu [-]          MECH_G g [m/s^2]
#       MECH_K k [N m/rad]       MECH_C c [N m s/rad]    MECH_WEIGHT (M + m) g [N]
#       MECH_INV_W0 1 / the motor's no-load speed [s/rad] (0: no torque-speed line)
#       MECH_JR the motor's reflected rotor inertia [kg m^2]
#   pt (8,), a point of the curve (`_point`):
#       PT_T t [s]   PT_THETA theta   PT_W theta'   PT_ACC theta''   PT_SIN, PT_COS sin, cos theta
#       PT_D the pendulum's drive on the base D [N]   PT_N the normal force N [N]
#   anc (8,), a slip's anchor (`_anchor`):
#       ANC_T t_a   ANC_V v_a   ANC_X x_a   ANC_COS_W cos(theta_a) theta'_a   ANC_SIN_W sin(theta_a) theta'_a
#       ANC_SIN sin(theta_a)   ANC_COS cos(theta_a)   ANC_S the slip direction s
#   hist (K, 2), per cycle from rest: HIST_DIST its distance, HIST_PEAK_U its peak |u|
#   acc_state (5,), the accumulator of `_record`:
#       ACC_T t of the last point   ACC_POWER its power   ACC_X its x   ACC_STARTED 1 once a point is in
#       ACC_U its motor torque
MECH_MTOT, MECH_ML, MECH_ML2, MECH_MGL, MECH_MU, MECH_G, MECH_K, MECH_C, MECH_WEIGHT, MECH_INV_W0, MECH_JR = range(11)
NMECH = 11
PT_T, PT_THETA, PT_W, PT_ACC, PT_SIN, PT_COS, PT_D, PT_N = range(8)
ANC_T, ANC_V, ANC_X, ANC_COS_W, ANC_SIN_W, ANC_SIN, ANC_COS, ANC_S = range(8)
_NANC = 8
HIST_DIST, HIST_PEAK_U = range(2)
ACC_T, ACC_POWER, ACC_X, ACC_STARTED, ACC_U = range(5)
_NACC = 5

#: Points closer than this [s] are the two sides of one instant (a switch, a piece
#: boundary): the torque's rate is not taken across them (module docstring of gait_eval).
_SAME_INSTANT_S = 1e-9


@njit(cache=True)
def stall_needed(u, w, inv_w0):
    """The stall torque a motor on the line tau_stall (1 - |w| / w0) needs to give |u| at
    speed w (inv_w0 = 1 / w0; inf at or beyond the no-load speed)."""
    free = 1.0 - abs(w) * inv_w0
    return abs(u) / free if free > 0.0 else np.inf


@njit(cache=True)
def _point(table, j, s_loc, mech):
    """(t, theta, theta', theta'', sin, cos, D, N) at local time s_loc of piece j."""
    th, w, acc = piece_point(table, j, s_loc)
    sn, cs = math.sin(th), math.cos(th)
    ml = mech[MECH_ML]
    d = ml * (cs * acc - sn * w * w)
    n = mech[MECH_MTOT] * mech[MECH_G] - ml * (sn * acc + cs * w * w)
    return piece_bounds(table, j)[0] + s_loc, th, w, acc, sn, cs, d, n


@njit(cache=True)
def _slip_state(pt, mech, anc):
    """(v, x) at the point pt in a slip anchored at anc =
    (t_a, v_a, x_a, cos(theta_a) theta'_a, sin(theta_a) theta'_a, sin(theta_a), cos(theta_a), s)."""
    Mt, ml, mu, g = mech[MECH_MTOT], mech[MECH_ML], mech[MECH_MU], mech[MECH_G]
    t, w, sn, cs = pt[PT_T], pt[PT_W], pt[PT_SIN], pt[PT_COS]
    dt = t - anc[ANC_T]
    s = anc[ANC_S]
    v = anc[ANC_V] + (ml * (cs * w - anc[ANC_COS_W]) - mu * s * (Mt * g * dt - ml * (sn * w - anc[ANC_SIN_W]))) / Mt
    x = (
        anc[ANC_X]
        + anc[ANC_V] * dt
        + (
            ml * (sn - anc[ANC_SIN] - anc[ANC_COS_W] * dt)
            - mu * s * (0.5 * Mt * g * dt * dt + ml * (cs - anc[ANC_COS]) + ml * anc[ANC_SIN_W] * dt)
        )
        / Mt
    )
    return v, x


@njit(cache=True)
def _anchor(pt, v, x, s, anc):
    anc[ANC_T] = pt[PT_T]
    anc[ANC_V] = v
    anc[ANC_X] = x
    anc[ANC_COS_W] = pt[PT_COS] * pt[PT_W]
    anc[ANC_SIN_W] = pt[PT_SIN] * pt[PT_W]
    anc[ANC_SIN] = pt[PT_SIN]
    anc[ANC_COS] = pt[PT_COS]
    anc[ANC_S] = s


@njit(cache=True)
def _g(pt, mech, stuck, anc):
    """Positive while the mode holds: s v in slip, mu N - |D| in stick."""
    if stuck:
        return mech[MECH_MU] * pt[PT_N] - abs(pt[PT_D])
    return anc[ANC_S] * _slip_state(pt, mech, anc)[0]


@njit(cache=True)
def _at_rest(pt, mech):
    """(stuck, s) of a base at rest: stick if |D| <= mu N, else slip along D."""
    if mech[MECH_MU] > 0.0 and abs(pt[PT_D]) <= mech[MECH_MU] * pt[PT_N]:
        return True, 0.0
    return False, 1.0 if pt[PT_D] >= 0.0 else -1.0


@njit(cache=True)
def _switch(pt, mech, stuck, v, x, anc):
    """Leave the current mode at pt: a stick breaks away along D; a slip stops and the base,
    at rest, sticks or slips on along D. Re-anchors anc; returns (stuck, s, v)."""
    if stuck:
        stuck, s = False, 1.0 if pt[PT_D] >= 0.0 else -1.0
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
    before = pt[PT_D] - mech[MECH_MU] * s_old * pt[PT_N]
    return (pt[PT_D] - mech[MECH_MU] * s * pt[PT_N]) / before if before != 0.0 else 0.0


@njit(cache=True)
def _record(pt, mech, stuck, s, v, x, acc_state, res):
    """Account one point (in the given mode) into res; acc_state = [t, power, x, started]."""
    t, th, w, acc, sn, cs, d, n = pt
    Mt, ml, ml2, mgl = mech[MECH_MTOT], mech[MECH_ML], mech[MECH_ML2], mech[MECH_MGL]
    mu, k, c = mech[MECH_MU], mech[MECH_K], mech[MECH_C]
    xdd = 0.0 if stuck else (d - mu * s * n) / Mt
    # the motor's torque: the pendulum's (Eq. 3 solved for u) and its rotor's, J_r theta''
    u = ml2 * acc - ml * cs * xdd - mgl * sn + k * th + c * w + mech[MECH_JR] * acc
    power = u * w
    if acc_state[ACC_STARTED] != 0.0:
        dt = t - acc_state[ACC_T]
        res[_R_ENERGY] += 0.5 * dt * (abs(power) + abs(acc_state[ACC_POWER]))
        res[_R_POSWORK] += 0.5 * dt * (max(power, 0.0) + max(acc_state[ACC_POWER], 0.0))
        dx = x - acc_state[ACC_X]
        if dx < 0.0:
            res[_R_BACK] -= dx
        if stuck:
            res[_R_STICK] += dt
        if dt > _SAME_INSTANT_S:
            res[_R_SLEW] = max(res[_R_SLEW], abs(u - acc_state[ACC_U]) / dt)
    acc_state[ACC_T] = t
    acc_state[ACC_POWER] = power
    acc_state[ACC_X] = x
    acc_state[ACC_STARTED] = 1.0
    acc_state[ACC_U] = u
    res[_R_STALL] = max(res[_R_STALL], stall_needed(u, w, mech[MECH_INV_W0]))
    res[_R_PEAK_U] = max(res[_R_PEAK_U], abs(u))
    res[_R_MIN_N] = min(res[_R_MIN_N], n)
    res[_R_MAX_TH] = max(res[_R_MAX_TH], abs(th))
    res[_R_PEAK_SPEED] = max(res[_R_PEAK_SPEED], abs(w))
    res[_R_MIN_V] = min(res[_R_MIN_V], v)


@njit(cache=True)
def _g_at(ctx, a):
    """`_g` at local time a of piece j: ctx = (table, j, mech, stuck, anc)."""
    table, j, mech, stuck, anc = ctx
    return _g(_point(table, j, a, mech), mech, stuck, anc)


@njit(cache=True)
def _root(table, j, lo, glo, hi, ghi, mech, stuck, anc):
    """The point of the first g < 0 in (lo, hi] (local times of piece j), by Illinois regula
    falsi (`engines.regula_falsi.illinois`): the point where |g| < 1e-15 ended the search
    (either side), else the bracket's g < 0 end."""
    _, hi, a, hit = illinois(_g_at, (table, j, mech, stuck, anc), lo, glo, hi, ghi, 100, 1e-13, 1e-15, True)
    return _point(table, j, a if hit else hi, mech)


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
    period = table[TABLE_PERIOD]
    anc = np.zeros(_NANC)
    acc_state = np.zeros(_NACC)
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
                gcur = (mech[MECH_MU] * pt[PT_N] - abs(pt[PT_D])) if stuck else s * v
                if gcur < 0.0 and mech[MECH_MU] > 0.0:  # already violated here (an acceleration jump at a piece start)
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
                if ghi >= 0.0 or mech[MECH_MU] == 0.0:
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
                cur, pt = pe[PT_T] - b0, pe
            _record(pt, mech, stuck, s, v, x, acc_state, res)
    res[_R_DIST] = x
    res[_R_VEND] = v
    res[_R_TH_END] = pt[PT_THETA]
    res[_R_THD_END] = pt[PT_W]
    res[_R_SENS] = sens


@njit(cache=True)
def _fold(res, ext, hist, c):
    """Fold cycle c's (1-based) figures res into the run's extremes ext (`_NF`,) and, while
    c <= len(hist), its distance and peak |u| into hist[c - 1]."""
    ext[_F_PEAK_U] = max(ext[_F_PEAK_U], res[_R_PEAK_U])
    ext[_F_MIN_N] = min(ext[_F_MIN_N], res[_R_MIN_N])
    ext[_F_MAX_TH] = max(ext[_F_MAX_TH], res[_R_MAX_TH])
    ext[_F_PEAK_SPEED] = max(ext[_F_PEAK_SPEED], res[_R_PEAK_SPEED])
    ext[_F_STALL] = max(ext[_F_STALL], res[_R_STALL])
    ext[_F_SLEW] = max(ext[_F_SLEW], res[_R_SLEW])
    if c <= hist.shape[0]:
        hist[c - 1, HIST_DIST] = res[_R_DIST]
        hist[c - 1, HIST_PEAK_U] = res[_R_PEAK_U]


@njit(cache=True)
def _start_extremes(ext):
    ext[:] = 0.0
    ext[_F_MIN_N] = np.inf


@njit(cache=True)
def _fixed_point(table, mech, grid, v, loose, res):
    """Newton on P(v) - v = 0 from v, with the cycle map's exact derivative
    (`prescribed_cycle`'s sens; a plain iteration step where Newton would not reduce the
    residual), to |P(v*) - v*| <= FIXED_POINT_TOL + 1e-8 |v*|. The map has a kink where a
    stick-slip switch appears or vanishes, so if that is never reached, the v of the
    smallest residual is taken when that residual is within `loose` [m/s]. res
    holds the cycle from the returned v. Returns (v, found)."""
    prescribed_cycle(table, mech, grid, v, res)
    best_v, best_r = v, abs(res[_R_VEND] - v)
    for _ in range(_NEWTON_ITERS):
        r = res[_R_VEND] - v
        if abs(r) < best_r:
            best_v, best_r = v, abs(r)
        if abs(r) <= FIXED_POINT_TOL + 1e-8 * abs(v):
            return v, True
        slope = res[_R_SENS] - 1.0
        if slope < -1e-3:
            v_try = v - r / slope
            prescribed_cycle(table, mech, grid, v_try, res)
            if abs(res[_R_VEND] - v_try) < abs(r):
                v = v_try  # res is the cycle from v
                continue
        v = v + r  # the map's own step
        prescribed_cycle(table, mech, grid, v, res)
    prescribed_cycle(table, mech, grid, best_v, res)
    return best_v, best_r <= loose


@njit(cache=True)
def prescribed_run(table, mech, grid, tol, floor, min_cycles, max_cycles, res, ext, hist, starts):
    """The settled cycle of the prescribed curve `table` and the run from rest into it.

    The settled cycle is the fixed point v* of the cycle map (`_fixed_point`, from rest, and
    if that fails from the approach's last start velocity; accepted within tol [m/s] where
    a kink of the map stops Newton).
    The run from rest (start velocity 0) then goes on until its start velocity is within
    floor x |v*| + tol [m/s] of v* and min_cycles are run (the from-rest figures' cycles are
    all computed), or max_cycles are run; should it settle (steps below tol) elsewhere, v*
    is sought again from there. res holds the cycle from v* (the settled
    cycle), ext (`_NF`,) the extremes over every cycle run and the settled cycle (the cycles
    not run lie between the last one run and the settled one), hist (K, 2) the distance [m]
    and peak |u| [N m] of the first K cycles, starts (max_cycles + 1,) the start velocity of
    each cycle run (starts[0] = 0). Returns (cycles run, v*, whether the fixed point was
    found)."""
    _start_extremes(ext)
    v_star, found = _fixed_point(table, mech, grid, 0.0, tol, res)
    v0 = 0.0
    starts[0] = 0.0
    n = 0
    for n in range(1, max_cycles + 1):
        prescribed_cycle(table, mech, grid, v0, res)
        _fold(res, ext, hist, n)
        v1 = res[_R_VEND]
        starts[n] = v1
        if abs(v1 - v_star) <= floor * abs(v_star) + tol:
            if n >= min_cycles or abs(v1 - v0) <= tol:  # the rest repeats the settled cycle
                break
        elif abs(v1 - v0) <= tol:  # settled, but not at v*: another fixed point
            v_star, found = _fixed_point(table, mech, grid, v1, tol, res)
            break
        v0 = v1
    if not found:  # Newton from rest did not converge: again, from where the approach got to
        v_star, found = _fixed_point(table, mech, grid, starts[n], tol, res)
    prescribed_cycle(table, mech, grid, v_star, res)
    _fold(res, ext, hist, max_cycles + 1)
    return n, v_star, found
