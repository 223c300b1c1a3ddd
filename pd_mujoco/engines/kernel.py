"""Compiled (numba) batch kernel of the exact model (SPEC equations, Eq. 7 form): engine "kernel".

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

The forcing column `PAR_FORCING` picks the excitation: 0 (`FORCING_MOTOR_ANGLE`) the motor
angle theta_m = -h cos(omega tau) through the joint (Eq. 7's reading), 1 (`FORCING_TORQUE`)
the torque u = -h cos(omega tau) (Eq. 3's), 2 (`FORCING_SCHEDULE`) a gait's motor-angle
schedule theta_m(tau), u = 0, read from the parameter row past its `NPAR` columns (a
`pd_mujoco.targets.gait` curve table in units of tau, `schedule_params`). The series-elastic gait
evaluator (`pd_mujoco.design.gait_eval`) drives `step` that way.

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

A restatement of `pd_mujoco.engines.exact`'s equations (compiled, for sweeps of thousands of
runs): held to the exact reference across stick-slip by
tests/analysis/test_analysis_core.py::test_kernel_matches_exact_reference_across_stick_slip and
to MuJoCo by tests/analysis/test_analysis_engines.py."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from ..targets.curves import curve_point
from .regula_falsi import illinois

if TYPE_CHECKING:
    from ..params import Nondimensional

__all__ = [
    "MODE_STUCK",
    "MODE_SIGN",
    "MODE_NMIN",
    "NMODE",
    "A_THDD",
    "A_XDD",
    "A_N",
    "A_D",
    "IN_U",
    "IN_THM",
    "IN_THMD",
    "PAR_LAMBDA",
    "PAR_RHO",
    "PAR_NU",
    "PAR_MU",
    "PAR_H",
    "PAR_OMEGA",
    "PAR_FORCING",
    "PAR_PAPER",
    "NPAR",
    "FORCING_MOTOR_ANGLE",
    "FORCING_TORQUE",
    "FORCING_SCHEDULE",
    "kernel_row",
    "schedule_params",
    "accel",
    "accel_forced",
    "step",
    "step_forced",
    "init_mode",
]


PAR_LAMBDA, PAR_RHO, PAR_NU, PAR_MU, PAR_H, PAR_OMEGA, PAR_FORCING, PAR_PAPER = range(8)


NPAR = 8


FORCING_MOTOR_ANGLE, FORCING_TORQUE, FORCING_SCHEDULE = 0.0, 1.0, 2.0


_MAX_EVENTS = 6


# The kernel's small records, by named field (numba folds these module-level ints):
#   mode (NMODE,), a run's contact mode: MODE_STUCK 1 sticking / 0 slipping, MODE_SIGN the
#       slip direction s (0 when stuck), MODE_NMIN the smallest normal force n seen so far;
#   an acceleration tuple (`_accel_forced`): A_THDD theta'', A_XDD X'', A_N n, A_D D;
#   an input triple (`_forcing`): IN_U u / (m g l), IN_THM theta_m, IN_THMD theta_m'.
MODE_STUCK, MODE_SIGN, MODE_NMIN = range(3)
NMODE = 3
A_THDD, A_XDD, A_N, A_D = range(4)
IN_U, IN_THM, IN_THMD = range(3)


@njit(cache=True)
def _forcing(tau, p):
    """(u, theta_m, theta_m') of the row's excitation at tau (`PAR_FORCING`)."""
    forcing = p[PAR_FORCING]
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
    f0 = f[0]  # the inputs at the step's start (f[1]: middle, f[2]: end)
    a1, b1, _, _ = _accel_forced(y[0], y[1], f0[IN_U], f0[IN_THM], f0[IN_THMD], stuck, s, p)
    _rk4_forced_from(y, dt, stuck, s, p, f, a1, b1, out)


@njit(cache=True)
def _rk4_forced_from(y, dt, stuck, s, p, f, a1, b1, out):
    """`_rk4_forced` given the accelerations (theta'', X'') at y (its first stage)."""
    th, thd, x, xd = y[0], y[1], y[2], y[3]
    _, fm, f1 = f
    k1 = (thd, a1, xd, b1)
    a2, b2, _, _ = _accel_forced(
        th + 0.5 * dt * k1[0], thd + 0.5 * dt * k1[1], fm[IN_U], fm[IN_THM], fm[IN_THMD], stuck, s, p
    )
    k2 = (thd + 0.5 * dt * k1[1], a2, xd + 0.5 * dt * k1[3], b2)
    a3, b3, _, _ = _accel_forced(
        th + 0.5 * dt * k2[0], thd + 0.5 * dt * k2[1], fm[IN_U], fm[IN_THM], fm[IN_THMD], stuck, s, p
    )
    k3 = (thd + 0.5 * dt * k2[1], a3, xd + 0.5 * dt * k2[3], b3)
    a4, b4, _, _ = _accel_forced(th + dt * k3[0], thd + dt * k3[1], f1[IN_U], f1[IN_THM], f1[IN_THMD], stuck, s, p)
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
        _, _, n, d = _accel_forced(y[0], y[1], f[IN_U], f[IN_THM], f[IN_THMD], True, 0.0, p)
        return p[PAR_MU] * n - abs(d)
    return s * y[3]


@njit(cache=True)
def _event(y, tau, stuck, s, p):
    """`_event_forced` under the row's excitation at tau."""
    return _event_forced(y, _forcing(tau, p), stuck, s, p)


@njit(cache=True)
def _event_at(ctx, a):
    """The event function a fraction a into a pass: ctx = (y, t0, rest, stuck, s, p, tmp);
    the RK4 sub-step of a * rest from (y, t0) is left in tmp."""
    y, t0, rest, stuck, s, p, tmp = ctx
    _rk4(y, t0, a * rest, stuck, s, p, tmp)
    return _event(tmp, t0 + a * rest, stuck, s, p)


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
        stuck = mode[MODE_STUCK] != 0.0
        s = mode[MODE_SIGN]
        if mu == 0.0 or it == _MAX_EVENTS:
            _rk4(y, t0, rest, stuck, s, p, tmp)
            _accept(y, tmp)
            break
        g0 = _event(y, t0, stuck, s, p)
        if g0 < 0.0:
            if stuck:  # the drive already exceeds mu n: break away now
                _, _, _, d = _accel(y[0], y[1], t0, True, 0.0, p)
                mode[MODE_STUCK] = 0.0
                mode[MODE_SIGN] = 1.0 if d > 0 else -1.0
            else:  # slipping against its own direction: stop and decide
                y[3] = 0.0
                st, sg = _decide(y, t0, p)
                mode[MODE_STUCK] = 1.0 if st else 0.0
                mode[MODE_SIGN] = sg
            continue
        _rk4(y, t0, rest, stuck, s, p, tmp)
        g1 = _event(tmp, t0 + rest, stuck, s, p)
        if not g1 < 0.0:
            _accept(y, tmp)
            break
        lo, glo, hi, ghi = 0.0, g0, 1.0, g1
        ctx = (y, t0, rest, stuck, s, p, tmp)
        if not stuck and g0 == 0.0:  # slip from rest: find where s X' > 0 first
            a = 1.0
            for _ in range(40):
                a *= 0.5
                ga = _event_at(ctx, a)
                if ga > 0.0:
                    lo, glo = a, ga
                    break
                hi, ghi = a, ga
            if glo == 0.0:  # it reverses at once: stick for the rest of the step
                y[3] = 0.0
                mode[MODE_STUCK] = 1.0
                mode[MODE_SIGN] = 0.0
                _rk4(y, t0, rest, True, 0.0, p, tmp)
                _accept(y, tmp)
                break
        lo, hi, a, hit = illinois(_event_at, ctx, lo, glo, hi, ghi, 60, 1e-12, 1e-14, False)
        if hit:  # converged on a (either side): switch there
            hi = a
        _rk4(y, t0, hi * rest, stuck, s, p, tmp)
        _accept(y, tmp)
        t0 += hi * rest
        rest -= hi * rest
        if stuck:
            mode[MODE_STUCK] = 0.0
            _, _, _, d = _accel(y[0], y[1], t0, True, 0.0, p)
            mode[MODE_SIGN] = 1.0 if d > 0 else -1.0
        else:
            y[3] = 0.0
            st, sg = _decide(y, t0, p)
            mode[MODE_STUCK] = 1.0 if st else 0.0
            mode[MODE_SIGN] = sg
        if rest <= 1e-12 * dt:
            break
    _, _, n, _ = _accel(y[0], y[1], tau + dt, mode[MODE_STUCK] != 0.0, mode[MODE_SIGN], p)
    if n < mode[MODE_NMIN]:
        mode[MODE_NMIN] = n


@njit(cache=True)
def _step_forced(y, tau, dt, mode, p, tmp, f, a0):
    """`_step` with the inputs at tau, tau + dt / 2 and tau + dt given (f: three (u,
    theta_m, theta_m') triples, e.g. a schedule sampled once for many cycles) and the
    accelerations at y in the current mode (a0 = (theta'', X'', n, D) under f[0], as
    `_accel_forced` gives them): a step that keeps its mode throughout is the same RK4 step
    as `_step`'s, taken without computing the inputs; one that starts at or crosses a switch
    is left to `_step`. mode[MODE_NMIN] (the smallest n) is updated only then."""
    stuck = mode[MODE_STUCK] != 0.0
    s = mode[MODE_SIGN]
    check = p[PAR_MU] != 0.0
    if check and not ((p[PAR_MU] * a0[A_N] - abs(a0[A_D])) if stuck else s * y[3]) > 0.0:
        _step(y, tau, dt, mode, p, tmp)
        return
    _rk4_forced_from(y, dt, stuck, s, p, f, a0[A_THDD], a0[A_XDD], tmp)
    if check and _event_forced(tmp, f[2], stuck, s, p) < 0.0:
        _step(y, tau, dt, mode, p, tmp)
        return
    _accept(y, tmp)


@njit(cache=True)
def _set_mode(y, tau, p, mode):
    """Mode from the state: at rest, decided by the stick condition; else slip along X'."""
    if y[3] == 0.0:
        st, sg = _decide(y, tau, p)
        mode[MODE_STUCK] = 1.0 if st else 0.0
        mode[MODE_SIGN] = sg
    else:
        mode[MODE_STUCK] = 0.0
        mode[MODE_SIGN] = 1.0 if y[3] > 0 else -1.0


@njit(cache=True)
def _init_mode(y, tau, p, mode):
    _set_mode(y, tau, p, mode)
    mode[MODE_NMIN] = np.inf


@njit(cache=True)
def _fix_twin_mode(y, tau, p, mode):
    """After a Benettin rescale: make the twin's mode agree with its new X'."""
    if mode[MODE_STUCK] == 0.0 and mode[MODE_SIGN] * y[3] <= 0.0:
        y[3] = 0.0  # a slip whose velocity the rescale reversed or zeroed: at rest now
    _set_mode(y, tau, p, mode)


def kernel_row(
    nd: Nondimensional,
    *,
    h: float = 0.0,
    omega: float = 0.0,
    forcing: float = FORCING_MOTOR_ANGLE,
    paper_normal: bool = False,
    table_tau: ArrayLike | None = None,
) -> np.ndarray:
    """The one packer of a kernel parameter row: (NPAR,), or (NPAR + table size,) with a
    schedule.

    Args:
        nd: the Eq. 6 groups (`Params.nondimensional()` of the system that runs): lambda_,
            rho, nu, mu fill `PAR_LAMBDA` .. `PAR_MU`.
        h, omega: the excitation's amplitude [rad, or m g l for a torque] and frequency
            Omega / omega_n (`PAR_H`, `PAR_OMEGA`; unused by a schedule).
        forcing: `FORCING_MOTOR_ANGLE`, `FORCING_TORQUE` or `FORCING_SCHEDULE` (`PAR_FORCING`).
        paper_normal: the "paper" normal force instead of the newtonian one (`PAR_PAPER`).
        table_tau: the schedule, a `pd_mujoco.targets.gait` curve table whose time is tau,
            appended past the `NPAR` columns (forcing `FORCING_SCHEDULE` only).
    """
    row = np.zeros(NPAR)
    row[PAR_LAMBDA], row[PAR_RHO], row[PAR_NU], row[PAR_MU] = nd.lambda_, nd.rho, nd.nu, nd.mu
    row[PAR_H], row[PAR_OMEGA] = h, omega
    row[PAR_FORCING] = forcing
    row[PAR_PAPER] = bool(paper_normal)
    if (table_tau is None) != (forcing != FORCING_SCHEDULE):
        raise ValueError("a kernel row has a schedule table exactly when its forcing is FORCING_SCHEDULE")
    return row if table_tau is None else np.concatenate([row, np.asarray(table_tau, dtype=float)])


def schedule_params(nd: Nondimensional, table_tau: ArrayLike) -> np.ndarray:
    """A parameter row (NPAR + table size,) for the Eq. 7 system at the groups `nd`
    (`Params.nondimensional()`, newtonian normal force) driven by the motor-angle schedule
    `table_tau` (a `pd_mujoco.targets.gait` curve table whose time is tau): `kernel_row`."""
    return kernel_row(nd, forcing=FORCING_SCHEDULE, table_tau=table_tau)


#: The step, its accelerations (at tau, or under given inputs) and the mode set-up, for
#: drivers of other forcings.
accel, accel_forced, step, step_forced, init_mode = _accel, _accel_forced, _step, _step_forced, _init_mode
