"""Physical parameters of the robot, in SI units, and their Eq. 6 non-dimensional form.

`Params` holds the seven dimensional quantities of SPEC.md (M, m, l, g, mu, k, c). The
non-dimensional groups of the paper's Eq. 6 are

    omega_n = sqrt(g / l)          [rad/s]   time scale: tau = omega_n t
    lambda_ = M / m                [-]       mass ratio
    rho     = k / (m g l)          [-]       spring stiffness
    nu      = c / (m l^2 omega_n)  [-]       damping
    length scale l                 [m]       X = x / l

(`lambda` is a Python keyword, hence `lambda_`.) `Params.from_nondimensional` inverts them
given the dimensional scales m, l and g, to floating point.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from . import checks

# A float or a NumPy array: the SI <-> tau conversions work on both and return the same kind.
_X = TypeVar("_X", float, np.ndarray)

__all__ = ["Params", "Nondimensional", "NONDIMENSIONAL_FIELDS", "PARAM_FIELDS", "SYSTEMS"]

#: Paper values, Section V (SPEC "Paper values").
_PAPER = dict(M=0.5, m=0.05, l=0.3, g=9.81, mu=0.01, rho=1.8, nu=0.6)

PARAM_FIELDS = ("M", "m", "l", "g", "mu", "k", "c")
NONDIMENSIONAL_FIELDS = ("lambda_", "rho", "nu")
#: The two robots: the viscoelastic one and the conventional pendulum-driven cart (k = c = 0).
SYSTEMS = ("viscoelastic", "pdc")


@dataclass(frozen=True)
class Nondimensional:
    """The Eq. 6 groups of a `Params`, plus the scales that undo them.

    Attributes:
        lambda_: M / m, mass ratio [-].
        rho: k / (m g l), non-dimensional joint stiffness [-].
        nu: c / (m l^2 omega_n), non-dimensional joint damping [-].
        mu: Coulomb friction coefficient [-] (already non-dimensional).
        omega_n: sqrt(g / l), the time scale [rad/s]; tau = omega_n t.
        length_m: l, the length scale [m]; X = x / l.
        time_s: 1 / omega_n, seconds per unit of tau [s].
        torque_Nm: m g l, the torque scale [N m]; Eq. 7 is Eq. 3 divided by it.
        force_N: m g, the force scale [N]; Eq. 7 is Eq. 4 divided by it.
    """

    lambda_: float
    rho: float
    nu: float
    mu: float
    omega_n: float
    length_m: float
    time_s: float
    torque_Nm: float
    force_N: float

    # The one SI <-> tau conversion. Each works on floats and NumPy arrays alike; angles need
    # none (theta is the same in both).

    @property
    def speed_m_per_s(self) -> float:
        """l omega_n, the speed scale [m/s]: X' = x' / (l omega_n)."""
        return self.length_m * self.omega_n

    def time_to_tau(self, t: _X) -> _X:
        """tau = omega_n t, from t [s]."""
        return t * self.omega_n

    def time_to_si(self, tau: _X) -> _X:
        """t = tau / omega_n [s], from tau."""
        return tau / self.omega_n

    def rate_to_tau(self, rate: _X) -> _X:
        """d/dtau = (d/dt) / omega_n, from an angular rate [rad/s]."""
        return rate / self.omega_n

    def rate_to_si(self, rate_tau: _X) -> _X:
        """d/dt = omega_n d/dtau [rad/s], from a rate per unit of tau."""
        return rate_tau * self.omega_n

    def length_to_tau(self, x: _X) -> _X:
        """X = x / l, from a length [m]."""
        return x / self.length_m

    def length_to_si(self, X: _X) -> _X:
        """x = X l [m]."""
        return X * self.length_m

    def velocity_to_tau(self, v: _X) -> _X:
        """X' = v / (l omega_n), from a base velocity [m/s]."""
        return v / (self.length_m * self.omega_n)

    def velocity_to_si(self, V: _X) -> _X:
        """v = X' l omega_n [m/s], from X' (multiplied by l, then by omega_n)."""
        return V * self.length_m * self.omega_n

    def state_to_tau(self, theta: _X, theta_dot: _X, x: _X, x_dot: _X) -> tuple[_X, _X, _X, _X]:
        """(theta, theta', X, X') of Eq. 7 from (theta [rad], theta_dot [rad/s], x [m], x_dot [m/s])."""
        return theta, self.rate_to_tau(theta_dot), self.length_to_tau(x), self.velocity_to_tau(x_dot)

    def state_to_si(self, theta: _X, theta_tau: _X, X: _X, X_tau: _X) -> tuple[_X, _X, _X, _X]:
        """(theta [rad], theta_dot [rad/s], x [m], x_dot [m/s]) from Eq. 7's (theta, theta', X, X')."""
        return theta, self.rate_to_si(theta_tau), self.length_to_si(X), self.velocity_to_si(X_tau)


@dataclass(frozen=True)
class Params:
    """Dimensional parameters of the viscoelastic pendulum-driven robot (SI units).

    Attributes:
        M: base mass [kg], > 0.
        m: ball mass [kg], > 0.
        l: rod length, pivot to ball centre [m], > 0.
        g: gravitational acceleration [m/s^2], > 0.
        mu: Coulomb friction coefficient of the base on the floor [-], >= 0.
        k: torsional stiffness of the viscoelastic joint [N m/rad], >= 0.
        c: torsional damping of the viscoelastic joint [N m s/rad], >= 0.

    Bad values raise `ValueError` naming the field and the value: not a finite number, or
    outside the documented range of `checks.RANGES` (each field, and the Eq. 6 groups
    lambda_, rho and nu), which is what the command line accepts too.
    """

    M: float
    m: float
    l: float
    g: float
    mu: float
    k: float
    c: float

    def __post_init__(self):
        for name in PARAM_FIELDS:
            check = checks.positive if name in ("M", "m", "l", "g") else checks.non_negative
            value = check(**{f"Params.{name}": getattr(self, name)})
            object.__setattr__(self, name, checks.in_range(name, value, label=f"Params.{name}"))
        nd = self.nondimensional()
        for name in NONDIMENSIONAL_FIELDS:
            checks.in_range(name, getattr(nd, name), label=f"Params.{name}")

    @classmethod
    def paper(cls) -> Params:
        """The paper's Section V values: M=0.5, m=0.05, l=0.3, g=9.81, mu=0.01, rho=1.8, nu=0.6."""
        p = _PAPER
        return cls.from_nondimensional(
            lambda_=p["M"] / p["m"], rho=p["rho"], nu=p["nu"], mu=p["mu"], m=p["m"], l=p["l"], g=p["g"]
        )

    @classmethod
    def from_nondimensional(
        cls, *, lambda_: float, rho: float, nu: float, mu: float, m: float, l: float, g: float
    ) -> Params:
        """Build from the Eq. 6 groups and the dimensional scales m [kg], l [m], g [m/s^2].

        Inverse of `nondimensional()`: with `nd = p.nondimensional()`,
        `Params.from_nondimensional(lambda_=nd.lambda_, rho=nd.rho, nu=nd.nu, mu=nd.mu,
        m=p.m, l=p.l, g=p.g)` equals `p` to floating point (a few ulp).
        """
        checked = dict(
            zip(
                ("lambda_", "rho", "nu", "mu"),
                checks.finite(**{f"Params.{n}": v for n, v in dict(lambda_=lambda_, rho=rho, nu=nu, mu=mu).items()}),
            )
        )
        scales: dict[str, Any] = {"Params.m": m, "Params.l": l, "Params.g": g}
        m, l, g = checks.positive(**scales)
        omega_n = math.sqrt(g / l)
        return cls(
            M=checked["lambda_"] * m,
            m=m,
            l=l,
            g=g,
            mu=checked["mu"],
            k=checked["rho"] * m * g * l,
            c=checked["nu"] * m * l * l * omega_n,
        )

    @property
    def omega_n(self) -> float:
        """Natural frequency sqrt(g / l) [rad/s]."""
        return math.sqrt(self.g / self.l)

    def nondimensional(self) -> Nondimensional:
        """The Eq. 6 groups and the scales of time, length, torque and force."""
        omega_n = self.omega_n
        return Nondimensional(
            lambda_=self.M / self.m,
            rho=self.k / (self.m * self.g * self.l),
            nu=self.c / (self.m * self.l**2 * omega_n),
            mu=self.mu,
            omega_n=omega_n,
            length_m=self.l,
            time_s=1.0 / omega_n,
            torque_Nm=self.m * self.g * self.l,
            force_N=self.m * self.g,
        )

    def pdc(self) -> Params:
        """The conventional pendulum-driven cart: the same robot with k = c = 0."""
        return dataclasses.replace(self, k=0.0, c=0.0)

    def for_system(self, system: str) -> Params:
        """The parameters `system` runs with: `pdc()` for "pdc", `self` for "viscoelastic".

        Raises:
            ValueError: `system` is not one of `SYSTEMS`.
        """
        if system not in SYSTEMS:
            raise ValueError(f"system must be one of {SYSTEMS}, got {system!r}")
        return self.pdc() if system == "pdc" else self

    def replace(self, **changes: float) -> Params:
        """A copy with some fields changed; non-dimensional names (lambda_, rho, nu) allowed.

        Dimensional and non-dimensional changes are applied in that order: e.g.
        `p.replace(l=0.5, rho=2.0)` sets l first, then k so that rho = 2 at the new l.
        """
        unknown = sorted(set(changes) - set(PARAM_FIELDS) - set(NONDIMENSIONAL_FIELDS))
        if unknown:
            raise ValueError(
                f"unknown parameter {unknown[0]!r}; known: {', '.join(PARAM_FIELDS + NONDIMENSIONAL_FIELDS)}"
            )
        dim = {k: v for k, v in changes.items() if k in PARAM_FIELDS}
        out = dataclasses.replace(self, **dim)
        nd = {k: v for k, v in changes.items() if k in NONDIMENSIONAL_FIELDS}
        if nd:
            groups = dataclasses.asdict(out.nondimensional())
            groups.update(nd)
            out = Params.from_nondimensional(
                lambda_=groups["lambda_"],
                rho=groups["rho"],
                nu=groups["nu"],
                mu=out.mu,
                m=out.m,
                l=out.l,
                g=out.g,
            )
        return out

    def as_dict(self) -> dict[str, float]:
        """The seven fields by name, SI units."""
        return {name: getattr(self, name) for name in PARAM_FIELDS}
