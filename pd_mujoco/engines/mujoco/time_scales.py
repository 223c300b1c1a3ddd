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
resolves w with w dt <= 0.0075, far inside RK4's stable and accurate range. The frictional
rows' damping b is scaled with tc (the default's b tc = 2): it sets how long the friction
takes to hold or turn the base (1 / b), and a robot w times faster needs it w times sooner
(a 3 cm rod with a base 36 x lighter than its ball, w = 550 1/s, crept 0.12 mm in two
periods at b = 2000 1/s, 11.7 x its x bound; at b = 2 / tc 0.32 x).

The frictional rows leak. Where the exact base sticks, MuJoCo's holds it only to a
fraction R_f / (A_f + R_f) of its free horizontal acceleration (then damped by b): R_f =
R_n / impratio, R_n = (1 - d) / d A_n (d the impedance), and the inverse masses of the
normal and frictional rows, A_n = (M + m sin^2 theta) / ((M + m) M) and A_f = (M + m
cos^2 theta) / ((M + m) M), differ by up to A_n / A_f = 1 + 1 / lambda (lambda = M / m). At
the default (d = 0.001, impratio 1e4) R_f / A_f is at most 0.11 (a leak of 0.10) for
lambda >= 10 (the paper's robot), but 3.5 (a leak of 0.78) for a base 30 x lighter than its ball, and its creep and the
theta'' it adds (x'' enters Eq. 3) exceed the bounds (a 1.65 cm rod at lambda = 0.27: x 2.1
x its bound). `resolving_contact` therefore raises impratio by (1 + 1 / lambda) / (1 + 1 /
`LAMBDA_REF`) where lambda < `LAMBDA_REF`, which holds the leak at the paper's.

The floor gives. The normal row holds the base at a depth of about tc^2 A_n N under a load N,
so a change of N moves the pivot, and its vertical acceleration enters theta'' as m l sin(theta)
z'' (Eq. 3 with the base's z): the pendulum's angle then misses the exact engine's by about 1
rad x (the give / l) (measured: a 2.4 cm rod with a 6 kg ball on a 0.18 kg base, snapping
from rest under its spring to N = 72 (M + m) g: a give of 5e-3 l, theta 4.8 mrad off).
`floor_give` estimates it from the start's load (the pendulum released at theta_0 under the
inputs at t = 0, its base held), with tc no shorter than MuJoCo's own floor on it: MuJoCo caps
the normal row's stiffness 1 / (dmax tc)^2 at 1 / mjMINVAL = 1e15, so a time constant below
1 / (dmax sqrt(1e15)) (31.6 us at dmax = 0.001) acts as that one (`effective_timeconst`).
The crossval refuses a robot whose give exceeds `MAX_FLOOR_GIVE_L` (of l).
"""

from __future__ import annotations

import dataclasses
import math

from ...params import Params
from .model import ContactSettings

__all__ = [
    "fastest_rate",
    "resolving_contact",
    "effective_timeconst",
    "floor_give",
    "MAX_RATE_TIMECONST",
    "MIN_TIMESTEP",
    "LAMBDA_REF",
    "MAX_FLOOR_GIVE_L",
]

#: The largest product of the fastest rate w [1/s] and the contact's time constant [s].
MAX_RATE_TIMECONST = 0.015
#: The smallest step `resolving_contact` chooses [s] (the default's is 0.5 ms).
MIN_TIMESTEP = 1e-5
#: The mass ratio M / m down to which the default impratio holds the frictional rows' leak
#: (module docstring): the paper's robot's.
LAMBDA_REF = 10.0
#: The largest give of the floor under the start's load the crossval runs [l] (module
#: docstring: theta misses by about 1 rad x the give / l, so half the 1 mrad bound).
MAX_FLOOR_GIVE_L = 5e-4
#: MuJoCo's cap on a constraint's stiffness [1/s^2]: 1 / mjMINVAL.
_MAX_STIFFNESS = 1e15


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
    """`contact` (default `ContactSettings()`), with tc, the step and the friction damping
    scaled down (b up) where the robot's fastest rate needs it, and impratio raised where its
    base is lighter than `LAMBDA_REF` balls (module docstring).

    Raises:
        ValueError: `where`, the rate and the step it would need, when that is below
            `MIN_TIMESTEP`, or when the settings use MuJoCo's direct solref form (negative
            stiffness and damping, not scaled here) and do not resolve the rate.
    """
    contact = ContactSettings() if contact is None else contact
    lam = params.nondimensional().lambda_
    if lam < LAMBDA_REF:  # the frictional rows' leak held at the paper robot's (module docstring)
        contact = dataclasses.replace(contact, impratio=contact.impratio * (1 + 1 / lam) / (1 + 1 / LAMBDA_REF))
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
    return dataclasses.replace(
        contact, solref_timeconst=need, timestep=step, friction_damping=contact.friction_damping * tc / need
    )


def effective_timeconst(contact: ContactSettings) -> float:
    """The normal row's time constant [s] MuJoCo acts on: `contact.solref_timeconst`, or the
    shortest its stiffness cap allows, 1 / (dmax dampratio sqrt(1e15)), if that is longer
    (positive solref only)."""
    dmax = contact.solimp[1]
    return max(contact.solref_timeconst, 1.0 / (dmax * contact.solref_dampratio * math.sqrt(_MAX_STIFFNESS)))


def floor_give(
    params: Params, contact: ContactSettings, theta0: float, inputs0: tuple, system: str = "viscoelastic"
) -> float:
    """The floor's give [m] from the weight's depth to the start's: tc^2 A_n |N_0 - (M + m) g|
    (module docstring), tc = `effective_timeconst`, A_n = (M + m sin^2 theta_0) / ((M + m) M).

    N_0 is the exact engine's normal force at the start: the pendulum at `theta0` at rest, its
    base held, under `inputs0` = (u [N m], theta_m [rad], theta_m_dot [rad/s]) at t = 0:
    theta'' = (u + k (theta_m - theta_0) + c theta_m' + m g l sin(theta_0)) / (m l^2), N_0 =
    (M + m) g - m l sin(theta_0) theta'', at least 0 (the floor cannot pull: below, the exact
    engine stops at a lift-off at once).
    """
    p = params.for_system(system)
    u, theta_m, theta_m_dot = (float(v) for v in inputs0)
    s = math.sin(theta0)
    theta_dd = (u + p.k * (theta_m - theta0) + p.c * theta_m_dot + p.m * p.g * p.l * s) / (p.m * p.l**2)
    weight = (p.M + p.m) * p.g
    n0 = max(weight - p.m * p.l * s * theta_dd, 0.0)
    a_n = (p.M + p.m * s**2) / ((p.M + p.m) * p.M)
    return effective_timeconst(contact) ** 2 * a_n * abs(n0 - weight)
