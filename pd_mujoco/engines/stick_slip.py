"""The equations the exact engine integrates: Eq. 3-4 with Coulomb stick-slip for one
parameter set (SI, or the unit system m = l = g = 1 of Eq. 7), in either contact mode, and
the inputs they are driven by (a motor-angle schedule, a torque, or a sampled record).

`Equations` evaluates, at one state and mode, the accelerations, the contact forces and the
inputs (`Evaluation`); `pd_mujoco.engines.exact` integrates it segment by segment between
located mode switches (its module docstring has the modes and the switching rule).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..params import Params
from ..trajectory import State

__all__ = ["STICK", "SLIP", "Evaluation", "Equations", "make_inputs"]

#: The contact modes.
STICK, SLIP = "stick", "slip"


# --- inputs -------------------------------------------------------------------------------


def make_inputs(inputs, duration: float) -> Callable[[float], tuple]:
    """Normalise `inputs` to a function t -> (u, theta_m, theta_m_dot) of floats."""
    if inputs is None:
        return lambda t: (0.0, 0.0, 0.0)
    if callable(inputs):

        def call(t, f=inputs):
            # refused here, not integrated: a NaN input would make the step control spin forever
            values = f(t)
            try:
                u, th, thd = (float(v) for v in values)
            except (TypeError, ValueError):
                raise ValueError(
                    f"inputs({t!r}) must return three numbers (u [N m], theta_m [rad], theta_m_dot [rad/s]), "
                    f"got {values!r}"
                ) from None
            for name, v in (("u", u), ("theta_m", th), ("theta_m_dot", thd)):
                if not math.isfinite(v):
                    raise ValueError(f"inputs({t!r}) returned {name} = {v!r}: the inputs must be finite")
            return u, th, thd

        return call
    try:
        t_samples, values = inputs
    except (TypeError, ValueError):
        raise ValueError(
            "inputs must be None, a callable t -> (u, theta_m, theta_m_dot), or a pair (t_samples (n,), values (n, 3))"
        ) from None
    t_samples = np.asarray(t_samples, dtype=float)
    values = np.asarray(values, dtype=float)
    if t_samples.ndim != 1 or t_samples.size < 2:
        raise ValueError(f"inputs t_samples must be one-dimensional with >= 2 samples, got shape {t_samples.shape}")
    if values.shape != (t_samples.size, 3):
        raise ValueError(f"inputs values must have shape ({t_samples.size}, 3) to match t_samples, got {values.shape}")
    if not np.all(np.isfinite(t_samples)):
        raise ValueError(f"inputs t_samples has a non-finite sample at index {int(np.argmin(np.isfinite(t_samples)))}")
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"inputs values has a non-finite sample {values[i, j]!r} at row {i}, column {j}")
    if np.any(np.diff(t_samples) <= 0):
        raise ValueError("inputs t_samples must be strictly increasing")
    if t_samples[0] > 0 or t_samples[-1] < duration:
        raise ValueError(
            f"inputs t_samples cover [{t_samples[0]!r}, {t_samples[-1]!r}], "
            f"which does not contain the run [0, {duration!r}]"
        )
    cols = [values[:, j].copy() for j in range(3)]

    def sampled(t):
        return tuple(float(np.interp(t, t_samples, col)) for col in cols)

    return sampled


# --- the equations ---------------------------------------------------------------------------
# The source the other engines are held to. Restated, each with the test that holds it here:
# engines/kernel.py (numba, Eq. 7), control.TrackingLaw (inverse dynamics), targets/eq8.py's
# stick_ratio (stick-mode D and N) and design/cycles.py (closed-form base motion under a
# prescribed theta(t)).


class Evaluation(NamedTuple):
    """The equations at one state and mode: accelerations, contact forces and inputs (SI, or
    the unit system's)."""

    theta_ddot: float  # [rad/s^2]
    x_ddot: float  # [m/s^2]
    normal: float  # N [N]
    friction: float  # F [N]
    drive: float  # D = m l (cos(theta) theta'' - sin(theta) theta'^2) [N]
    u: float  # motor torque [N m]
    theta_m: float  # [rad]
    theta_m_dot: float  # [rad/s]


#: `Evaluation`'s constructor without its keyword handling (the right-hand side's hot path).
evaluation_tuple = tuple.__new__


class Equations:
    """Eq. 3-4 with Coulomb friction for one parameter set (SI, or unit m = l = g = 1)."""

    def __init__(self, p: Params, normal_force: str, inputs, torque_law):
        self.ml2 = p.m * p.l * p.l
        self.ml = p.m * p.l
        self.mgl = p.m * p.g * p.l
        self.Mt = p.M + p.m
        self.weight = (p.M + p.m) * p.g
        self.k, self.c, self.mu, self.l = p.k, p.c, p.mu, p.l
        self.paper = normal_force == "paper"
        self.inputs = inputs
        self.torque_law = torque_law

    def applied(self, t, y, stick: bool):
        """(u, theta_m, theta_m_dot) at (t, y), u including the law's torque for this mode."""
        u, th_m, th_m_dot = self.inputs(t)
        if self.torque_law is not None:
            u += float(self.torque_law(State(t, y[0], y[1], y[2], y[3], stick)))
        return u, th_m, th_m_dot

    def evaluate(self, t, y, mode: str, s: float):
        """The `Evaluation` at (t, y) in `mode` (slip direction s)."""
        theta, theta_dot = y[0], y[1]
        u, th_m, th_m_dot = self.applied(t, y, mode == STICK)
        sn, cs = math.sin(theta), math.cos(theta)
        joint = self.k * (theta - th_m) + self.c * (theta_dot - th_m_dot)
        q = u + self.mgl * sn - joint  # Eq. 3: ml2 theta'' - ml cos x'' = q
        w2 = theta_dot * theta_dot
        n0 = self.weight - self.ml * cs * w2 - (sn * joint / self.l if self.paper else 0.0)
        if mode == STICK:
            th_dd = q / self.ml2
            x_dd = 0.0
            n = n0 - self.ml * sn * th_dd
            drive = self.ml * (cs * th_dd - sn * w2)
            return evaluation_tuple(Evaluation, (th_dd, x_dd, n, -drive, drive, u, th_m, th_m_dot))
        # slip: (M+m) x'' - ml cos theta'' + ml sin theta'^2 = -mu s (n0 - ml sin theta'')
        a11, a12 = self.ml2, -self.ml * cs
        a21, a22 = -self.ml * (cs + self.mu * s * sn), self.Mt
        b2 = -self.mu * s * n0 - self.ml * sn * w2
        det = a11 * a22 - a12 * a21
        th_dd = (q * a22 - a12 * b2) / det
        x_dd = (a11 * b2 - a21 * q) / det
        n = n0 - self.ml * sn * th_dd
        drive = self.ml * (cs * th_dd - sn * w2)
        return evaluation_tuple(Evaluation, (th_dd, x_dd, n, -self.mu * s * n, drive, u, th_m, th_m_dot))

    def rhs(self, mode: str, s: float):
        def f(t, y):
            r = self.evaluate(t, y, mode, s)
            return (y[1], r.theta_ddot, y[3], r.x_ddot)

        return f

    def events(self, mode: str, s: float, t0: float, y0):
        """Terminal events of the segment starting at (t0, y0): (function, kind) pairs, all
        falling through zero."""

        def normal(t, y):
            return self.evaluate(t, y, mode, s).normal

        evs: list[tuple[Any, str]] = [(normal, "normal")]
        if self.mu > 0 and mode == SLIP:
            if y0[3] == 0.0:
                # A slip that starts from rest has s x' = 0 at t0, and a root finder handed a
                # bracket [t0, t1] would return t0 itself. Counting t0 as "still moving" (+1)
                # leaves exactly the later roots; a slip that is not consistent (s x' < 0 at
                # once) still stops an instant later, and the instant-switch guard reports it.
                def stop(t, y):
                    return 1.0 if t <= t0 else s * y[3]
            else:

                def stop(t, y):
                    return s * y[3]

            evs.append((stop, "stop"))
        elif mode == STICK:

            def forward(t, y):
                r = self.evaluate(t, y, mode, s)
                return self.mu * r.normal - r.drive

            def backward(t, y):
                r = self.evaluate(t, y, mode, s)
                return self.mu * r.normal + r.drive

            evs += [(forward, "break"), (backward, "break")]
        for fn, _ in evs:
            fn.terminal = True
            fn.direction = -1
        return evs

    def mode_at_rest(self, t, y) -> tuple[str, float]:
        """The mode a base at rest (x' = 0) takes: stick if |D| <= mu N, else slip along D."""
        r = self.evaluate(t, y, STICK, 0.0)
        n, drive = r.normal, r.drive
        if self.mu > 0 and abs(drive) <= self.mu * n:
            return STICK, 0.0
        return SLIP, (1.0 if drive >= 0 else -1.0)
