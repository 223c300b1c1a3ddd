"""Gaits: periodic pendulum trajectories theta(t), or motor-angle schedules theta_m(t).

A gait is what one design repeats every cycle (SPEC "Gait design"):

| design         | the gait prescribes        | motor torque                               |
| -------------- | -------------------------- | ------------------------------------------ |
| `pdc`          | theta(t) (tracked, k = c = 0) | u                                       |
| `viscoelastic` | theta(t) (tracked, theta_m = 0) | u                                     |
| `series`       | theta_m(t) (u = 0)         | k (theta_m - theta) + c (theta_m' - theta') |

Two families of curves, both periodic with a free period:

- `eq8`: the repaired Eq. 8 seven-phase profile (`pd_mujoco.targets.eq8.Profile`), free
  parameters `EQ8_FIELDS` inside `EQ8_BOUNDS`. The cycle starts and ends at rest at
  -theta0.
- `spline`: a periodic cubic spline (C2: angle, rate and acceleration continuous, also
  across the cycle boundary) through K equally spaced knots of one cycle, with the period
  T [s] free: parameters `{"period": T, "knots": [theta_0, ..., theta_{K-1}]}` [rad], knot
  j at t = j T / K.

Both are compiled into a flat float table (`Gait.table`) that the numba evaluator
(`pd_mujoco.design.gait_eval`) and the analysis kernel read with `curve_point`; the Python side
(`Gait.reference`, `angle`, ...) reads the same table, so the closed loop in MuJoCo tracks
exactly the curve that was evaluated. A gait is a `pd_mujoco.targets.target.Target` whose
`drives` says what its curve prescribes (the motor angle for series, else the pendulum
angle). A gait is saved as JSON:
`{"family", "design", "period", "parameters"}` (`Gait.to_dict` / `Gait.load`).

Table layout (`TABLE_*` offsets): [family code, period, ...]; eq8 continues with
P1, P2, P3, T1..T7, the 8 phase boundaries and the 7 phase start angles; spline with
K, the knot spacing h, the K knot values and their K second derivatives."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..io import atomic_write
from ..params import Params
from .curves import (
    EQ8_FIELDS,
    EQ8_TABLE_LEN,
    TABLE_PERIOD,
    curve_point,
    curve_values,
    eq8_phase,
    eq8_table,
    spline_table,
)
from .eq8 import Profile
from .target import MOTOR, PENDULUM, CurveFace, Value

__all__ = [
    "Gait",
    "GAIT_FILE_FIELDS",
    "DESIGNS",
    "FAMILIES",
    "EQ8_FIELDS",
    "EQ8_BOUNDS",
    "SPLINE_PERIOD_BOUNDS",
    "SPLINE_KNOT_BOUNDS",
    "DEFAULT_KNOTS",
    "design_system",
    "design_params",
    "holding_torque",
    "THETA0_MIN",
    "check_kind",
]


DESIGNS = ("pdc", "viscoelastic", "series")


FAMILIES = ("eq8", "spline")


#: Their bounds [rad, rad, rad/s x 3, s x 5]. theta_max < pi/2 (THETA_MAX_LIMIT) keeps the
#: lever cos(theta) positive; the rates and durations span well beyond the default profile
#: (P1 6 rad/s, T's 0.1-0.5 s). The floors are not limits of the robot, and sit below where
#: the motor or the rules bind (`pd_mujoco.motor`; the rates and theta_max reach 1/50 of the
#: slowest answer's): T2 = 0 (no hold) is a six-phase profile and theta0 =
#: 0 a start upright; as T1, T3, T5 or T7 shrink towards 0.1 ms the rate step they make costs
#: the motor's rotor torque (~ J_r / T) and the torque's rate (~ 1 / T^2) meets its slew
#: limit long before the floor.
#: Two more conditions are structural: P2 < P1, and the derived T4 > 0, T6 >= 0.
EQ8_BOUNDS = {
    "theta0": (0.0, 1.45),
    "theta_max": (0.02, 1.55),
    "P1": (0.02, 25.0),
    "P2": (0.01, 25.0),
    "P3": (0.01, 25.0),
    "T1": (0.0001, 1.0),
    "T2": (0.0, 1.0),
    "T3": (0.0001, 1.0),
    "T5": (0.0001, 1.5),
    "T7": (0.0001, 1.5),
}


THETA0_MIN = EQ8_BOUNDS["theta0"][0]


#: Spline family: period [s] and knot values [rad] (theta for pdc/viscoelastic, theta_m
#: for series, whose motor side may wind further than the pendulum).
SPLINE_PERIOD_BOUNDS = (0.3, 8.0)


SPLINE_KNOT_BOUNDS = {"pdc": (-1.55, 1.55), "viscoelastic": (-1.55, 1.55), "series": (-3.0, 3.0)}


DEFAULT_KNOTS = 8


def check_kind(design: str, family: str) -> None:
    """Refuse (ValueError naming the value) a design not in `DESIGNS` or a family not in
    `FAMILIES`."""
    if design not in DESIGNS:
        raise ValueError(f"gait design must be one of {', '.join(DESIGNS)}, got {design!r}")
    if family not in FAMILIES:
        raise ValueError(f"gait family must be one of {', '.join(FAMILIES)}, got {family!r}")


def design_system(design: str) -> str:
    """The robot (`params.SYSTEMS`) a design runs on, the one design -> system mapping: "pdc"
    for pdc, "viscoelastic" for the two spring designs (viscoelastic; series, whose motor
    drives the spring's far end)."""
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, got {design!r}")
    return "pdc" if design == "pdc" else "viscoelastic"


def design_params(params: Params, design: str) -> Params:
    """The parameters a design runs with: `Params.for_system` of its `design_system`."""
    return params.for_system(design_system(design))


def holding_torque(params: Params, design: str, theta: float) -> float:
    """|motor torque| [N m] that holds the pendulum at rest at angle `theta` [rad].

    pdc: m g l |sin(theta)|; viscoelastic: |m g l sin(theta) - k theta| (the parallel
    spring helps); series: the spring carries gravity's torque, m g l |sin(theta)|.
    """
    p = design_params(params, design)
    gravity = p.m * p.g * p.l * math.sin(theta)
    return abs(gravity - p.k * theta) if design == "viscoelastic" else abs(gravity)


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    return float(value)


#: The fields a gait file may hold: the gait (`Gait.to_dict`), the optimiser's claims, the
#: start-up cycles, the provenance, and the joint a co-design chose for it.
GAIT_FILE_FIELDS = ("family", "design", "period", "parameters", "claimed", "startup", "provenance", "joint")


@dataclass(frozen=True)
class Gait(CurveFace):
    """One periodic gait of one design (module docstring).

    Attributes:
        family: "eq8" or "spline".
        design: "pdc", "viscoelastic" or "series".
        parameters: eq8: the `EQ8_FIELDS` by name (SI); spline: {"period": T [s],
            "knots": [rad, ...] (K >= 4)}.
    Derived: `period` [s], `table` (the compiled curve). Out-of-bounds or infeasible
    parameters raise `ValueError` naming the value.
    """

    family: str
    design: str
    parameters: dict
    table: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_kind(self.design, self.family)
        if not isinstance(self.parameters, dict):
            raise ValueError(f"gait parameters must be an object, got {type(self.parameters).__name__}")
        if self.family == "eq8":
            unknown = sorted(set(self.parameters) - set(EQ8_FIELDS))
            missing = [n for n in EQ8_FIELDS if n not in self.parameters]
            if unknown or missing:
                raise ValueError(
                    f"eq8 gait parameters: unknown {unknown!r}, missing {missing!r}; expected {', '.join(EQ8_FIELDS)}"
                )
            x = np.array([_number(f"eq8 gait parameter {n}", self.parameters[n]) for n in EQ8_FIELDS])
            for n, v in zip(EQ8_FIELDS, x):
                lo, hi = EQ8_BOUNDS[n]
                if not lo <= v <= hi:
                    raise ValueError(f"eq8 gait parameter {n} = {float(v)!r} is outside its bounds [{lo}, {hi}]")
            table = np.zeros(EQ8_TABLE_LEN)
            bad = eq8_table(x, table)
            if bad > 0:
                raise ValueError(
                    f"eq8 gait {dict(zip(EQ8_FIELDS, x.tolist()))} is infeasible: it needs P2 < P1 "
                    f"and a swing that reaches theta_max in phase IV and returns in phases V-VII "
                    f"(violation {bad:.3g})"
                )
            params = dict(zip(EQ8_FIELDS, x.tolist()))
        else:
            if set(self.parameters) != {"period", "knots"}:
                raise ValueError(
                    f"spline gait parameters must be exactly 'period' and 'knots', got {sorted(self.parameters)!r}"
                )
            T = _number("spline gait period", self.parameters["period"])
            lo, hi = SPLINE_PERIOD_BOUNDS
            if not lo <= T <= hi:
                raise ValueError(f"spline gait period = {T!r} s is outside its bounds [{lo}, {hi}]")
            knots = self.parameters["knots"]
            if not isinstance(knots, (list, tuple)) or len(knots) < 4:
                raise ValueError(f"spline gait knots must be a list of >= 4 angles, got {knots!r}")
            y = np.array([_number(f"spline gait knot {j}", v) for j, v in enumerate(knots)])
            klo, khi = SPLINE_KNOT_BOUNDS[self.design]
            out = np.flatnonzero((y < klo) | (y > khi))
            if out.size:
                raise ValueError(f"spline gait knot {int(out[0])} = {float(y[out[0]])!r} rad is outside [{klo}, {khi}]")
            table = np.zeros(4 + 2 * y.size)
            spline_table(T, y, table)
            params = {"period": T, "knots": y.tolist()}
        object.__setattr__(self, "parameters", params)
        object.__setattr__(self, "table", table)

    # --- construction ------------------------------------------------------------------
    @classmethod
    def from_profile(cls, profile: Profile, design: str = "viscoelastic") -> Gait:
        """The eq8 gait of an existing `Profile` (its P3 made explicit)."""
        return cls("eq8", design, {n: getattr(profile, n) for n in EQ8_FIELDS})

    @classmethod
    def default(cls, design: str, family: str = "eq8", knots: int = DEFAULT_KNOTS) -> Gait:
        """The design's reference gait: the default Eq. 8 profile
        (`Profile.designed_for(Params.paper())`); for the spline family, the spline through
        that profile's angle at `knots` equally spaced times of its period."""
        eq8 = cls.from_profile(Profile.designed_for(Params.paper()), design)
        if family == "eq8":
            return eq8
        t = np.arange(knots) * eq8.period / knots
        return cls("spline", design, {"period": eq8.period, "knots": np.asarray(eq8.angle(t)).tolist()})

    # --- evaluation ----------------------------------------------------------------------
    @property
    def period(self) -> float:
        """Cycle duration [s]."""
        return float(self.table[TABLE_PERIOD])

    @property
    def theta0(self) -> float:
        """Minus the curve's angle at the cycle start [rad] (eq8: the start at rest at -theta0)."""
        return -self.start[0]

    @property
    def start(self) -> tuple[float, float]:
        """(angle [rad], rate [rad/s]) of the curve at t = 0."""
        a, w, _ = curve_point(self.table, 0.0)
        return float(a), float(w)

    @property
    def drives(self) -> str:
        """What the curve prescribes (`pd_mujoco.targets.target`): the motor angle (`MOTOR`)
        for a series gait, else the pendulum angle (`PENDULUM`)."""
        return MOTOR if self.design == "series" else PENDULUM

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        """(angle, rate, acceleration) at t [s] (any t: periodic): floats for a scalar t,
        else arrays of t's shape (`angle`, `velocity`, `acceleration` are its parts;
        `restoring` is where the rate is negative)."""
        if isinstance(t, float):  # the controllers' per-step call
            return curve_point(self.table, t)
        return curve_values(self.table, t)

    def phase(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """eq8: the phase index 1..7 (I..VII) at t [s] (an int for a scalar t, else an array);
        a spline gait has no phases (ValueError)."""
        if self.family != "eq8":
            raise ValueError("a spline gait has no phases")
        k = eq8_phase(self.table, t)[1]
        return int(k) if np.ndim(k) == 0 else k

    def vector(self) -> np.ndarray:
        """The free parameters as one vector: eq8 `EQ8_FIELDS`; spline (period, knots...)."""
        if self.family == "eq8":
            return np.array([self.parameters[n] for n in EQ8_FIELDS])
        return np.array([self.parameters["period"], *self.parameters["knots"]])

    @classmethod
    def from_vector(cls, family: str, design: str, x: Sequence[float] | np.ndarray) -> Gait:
        """Inverse of `vector`."""
        x = [float(v) for v in x]
        if family == "eq8":
            return cls("eq8", design, dict(zip(EQ8_FIELDS, x)))
        return cls(family, design, {"period": x[0], "knots": x[1:]})

    # --- JSON ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """{"family", "design", "period" [s], "parameters"} (JSON-able)."""
        return {"family": self.family, "design": self.design, "period": self.period, "parameters": self.parameters}

    @classmethod
    def from_dict(cls, d: dict) -> Gait:
        """Inverse of `to_dict` ("period" is derived and checked against the parameters)."""
        if not isinstance(d, dict):
            raise ValueError(f"a gait must be a JSON object, got {type(d).__name__}")
        unknown = sorted(set(d) - set(GAIT_FILE_FIELDS))
        if unknown:
            raise ValueError(f"unknown gait field {unknown[0]!r}; known: {', '.join(GAIT_FILE_FIELDS)}")
        if "claimed" in d and not isinstance(d["claimed"], dict):
            raise ValueError(f"gait field 'claimed' must be an object, got {type(d['claimed']).__name__}")
        missing = [k for k in ("family", "design", "parameters") if k not in d]
        if missing:
            raise ValueError(f"gait is missing {missing[0]!r}")
        gait = cls(d["family"], d["design"], d["parameters"])
        if "period" in d:
            period = _number("gait period", d["period"])
            if abs(period - gait.period) > 1e-9 * max(1.0, gait.period):
                raise ValueError(f"gait period = {period!r} s disagrees with its parameters' {gait.period!r} s")
        return gait

    @staticmethod
    def is_gait_dict(d: object) -> bool:
        """Whether a JSON object is a gait (it has "family" and "parameters"), not a profile."""
        return isinstance(d, dict) and "family" in d and "parameters" in d

    def save(self, path: str | Path, claimed: dict | None = None, **extra: object) -> None:
        """Write the gait JSON to `path` (whole or not at all), with the optimiser's claimed
        figures (`claimed`: the settled start state and the evaluator's per-cycle figures,
        read back by `claims_of`) if given, and `extra` fields ("startup": the start-up
        cycles' parameters, `startup_of`; "provenance"; "joint": a co-designed joint's k, c and
        params, `pd_mujoco.studies.codesign`)."""
        d = self.to_dict() if claimed is None else {**self.to_dict(), "claimed": claimed}
        d.update(extra)
        atomic_write(path, json.dumps(d, indent=2, allow_nan=False) + "\n")

    def startup_of(self, d: object) -> tuple:
        """The start-up cycles (`Gait`s) a gait JSON object of this gait carries ("startup"),
        () if none; a malformed one raises ValueError."""
        cycles = d.get("startup", []) if isinstance(d, dict) else []
        if not isinstance(cycles, list):
            raise ValueError(f"gait field 'startup' must be a list of cycle parameters, got {type(cycles).__name__}")
        out = []
        for k, p in enumerate(cycles):
            try:
                out.append(Gait(self.family, self.design, p))
            except ValueError as e:
                raise ValueError(f"start-up cycle {k + 1}: {e}") from None
        return tuple(out)

    @staticmethod
    def claims_of(d: object) -> dict | None:
        """The "claimed" object of a gait JSON object (`save`), or None."""
        return d.get("claimed") if isinstance(d, dict) else None

    @classmethod
    def load(cls, path: str | Path) -> Gait:
        """Read a gait JSON file; a missing, unreadable or malformed file raises ValueError."""
        try:
            d = json.loads(Path(path).read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ValueError(f"gait file {str(path)!r}: {e}") from None
        try:
            return cls.from_dict(d)
        except ValueError as e:
            raise ValueError(f"gait file {str(path)!r}: {e}") from None
