"""Compiled (numba) batch kernel of the reference model (SPEC equations, Eq. 7 form).

Non-dimensional state y = (theta [rad], theta' [1/tau], X = x / l, X' [1/tau]) with
tau = omega_n t. Per batch member the parameters are
`(lambda_, rho, nu, mu, h, omega, torque_mode, paper_normal)` (see `PAR_*`).

Equations (Eq. 7, SPEC "Equations of motion" divided by m g l and m g):

    theta'' - cos(theta) X'' - sin(theta) + T = u,    T = rho (theta - theta_m) + nu (theta' - theta_m')
    (lambda + 1) X'' - cos(theta) theta'' + sin(theta) theta'^2 = f

with Coulomb friction f: slipping (sign s = sgn X'), f = -mu n s; sticking (X' = 0),
f = -D, D = cos(theta) theta'' - sin(theta) theta'^2, held while |D| <= mu n. The
normal force n = N / (m g) is (lambda + 1) - sin(theta) theta'' - cos(theta) theta'^2
("newtonian"), minus sin(theta) T for the "paper" variant.

The forcing column `PAR_TORQUE` picks the excitation: 0 (`FORCING_MOTOR_ANGLE`) the motor
angle theta_m = -h cos(omega tau) through the joint (Eq. 7's reading), 1 (`FORCING_TORQUE`)
the torque u = -h cos(omega tau) (Eq. 3's), 2 (`FORCING_SCHEDULE`) a gait's motor-angle
schedule theta_m(tau), u = 0, read from the parameter row past its `NPAR` columns (a
`pd_mujoco.gait` curve table in units of tau, `schedule_params`). The series-elastic gait
evaluator (`pd_mujoco.gait_eval`) drives `step` that way.

Integration: classical RK4 at a fixed step dtau = (2 pi / omega) / steps_per_period (so
every excitation period is a whole number of steps and the section falls on a step), with
the stick-slip switches located inside the step: each step is taken in the current mode;
if the mode's event function changes sign over it (s X' for slip, mu n - |D| for stick)
the switching instant is found by Illinois regula falsi on the RK4 sub-step fraction, the
switch is applied there (X' := 0 and a stick test, or breakaway in the direction of D),
and the rest of the step is integrated in the new mode. So the switches are resolved to
~1e-10 of a step, not to a whole step. A slip that starts from rest has g = 0 where it
starts; its bracket starts where s X' > 0 (`_step`), so a reversal within the same step is
caught too.

A restatement of `pd_mujoco.reference`'s equations (compiled, for sweeps of thousands of
runs): held to the exact reference across stick-slip by
tests/test_analysis_core.py::test_kernel_matches_exact_reference_across_stick_slip and
to MuJoCo by tests/test_analysis_engines.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from ..gait import curve_point

__all__ = ["PAR_LAMBDA", "PAR_RHO", "PAR_NU", "PAR_MU", "PAR_H", "PAR_OMEGA", "PAR_TORQUE", "PAR_PAPER",
           "NPAR", "run_batch", "run_blocks", "simulate_history", "set_threads", "FORCING_MOTOR_ANGLE",
           "FORCING_TORQUE", "FORCING_SCHEDULE", "schedule_params", "accel", "accel_forced", "step", "step_forced",
           "init_mode"]

PAR_LAMBDA, PAR_RHO, PAR_NU, PAR_MU, PAR_H, PAR_OMEGA, PAR_TORQUE, PAR_PAPER = range(8)
NPAR = 8
FORCING_MOTOR_ANGLE, FORCING_TORQUE, FORCING_SCHEDULE = 0.0, 1.0, 2.0
_MAX_EVENTS = 6


@njit(cache=True)
def _forcing(tau, p):
    """(u, theta_m, theta_m') of the row's excitation at tau (`PAR_TORQUE`)."""
    forcing = p[PAR_TORQUE]
    if forcing == FORCING_SCHEDULE:
        thm, thmd, _ = curve_point(p[NPAR:], tau)
        return 0.0, thm, thmd
    h = p[PAR_H]
    om = p[PAR_OMEGA]
    if forcing == FORCING_TORQUE:
        return -h * math.cos(om * tau), 0.0, 0.0
    return 0.0, -h * math.cos(om * tau), h * om * math.sin(om * tau)


@njit(cache=True)
def _accel_forced(th, thd, u, thm, thmd, stuck, s, p):
    """(theta'', X'', n, D) at one state under the inputs (u, theta_m, theta_m'), in mode
    `stuck` (slip sign `s` otherwise)."""
    lam1 = p[PAR_LAMBDA] + 1.0
    mu = p[PAR_MU]
    T = p[PAR_RHO] * (th - thm) + p[PAR_NU] * (thd - thmd)
    sn = math.sin(th)
    cs = math.cos(th)
    q = sn - T + u
    extra = sn * T if p[PAR_PAPER] != 0.0 else 0.0
    if stuck:
        thdd = q
        xdd = 0.0
        d = cs * q - sn * thd * thd
    else:
        a = cs + mu * s * sn
        b = -sn * thd * thd + mu * s * cs * thd * thd - mu * s * lam1 + mu * s * extra
        xdd = (a * q + b) / (lam1 - a * cs)
        thdd = q + cs * xdd
        d = cs * thdd - sn * thd * thd
    n = lam1 - sn * thdd - cs * thd * thd - extra
    return thdd, xdd, n, d


@njit(cache=True)
def _accel(th, thd, tau, stuck, s, p):
    """(theta'', X'', n, D) at one state in mode `stuck` (slip sign `s` otherwise)."""
    u, thm, thmd = _forcing(tau, p)
    return _accel_forced(th, thd, u, thm, thmd, stuck, s, p)


@njit(cache=True)
def _rk4_forced(y, dt, stuck, s, p, f, out):
    """One RK4 step of dt from y into out under the inputs f: three (u, theta_m, theta_m')
    triples, at the step's start, middle and end."""
    f0 = f[0]
    a1, b1, _, _ = _accel_forced(y[0], y[1], f0[0], f0[1], f0[2], stuck, s, p)
    _rk4_forced_from(y, dt, stuck, s, p, f, a1, b1, out)


@njit(cache=True)
def _rk4_forced_from(y, dt, stuck, s, p, f, a1, b1, out):
    """`_rk4_forced` given the accelerations (theta'', X'') at y (its first stage)."""
    th, thd, x, xd = y[0], y[1], y[2], y[3]
    _, fm, f1 = f
    k1 = (thd, a1, xd, b1)
    a2, b2, _, _ = _accel_forced(th + 0.5 * dt * k1[0], thd + 0.5 * dt * k1[1], fm[0], fm[1], fm[2], stuck, s, p)
    k2 = (thd + 0.5 * dt * k1[1], a2, xd + 0.5 * dt * k1[3], b2)
    a3, b3, _, _ = _accel_forced(th + 0.5 * dt * k2[0], thd + 0.5 * dt * k2[1], fm[0], fm[1], fm[2], stuck, s, p)
    k3 = (thd + 0.5 * dt * k2[1], a3, xd + 0.5 * dt * k2[3], b3)
    a4, b4, _, _ = _accel_forced(th + dt * k3[0], thd + dt * k3[1], f1[0], f1[1], f1[2], stuck, s, p)
    k4 = (thd + dt * k3[1], a4, xd + dt * k3[3], b4)
    out[0] = th + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    out[1] = thd + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    out[2] = x + dt / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
    out[3] = 0.0 if stuck else xd + dt / 6.0 * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])


@njit(cache=True)
def _rk4(y, tau, dt, stuck, s, p, out):
    _rk4_forced(y, dt, stuck, s, p, (_forcing(tau, p), _forcing(tau + 0.5 * dt, p), _forcing(tau + dt, p)), out)


@njit(cache=True)
def _event_forced(y, f, stuck, s, p):
    """Positive while the mode holds: s X' when slipping, mu n - |D| when sticking (under
    the inputs f = (u, theta_m, theta_m'))."""
    if stuck:
        _, _, n, d = _accel_forced(y[0], y[1], f[0], f[1], f[2], True, 0.0, p)
        return p[PAR_MU] * n - abs(d)
    return s * y[3]


@njit(cache=True)
def _event(y, tau, stuck, s, p):
    """`_event_forced` under the row's excitation at tau."""
    return _event_forced(y, _forcing(tau, p), stuck, s, p)


@njit(cache=True)
def _decide(y, tau, p):
    """Mode at a state with X' = 0: (stuck, s); breakaway goes in the direction of D."""
    _, _, n, d = _accel(y[0], y[1], tau, True, 0.0, p)
    if abs(d) <= p[PAR_MU] * n:
        return True, 0.0
    return False, 1.0 if d > 0 else -1.0


@njit(cache=True)
def _accept(y, tmp):
    for i in range(4):
        y[i] = tmp[i]


@njit(cache=True)
def _step(y, tau, dt, mode, p, tmp):
    """Advance y (in place) by dt from tau, resolving stick-slip switches inside the step.

    mode = [stuck (0/1), s, min n seen]; updated in place. Each pass integrates what is
    left of the step in the current mode and, if the mode's event function g (`_event`)
    goes from >= 0 to < 0, moves to the switching instant and changes mode there:
    - a mode that is already violated where the pass starts (a stick with |D| > mu n, a
      slip against its own direction) is switched at once;
    - a slip that starts from rest (g = s X' = 0) is bracketed from a point where s X' > 0,
      found by halving the pass, so a reversal inside the pass is not missed (missing it
      would leave friction pushing the base along: a runaway);
    - a slip from rest that reverses at once (only at |D| = mu n, to rounding) sticks for
      the rest of the step.
    After `_MAX_EVENTS` switches the rest of the step is integrated in the current mode.
    """
    rest = dt
    t0 = tau
    mu = p[PAR_MU]
    for it in range(_MAX_EVENTS + 1):
        stuck = mode[0] != 0.0
        s = mode[1]
        if mu == 0.0 or it == _MAX_EVENTS:
            _rk4(y, t0, rest, stuck, s, p, tmp)
            _accept(y, tmp)
            break
        g0 = _event(y, t0, stuck, s, p)
        if g0 < 0.0:
            if stuck:  # the drive already exceeds mu n: break away now
                _, _, _, d = _accel(y[0], y[1], t0, True, 0.0, p)
                mode[0] = 0.0
                mode[1] = 1.0 if d > 0 else -1.0
            else:  # slipping against its own direction: stop and decide
                y[3] = 0.0
                st, sg = _decide(y, t0, p)
                mode[0] = 1.0 if st else 0.0
                mode[1] = sg
            continue
        _rk4(y, t0, rest, stuck, s, p, tmp)
        g1 = _event(tmp, t0 + rest, stuck, s, p)
        if not g1 < 0.0:
            _accept(y, tmp)
            break
        lo, glo, hi, ghi = 0.0, g0, 1.0, g1
        if not stuck and g0 == 0.0:  # slip from rest: find where s X' > 0 first
            a = 1.0
            for _ in range(40):
                a *= 0.5
                _rk4(y, t0, a * rest, stuck, s, p, tmp)
                ga = _event(tmp, t0 + a * rest, stuck, s, p)
                if ga > 0.0:
                    lo, glo = a, ga
                    break
                hi, ghi = a, ga
            if glo == 0.0:  # it reverses at once: stick for the rest of the step
                y[3] = 0.0
                mode[0] = 1.0
                mode[1] = 0.0
                _rk4(y, t0, rest, True, 0.0, p, tmp)
                _accept(y, tmp)
                break
        side = 0
        for _ in range(60):
            a = (lo * ghi - hi * glo) / (ghi - glo)
            _rk4(y, t0, a * rest, stuck, s, p, tmp)
            ga = _event(tmp, t0 + a * rest, stuck, s, p)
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
            if abs(ga) < 1e-14:  # converged on a (either side): switch there
                hi = a
                break
            if hi - lo < 1e-12:
                break
        _rk4(y, t0, hi * rest, stuck, s, p, tmp)
        _accept(y, tmp)
        t0 += hi * rest
        rest -= hi * rest
        if stuck:
            mode[0] = 0.0
            _, _, _, d = _accel(y[0], y[1], t0, True, 0.0, p)
            mode[1] = 1.0 if d > 0 else -1.0
        else:
            y[3] = 0.0
            st, sg = _decide(y, t0, p)
            mode[0] = 1.0 if st else 0.0
            mode[1] = sg
        if rest <= 1e-12 * dt:
            break
    _, _, n, _ = _accel(y[0], y[1], tau + dt, mode[0] != 0.0, mode[1], p)
    if n < mode[2]:
        mode[2] = n


@njit(cache=True)
def _step_forced(y, tau, dt, mode, p, tmp, f, a0):
    """`_step` with the inputs at tau, tau + dt / 2 and tau + dt given (f: three (u,
    theta_m, theta_m') triples, e.g. a schedule sampled once for many cycles) and the
    accelerations at y in the current mode (a0 = (theta'', X'', n, D) under f[0], as
    `_accel_forced` gives them): a step that keeps its mode throughout is the same RK4 step
    as `_step`'s, taken without computing the inputs; one that starts at or crosses a switch
    is left to `_step`. mode[2] (the smallest n) is updated only then."""
    stuck = mode[0] != 0.0
    s = mode[1]
    check = p[PAR_MU] != 0.0
    if check and not ((p[PAR_MU] * a0[2] - abs(a0[3])) if stuck else s * y[3]) > 0.0:
        _step(y, tau, dt, mode, p, tmp)
        return
    _rk4_forced_from(y, dt, stuck, s, p, f, a0[0], a0[1], tmp)
    if check and _event_forced(tmp, f[2], stuck, s, p) < 0.0:
        _step(y, tau, dt, mode, p, tmp)
        return
    _accept(y, tmp)


@njit(cache=True)
def _set_mode(y, tau, p, mode):
    """Mode from the state: at rest, decided by the stick condition; else slip along X'."""
    if y[3] == 0.0:
        st, sg = _decide(y, tau, p)
        mode[0] = 1.0 if st else 0.0
        mode[1] = sg
    else:
        mode[0] = 0.0
        mode[1] = 1.0 if y[3] > 0 else -1.0


@njit(cache=True)
def _init_mode(y, tau, p, mode):
    _set_mode(y, tau, p, mode)
    mode[2] = np.inf


@njit(cache=True)
def _fix_twin_mode(y, tau, p, mode):
    """After a Benettin rescale: make the twin's mode agree with its new X'."""
    if mode[0] == 0.0 and mode[1] * y[3] <= 0.0:
        y[3] = 0.0  # a slip whose velocity the rescale reversed or zeroed: at rest now
    _set_mode(y, tau, p, mode)


@njit(cache=True)
def _renormalise(y, twin, lyap_d0):
    """Benettin's step: log(separation / lyap_d0) over (theta, theta', X'), the twin pulled
    back (in place) along the separation to lyap_d0, its X set to the reference's."""
    d = math.sqrt((twin[0] - y[0]) ** 2 + (twin[1] - y[1]) ** 2 + (twin[3] - y[3]) ** 2)
    if d == 0.0:
        d = 1e-300
    f = lyap_d0 / d
    twin[0] = y[0] + f * (twin[0] - y[0])
    twin[1] = y[1] + f * (twin[1] - y[1])
    twin[3] = y[3] + f * (twin[3] - y[3])
    twin[2] = y[2]
    return math.log(d / lyap_d0)


@njit(cache=True)
def _run_one(y0, p, spp, n_transient, n_sample, lyap_d0, sections, yend):
    om = p[PAR_OMEGA]
    period = 2.0 * math.pi / om
    dt = period / spp
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(3)
    _init_mode(y, 0.0, p, mode)
    k0 = n_transient * spp
    for k in range(k0):
        _step(y, k * dt, dt, mode, p, tmp)
    sections[0, :] = y
    twin = y.copy()
    tmode = mode.copy()
    do_lyap = lyap_d0 > 0.0
    if do_lyap:
        twin[0] += lyap_d0 / math.sqrt(2.0)
        twin[1] += lyap_d0 / math.sqrt(2.0)
        _fix_twin_mode(twin, k0 * dt, p, tmode)
    logsum = 0.0
    for j in range(n_sample):
        for i in range(spp):
            k = k0 + j * spp + i
            _step(y, k * dt, dt, mode, p, tmp)
            if do_lyap:
                _step(twin, k * dt, dt, tmode, p, tmp)
        sections[j + 1, :] = y
        if do_lyap:
            logsum += _renormalise(y, twin, lyap_d0)
            _fix_twin_mode(twin, (k0 + (j + 1) * spp) * dt, p, tmode)
    yend[:4] = y
    yend[4] = mode[2]
    return logsum / (n_sample * period) if (do_lyap and n_sample > 0) else np.nan


@njit(cache=True, parallel=True)
def _run_batch_parallel(y0, par, spp, n_transient, n_sample, lyap_d0, sections, yend, lyap):
    for b in prange(par.shape[0]):
        lyap[b] = _run_one(y0[b], par[b], spp, n_transient, n_sample, lyap_d0, sections[b], yend[b])


def run_batch(y0, par, steps_per_period, n_transient, n_sample, lyap_d0=0.0):
    """Integrate a batch of independent runs and sample them once per excitation period.

    Args:
        y0: (B, 4) initial states (theta, theta', X, X') at tau = 0.
        par: (B, NPAR) parameters, columns `PAR_*`.
        steps_per_period: RK4 steps per excitation period (>= 8).
        n_transient: periods discarded before the first section.
        n_sample: periods sampled after it.
        lyap_d0: if > 0, also run a twin at this separation and return the largest
            Lyapunov exponent (Benettin, renormalised once per period) [1/tau].

    Returns:
        sections (B, n_sample + 1, 4): states at tau = (n_transient + j) T, j = 0..n_sample
            (phase 0: theta_T = -h); the last one is where the run ends;
        n_min (B,): the smallest normal force n = N / (m g) seen (< 0: the base left the floor);
        lyap (B,): the exponent [1/tau], NaN if not asked.
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    par = np.ascontiguousarray(par, dtype=float)
    nb = par.shape[0]
    sections = np.empty((nb, n_sample + 1, 4))
    yend = np.empty((nb, 5))
    lyap = np.empty(nb)
    _run_batch_parallel(y0, par, int(steps_per_period), int(n_transient), int(n_sample),
                        float(lyap_d0), sections, yend, lyap)
    return sections, yend[:, 4].copy(), lyap


@njit(cache=True)
def _run_block_one(y0, twin0, p, spp, n_sample, lyap_d0, sections, twin_end, info):
    """One block of `n_sample` periods from the section state y0 (phase 0), the Benettin twin
    continued from twin0 (a fresh one at lyap_d0 if twin0[0] is NaN). Writes the sections,
    the twin's end state and info = [log-sum of the separation ratios, smallest n, first
    step at which n < 0, in periods from y0 (-1: none)]."""
    om = p[PAR_OMEGA]
    dt = 2.0 * math.pi / om / spp
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(3)
    _init_mode(y, 0.0, p, mode)
    sections[0, :] = y
    do_lyap = lyap_d0 > 0.0
    twin = y.copy()
    tmode = mode.copy()
    if do_lyap:
        if math.isnan(twin0[0]):
            twin[0] += lyap_d0 / math.sqrt(2.0)
            twin[1] += lyap_d0 / math.sqrt(2.0)
        else:
            for i in range(4):
                twin[i] = twin0[i]
        _fix_twin_mode(twin, 0.0, p, tmode)
    logsum = 0.0
    first = -1.0
    for j in range(n_sample):
        for i in range(spp):
            k = j * spp + i
            _step(y, k * dt, dt, mode, p, tmp)
            if first < 0.0 and mode[2] < 0.0:
                first = (k + 1.0) / spp
            if do_lyap:
                _step(twin, k * dt, dt, tmode, p, tmp)
        sections[j + 1, :] = y
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(y[3])):
            for r in range(j + 2, n_sample + 1):
                sections[r, :] = np.nan
            break
        if do_lyap:
            logsum += _renormalise(y, twin, lyap_d0)
            _fix_twin_mode(twin, (j + 1) * spp * dt, p, tmode)
    twin_end[:] = twin
    info[0] = logsum
    info[1] = mode[2]
    info[2] = first


@njit(cache=True, parallel=True)
def _run_blocks_parallel(y0, twin0, par, spp, n_sample, lyap_d0, sections, twin_end, info):
    for b in prange(par.shape[0]):
        _run_block_one(y0[b], twin0[b], par[b], spp, n_sample, lyap_d0, sections[b], twin_end[b], info[b])


def run_blocks(y0, par, steps_per_period, n_periods, lyap_d0=0.0, twin0=None):
    """Continue a batch of runs by one block of `n_periods` excitation periods from section
    states (phase 0, where the forcing repeats), with the Benettin twin carried over from
    the previous block, so that consecutive blocks make one run.

    Args:
        y0: (B, 4) section states (theta, theta', X, X').
        par: (B, NPAR) parameters, columns `PAR_*`.
        steps_per_period: RK4 steps per excitation period (>= 8).
        n_periods: periods in the block (>= 1).
        lyap_d0: if > 0, advance a twin and renormalise it to this separation once per
            period (Benettin), as `run_batch` does.
        twin0: (B, 4) the twins' states at y0 (the previous block's `twin_end`); None or a
            NaN row starts a fresh twin at lyap_d0 along (theta, theta').

    Returns:
        sections (B, n_periods + 1, 4): the states at the block's sections (row 0 is y0;
            NaN after a state stopped being finite);
        twin_end (B, 4): the twins at the last section;
        log_sum (B,): sum over the block's periods of log(separation / lyap_d0) (0 if no twin);
        n_min (B,): the smallest normal force n = N / (m g) over the block;
        first_liftoff (B,): periods from the block's start to the first step with n < 0, NaN if none.
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    par = np.ascontiguousarray(par, dtype=float)
    nb = par.shape[0]
    tw = np.full((nb, 4), np.nan) if twin0 is None else np.ascontiguousarray(twin0, dtype=float)
    sections = np.empty((nb, int(n_periods) + 1, 4))
    twin_end = np.empty((nb, 4))
    info = np.empty((nb, 3))
    _run_blocks_parallel(y0, tw, par, int(steps_per_period), int(n_periods), float(lyap_d0), sections, twin_end, info)
    first = np.where(info[:, 2] < 0, np.nan, info[:, 2])
    return sections, twin_end, info[:, 0].copy(), info[:, 1].copy(), first


@njit(cache=True)
def _history(y0, p, dt, nsteps, out, stick):
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(3)
    _init_mode(y, 0.0, p, mode)
    out[0, :] = y
    stick[0] = mode[0] != 0.0
    for k in range(nsteps):
        _step(y, k * dt, dt, mode, p, tmp)
        out[k + 1, :] = y
        stick[k + 1] = mode[0] != 0.0
    return mode[2]


def simulate_history(y0, par, steps_per_period, n_periods):
    """One run recorded at every step: (tau (n,), states (n, 4), stick (n,) bool, n_min).

    n = n_periods * steps_per_period + 1; see `run_batch` for the arguments.
    """
    par = np.ascontiguousarray(par, dtype=float)
    dt = 2.0 * math.pi / par[PAR_OMEGA] / steps_per_period
    nsteps = int(n_periods * steps_per_period)
    out = np.empty((nsteps + 1, 4))
    stick = np.empty(nsteps + 1, dtype=np.bool_)
    n_min = _history(np.asarray(y0, dtype=float), par, dt, nsteps, out, stick)
    return np.arange(nsteps + 1) * dt, out, stick, n_min


def schedule_params(nd, table_tau) -> np.ndarray:
    """A parameter row (NPAR + table size,) for the Eq. 7 system at the groups `nd`
    (`Params.nondimensional()`, newtonian normal force) driven by the motor-angle schedule
    `table_tau` (a `pd_mujoco.gait` curve table whose time is tau)."""
    row = np.zeros(NPAR)
    row[PAR_LAMBDA], row[PAR_RHO], row[PAR_NU], row[PAR_MU] = nd.lambda_, nd.rho, nd.nu, nd.mu
    row[PAR_TORQUE] = FORCING_SCHEDULE
    return np.concatenate([row, np.asarray(table_tau, dtype=float)])


#: The step, its accelerations (at tau, or under given inputs) and the mode set-up, for
#: drivers of other forcings.
accel, accel_forced, step, step_forced, init_mode = _accel, _accel_forced, _step, _step_forced, _init_mode


def set_threads(n: int | None) -> None:
    """Use n numba threads for `run_batch` (None: all cores)."""
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS if n is None else max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
