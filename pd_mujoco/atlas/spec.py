"""The atlas grid: axes, fixed values, chunks (AtlasSpec), parsed from NAME=VALUE text."""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import checks
from ..analysis import classify as C
from ..analysis import settle as S
from ..analysis.bifurcation import make_case
from ..engines.exact import NORMAL_FORCES
from ..engines.sweeps import sweep_engine
from ..folders import MARKER
from ..targets.excitation import EXCITATION_MODES

__all__ = [
    "AXES",
    "NUMERIC_AXES",
    "CATEGORICAL_AXES",
    "DEFAULTS",
    "START_BOX",
    "DEFAULT_CHUNK_POINTS",
    "LABELS",
    "AtlasSpec",
    "parse_axis",
    "parse_fixed",
]


NUMERIC_AXES = ("h", "omega", "rho", "nu", "lambda_", "mu")


CATEGORICAL_AXES = {"excitation": EXCITATION_MODES, "normal_force": NORMAL_FORCES}


AXES = NUMERIC_AXES + tuple(CATEGORICAL_AXES)


#: Values of what no axis sweeps and `fixed` leaves out (the paper's; SPEC "Paper values").
DEFAULTS = {
    "h": 1.0,
    "omega": 1.7,
    "rho": 1.8,
    "nu": 0.6,
    "lambda_": 10.0,
    "mu": 0.01,
    "excitation": "motor_angle",
    "normal_force": "newtonian",
}


#: The box the extra starts are drawn from: theta [rad], theta' [1/tau], X' [1/tau].
START_BOX = {"theta": (-math.pi / 2, math.pi / 2), "theta_dot": (-1.0, 1.0), "X_dot": (-0.1, 0.1)}


#: Points per chunk (see benchmarks/bench_atlas.py: at 64 the atlas path runs within a few
#: per cent of direct kernel calls, and an interruption loses little work).
DEFAULT_CHUNK_POINTS = 64
#: Points per Dask task at most: a chunk goes out as ceil(chunk points / TASK_POINTS) tasks,
#: part j taking every p-th of its points from the j-th, so that the parts of a chunk cost
#: alike while chunks do not (a point runs until it is decided, the chaotic and unsettled
#: regions the longest), and the last tasks are small: no worker idles long at the end.
TASK_POINTS = 8


#: The `class` codes: index into this tuple.
LABELS = ("not computed",) + C.CLASSES


SECTION_SAMPLES = 16


_FORMAT = "pd_mujoco atlas 2"


# Zarr lists the store's result-folder marker (`folders.MARKER`) as an object it does not know.
warnings.filterwarnings("ignore", message=f"Object at {re.escape(MARKER)} is not recognized")


def parse_axis(text: str) -> tuple[str, tuple]:
    """`NAME=START:STOP:NUM` (NUM points, ends included) or `NAME=V1,V2,...` -> (name, values).

    Raises ValueError (one line) for an unknown NAME, an empty or reversed range, a NUM
    that is not a positive integer, non-numbers on a numeric axis, repeated values, or a
    categorical value that does not exist.
    """
    ((name, rest),) = checks.name_values(
        "--axis", [text], names=AXES, kind=str, form="NAME=START:STOP:NUM or NAME=V1,V2,..."
    ).items()
    values: tuple[Any, ...]
    if name in CATEGORICAL_AXES:
        values = tuple(v.strip() for v in rest.split(","))
        bad = [v for v in values if v not in CATEGORICAL_AXES[name]]
        if bad:
            raise ValueError(f"--axis {text!r}: {bad[0]!r} is not one of {', '.join(CATEGORICAL_AXES[name])}")
    elif ":" in rest:
        parts = rest.split(":")
        if len(parts) != 3:
            raise ValueError(f"--axis {text!r}: a range is START:STOP:NUM")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"--axis {text!r}: START and STOP must be numbers") from None
        try:
            num = int(parts[2])
        except ValueError:
            raise ValueError(f"--axis {text!r}: NUM must be an integer, got {parts[2]!r}") from None
        if num < 1:
            raise ValueError(f"--axis {text!r}: empty range (NUM = {num})")
        checks.in_range("--axis NUM", num, label=f"--axis {name} NUM")
        if stop < start:
            raise ValueError(f"--axis {text!r}: reversed range (START {start:g} > STOP {stop:g})")
        if num == 1 and stop != start:
            raise ValueError(f"--axis {text!r}: one point cannot include both ends {start:g} and {stop:g}")
        if num > 1 and stop == start:
            raise ValueError(f"--axis {text!r}: empty range ({num} points between {start:g} and itself)")
        values = tuple(float(v) for v in np.linspace(start, stop, num))
    else:
        try:
            values = tuple(float(v) for v in rest.split(","))
        except ValueError:
            raise ValueError(f"--axis {text!r}: values must be numbers") from None
        if any(b <= a for a, b in zip(values, values[1:])):
            raise ValueError(f"--axis {text!r}: listed values must increase strictly")
    if name in NUMERIC_AXES and not all(math.isfinite(v) for v in values):
        raise ValueError(f"--axis {text!r}: values must be finite")
    checks.in_range("--axis NUM", len(values), label=f"--axis {name}: the number of values")
    if name in NUMERIC_AXES:
        for v in (values[0], values[-1]):  # increasing: the ends decide
            checks.in_range(name, v, label=f"--axis {name}")
    if len(set(values)) != len(values):
        raise ValueError(f"--axis {text!r}: repeated values")
    return name, values


def parse_fixed(text: str, flag: str = "--fixed") -> tuple[str, object]:
    """`NAME=VALUE` -> (name, value): a number (within `checks.RANGES`), or a categorical
    value; `flag` names the option in the messages."""
    ((name, value),) = checks.name_values(flag, [text], names=AXES, kind=str).items()
    value = value.strip()
    if name in CATEGORICAL_AXES:
        if value not in CATEGORICAL_AXES[name]:
            raise ValueError(f"{flag} {text!r}: {value!r} is not one of {', '.join(CATEGORICAL_AXES[name])}")
        return name, value
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"{flag} {text!r}: {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{flag} {text!r}: {value!r} is not finite")
    return name, checks.in_range(name, v, label=f"{flag} {name}")


@dataclass(frozen=True)
class AtlasSpec:
    """Everything that decides an atlas's values (and so must match for `resume`).

    Attributes:
        axes: ((name, values), ...) in dimension order; names from `AXES`.
        fixed: {name: value} for parameters no axis sweeps (missing: `DEFAULTS`).
        engine: "kernel" (the numba kernel) or "mujoco".
        n_transient: excitation periods discarded before the first block.
        n_periods: periods per classification block (`settle.SettleRules.block`).
        max_periods: the cap on periods after the transient (whole blocks).
        lyapunov: the largest Lyapunov exponent, per block (without it no point is chaotic
            or quasi-periodic: what is not periodic at the cap is "aperiodic").
        starts, seed: initial states per point (see the module docstring) and their seed.
        steps_per_period: the kernel's RK4 steps per period (MuJoCo: its own timestep).
        chunk_points: at most this many points per chunk (task and Zarr chunk).
        tol, max_period, lyapunov_tol, drift_tol: the classification's (`classify`).
        theta0: the paper start's angle [rad] (at rest).
    """

    axes: tuple
    fixed: dict = field(default_factory=dict)
    engine: str = "kernel"
    n_transient: int = S.DEFAULT_TRANSIENT
    n_periods: int = S.DEFAULT_BLOCK
    max_periods: int = S.DEFAULT_MAX_PERIODS
    lyapunov: bool = True
    starts: int = 1
    seed: int = 0
    steps_per_period: int = 256
    chunk_points: int = DEFAULT_CHUNK_POINTS
    tol: float = C.DEFAULT_TOL
    max_period: int = C.DEFAULT_MAX_PERIOD
    lyapunov_tol: float = C.DEFAULT_LYAPUNOV_TOL
    drift_tol: float = C.DEFAULT_DRIFT_TOL
    theta0: float = -math.pi / 3

    def __post_init__(self):
        axes = tuple((str(n), tuple(v)) for n, v in self.axes)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "fixed", dict(self.fixed))
        names = [n for n, _ in axes]
        if not names:
            raise ValueError("an atlas needs at least one --axis")
        for n in names:
            if n not in AXES:
                raise ValueError(f"unknown axis {n!r}; known: {', '.join(AXES)}")
        dup = [n for n in names if names.count(n) > 1]
        if dup:
            raise ValueError(f"axis {dup[0]!r} given twice")
        for n in self.fixed:
            if n not in AXES:
                raise ValueError(f"unknown fixed parameter {n!r}; known: {', '.join(AXES)}")
            if n in names:
                raise ValueError(f"{n!r} is both swept (--axis) and fixed (--fixed)")
        for n, v in axes:
            if len(v) == 0:
                raise ValueError(f"axis {n!r} has no values")
        object.__setattr__(self, "engine", sweep_engine(self.engine))
        for name, lo in (
            ("n_transient", 0),
            ("n_periods", S.MIN_BLOCK),
            ("starts", 1),
            ("steps_per_period", 8),
            ("chunk_points", 1),
            ("max_period", 1),
            ("max_periods", 1),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if self.max_periods < self.n_periods:
            raise ValueError(
                f"max_periods ({self.max_periods}) must be at least one block (n_periods = {self.n_periods})"
            )
        if self.engine == "mujoco" and "paper" in self.values_of("normal_force"):
            raise ValueError("the MuJoCo engine has only the 'newtonian' normal force")
        # Params and Excitation validation: the fixed values, then one axis value at a time
        # (each check is monotone in one parameter, so the grid's corners need no own try).
        for n, v in self.fixed.items():
            if n in NUMERIC_AXES:
                try:
                    make_case({**self._numeric_defaults(), n: v})
                except ValueError as e:
                    raise ValueError(f"fixed {n} = {v!r}: {e}") from None
        for n in NUMERIC_AXES:
            for v in self.values_of(n):
                try:
                    make_case({**self._numeric_defaults(), n: v})
                except ValueError as e:
                    raise ValueError(f"{n} = {v!r}: {e}") from None

    def rules(self) -> S.SettleRules:
        """The settle-then-decide rules of this atlas."""
        return S.SettleRules(
            block=int(self.n_periods),
            max_periods=int(self.max_periods),
            tol=self.tol,
            max_period=int(self.max_period),
            lyapunov_tol=self.lyapunov_tol,
        )

    def values_of(self, name: str) -> tuple:
        """The values `name` takes: its axis, or the one fixed (or default) value."""
        for n, v in self.axes:
            if n == name:
                return v
        return (self.fixed.get(name, DEFAULTS[name]),)

    def _numeric_defaults(self) -> dict:
        return {n: float(self.fixed.get(n, DEFAULTS[n])) for n in NUMERIC_AXES}

    @property
    def dims(self) -> tuple:
        return tuple(n for n, _ in self.axes)

    @property
    def shape(self) -> tuple:
        return tuple(len(v) for _, v in self.axes)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def chunk_shape(self) -> tuple:
        """Chunk block shape: the last axes whole first, as long as the block stays within
        `chunk_points` (so a chunk is a contiguous run of the C-ordered grid)."""
        out = []
        room = int(self.chunk_points)
        for n in reversed(self.shape):
            c = max(1, min(n, room))
            out.append(c)
            room = max(1, room // c)
        return tuple(reversed(out))

    @property
    def chunk_grid(self) -> tuple:
        return tuple(-(-n // c) for n, c in zip(self.shape, self.chunk_shape))

    @property
    def n_chunks(self) -> int:
        return int(np.prod(self.chunk_grid))

    def chunk_region(self, index: int) -> dict:
        """{dim: slice} of chunk `index` (C order over `chunk_grid`)."""
        pos = np.unravel_index(int(index), self.chunk_grid)
        return {
            d: slice(int(p) * c, min(n, (int(p) + 1) * c))
            for d, p, c, n in zip(self.dims, pos, self.chunk_shape, self.shape)
        }

    def start_states(self) -> np.ndarray:
        """(starts, 4) initial states (theta, theta', X, X'): the paper start, then the drawn ones."""
        rng = np.random.default_rng(self.seed)
        y0 = np.zeros((self.starts, 4))
        y0[0, 0] = self.theta0
        k = self.starts - 1
        for col, key in ((0, "theta"), (1, "theta_dot"), (3, "X_dot")):
            lo, hi = START_BOX[key]
            y0[1:, col] = rng.uniform(lo, hi, size=k)
        return y0

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["axes"] = [[n, list(v)] for n, v in self.axes]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> AtlasSpec:
        d = dict(d)
        d["axes"] = tuple((n, tuple(v)) for n, v in d["axes"])
        return cls(**d)
