"""The MuJoCo step and contact time constant a robot needs: chosen from its fastest time scale.

The floor contact is a spring-damper (`ContactSettings`: per unit mass, stiffness
1 / tc^2 and damping 2 / tc, tc = `solref_timeconst`), so the base is not rigidly held:
it moves vertically by about a tc^2 under an acceleration a, and it answers a change of
the normal force within about tc. The exact engine's base does neither. Over one swing
the normal force changes by about (M + m) g (Eq. 4: m l (sin(theta) theta'' +
cos(theta) theta'^2) is of that order in the paper's motions), so the contact lags the
motion by a phase of about w tc, where w [1/s] is the fastest rate at which the motion
(and the normal force) changes:

    w = max(omega_n sqrt(1 + rho),   the pendulum on gravity and the joint's spring
            nu omega_n,              the joint damper's rate, c / (m l^2)
            Omega)                   the excitation (omega omega_n), if any

(omega_n = sqrt(g / l), rho = k / (m g l), nu = c / (m l^2 omega_n): Eq. 6; the PDC has
k = c = 0). The pendulum angle then differs from the exact engine's by about C w tc; the
crossval measures C ~ 0.075 rad at h = 1 (a 1 cm rod at the paper's rho, nu, omega = 1.7:
w tc = 0.053 at tc = 1 ms gives 2.2 mrad, 0.016 at tc = 0.3 ms gives 0.76 mrad), so
the crossval's theta bound (1 mrad, `pd_mujoco.analysis.crossval.THETA_BOUND_RAD`) holds
while w tc <= `MAX_RATE_TIMECONST` = 0.015. The paper's robot has w tc = 0.011 at the
default tc = 1 ms (and every crossval scenario at most that), so its settings stay.

`resolving_contact` keeps the given settings where w tc is small enough, and otherwise
scales tc down to `MAX_RATE_TIMECONST` / w and the step to tc / 2 (MuJoCo's own stability
limit for a solref time constant: tc >= 2 dt); a step below `MIN_TIMESTEP` (over 50 times
the default's steps) is refused with the reason. The step itself (RK4 at dt <= tc / 2)
resolves w with w dt <= 0.0075, far inside RK4's stable and accurate range.
"""

from __future__ import annotations

import dataclasses
import math

from ...params import Params
from .model import ContactSettings

__all__ = ["fastest_rate", "resolving_contact", "MAX_RATE_TIMECONST", "MIN_TIMESTEP"]

#: The largest product of the fastest rate w [1/s] and the contact's time constant [s].
MAX_RATE_TIMECONST = 0.015
#: The smallest step `resolving_contact` chooses [s] (the default's is 0.5 ms).
MIN_TIMESTEP = 1e-5


def fastest_rate(params: Params, system: str = "viscoelastic", excitation_rate: float = 0.0) -> float:
    """w [1/s] of the module docstring: the fastest of the pendulum's natural rate on gravity
    and the spring, the damper's rate, and `excitation_rate` (Omega [rad/s]; 0: none)."""
    nd = params.nondimensional()
    rho, nu = (0.0, 0.0) if system == "pdc" else (nd.rho, nd.nu)
    return max(params.omega_n * math.sqrt(1.0 + rho), nu * params.omega_n, float(excitation_rate))


def resolving_contact(
    params: Params,
    system: str = "viscoelastic",
    excitation_rate: float = 0.0,
    contact: ContactSettings | None = None,
    *,
    where: str = "contact",
) -> ContactSettings:
    """`contact` (default `ContactSettings()`), with tc and the step scaled down where the
    robot's fastest rate needs it (module docstring).

    Raises:
        ValueError: `where`, the rate and the step it would need, when that is below
            `MIN_TIMESTEP`, or when the settings use MuJoCo's direct solref form (negative
            stiffness and damping, not scaled here) and do not resolve the rate.
    """
    contact = ContactSettings() if contact is None else contact
    w = fastest_rate(params, system, excitation_rate)
    tc = contact.solref_timeconst
    if tc > 0 and w * tc <= MAX_RATE_TIMECONST:
        return contact
    need = MAX_RATE_TIMECONST / w
    why = (
        f"{where}: the robot's fastest rate is {w:.4g} 1/s (omega_n sqrt(1 + rho), nu omega_n, the "
        f"excitation): the floor contact must answer within {need:.3g} s"
    )
    if tc <= 0:
        raise ValueError(f"{why}; give solref_timeconst > 0 (the direct form is not scaled)")
    step = min(contact.timestep, need / 2)
    if step < MIN_TIMESTEP:
        raise ValueError(
            f"{why}, at a step of {step:.3g} s, below {MIN_TIMESTEP:g} s (a run of over "
            f"{ContactSettings().timestep / step:.0f} times the default's steps): a robot this fast "
            "is beyond what the MuJoCo engine runs here; use the exact engine"
        )
    return dataclasses.replace(contact, solref_timeconst=need, timestep=step)
