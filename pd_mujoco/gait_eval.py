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
from .analysis.kernel import accel as _k_accel, init_mode as _k_init_mode, step as _k_step
from .gait import Gait, curve_point, design_params, n_pieces, piece_bounds, piece_point, time_scaled
from .params import Params

__all__ = ["GaitResult", "evaluate", "evaluate_table", "DEFAULT_GRID", "DEFAULT_STEPS", "VELOCITY_TOL",
           "MAX_CYCLES", "mechanics"]

#: Grid points per cycle of the prescribed-theta evaluator (switches are located between them).
DEFAULT_GRID = 512
#: RK4 steps per cycle of the series evaluator.
DEFAULT_STEPS = 1024
#: Periodicity tolerance of the cycle-start state [m/s, and rad, rad/s for series].
VELOCITY_TOL = 1e-9
#: Most cycles run while waiting for the steady state.
MAX_CYCLES = 200

# The result vector of one cycle (`_R_*` indices).
(_R_DIST, _R_VEND, _R_PEAK_U, _R_ENERGY, _R_POSWORK, _R_MIN_N, _R_MAX_TH, _R_PEAK_SPEED, _R_BACK, _R_MIN_V,
 _R_STICK, _R_SWITCHES, _R_TH_END, _R_THD_END) = range(14)
_NR = 14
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
    switches, theta and theta' at the end."""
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
                    stuck, s, v = _switch(pt, mech, stuck, v, x, anc)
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
                        stuck, s = True, 0.0
                        _anchor(pt, 0.0, x, s, anc)
                        continue
                pe = _root(table, j, lo, glo, hi, ghi, mech, stuck, anc)
                if not stuck:
                    v, x = _slip_state(pe, mech, anc)
                _record(pe, mech, stuck, s, v, x, acc_state, res)  # the limit from before
                stuck, s, v = _switch(pe, mech, stuck, v, x, anc)
                _record(pe, mech, stuck, s, v, x, acc_state, res)  # and from after
                res[_R_SWITCHES] += 1
                cur, pt = pe[0] - b0, pe
            _record(pt, mech, stuck, s, v, x, acc_state, res)
    res[_R_DIST] = x
    res[_R_VEND] = v
    res[_R_TH_END] = pt[1]
    res[_R_THD_END] = pt[2]


@njit(cache=True)
def prescribed_steady(table, mech, grid, tol, max_cycles, res):
    """Cycles from rest until the start velocity repeats to tol [m/s]; res holds the last
    cycle. Returns (cycles run, start velocity of the last cycle, converged)."""
    v0 = 0.0
    for n in range(1, max_cycles + 1):
        prescribed_cycle(table, mech, grid, v0, res)
        if abs(res[_R_VEND] - v0) <= tol:
            return n, v0, True
        v0 = res[_R_VEND]
    return max_cycles, v0, False


@njit(cache=True)
def series_steady(y0, p, steps, tol_th, tol_thd, tol_xd, max_cycles, res, ystart):
    """Periodic steady state of the Eq. 7 system driven by the motor-angle schedule in p
    (`kernel.schedule_params`): cycles of `steps` RK4 steps from y0 until the cycle-start
    state repeats (theta to tol_th, theta' to tol_thd, X' to tol_xd, non-dimensional);
    res (`_NR`,) holds the last cycle in non-dimensional units (torque in m g l, energy in
    m g l, speed in 1/tau, velocity in l/tau, time in tau) and ystart its start state.
    Returns (cycles run, converged)."""
    period = p[NPAR + 1]
    dt = period / steps
    rho, nu = p[PAR_RHO], p[PAR_NU]
    table = p[NPAR:]
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(3)
    _k_init_mode(y, 0.0, p, mode)
    for n in range(1, max_cycles + 1):
        ystart[:] = y
        res[:] = 0.0
        res[_R_MIN_N] = np.inf
        res[_R_MIN_V] = np.inf
        x_start = y[2]
        prev_p = 0.0
        prev_x = y[2]
        for i in range(steps + 1):
            t = i * dt
            thm, thmd, _ = curve_point(table, t)
            torque = rho * (thm - y[0]) + nu * (thmd - y[1])
            power = torque * thmd
            if i > 0:
                res[_R_ENERGY] += 0.5 * dt * (abs(power) + abs(prev_p))
                res[_R_POSWORK] += 0.5 * dt * (max(power, 0.0) + max(prev_p, 0.0))
                if y[2] < prev_x:
                    res[_R_BACK] += prev_x - y[2]
                if mode[0] != 0.0:
                    res[_R_STICK] += dt
            prev_p = power
            prev_x = y[2]
            res[_R_PEAK_U] = max(res[_R_PEAK_U], abs(torque))
            res[_R_MAX_TH] = max(res[_R_MAX_TH], abs(y[0]))
            res[_R_PEAK_SPEED] = max(res[_R_PEAK_SPEED], abs(thmd))
            res[_R_MIN_V] = min(res[_R_MIN_V], y[3])
            _, _, nn, _ = _k_accel(y[0], y[1], t, mode[0] != 0.0, mode[1], p)
            res[_R_MIN_N] = min(res[_R_MIN_N], nn)
            if i < steps:
                was = mode[0]
                _k_step(y, t, dt, mode, p, tmp)
                if mode[0] != was:
                    res[_R_SWITCHES] += 1
        res[_R_DIST] = y[2] - x_start
        res[_R_VEND] = y[3]
        res[_R_TH_END] = y[0]
        res[_R_THD_END] = y[1]
        y[2] = 0.0
        if abs(y[0] - ystart[0]) <= tol_th and abs(y[1] - ystart[1]) <= tol_thd and abs(y[3] - ystart[3]) <= tol_xd:
            ystart[2] = 0.0
            return n, True
    ystart[2] = 0.0
    return max_cycles, False


def mechanics(params: Params, design: str) -> np.ndarray:
    """(9,) [M + m, m l, m l^2, m g l, mu, g, k, c, (M + m) g] of a design (SI)."""
    p = design_params(params, design)
    Mt = p.M + p.m
    return np.array([Mt, p.m * p.l, p.m * p.l ** 2, p.m * p.g * p.l, p.mu, p.g, p.k, p.c, Mt * p.g])


@dataclass(frozen=True)
class GaitResult:
    """The periodic steady state of one gait (SI units; one cycle).

    Attributes:
        speed_m_per_s: mean speed, distance per cycle / period.
        distance_per_cycle_m: distance per cycle [m].
        period_s: the gait's period [s].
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
        converged: whether the steady state was reached (start state repeats).
        cycles: cycles run to reach it.
        start_state: (theta [rad], theta' [rad/s], x' [m/s]) at the steady cycle's start.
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

    def as_dict(self) -> dict:
        """JSON-able dict (an infinite cost of transport becomes None)."""
        d = asdict(self)
        d["start_state"] = list(self.start_state)
        if not math.isfinite(d["cost_of_transport"]):
            d["cost_of_transport"] = None
        return d


def _result(res, period, start, cycles, converged, weight) -> GaitResult:
    d = float(res[_R_DIST])
    e = float(res[_R_ENERGY])
    return GaitResult(
        speed_m_per_s=d / period, distance_per_cycle_m=d, period_s=period, peak_torque_Nm=float(res[_R_PEAK_U]),
        energy_per_cycle_J=e, positive_work_J=float(res[_R_POSWORK]),
        cost_of_transport=e / (weight * d) if d > 0 else math.inf, min_normal_force_N=float(res[_R_MIN_N]),
        max_abs_theta_rad=float(res[_R_MAX_TH]), peak_motor_speed_rad_per_s=float(res[_R_PEAK_SPEED]),
        backward_slide_m=float(res[_R_BACK]), min_base_velocity_m_per_s=float(res[_R_MIN_V]),
        stick_fraction=float(res[_R_STICK]) / period, switches=int(res[_R_SWITCHES]), converged=bool(converged),
        cycles=int(cycles), start_state=tuple(float(v) for v in start))


def evaluate_table(table: np.ndarray, design: str, params: Params, *, grid: int = DEFAULT_GRID,
                   steps: int = DEFAULT_STEPS, max_cycles: int = MAX_CYCLES) -> GaitResult:
    """`evaluate` on a compiled curve table (`Gait.table`), skipping the Gait object."""
    res = np.empty(_NR)
    period = float(table[1])
    if design != "series":
        mech = mechanics(params, design)
        n, v0, ok = prescribed_steady(table, mech, grid, VELOCITY_TOL, max_cycles, res)
        th, w, _ = curve_point(table, 0.0)
        return _result(res, period, (th, w, v0), n, ok, mech[8])
    nd = params.nondimensional()
    wn, l = nd.omega_n, nd.length_m
    p = K.schedule_params(nd, time_scaled(table, wn))
    thm, thmd, _ = curve_point(table, 0.0)
    y0 = np.array([thm, 0.0, 0.0, 0.0])
    ystart = np.empty(4)
    n, ok = series_steady(y0, p, steps, VELOCITY_TOL, VELOCITY_TOL / wn, VELOCITY_TOL / (l * wn), max_cycles,
                          res, ystart)
    torque, force = nd.torque_Nm, nd.force_N
    res[_R_DIST] *= l
    res[_R_PEAK_U] *= torque
    res[_R_ENERGY] *= torque
    res[_R_POSWORK] *= torque
    res[_R_MIN_N] *= force
    res[_R_PEAK_SPEED] *= wn
    res[_R_BACK] *= l
    res[_R_MIN_V] *= l * wn
    res[_R_STICK] /= wn
    return _result(res, period, (ystart[0], ystart[1] * wn, ystart[3] * l * wn), n, ok,
                   (params.M + params.m) * params.g)


def evaluate(gait: Gait, params: Params, **kwargs) -> GaitResult:
    """The periodic steady state of `gait` at `params` (module docstring).

    Args:
        gait: the gait (its design picks the model: k = c = 0 for pdc).
        params: the robot's parameters (SI).
        grid: points per cycle of the prescribed-theta evaluator.
        steps: RK4 steps per cycle of the series evaluator.
        max_cycles: cycles run at most while waiting for the steady state.
    """
    if not isinstance(gait, Gait):
        raise ValueError(f"gait must be a pd_mujoco.gait.Gait, got {type(gait).__name__}")
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pd_mujoco.Params, got {type(params).__name__}")
    return evaluate_table(gait.table, gait.design, params, **kwargs)
