"""The repaired Eq. 8 locomotion profile (SPEC "Synthesised locomotion profile").

Time is in seconds (the paper's Section V runs in the dimensional coordinate), angles in
rad, rates in rad/s. One cycle of the pendulum's angular-velocity target, from rest at
`theta = -theta0`:

    phase  duration  theta_dot_d over local time s in [0, T)
    I      T1        P1 sin(pi s / (2 T1))                 quarter-sine rise 0 -> P1
    II     T2        P1                                    hold
    III    T3        P2 + (P1 - P2) cos(pi s / (2 T3))     quarter-cosine fall P1 -> P2
    IV     T4        P2 (1 - s / T4)                       slow linear fall P2 -> 0
    V      T5        -P3 s / T5                            short linear fall 0 -> -P3
    VI     T6        -P3                                   hold (return at the critical speed)
    VII    T7        -P3 (1 - s / T7)                      linear rise -P3 -> 0

I-III are the progressive stage, V-VII the restoring stage (IV ends the swing at
`theta_max`). Two durations are solved, not chosen: T4 so that the swing ends exactly at
`theta_max`, and T6 so that the cycle closes at `-theta0`. The angle and acceleration are
the closed-form integral and derivative of the rate; the rate is continuous everywhere
(the acceleration jumps at the boundaries of the linear phases). Times past one period
repeat the cycle (t modulo the period), so the angle closes exactly every cycle. The formulas
live once, in the compiled table of `pd_mujoco.targets.curves` (`eq8_table`, `piece_point`):
a `Profile` validates its fields, fills that table and evaluates it, as the eq8 gaits and
the numba kernels do.

How the defaults were chosen (at `Params.paper()`):

- theta0 = pi/3 (the paper's start angle) and theta_max = 1.2 rad (about the paper's
  1.2059 rad).
- T1 = pi / (2 Omega) with the paper's Omega = omega omega_n (omega = 1.7): phase I is the
  quarter period of Eq. 8's sin(omega tau). P1 = 6 rad/s: a peak acceleration
  P1 pi/(2 T1) = 58 rad/s^2, whose drive on the base (m l theta'' = 0.87 N) far exceeds
  the friction mu N = 0.054 N, so the base slides forward in phase I; while it slides its
  momentum is m l cos(theta) theta' minus the friction impulse, so it coasts through II-III.
  T2 = 0.1 s, T3 = 0.15 s: phases I-III sweep 2.0 of the 2.25 rad, so that the slow
  phase IV (0.8 s) is short and the cycle 3.6 s.
- P2 = 1 rad/s: low enough that the slow fall of phase IV (the base has stopped by then)
  keeps |D| below mu N, so the base does not slide back near theta_max
  (`critical_return_speed` refuses a P2 that breaks this).
- T5 = T7 = 0.5 s and, in `Profile.designed_for(params)` (what the scripts and the
  library use when no profile is given, at `Params.paper()`), P3 =
  `critical_return_speed(params, ...)` times (1 - DEFAULT_MARGIN): the largest return speed
  for which the drive on the base, D = m l (cos(theta) theta'' - sin(theta) theta'^2),
  stays within mu N in phases IV-VII (SPEC Eq. 1 stick condition, newtonian N), with a
  20 % margin. `Profile()` itself is a plain value (no design step), with the round
  P3 = 1 rad/s, below that boundary at the paper's values.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import checks
from ..params import Params
from .curves import (
    EQ8_FIELDS,
    EQ8_TABLE_LEN,
    TABLE_PERIOD,
    curve_point,
    curve_values,
    eq8_boundaries,
    eq8_closure,
    eq8_durations,
    eq8_phase,
    eq8_table,
)
from .target import PENDULUM, CurveFace, Value

__all__ = ["Profile", "critical_return_speed", "stick_ratio", "THETA_MAX_LIMIT", "DEFAULT_MARGIN", "PHASES"]

#: Largest allowed swing angle [rad]: beyond pi/2 the ball passes the pivot's horizontal and
#: cos(theta) (the drive's lever) changes sign.
THETA_MAX_LIMIT = math.pi / 2
#: Safety margin of the default return speed below the critical boundary [-].
DEFAULT_MARGIN = 0.2
PHASES = ("I", "II", "III", "IV", "V", "VI", "VII")
#: The paper's Section V excitation frequency, non-dimensional (SPEC "Paper values").
_PAPER_OMEGA = 1.7


def _default_T1() -> float:
    return math.pi / (2 * _PAPER_OMEGA * Params.paper().omega_n)


@dataclass(frozen=True)
class Profile(CurveFace):
    """One repaired Eq. 8 cycle, repeated (module docstring has the phases).

    Attributes (chosen):
        P1: peak forward rate [rad/s], > P2.
        P2: rate at the end of phase III [rad/s], > 0.
        P3: return speed [rad/s], > 0; `Profile.designed_for(params)` sets it to
            `critical_return_speed(params, ...)` * (1 - DEFAULT_MARGIN).
        T1, T2, T3, T5, T7: durations of phases I, II, III, V, VII [s], > 0.
        theta0: the cycle starts and ends at rest at theta = -theta0 [rad], 0 < theta0 < pi/2.
        theta_max: the swing's end angle [rad], -theta0 < theta_max <= THETA_MAX_LIMIT.
    Derived: T4 (swing ends at theta_max), T6 (cycle closes), `durations`, `boundaries`,
    `period`, `table` (the compiled curve). An infeasible choice raises `ValueError` naming
    the value. A `pd_mujoco.targets.target.Target` that drives the pendulum.
    """

    P1: float = 6.0
    P2: float = 1.0
    P3: float = 1.0
    T1: float = field(default_factory=_default_T1)
    T2: float = 0.1
    T3: float = 0.15
    T5: float = 0.5
    T7: float = 0.5
    theta0: float = math.pi / 3
    theta_max: float = 1.2

    if TYPE_CHECKING:
        _table: ClassVar[np.ndarray]  # the compiled curve, set by __post_init__ (not a field)

    def __post_init__(self):
        for name in ("P1", "P2", "T1", "T2", "T3", "T5", "T7", "theta0"):
            object.__setattr__(self, name, checks.positive(**{f"Profile.{name}": getattr(self, name)}))
        if self.P1 <= self.P2:
            raise ValueError(f"Profile.P1 = {self.P1!r} must exceed P2 = {self.P2!r}")
        if self.theta0 >= THETA_MAX_LIMIT:
            raise ValueError(f"Profile.theta0 = {self.theta0!r} must be below {THETA_MAX_LIMIT!r} rad")
        object.__setattr__(self, "theta_max", checks.finite(**{"Profile.theta_max": self.theta_max}))
        if self.theta_max > THETA_MAX_LIMIT:
            raise ValueError(f"Profile.theta_max = {self.theta_max!r} exceeds the limit {THETA_MAX_LIMIT!r} rad")
        if self.theta_max <= -self.theta0:
            raise ValueError(f"Profile.theta_max = {self.theta_max!r} must exceed -theta0 = {-self.theta0!r}")
        object.__setattr__(self, "P3", checks.positive(**{"Profile.P3": self.P3}))
        x = np.array([getattr(self, n) for n in EQ8_FIELDS], dtype=float)
        rise13, T4, T6 = eq8_closure(x)
        if T4 <= 0:
            raise ValueError(
                f"Profile.theta_max = {self.theta_max!r} is reached before phase IV (phases I-III alone swing "
                f"{rise13!r} rad of the {self.rise!r} rad): infeasible, T4 = {T4!r} s"
            )
        if T6 < 0:
            raise ValueError(
                f"Profile.P3 = {self.P3!r} rad/s returns {self.rise!r} rad faster than phases V and VII allow: "
                f"T6 = {T6!r} s < 0"
            )
        table = np.zeros(EQ8_TABLE_LEN)
        eq8_table(x, table)
        object.__setattr__(self, "_table", table)

    @classmethod
    def designed_for(cls, params: Params, **chosen: float) -> Profile:
        """The profile of the `chosen` fields (the defaults for the others) whose return speed
        is designed for `params`: P3 = `critical_return_speed(params, ...)` * (1 - DEFAULT_MARGIN).

        `Profile.designed_for(Params.paper())` is the default profile of the scripts and
        the library. Costs a bisection (about 0.2 s).

        Raises:
            ValueError: a bad field, P3 among `chosen`, or no critical return speed exists.
        """
        if "P3" in chosen:
            raise ValueError("Profile.designed_for designs P3: give the other fields only (or use Profile(P3=...))")
        plain = cls(**chosen)
        try:
            critical = critical_return_speed(params, plain)
        except ValueError as e:
            raise ValueError(
                f"Profile.P3 is not given and its default (the critical return speed) does not "
                f"exist: {e}; give P3 explicitly"
            ) from None
        return dataclasses.replace(plain, P3=(1 - DEFAULT_MARGIN) * critical)

    # --- derived quantities ------------------------------------------------------------
    @property
    def table(self) -> np.ndarray:
        """The compiled curve (`pd_mujoco.targets.curves.eq8_table`) that every
        evaluation reads."""
        return self._table

    @property
    def rise(self) -> float:
        """Swing of the progressive stage, theta_max + theta0 [rad]."""
        return self.theta_max + self.theta0

    @property
    def T4(self) -> float:
        """Phase IV duration [s], solved so that the swing ends at theta_max."""
        return self.durations[3]

    @property
    def T6(self) -> float:
        """Phase VI duration [s], solved so that the cycle closes at -theta0."""
        return self.durations[5]

    @property
    def durations(self) -> tuple[float, ...]:
        """(T1, ..., T7) [s]."""
        return eq8_durations(self._table)

    @property
    def boundaries(self) -> np.ndarray:
        """(8,) phase start times of one cycle, 0 .. period [s]."""
        return eq8_boundaries(self._table)

    @property
    def period(self) -> float:
        """Duration of one cycle [s]."""
        return float(self._table[TABLE_PERIOD])

    @property
    def drives(self) -> str:
        """The profile prescribes the pendulum angle (`pd_mujoco.targets.target.PENDULUM`)."""
        return PENDULUM

    # --- evaluation (the compiled table, `pd_mujoco.targets.curves`) ---------------------
    @staticmethod
    def _times(t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if np.any(~np.isfinite(t)) or np.any(t < 0):
            raise ValueError(f"profile time must be finite and >= 0 s, got {t!r}")
        return t

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        """(theta_d, theta_dot_d, theta_ddot_d) at t [s] (>= 0), in one evaluation: floats for
        a scalar t, else arrays of t's shape (`angle`, `velocity`, `acceleration` are its parts;
        the acceleration is right-continuous at phase boundaries)."""
        if isinstance(t, float) and math.isfinite(t) and t >= 0:  # the controllers' per-step call
            return curve_point(self._table, t)
        return curve_values(self._table, self._times(t))

    def phase(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """Phase index 1..7 (I..VII) at t."""
        k = eq8_phase(self._table, self._times(t))[1]
        return int(k) if np.ndim(k) == 0 else k

    def restoring(self, t: ArrayLike) -> bool | NDArray[np.bool_]:
        """True in the restoring stage (phases V-VII) at t."""
        return self.phase(t) >= 5

    def cycle(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """Cycle index 0, 1, ... at t."""
        c = eq8_phase(self._table, self._times(t))[0]
        return int(c) if np.ndim(c) == 0 else c

    # --- feasibility against the model ---------------------------------------------------
    def check_restoring(self, params: Params, margin: float = 0.0) -> None:
        """Refuse (ValueError naming P3) a return too fast for the base to stay still.

        The base, at rest, stays stuck while |D| <= (1 - margin) mu N over phases IV-VII.
        """
        limit = critical_return_speed(params, self, margin=margin)
        if self.P3 > limit:
            raise ValueError(
                f"Profile.P3 = {self.P3!r} rad/s exceeds the critical boundary {limit!r} rad/s at which the base "
                f"stays stationary in the restoring stage (margin {margin!r}, mu = {params.mu!r})"
            )

    # --- serialisation -----------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-able dict: the chosen fields plus the derived durations (for reading only)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d.update(T4=self.T4, T6=self.T6, period=self.period, time_unit="s")
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Profile:
        """Inverse of `to_dict` (derived keys ignored; missing fields take their defaults,
        and a missing or null P3 is designed for `Params.paper()`, see `designed_for`)."""
        if not isinstance(d, dict):
            raise ValueError(f"a profile must be a JSON object, got {type(d).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names - {"T4", "T6", "period", "time_unit"})
        if unknown:
            raise ValueError(f"unknown profile field {unknown[0]!r}; known: {', '.join(sorted(names))}")
        chosen = {k: v for k, v in d.items() if k in names}
        if chosen.get("P3") is None:
            chosen.pop("P3", None)
            profile = cls.designed_for(Params.paper(), **chosen)
        else:
            profile = cls(**chosen)
        derived = profile.to_dict()
        for key in sorted({"T4", "T6", "period", "time_unit"} & set(d)):  # outputs, not inputs: must agree
            given, own = d[key], derived.get(key)
            same = given == own or (
                isinstance(given, (int, float))
                and isinstance(own, (int, float))
                and math.isclose(given, own, rel_tol=1e-9, abs_tol=1e-12)
            )
            if not same:
                raise ValueError(
                    f"profile field {key!r} = {given!r} disagrees with the {own!r} the other fields "
                    f"give; it is derived, not an input: drop it or change the fields it comes from"
                )
        return profile


def stick_ratio(params: Params, theta: ArrayLike, theta_dot: ArrayLike, theta_ddot: ArrayLike) -> np.ndarray:
    """|D| / (mu N) for a base held at rest with the pendulum moving as given [-].

    D = m l (cos(theta) theta'' - sin(theta) theta'^2) is the pendulum's drive on the base
    and N = (M + m) g - m l (sin(theta) theta'' + cos(theta) theta'^2) the newtonian normal
    force (SPEC Eq. 1); the base stays stuck where the ratio is <= 1. inf where mu N <= 0.
    Vectorised over samples, it restates `pd_mujoco.engines.exact`'s stick-mode D and N:
    tests/targets/test_profile.py::test_stick_ratio_is_the_references_friction_over_mu_n holds
    it to a reference run.
    """
    m, l = params.m, params.l
    th, w, a = (np.asarray(v, dtype=float) for v in (theta, theta_dot, theta_ddot))
    D = m * l * (np.cos(th) * a - np.sin(th) * w * w)
    N = (params.M + m) * params.g - m * l * (np.sin(th) * a + np.cos(th) * w * w)
    cap = params.mu * N
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cap > 0, np.abs(D) / np.where(cap > 0, cap, 1.0), np.inf)


def critical_return_speed(
    params: Params, profile: Profile | None = None, *, margin: float = 0.0, samples: int = 4000
) -> float:
    """The largest P3 [rad/s] for which the base stays stationary in phases IV-VII.

    The paper's "critical boundary": with everything else of `profile` kept (its P3
    replaced), the largest return speed such that `stick_ratio <= 1 - margin` on `samples`
    points of each of phases IV-VII, found by bisection (the ratio grows with P3: the
    accelerations scale with it and the centripetal term with its square). Phase IV
    does not depend on P3; if it alone breaks the bound the profile is refused.

    Args:
        params: the model's parameters (only M, m, l, g, mu enter).
        profile: the profile whose other values are kept; `Profile()`'s if None.
        margin: safety margin in [0, 1).
    """
    if not (isinstance(margin, (int, float)) and 0 <= margin < 1):
        raise ValueError(f"margin must be in [0, 1), got {margin!r}")
    if params.mu <= 0:
        raise ValueError(f"mu = {params.mu!r}: without friction the base cannot stay stationary")
    source = profile if profile is not None else Profile()
    base = {f.name: getattr(source, f.name) for f in fields(Profile)}
    bound = 1.0 - margin
    # The fastest return that still closes (T6 = 0), with the chosen P1, P2, T's.
    template = Profile(**{**base, "P3": 1.0})
    p3_max = template.rise / (0.5 * (template.T5 + template.T7))

    def worst(p3: float) -> float:
        prof = Profile(**{**base, "P3": p3})
        b = prof.boundaries
        t = np.concatenate([np.linspace(b[k], b[k + 1], samples, endpoint=k == 6) for k in range(3, 7)])
        t = np.minimum(t, np.nextafter(prof.period, 0))
        return float(np.max(stick_ratio(params, *prof.reference(t))))

    if worst(p3_max * 1e-9) > bound:
        raise ValueError(
            f"phase IV alone breaks the base's stick (|D|/(mu N) = {worst(p3_max * 1e-9)!r} > {bound!r}): "
            f"lower Profile.P2 = {base['P2']!r} or raise mu = {params.mu!r}"
        )
    if worst(p3_max) <= bound:
        return p3_max
    lo, hi = p3_max * 1e-9, p3_max
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if worst(mid) <= bound else (lo, mid)
    return lo
