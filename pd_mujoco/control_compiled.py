"""The tracking law of `pd_mujoco.control.TrackingLaw` compiled (numba), with the closed loop
it runs in MuJoCo: whole chunks of steps in one compiled call, no Python call per step.

The law's feedback linearisation, the torque that makes theta'' = v in the contact mode the
law sees, is written once, `feedback_torque`: plain Python that `pd_mujoco.control.TrackingLaw`
(the readable reference) runs as it is and `tracking_torque` runs compiled. The rest of
`tracking_torque` (the commanded v, the torque bound, the motor) is `TrackingLaw`'s line for
line (the same operations in the same order, so the torque is the Python law's to rounding:
the trajectories agree to 1e-12, tests/control/test_control_compiled.py), on flat arrays:

- the law's constants, `law_vector` (the system's m, l, g, mu, M + m, k, c; the gains; the
  hold; the torque bound; the motor's rotor inertia, inverse no-load speed, rise time and
  slew limit; the slip speed that decides the contact mode);
- the target as compiled curve tables, `target_tables` (`pd_mujoco.targets.curves`): one
  table for a `Profile` or a `Gait`, the start-up cycles' tables then the gait's for a
  `StartedGait`, each with the time it starts at; None for a target of another kind (its
  run goes through the Python law);
- the slew limit's memory, (6,): whether the law has a value now, its time and torque, and
  the same for the last earlier time (`TrackingLaw._slew`).

`simulate_tracking` runs the zero-order-hold loop of `simulate_mujoco(controller=...)` with
it through `pd_mujoco.engines.mujoco.compiled_loop`: per step the law at the state at t, one
`mj_step` (its forward pass serving the record as well), the row recorded.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
from numba import njit

from .engines.mujoco.compiled_loop import (
    forward,
    record_row,
    simulate_compiled,
    step_finish,
    step_start,
    warnings_given,
)
from .engines.mujoco.model import Robot
from .motor import Motor
from .params import Params
from .targets.curves import curve_point
from .targets.eq8 import Profile
from .targets.gait import Gait
from .targets.started_gait import StartedGait
from .targets.target import Target
from .trajectory import Trajectory

__all__ = ["feedback_torque", "law_vector", "target_tables", "tracking_torque", "simulate_tracking"]

# law_vector's entries
_M, _L, _G, _MU, _MT, _K, _C, _KP, _KD, _HOLD = range(10)
_HAS_LIMIT, _LIMIT, _HAS_MOTOR, _ROTOR, _INV_W0, _RISE, _SLEW, _SLIP = range(10, 18)
_THETA, _X, _VX, _VTHETA = Robot.QPOS_THETA, Robot.QPOS_X, Robot.QVEL_X, Robot.QVEL_THETA
_U, _UM, _UMR = Robot.CTRL_TORQUE, Robot.CTRL_MOTOR_ANGLE, Robot.CTRL_MOTOR_RATE


def law_vector(
    params: Params,
    kp: float,
    kd: float,
    hold: float,
    torque_limit_Nm: float | None,
    motor: Motor | None,
    slip_speed: float,
) -> np.ndarray:
    """(18,) the law's constants (module docstring): `params` the system's (k = c = 0 for
    the PDC), kp [1/s^2] and kd [1/s] the gains, hold [s], the torque bound [N m] (None:
    none), the motor (None: none) and slip_speed [m/s]."""
    v = np.zeros(18)
    v[_M : _HOLD + 1] = (params.m, params.l, params.g, params.mu, params.M + params.m, params.k, params.c, kp, kd, hold)
    if torque_limit_Nm is not None:
        v[_HAS_LIMIT], v[_LIMIT] = 1.0, torque_limit_Nm
    if motor is not None:
        assert torque_limit_Nm is not None  # a motor needs its stall torque (RunSetup checks)
        v[_HAS_MOTOR] = 1.0
        v[_ROTOR] = motor.rotor_inertia_kg_m2
        v[_INV_W0] = motor.inverse_no_load_speed
        v[_RISE] = motor.rise_time_s
        v[_SLEW] = motor.slew_limit(torque_limit_Nm)
    v[_SLIP] = slip_speed
    return v


def target_tables(target: Target) -> tuple[np.ndarray, np.ndarray] | None:
    """((n, L) curve tables, (n,) the times [s] each starts at) of a `Profile`, `Gait` or
    `StartedGait` (the last table repeating from its start on); None for another target."""
    if isinstance(target, Profile):
        parts, starts = [target.table], [0.0]
    elif isinstance(target, Gait):
        parts, starts = [target.table], [0.0]
    elif isinstance(target, StartedGait):
        parts, starts = [g.table for g in target.startup] + [target.gait.table], list(target.edges)
    else:
        return None
    tables = np.zeros((len(parts), max(p.size for p in parts)))
    for k, p in enumerate(parts):
        tables[k, : p.size] = p
    return tables, np.array(starts, dtype=float)


@njit(cache=True)
def _reference(tables, starts, t):
    """(angle, rate, acceleration) of the target at t [s] (`StartedGait.reference`)."""
    last = starts.shape[0] - 1
    for k in range(last):
        if t < starts[k + 1]:
            return curve_point(tables[k], t - starts[k])
    return curve_point(tables[last], t - starts[last])


@njit(cache=True)
def _clip(u, lo, hi):
    """min(max(u, lo), hi) as Python evaluates it."""
    x = lo if lo > u else u
    return hi if hi < x else x


def feedback_torque(
    system: tuple[float, float, float, float, float, float, float],
    th: float,
    w: float,
    v: float,
    stick: bool,
    x_dot: float,
) -> float:
    """The torque u [N m] that makes theta'' = v [rad/s^2] (the law of `pd_mujoco.control`'s
    module docstring, SPEC Eqs. 3, 4, 1) at theta = th [rad], theta' = w [rad/s] and
    x' = x_dot [m/s], the base told to stick (`stick`) or slipping; system: the system's
    (m, l, g, mu, M + m, k, c) [SI]. A stick holds only while friction can carry the drive;
    at a breakaway (x' = 0) the base slips along it. Plain Python: `TrackingLaw` runs it as
    it is, `tracking_torque` compiled (`_feedback_torque`)."""
    m, l, g, mu, Mt, k, c = system
    sin, cos = math.sin(th), math.cos(th)
    h = -m * g * l * sin + k * th + c * w
    s = 0.0
    if stick:  # the base holds only while friction can carry the drive (SPEC Eq. 1)
        drive = m * l * (cos * v - sin * w * w)
        if abs(drive) > mu * (Mt * g - m * l * (sin * v + cos * w * w)):
            stick, s = False, math.copysign(1.0, drive)
    if stick:
        return m * l * l * v + h
    if s == 0.0:
        s = math.copysign(1.0, x_dot) if x_dot != 0 else math.copysign(1.0, cos * v - sin * w * w)
    a = m * l * (cos + mu * s * sin) / Mt
    b = (-m * l * sin * w * w + mu * s * (m * l * cos * w * w - Mt * g)) / Mt
    return (m * l * l - m * l * cos * a) * v - m * l * cos * b + h


_feedback_torque = njit(cache=True, inline="always")(feedback_torque)


@njit(cache=True)
def tracking_torque(p, tables, starts, memory, t, th, w, x_dot):
    """The torque u [N m] of `TrackingLaw` at time t [s], theta [rad], theta' [rad/s] and
    x' [m/s] (the contact mode from |x'| <= slip speed, as `MujocoTracking`); p: `law_vector`;
    memory: the slew limit's (6,), updated."""
    th_d, w_d, a_d = _reference(tables, starts, t)
    hold = p[_HOLD]
    if hold > 0:
        a_d = (_reference(tables, starts, t + hold)[1] - w_d) / hold
    v = a_d + p[_KD] * (w_d - w) + p[_KP] * (th_d - th)
    system = (p[_M], p[_L], p[_G], p[_MU], p[_MT], p[_K], p[_C])
    u = _feedback_torque(system, th, w, v, abs(x_dot) <= p[_SLIP], x_dot)
    if p[_HAS_MOTOR] == 0.0:
        if p[_HAS_LIMIT] != 0.0:
            u = _clip(u, -p[_LIMIT], p[_LIMIT])
        return u
    rotor = p[_ROTOR] * v
    free = 1.0 - abs(w) * p[_INV_W0]
    limit = p[_LIMIT] * (free if free > 0.0 else 0.0)
    u_motor = _clip(u + rotor, -limit, limit)
    if p[_RISE] > 0:  # TrackingLaw._slew
        if memory[0] != 0.0 and t > memory[1]:
            memory[3], memory[4], memory[5] = 1.0, memory[1], memory[2]
        elif memory[0] != 0.0 and t < memory[1]:
            memory[3] = 0.0
        if memory[3] != 0.0:
            step = p[_SLEW] * (t - memory[4])
            u_motor = _clip(u_motor, memory[5] - step, memory[5] + step)
        memory[0], memory[1], memory[2] = 1.0, t, u_motor
    return u_motor - rotor


@njit(cache=True)
def _tracking_chunk(m, d, integrator, i0, i1, nsteps, every, rec, r, *views_and_law):
    """Steps i0 .. i1 - 1 of the closed loop (`compiled_loop.Chunk`)."""
    time, warning, qpos, qvel, ctrl, qfrc, mu, p, tables, starts, memory = views_and_law
    base = warnings_given(warning)
    t = time[0]
    for i in range(i0, i1):
        t = time[0]
        ctrl[_U] = tracking_torque(p, tables, starts, memory, t, qpos[_THETA], qvel[_VTHETA], qvel[_VX])
        ctrl[_UM] = 0.0
        ctrl[_UMR] = 0.0
        if i < nsteps:
            step_start(m, d, integrator)
        else:
            forward(m, d)
        if warnings_given(warning) != base:
            return r, i, t, True
        if i % every == 0:
            record_row(rec, r, t, qpos, qvel, ctrl, qfrc, mu)
            r += 1
        if i < nsteps:
            step_finish(m, d, integrator)
            if warnings_given(warning) != base:
                return r, i, t, True
    return r, i1, t, False


def simulate_tracking(
    setup,
    law: np.ndarray,
    tables: np.ndarray,
    starts: np.ndarray,
    *,
    model: mujoco.MjModel | None = None,
    on_step: Callable[[int, int], None] | None = None,
    reference: Callable[[], Trajectory],
) -> Trajectory:
    """`simulate_mujoco(setup, controller=MujocoTracking(...))` compiled: the closed loop of
    the law `law` (`law_vector`) tracking `tables` / `starts` (`target_tables`), run by
    `compiled_loop.simulate_compiled`; `reference()` is the Python loop's run, used where
    MuJoCo warns without counting it in mjData."""
    memory = np.zeros(6)
    return simulate_compiled(
        setup, _tracking_chunk, (law, tables, starts, memory), model=model, on_step=on_step, reference=reference
    )
