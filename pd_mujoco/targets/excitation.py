"""Section IV's periodic excitation (paper Eq. 5 with Eq. 7), as open-loop inputs.

Two readings of the printed equations (SPEC "Inputs"):

- ``"motor_angle"`` (default): the motor-side angle of the viscoelastic joint is
  prescribed, theta_m(tau) = -h cos(omega tau), u = 0; h is an angle [rad]. Eq. 7's
  right-hand side rho theta_T + nu theta_T' is then the joint torque k theta_m + c theta_m'
  divided by m g l. (With k = c = 0, i.e. the PDC, this excitation does nothing.)
- ``"torque"``: the literal Eq. 3 reading, u = theta_T = -h cos(omega tau) m g l [N m],
  theta_m = 0; h is a non-dimensional torque amplitude.

Time: tau = omega_n t, so the dimensional angular frequency is Omega = omega omega_n
[rad/s] and one excitation period lasts 2 pi / (omega omega_n) seconds.

`Excitation.target(params)` is the motor-angle excitation as a `pd_mujoco.targets.target.Target`
(`MotorAngleTarget`, which drives the motor angle), so the closed-loop tools (`run_cycles`,
the metrics, the renderer) take it like a gait.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import checks
from ..params import Params
from .target import MOTOR, CurveFace, Value

__all__ = ["Excitation", "EXCITATION_MODES", "MotorAngleTarget"]

EXCITATION_MODES = ("motor_angle", "torque")


@dataclass(frozen=True)
class Excitation:
    """theta_T = -h cos(omega tau), applied as `mode` (see the module docstring).

    Attributes:
        h: amplitude; rad for "motor_angle", non-dimensional torque for "torque"; in
            `checks.RANGES["h"]`, (0, 10].
        omega: non-dimensional frequency Omega / omega_n [-]; in `checks.RANGES["omega"]`,
            (0, 100].
        mode: "motor_angle" or "torque".
    """

    h: float = 1.0
    omega: float = 1.7
    mode: str = "motor_angle"

    def __post_init__(self):
        checks.in_range("h", self.h, label="Excitation.h")
        checks.in_range("omega", self.omega, label="Excitation.omega")
        if self.mode not in EXCITATION_MODES:
            raise ValueError(f"Excitation.mode must be one of {EXCITATION_MODES}, got {self.mode!r}")

    def frequency(self, params: Params) -> float:
        """Dimensional angular frequency Omega = omega omega_n [rad/s]."""
        return self.omega * params.omega_n

    def period(self, params: Params) -> float:
        """One excitation period 2 pi / Omega [s]."""
        return 2.0 * math.pi / self.frequency(params)

    def inputs(self, t: ArrayLike, params: Params) -> tuple[Value, Value, Value]:
        """(u [N m], theta_m [rad], theta_m_dot [rad/s]) at time(s) t [s], each shaped like t."""
        t = np.asarray(t, dtype=float)
        big_omega = self.frequency(params)
        zero = np.zeros_like(t)
        if self.mode == "motor_angle":
            angle, rate, _ = _motor_angle(self.h, big_omega, t, np)
            return zero, angle, rate
        return -self.h * params.m * params.g * params.l * np.cos(big_omega * t), zero, zero.copy()

    def controls(self, t: ArrayLike, params: Params) -> np.ndarray:
        """MuJoCo control array (len(t), 3) in `pd_mujoco.engines.mujoco.model.CONTROLS` order."""
        return np.column_stack(self.inputs(np.atleast_1d(t), params))

    def target(self, params: Params) -> MotorAngleTarget:
        """The motor-angle excitation at `params` as a `Target` (it drives the motor angle);
        a torque excitation prescribes no angle (ValueError)."""
        if self.mode != "motor_angle":
            raise ValueError(
                f"Excitation.mode {self.mode!r} prescribes the motor torque, not an angle: only a "
                "'motor_angle' excitation is a Target (use Excitation.inputs for the torque)"
            )
        return MotorAngleTarget(self, self.frequency(params))


def _motor_angle(h: float, big_omega: float, t, xp):
    """(theta_m [rad], theta_m' [rad/s], theta_m'' [rad/s^2]) = (-h cos, h Omega sin,
    h Omega^2 cos)(Omega t), with `xp` = math (a float t) or numpy (arrays)."""
    phase = big_omega * t
    cos = xp.cos(phase)
    return -h * cos, h * big_omega * xp.sin(phase), h * big_omega * big_omega * cos


@dataclass(frozen=True)
class MotorAngleTarget(CurveFace):
    """A motor-angle `Excitation` as a `pd_mujoco.targets.target.Target`: theta_m(t) =
    -h cos(Omega t), at the angular frequency `big_omega` = Omega [rad/s] of some params
    (`Excitation.target`). No phases; its return stroke is where theta_m falls."""

    excitation: Excitation
    big_omega: float

    @property
    def period(self) -> float:
        """2 pi / Omega [s]."""
        return 2.0 * math.pi / self.big_omega

    @property
    def drives(self) -> str:
        """The motor angle (`pd_mujoco.targets.target.MOTOR`)."""
        return MOTOR

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        """(theta_m, theta_m', theta_m'') at t [s]: floats for a scalar t, else arrays
        (`angle`, `velocity`, `acceleration` are its parts; `restoring` is where theta_m falls)."""
        if isinstance(t, float):
            return _motor_angle(self.excitation.h, self.big_omega, t, math)
        t = np.asarray(t, dtype=float)
        values = _motor_angle(self.excitation.h, self.big_omega, t, np)
        return cast("tuple[Value, Value, Value]", tuple(float(v) for v in values) if t.ndim == 0 else values)

    def phase(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """A sinusoid has no phases: ValueError."""
        raise ValueError("an excitation has no phases")

    def to_dict(self) -> dict:
        """{"excitation": {"h", "omega", "mode"}, "period" [s]}."""
        e = self.excitation
        return {"excitation": {"h": e.h, "omega": e.omega, "mode": e.mode}, "period": self.period}
