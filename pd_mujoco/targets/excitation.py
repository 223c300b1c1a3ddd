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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..params import Params

__all__ = ["Excitation", "EXCITATION_MODES"]

EXCITATION_MODES = ("motor_angle", "torque")


@dataclass(frozen=True)
class Excitation:
    """theta_T = -h cos(omega tau), applied as `mode` (see the module docstring).

    Attributes:
        h: amplitude; rad for "motor_angle", non-dimensional torque for "torque".
        omega: non-dimensional frequency Omega / omega_n [-].
        mode: "motor_angle" or "torque".
    """

    h: float = 1.0
    omega: float = 1.7
    mode: str = "motor_angle"

    def __post_init__(self):
        checks.finite(**{"Excitation.h": self.h})
        checks.positive(**{"Excitation.omega": self.omega})
        if self.mode not in EXCITATION_MODES:
            raise ValueError(f"Excitation.mode must be one of {EXCITATION_MODES}, got {self.mode!r}")

    def frequency(self, params: Params) -> float:
        """Dimensional angular frequency Omega = omega omega_n [rad/s]."""
        return self.omega * params.omega_n

    def period(self, params: Params) -> float:
        """One excitation period 2 pi / Omega [s]."""
        return 2.0 * math.pi / self.frequency(params)

    def inputs(self, t, params: Params):
        """(u [N m], theta_m [rad], theta_m_dot [rad/s]) at time(s) t [s], each shaped like t."""
        t = np.asarray(t, dtype=float)
        big_omega = self.frequency(params)
        phase = big_omega * t
        zero = np.zeros_like(t)
        if self.mode == "motor_angle":
            return zero, -self.h * np.cos(phase), self.h * big_omega * np.sin(phase)
        return -self.h * params.m * params.g * params.l * np.cos(phase), zero, zero.copy()

    def controls(self, t, params: Params) -> np.ndarray:
        """MuJoCo control array (len(t), 3) in `pd_mujoco.engines.mujoco.model.CONTROLS` order."""
        return np.column_stack(self.inputs(np.atleast_1d(t), params))
