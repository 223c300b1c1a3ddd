"""Parameter atlas of the open-loop robot: a regular grid over the Eq. 7 parameters, every
point classified by the Section IV analysis, computed on Dask and stored in Zarr.

Axes: any of `AXES` -- the Eq. 7 numbers h [rad], omega [-], rho [-], nu [-], lambda_ [-],
mu [-], and the categorical readings excitation ("motor_angle", "torque") and normal_force
("newtonian", "paper"). What no axis sweeps is `fixed` (missing: the paper's values, h = 1,
omega = 1.7, motor-angle excitation, newtonian normal force).

Each grid point runs on the compiled reference kernel (engine "reference", the default) or
on MuJoCo (engine "mujoco") from rest at theta0 = -pi/3: n_transient excitation periods,
then blocks of n_periods, until `analysis.settle` decides it (periodic to the tolerance,
confidently chaotic, a torus, the settled orbit off the floor, diverged) or max_periods
after the transient are spent ("unsettled"). The variables, one value per point
(dimensions: the axes, in order):

    class             int8, code into the attribute `labels` (0: not computed yet)
    period            int16, k of a period-k orbit, 0 otherwise
    progression       mean progression per period after the transient [l]
    lyapunov          largest Lyapunov exponent after the transient [1/tau] (NaN unless `lyapunov`)
    theta_section     theta at the last `section_samples` sections [rad] (extra dim "section")
    min_normal_force  smallest normal force over the last block (the settled orbit's), N / (m g)
    attractors        (starts > 1) distinct attractors the starts reached
    basin_fraction    (starts > 1) share of the starts on the paper start's attractor
    done              True where the point's chunk is written
  and, from the settle-then-decide rules (`SETTLE_VARIABLES`):
    periods_used      int32, periods run, the transient included
    lyapunov_lo, lyapunov_hi   the exponent's interval from its block estimates [1/tau]
    first_liftoff     periods from the start to the first lift-off (N < 0), NaN if none

A "diverged" point has NaN numbers. A point that lifts off during the start-up and then
settles on the floor has a finite `first_liftoff` and the class of its settled orbit (the
kernel holds the base on the floor through the lift-off); "left-floor" means the settled
orbit itself leaves the floor.

Coexisting attractors: with `starts` = K, every point also runs K - 1 starts drawn once from
`numpy.random.default_rng(seed)`, uniform over `START_BOX` (theta, theta', X'; X = 0), the
same for every point. Two starts are on the same attractor when the last section point of
one lies within the period test's tolerance (max-norm over theta, theta', X') of some
section point of the other; starts that leave the floor count as one outcome.

Work goes out in chunks: hyper-rectangles of at most `chunk_points` grid points, which are
also the store's Zarr chunks. A task carries the `AtlasSpec` (numbers only) and a chunk
index. The client writes each chunk (`Dataset.to_zarr(region=...)`) as soon as it arrives,
then sets its `done`; `run_atlas(..., resume=True)` computes only the chunks not done, so an
interrupted atlas ends identical to an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import math
import shutil
import re
import tempfile
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import checks
from .cli import MARKER
from .analysis import classify as C
from .analysis import settle as S
from .analysis.bifurcation import make_case
from .analysis.engines import SWEEP_ENGINES, block_advance
from .reference import NORMAL_FORCES
from .excitation import EXCITATION_MODES

__all__ = ["AXES", "NUMERIC_AXES", "CATEGORICAL_AXES", "DEFAULTS", "START_BOX", "DEFAULT_CHUNK_POINTS", "LABELS",
           "SETTLE_VARIABLES", "AtlasSpec", "parse_axis", "parse_fixed", "compute_chunk", "claim_store", "check_store",
           "check_intact", "run_atlas", "open_atlas", "atlas_info", "point_labels", "liftoff_shares", "slice_title",
           "select_slice", "plot_slice", "plot_shares", "engine_check", "warm_kernel"]

NUMERIC_AXES = ("h", "omega", "rho", "nu", "lambda_", "mu")
CATEGORICAL_AXES = {"excitation": EXCITATION_MODES, "normal_force": NORMAL_FORCES}
AXES = NUMERIC_AXES + tuple(CATEGORICAL_AXES)
#: Values of what no axis sweeps and `fixed` leaves out (the paper's; SPEC "Paper values").
DEFAULTS = {"h": 1.0, "omega": 1.7, "rho": 1.8, "nu": 0.6, "lambda_": 10.0, "mu": 0.01,
            "excitation": "motor_angle", "normal_force": "newtonian"}
#: The box the extra starts are drawn from: theta [rad], theta' [1/tau], X' [1/tau].
START_BOX = {"theta": (-math.pi / 2, math.pi / 2), "theta_dot": (-1.0, 1.0), "X_dot": (-0.1, 0.1)}
#: Points per chunk (see benchmarks/bench_atlas.py: at 64 the atlas path runs within a few
#: per cent of direct kernel calls, and an interruption loses little work).
DEFAULT_CHUNK_POINTS = 64
#: The `class` codes: index into this tuple.
LABELS = ("not computed",) + C.CLASSES
SECTION_SAMPLES = 16
_FORMAT = "pd_mujoco atlas 2"
# Zarr lists the store's result-folder marker (`cli.MARKER`) as an object it does not know.
warnings.filterwarnings("ignore", message=f"Object at {re.escape(MARKER)} is not recognized")


def parse_axis(text: str) -> tuple[str, tuple]:
    """`NAME=START:STOP:NUM` (NUM points, ends included) or `NAME=V1,V2,...` -> (name, values).

    Raises ValueError (one line) for an unknown NAME, an empty or reversed range, a NUM
    that is not a positive integer, non-numbers on a numeric axis, repeated values, or a
    categorical value that does not exist.
    """
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or name not in AXES:
        raise ValueError(f"--axis {text!r}: expected NAME=START:STOP:NUM or NAME=V1,V2,... with NAME one of "
                         f"{', '.join(AXES)}")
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
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or name not in AXES:
        raise ValueError(f"{flag} {text!r}: expected NAME=VALUE with NAME one of {', '.join(AXES)}")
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
        engine: "reference" (numba kernel) or "mujoco".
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
    engine: str = "reference"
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
        if self.engine not in SWEEP_ENGINES:
            raise ValueError(f"engine must be one of {SWEEP_ENGINES}, got {self.engine!r}")
        for name, lo in (("n_transient", 0), ("n_periods", S.MIN_BLOCK), ("starts", 1), ("steps_per_period", 8),
                         ("chunk_points", 1), ("max_period", 1), ("max_periods", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if self.max_periods < self.n_periods:
            raise ValueError(f"max_periods ({self.max_periods}) must be at least one block (n_periods = "
                             f"{self.n_periods})")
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
        return S.SettleRules(block=int(self.n_periods), max_periods=int(self.max_periods), tol=self.tol,
                             max_period=int(self.max_period), lyapunov_tol=self.lyapunov_tol)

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
        return {d: slice(int(p) * c, min(n, (int(p) + 1) * c))
                for d, p, c, n in zip(self.dims, pos, self.chunk_shape, self.shape)}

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
    def from_dict(cls, d: dict) -> "AtlasSpec":
        d = dict(d)
        d["axes"] = tuple((n, tuple(v)) for n, v in d["axes"])
        return cls(**d)


# ---------------------------------------------------------------- the work of one chunk

def warm_kernel() -> None:
    """Load (or compile, the first time on a machine) the numba kernel in this process, one
    thread: a Dask worker runs it once as it starts (`executor.warm_up`)."""
    from .analysis import kernel as K
    K.set_threads(1)
    y0 = np.array([[-math.pi / 3, 0.0, 0.0, 0.0]])
    par = np.zeros((1, K.NPAR))
    par[0, [K.PAR_LAMBDA, K.PAR_RHO, K.PAR_NU, K.PAR_MU, K.PAR_H, K.PAR_OMEGA]] = [10, 1.8, 0.6, 0.01, 1.0, 1.7]
    K.run_batch(y0, par, 8, 1, 2, 1e-8)


def _chunk_points(spec: AtlasSpec, index: int) -> list[dict]:
    """The parameter dicts of chunk `index`'s points, in C order over the chunk's block."""
    region = spec.chunk_region(index)
    ranges = [range(s.start, s.stop) for s in region.values()]
    base = {n: spec.fixed.get(n, DEFAULTS[n]) for n in AXES}
    out = []
    for idx in np.ndindex(*[len(r) for r in ranges]):
        p = dict(base)
        for (name, values), r, i in zip(spec.axes, ranges, idx):
            p[name] = values[r[i]]
        out.append(p)
    return out


def _same_attractor(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Does b's last section point lie within tol (max-norm) of some section point of a, or
    a's of b? a, b: (n, 3) sections over (theta, theta', X')."""
    return bool(np.min(np.max(np.abs(a - b[-1]), axis=1)) <= tol or
                np.min(np.max(np.abs(b - a[-1]), axis=1)) <= tol)


def _attractors(runs, tol: float) -> tuple[int, float]:
    """(distinct attractors, share of starts on start 0's) of one point's K runs.

    runs: K section arrays (n, 3), or None where the start left the floor (all such starts
    are one outcome)."""
    reps, labels = [], []
    for sec in runs:
        if sec is None:
            labels.append(-1)
            continue
        for i, r in enumerate(reps):
            if _same_attractor(r, sec, tol):
                labels.append(i)
                break
        else:
            reps.append(sec)
            labels.append(len(reps) - 1)
    return len(set(labels)), labels.count(labels[0]) / len(labels)


def _settle_runs(spec: AtlasSpec, cases, y0) -> list:
    """`settle.settle` of `cases` from the states y0 (one per case) on the atlas's engine."""
    advance = block_advance(cases, spec.engine, steps_per_period=spec.steps_per_period, workers=1)
    period_tau = [2 * math.pi / c.excitation.omega for c in cases]
    return S.settle(advance, y0, int(spec.n_transient), period_tau, spec.rules(), lyapunov=spec.lyapunov,
                    coords=_COLS)


_COLS = [0, 1, 3]  # the classified coordinates: theta, theta', X' (X drifts)


def compute_chunk(spec: AtlasSpec, index: int) -> dict:
    """Compute chunk `index` of `spec` in this process (one thread). Returns {variable:
    array of the chunk's block shape (+ (SECTION_SAMPLES,) for theta_section)}."""
    points = _chunk_points(spec, index)
    block = tuple(s.stop - s.start for s in spec.chunk_region(index).values())
    cases = [make_case({n: p[n] for n in NUMERIC_AXES}, excitation_mode=p["excitation"],
                       normal_force=p["normal_force"]) for p in points]
    y0 = spec.start_states()
    main = _settle_runs(spec, cases, np.repeat(y0[:1], len(cases), 0))
    ns = min(SECTION_SAMPLES, int(spec.n_periods) + 1)
    theta = np.full((len(cases), SECTION_SAMPLES), np.nan)
    prog = np.full(len(cases), np.nan)
    for i, r in enumerate(main):
        if r.cls != "diverged":
            theta[i, :ns] = r.last[-ns:, 0]
            prog[i] = (r.last[-1, 2] - r.start[2]) / (r.periods_used - spec.n_transient)
    diverged = np.array([r.cls == "diverged" for r in main])
    out = {
        "class": np.array([LABELS.index(r.cls) for r in main], dtype=np.int8),
        "period": np.array([r.period or 0 for r in main], dtype=np.int16),
        "progression": prog,
        "lyapunov": np.array([r.lyapunov for r in main], dtype=float),
        "theta_section": theta,
        "min_normal_force": np.where(diverged, np.nan, [r.min_normal_force for r in main]),
        # the settle-then-decide variables (SETTLE_VARIABLES)
        "periods_used": np.array([r.periods_used for r in main], dtype=np.int32),
        "lyapunov_lo": np.array([r.lyapunov_lo for r in main], dtype=float),
        "lyapunov_hi": np.array([r.lyapunov_hi for r in main], dtype=float),
        "first_liftoff": np.array([r.first_liftoff for r in main], dtype=float),
    }
    if spec.starts > 1:
        k = spec.starts - 1
        extra = _settle_runs(spec, cases * k, np.repeat(y0[1:], len(cases), 0))
        attractors = np.empty(len(cases), dtype=np.int16)
        basin = np.empty(len(cases))
        off = ("left-floor", "diverged")
        for i in range(len(cases)):
            runs = [None if main[i].cls in off else main[i].last[:, _COLS]]
            for j in range(k):
                r = extra[j * len(cases) + i]
                runs.append(None if r.cls in off else r.last[:, _COLS])
            attractors[i], basin[i] = _attractors(runs, spec.tol)
        out["attractors"] = attractors
        out["basin_fraction"] = basin
    return {name: v.reshape(block + v.shape[1:]) for name, v in out.items()}


# ---------------------------------------------------------------- the store

_VAR_ATTRS = {
    "class": {"long_name": "class of the paper start's orbit"},
    "period": {"long_name": "period k of a period-k orbit (0: not periodic)"},
    "progression": {"long_name": "mean progression per excitation period", "units": "l"},
    "lyapunov": {"long_name": "largest Lyapunov exponent", "units": "1/tau"},
    "theta_section": {"long_name": "theta at the last stroboscopic sections", "units": "rad"},
    "min_normal_force": {"long_name": "smallest normal force over the last block (the settled orbit), N / (m g)",
                         "units": "1"},
    "attractors": {"long_name": "distinct attractors reached by the starts"},
    "basin_fraction": {"long_name": "share of the starts on the paper start's attractor"},
    "done": {"long_name": "chunk written"},
}
#: The variables of the settle-then-decide rules: {name: (dtype, attributes)}.
SETTLE_VARIABLES = {
    "periods_used": (np.int32, {"long_name": "excitation periods run before the decision, transient included"}),
    "lyapunov_lo": (float, {"long_name": "lower end of the exponent's interval (block estimates)", "units": "1/tau"}),
    "lyapunov_hi": (float, {"long_name": "upper end of the exponent's interval (block estimates)", "units": "1/tau"}),
    "first_liftoff": (float, {"long_name": "excitation periods from the start to the first lift-off (N < 0); "
                                           "NaN: never", "units": "periods"}),
}
_AXIS_ATTRS = {"h": ("excitation amplitude h", "rad"), "omega": ("excitation frequency omega = Omega / omega_n", "1"),
               "rho": ("joint stiffness rho = k / (m g l)", "1"), "nu": ("joint damping nu = c / (m l^2 omega_n)", "1"),
               "lambda_": ("mass ratio lambda = M / m", "1"), "mu": ("Coulomb friction coefficient mu", "1"),
               "excitation": ("excitation reading", ""), "normal_force": ("normal-force variant", "")}


def _versions() -> dict:
    out = {}
    for pkg in ("pd_mujoco", "numpy", "numba", "mujoco", "dask", "distributed", "xarray", "zarr"):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _template(spec: AtlasSpec):
    """The store's Dataset, lazily (dask) filled, chunked like the atlas."""
    import dask.array as da
    import xarray as xr

    dims, shape, chunks = spec.dims, spec.shape, spec.chunk_shape
    kinds = {"class": np.int8, "period": np.int16, "progression": float, "lyapunov": float,
             "min_normal_force": float}
    if spec.starts > 1:
        kinds.update(attractors=np.int16, basin_fraction=float)
    data = {}
    for name, dt in kinds.items():
        fill = np.nan if dt is float else 0
        data[name] = (dims, da.full(shape, fill, dtype=dt, chunks=chunks), _VAR_ATTRS[name])
    for name, (dt, var_attrs) in SETTLE_VARIABLES.items():
        data[name] = (dims, da.full(shape, np.nan if dt is float else 0, dtype=dt, chunks=chunks), var_attrs)
    data["theta_section"] = (dims + ("section",), da.full(shape + (SECTION_SAMPLES,), np.nan,
                                                           chunks=chunks + (SECTION_SAMPLES,)),
                             _VAR_ATTRS["theta_section"])
    data["done"] = (dims, da.zeros(shape, dtype=bool, chunks=chunks), _VAR_ATTRS["done"])
    data["class"][2].update(labels=list(LABELS), flag_values=list(range(len(LABELS))),
                            flag_meanings=" ".join(s.replace(" ", "_") for s in LABELS))
    coords = {}
    for n, v in spec.axes:
        long_name, units = _AXIS_ATTRS[n]
        arr = np.array(v, dtype=str if n in CATEGORICAL_AXES else float)
        coords[n] = (n, arr, {"long_name": long_name, "units": units})
    coords["section"] = ("section", np.arange(1 - SECTION_SAMPLES, 1),
                         {"long_name": "section index relative to the last one"})
    fixed = {n: spec.fixed.get(n, DEFAULTS[n]) for n in AXES if n not in dims}
    settings = {k: v for k, v in spec.to_dict().items() if k not in ("axes", "fixed")}
    attrs = {"format": _FORMAT, "title": "pd_mujoco parameter atlas", "fixed": fixed, "settings": settings,
             "start_box": {k: list(v) for k, v in START_BOX.items()}, "versions": _versions(),
             "atlas_spec": json.dumps(spec.to_dict(), sort_keys=True, allow_nan=False)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def open_atlas(store):
    """The atlas at `store` as an `xarray.Dataset` (lazy)."""
    import xarray as xr
    path = Path(store)
    if not path.exists():
        raise ValueError(f"no atlas at {path}")
    try:
        ds = xr.open_zarr(path, consolidated=None)
    except Exception as e:  # a folder that is not a Zarr store, or a broken one
        raise ValueError(f"{path} is not an atlas store ({type(e).__name__})") from None
    if ds.attrs.get("format") != _FORMAT:
        raise ValueError(f"{path} is not an atlas store (format {ds.attrs.get('format')!r})")
    return ds


def _stored_spec(store) -> AtlasSpec:
    return AtlasSpec.from_dict(json.loads(open_atlas(store).attrs["atlas_spec"]))


def _check_resume(store, spec: AtlasSpec) -> None:
    old = json.loads(open_atlas(store).attrs["atlas_spec"])
    new = spec.to_dict()
    new = json.loads(json.dumps(new, sort_keys=True))
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            def short(v):
                s = json.dumps(v)
                return s if len(s) <= 60 else s[:57] + "..."
            raise ValueError(f"--resume: {store} was made with other {key} ({short(old.get(key))} there, "
                             f"{short(new.get(key))} now); pass --force to start it over")


def _create(claim, spec: AtlasSpec) -> None:
    """Write the empty store (metadata, coordinates and the result-folder marker) at the
    claimed path, whole or not at all, replacing the old store if the claim says so."""
    from .cli import put_in_place, write_marker

    store = claim.path
    tmp = Path(tempfile.mkdtemp(prefix=f".{store.name}.tmp-", dir=store.parent))
    try:
        # Zarr format 2: its string and consolidated-metadata encodings are settled (v3's are not yet).
        _template(spec).to_zarr(tmp / "store.zarr", mode="w-", compute=False, consolidated=True, zarr_format=2)
        write_marker(tmp / "store.zarr")
        put_in_place(tmp / "store.zarr", claim)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


#: The data variables with one Zarr chunk per atlas chunk (besides `done`).
_CHUNKED = ("class", "period", "progression", "lyapunov", "theta_section", "min_normal_force", "attractors",
            "basin_fraction")


def _verified_chunks(store, spec: AtlasSpec) -> tuple[set, set]:
    """(chunks done and intact, chunks marked done but damaged). A chunk is intact when its
    `done` flags are set and every variable's chunk file of it is there and decodes (a
    deleted chunk file reads as fill values, silently; a truncated one fails to decode)."""
    import zarr

    store = Path(store)
    arrays = []
    for name in _CHUNKED:
        meta = store / name / ".zarray"
        if meta.is_file():
            sep = json.loads(meta.read_text()).get("dimension_separator", ".")
            arrays.append((name, zarr.open_array(str(store / name), mode="r", zarr_format=2), sep))
    done = zarr.open_array(str(store / "done"), mode="r", zarr_format=2)
    intact, damaged = set(), set()
    for i in range(spec.n_chunks):
        region = tuple(spec.chunk_region(i).values())
        pos = [str(int(p)) for p in np.unravel_index(i, spec.chunk_grid)]
        try:
            if not np.all(done[region]):
                continue
            for name, arr, sep in arrays:
                if not (store / name / sep.join(pos + ["0"] * (arr.ndim - len(pos)))).is_file():
                    raise FileNotFoundError(name)
                arr[region]
        except Exception:  # a missing file, or numcodecs / blosc failing on a truncated one
            damaged.add(i)
            continue
        intact.add(i)
    return intact, damaged


def check_intact(store) -> set:
    """The chunks done; refuses (ValueError, one line) a store with chunks marked done that
    are missing or unreadable, which `info` and `plot` would misreport or fail on."""
    intact, damaged = _verified_chunks(store, _stored_spec(store))
    if damaged:
        raise ValueError(f"{store}: {len(damaged)} chunk(s) marked done are missing or unreadable (a damaged "
                         "store); run the same `atlas.py run` with --resume to recompute them")
    return intact


def _write_chunk(store, spec: AtlasSpec, index: int, result: dict) -> None:
    """Write chunk `index`'s values, then (a second write) mark it done."""
    import xarray as xr
    region = spec.chunk_region(index)
    dims = spec.dims
    data = {n: ((dims + ("section",)) if v.ndim > len(dims) else dims, v) for n, v in result.items()}
    # every chunk file written, also one all fill value (NaN lyapunov): a missing file is damage
    xr.Dataset(data).to_zarr(store, region=region, mode="r+", consolidated=False, write_empty_chunks=True)
    block = tuple(s.stop - s.start for s in region.values())
    xr.Dataset({"done": (dims, np.ones(block, dtype=bool))}).to_zarr(store, region=region, mode="r+",
                                                                      consolidated=False, write_empty_chunks=True)


# ---------------------------------------------------------------- running

def claim_store(spec: AtlasSpec, store, *, resume: bool = False, force: bool = False):
    """Take `store` for a run of `spec` before any work starts (`cli.claim_folder`: a lock
    beside it, held until the claim is released; another run on it is refused).

    Refuses (ValueError, one line) an existing store without resume or force, a folder
    that is not a store of this package with force (`cli.is_result_folder`), resume
    without a store or on a store made with another spec. Returns the `cli.FolderClaim`.
    """
    from .cli import claim_folder

    if resume and force:
        raise ValueError("--resume and --force exclude each other")
    if resume and not Path(store).exists():
        raise ValueError(f"--resume: no atlas at {store}")
    claim = claim_folder(store, force=force, resume=resume)
    try:
        if resume:
            _check_resume(store, spec)
    except BaseException:
        claim.release()
        raise
    return claim


def check_store(spec: AtlasSpec, store, *, resume: bool = False, force: bool = False) -> None:
    """Refuse what `run_atlas` would refuse about `store` (see `claim_store`), taking nothing."""
    claim_store(spec, store, resume=resume, force=force).release()


def run_atlas(spec: AtlasSpec, store, *, client=None, resume: bool = False, force: bool = False,
              progress: Callable[[int], None] | None = None, start: Callable[[int, int], None] | None = None,
              warn: Callable[[str], None] | None = None) -> Path:
    """Compute the atlas `spec` into the Zarr store `store` (a folder).

    Args:
        store: the store's path, or a `cli.FolderClaim` of it from `claim_store` (released
            when the run ends).
        client: a `distributed.Client` (see `executor.dask_client`); None computes the
            chunks one after the other in this process.
        resume: continue the store `store`, which must hold the same spec: only the chunks
            not done are computed; so are chunks marked done whose files are missing or
            unreadable (a damaged store), with a message to `warn`.
        force: replace an existing `store`.
        progress: called with the number of points each written chunk adds.
        start: called once with (points already done, total points) before work starts.
        warn: called with one line about damaged chunks being recomputed.

    Raises:
        ValueError (one line): see `claim_store`.
    """
    from .cli import FolderClaim, write_marker

    claim = store if isinstance(store, FolderClaim) else claim_store(spec, store, resume=resume, force=force)
    try:
        store = claim.path
        if resume:
            done, damaged = _verified_chunks(store, spec)
            if damaged and warn is not None:
                warn(f"{len(damaged)} chunk(s) marked done are missing or unreadable; computing them again")
            write_marker(store)  # a store made before the marker existed
        else:
            _create(claim, spec)
            done = set()
        _compute(spec, store, done, client, progress, start)
    finally:
        claim.release(written=True)
    return store


def _compute(spec: AtlasSpec, store: Path, done: set, client, progress, start) -> None:
    """Compute and write the chunks not in `done`."""
    todo = [i for i in range(spec.n_chunks) if i not in done]
    if start is not None:
        done_points = spec.size - sum(_chunk_size(spec, i) for i in todo)
        start(done_points, spec.size)
    if client is None:
        warm_kernel()
        for i in todo:
            _write_chunk(store, spec, i, compute_chunk(spec, i))
            if progress:
                progress(_chunk_size(spec, i))
        return
    from distributed import as_completed

    from .executor import warm_up
    warm_up(client, warm_kernel, "pd_mujoco-numba-kernel")
    run_id = uuid.uuid4().hex[:8]  # fresh task keys: a resumed run never meets an old run's results
    futures = {client.submit(compute_chunk, spec, i, pure=False, key=f"atlas-{run_id}-chunk-{i}"): i for i in todo}
    try:
        for fut in as_completed(futures):
            i = futures[fut]
            _write_chunk(store, spec, i, fut.result())
            fut.release()
            if progress:
                progress(_chunk_size(spec, i))
    finally:
        client.cancel(list(futures))


def _chunk_size(spec: AtlasSpec, index: int) -> int:
    return int(np.prod([s.stop - s.start for s in spec.chunk_region(index).values()]))


# ---------------------------------------------------------------- reading

def point_labels(ds) -> np.ndarray:
    """Labels ('period-1', 'period-3', 'chaotic', 'left-floor', 'not computed', ...) of every
    point of an atlas Dataset (or a slice of one), same shape as its `class`."""
    cls = np.asarray(ds["class"].values)
    period = np.asarray(ds["period"].values).reshape(-1)
    names = np.array(LABELS, dtype=object)[cls.reshape(-1)]
    periodic = names == "periodic"
    names[periodic] = np.char.add("period-", period[periodic].astype(str))
    return names.astype(str).reshape(cls.shape)


def liftoff_shares(ds) -> dict:
    """Over the done points of an atlas Dataset (or a slice): {'settled': share whose settled
    orbit leaves the floor ("left-floor"), 'startup': share that lifted off during the
    start-up only (a first lift-off, then a settled orbit on the floor)}; None if none done."""
    done = np.asarray(ds["done"].values)
    n = int(done.sum())
    if n == 0:
        return {"settled": None, "startup": None}
    labels = point_labels(ds)
    lifted = np.isfinite(np.asarray(ds["first_liftoff"].values))
    settled = (labels == "left-floor") & done
    return {"settled": float(settled.sum() / n), "startup": float((lifted & ~settled & done).sum() / n)}


def atlas_info(store) -> dict:
    """{'kind': 'atlas', 'axes': {name: values}, 'fixed', 'settings', 'points', 'done_points', 'chunks',
    'done_chunks', 'classes': {label: count over the done points}, 'liftoff': `liftoff_shares`,
    'periods_used': {'mean', 'max'} over the done points (None if none)}: plain JSON, no NaN."""
    done_chunks = check_intact(store)
    ds = open_atlas(store)
    spec = _stored_spec(store)
    done = ds["done"].values
    labels = point_labels(ds)[done]
    names, counts = np.unique(labels, return_counts=True)
    used = np.asarray(ds["periods_used"].values)[done]
    return {"kind": "atlas", "axes": {n: list(v) for n, v in spec.axes}, "fixed": ds.attrs["fixed"], "settings": ds.attrs["settings"],
            "versions": ds.attrs["versions"], "points": spec.size, "done_points": int(done.sum()),
            "chunks": spec.n_chunks, "done_chunks": len(done_chunks),
            "classes": {str(n): int(c) for n, c in zip(names, counts)}, "liftoff": liftoff_shares(ds),
            "periods_used": {"mean": float(used.mean()) if used.size else None,
                             "max": int(used.max()) if used.size else None}}


def select_slice(ds, x: str, y: str, at: dict, *, keep_others: bool = False):
    """The 2-D slice (y, x) of an atlas Dataset: every other axis at its value in `at` (one
    that has a single value may be left out). Numeric values match to 1e-9 (relative).
    keep_others: the axes not in `at` stay whole (after y and x) instead of being refused.

    Raises ValueError (one line) for an unknown or repeated axis, a missing or unknown value.
    """
    dims = [d for d in ds["class"].dims]
    for name in (x, y):
        if name not in dims:
            raise ValueError(f"{name!r} is not an axis of this atlas; its axes: {', '.join(dims)}")
    if x == y:
        raise ValueError(f"--x and --y are both {x!r}")
    for name in at:
        if name not in dims or name in (x, y):
            raise ValueError(f"--at {name}: not one of the other axes ({', '.join(d for d in dims if d not in (x, y))})")
    sel = {}
    for d in dims:
        if d in (x, y):
            continue
        coord = ds[d].values
        if d not in at:
            if keep_others:
                continue
            if len(coord) != 1:
                raise ValueError(f"--at: give {d}=VALUE (one of {', '.join(map(_fmt, coord))})")
            sel[d] = 0
            continue
        value = at[d]
        if d in CATEGORICAL_AXES:
            hits = [i for i, c in enumerate(coord) if str(c) == str(value)]
        else:
            v = float(value)
            hits = [i for i, c in enumerate(coord) if abs(float(c) - v) <= 1e-9 * max(1.0, abs(v))]
        if not hits:
            raise ValueError(f"--at {d}={value}: not on the grid ({', '.join(map(_fmt, coord))})")
        sel[d] = hits[0]
    return ds.isel(sel).transpose(y, x, ...)


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, (float, np.floating)) else str(v)


_SYMBOLS = {"h": "$h$ [rad]", "omega": r"$\omega = \Omega / \omega_n$", "rho": r"$\rho = k / (m g l)$",
            "nu": r"$\nu = c / (m l^2 \omega_n)$", "lambda_": r"$\lambda = M / m$", "mu": r"$\mu$",
            "excitation": "excitation", "normal_force": "normal force"}
_CLASS_COLOURS = {"period-1": "#c6dbef", "quasi-periodic": "#2ca02c", "chaotic": "#d62728", "aperiodic": "#9467bd",
                  "left-floor": "#636363", "unsettled": "#fdd0a2", "diverged": "#000000", "not computed": "#ffffff"}
#: period-2 .. period-16, one colour each.
_PERIOD_COLOURS = ("#1f77b4", "#ff7f0e", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79", "#ffbb78", "#c49c94",
                   "#f7b6d2", "#dbdb8d", "#9edae5", "#5254a3", "#8c6d31", "#e7969c")


def _edges(values):
    """Cell edges around the coordinate values (index cells for a categorical axis)."""
    v = np.asarray(values)
    if v.dtype.kind in "US" or len(v) == 1:
        return np.arange(len(v) + 1) - 0.5, v.dtype.kind in "US" or len(v) == 1
    v = v.astype(float)
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]]), False


def slice_title(ds, sl, x: str, y: str) -> str:
    """"name = value, ..." of every fixed value of the slice `sl` of `ds`: the atlas's fixed
    parameters and the swept axes other than x and y, at the values the slice took."""
    fixed = dict(ds.attrs.get("fixed", {}))
    for d in ds["class"].dims:
        if d not in (x, y):
            fixed[d] = sl[d].values.item()
    return ", ".join(f"{k} = {_fmt(v)}" for k, v in fixed.items())


def plot_slice(ds, x: str, y: str, at: dict, path, *, title: str | None = None) -> dict:
    """Heat maps of one 2-D slice (`select_slice`): the class of every point (period-k,
    quasi-periodic, chaotic, left-floor, ...; a dot where the base lifted off during the
    start-up only) and the mean progression per period [l]. Returns {label: count} over
    the slice."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from .analysis.plots import _label_order

    sl = select_slice(ds, x, y, at)
    labels = point_labels(sl)
    kinds = sorted(set(labels.reshape(-1)), key=lambda s: (2, 0) if s == "not computed" else _label_order(s))
    colours = []
    for k in kinds:
        if k in _CLASS_COLOURS:
            colours.append(_CLASS_COLOURS[k])
        else:
            colours.append(_PERIOD_COLOURS[(int(k.split("-")[1]) - 2) % len(_PERIOD_COLOURS)])
    index = np.vectorize(kinds.index, otypes=[int])(labels)
    xe, xcat = _edges(sl[x].values)
    ye, ycat = _edges(sl[y].values)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    a1.pcolormesh(xe, ye, index, cmap=ListedColormap(colours), shading="flat",
                  norm=BoundaryNorm(np.arange(len(kinds) + 1) - 0.5, len(kinds)))
    counts = {k: int((labels == k).sum()) for k in kinds}
    handles = [Patch(facecolor=c, edgecolor="0.5", label=f"{k} ({counts[k]})") for k, c in zip(kinds, colours)]
    # points that lift off during the start-up only, then settle on the floor
    startup = np.isfinite(np.asarray(sl["first_liftoff"].values, dtype=float)) & (labels != "left-floor")
    if startup.any():
        xc = np.arange(len(sl[x])) if xcat else np.asarray(sl[x].values, dtype=float)
        yc = np.arange(len(sl[y])) if ycat else np.asarray(sl[y].values, dtype=float)
        jj, ii = np.nonzero(startup)
        handles.append(a1.scatter(xc[ii], yc[jj], marker=".", s=6, c="k",
                                  label=f"lifts off at start-up only ({int(startup.sum())})"))
    a1.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    a1.set_title("class of the settled orbit (paper start)", fontsize=9)
    prog = np.asarray(sl["progression"].values, dtype=float)
    drift_tol = float(ds.attrs.get("settings", {}).get("drift_tol", C.DEFAULT_DRIFT_TOL))
    reach = max(float(np.nanmax(np.abs(prog), initial=0.0)), 2 * drift_tol)
    im = a2.pcolormesh(xe, ye, prog, cmap="coolwarm", shading="flat", vmin=-reach, vmax=reach)
    fig.colorbar(im, ax=a2, label="mean progression per period [l]")
    a2.set_title("progression", fontsize=9)
    for a in (a1, a2):
        a.set_xlabel(_SYMBOLS[x])
        a.set_ylabel(_SYMBOLS[y])
        if xcat:
            a.set_xticks(np.arange(len(sl[x])), [_fmt(v) for v in sl[x].values])
        if ycat:
            a.set_yticks(np.arange(len(sl[y])), [_fmt(v) for v in sl[y].values])
    settings = ds.attrs.get("settings", {})
    fig.suptitle(title or f"{slice_title(ds, sl, x, y)}\n{settings.get('engine', '')} engine, "
                 f"{settings.get('n_transient')} transient periods, then blocks of {settings.get('n_periods')} up to "
                 f"{settings.get('max_periods')}, grid {len(sl[x])} x {len(sl[y])}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return counts


def plot_shares(ds, x: str, y: str, at: dict, path) -> dict:
    """Heat maps over (x, y) of three shares over all the other axes (those not fixed by
    `at`): of the points whose settled orbit is not period-1 (period-k > 1, quasi-periodic,
    chaotic, unsettled; on the floor), of those whose settled orbit leaves the floor, and of
    those that lift off during the start-up only. Each cell is annotated with its share.
    Returns {'not_period_1', 'left_floor', 'startup_liftoff'}: (Y, X) each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sl = select_slice(ds, x, y, at, keep_others=True)
    labels = point_labels(sl)
    done = np.asarray(sl["done"].values)
    others = tuple(range(2, labels.ndim))
    n = np.maximum(done.sum(axis=others), 1)
    left = labels == "left-floor"
    lifted = np.isfinite(np.asarray(sl["first_liftoff"].values)) & ~left
    on_floor_other = ~np.isin(labels, ("period-1", "left-floor", "diverged", "not computed"))
    shares = {"not_period_1": (on_floor_other & done).sum(axis=others) / n,
              "left_floor": (left & done).sum(axis=others) / n,
              "startup_liftoff": (lifted & done).sum(axis=others) / n}
    rest = list(sl["class"].dims[2:])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    titles = {"not_period_1": "share not period-1 (settled, on the floor)",
              "left_floor": "share whose settled orbit leaves the floor",
              "startup_liftoff": "share lifting off at start-up only"}
    for a, (key, val) in zip(axes, shares.items()):
        a.imshow(val, origin="lower", aspect="auto", cmap="magma_r", vmin=0, vmax=1, interpolation="nearest")
        for (i, j), v in np.ndenumerate(val):
            a.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6, color="w" if v > 0.5 else "k")
        a.set_xticks(np.arange(len(sl[x])), [_fmt(v) for v in sl[x].values], fontsize=7)
        a.set_yticks(np.arange(len(sl[y])), [_fmt(v) for v in sl[y].values], fontsize=7)
        a.set_xlabel(_SYMBOLS[x])
        a.set_ylabel(_SYMBOLS[y])
        a.set_title(titles[key], fontsize=9)
    over = " x ".join(f"{d} ({len(sl[d])})" for d in rest) or "nothing"
    fixed = {**ds.attrs.get("fixed", {}), **at}
    fig.suptitle(f"shares over {over}; " + ", ".join(f"{k} = {_fmt(v)}" for k, v in fixed.items()), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return shares


# ---------------------------------------------------------------- one point on every engine

def _exact_advance(case) -> Callable:
    """The `settle.settle` advance of one case on the exact stick-slip ODE
    (`pd_mujoco.reference`, DOP853 with located events), period by period, the Benettin
    twin at `engines.LYAPUNOV_D0` renormalised once per period as the kernel does. The exact
    model stops where the base leaves the floor: it raises `NegativeNormalForce` there."""
    from .analysis.engines import LYAPUNOV_D0
    from .reference import simulate_reference

    p = case.physical
    T = case.excitation.period(p)
    wn, l = p.omega_n, p.l

    def inputs(t):
        return case.excitation.inputs(t, p)

    def period(y):
        """Advance the non-dimensional state y by one excitation period (from phase 0)."""
        tr = simulate_reference(p, T, system=case.system, inputs=inputs, theta0=y[0], theta_dot0=y[1] * wn,
                                x0=y[2] * l, x_dot0=y[3] * l * wn, normal_force=case.normal_force, sample_dt=T / 64)
        y = np.array([tr.theta[-1], tr.theta_dot[-1] / wn, tr.x[-1] / l, tr.x_dot[-1] / (l * wn)])
        return y, float(np.min(tr.normal_force)) / (p.m * p.g)  # (sampled 64 times a period)

    def advance(index, states, twins, n, lyapunov):
        y = np.array(states[0], dtype=float)
        twin = None
        if lyapunov:
            twin = y + np.array([1, 1, 0, 0]) * LYAPUNOV_D0 / math.sqrt(2) if twins is None else np.array(twins[0])
        sections = np.empty((1, n + 1, 4))
        sections[0, 0] = y
        n_min, log_sum = np.inf, 0.0
        for j in range(n):
            y, nj = period(y)
            n_min = min(n_min, nj)
            sections[0, j + 1] = y
            if lyapunov:
                twin, _ = period(twin)
                d = max(float(np.sqrt(np.sum((twin - y)[[0, 1, 3]] ** 2))), 1e-300)
                log_sum += math.log(d / LYAPUNOV_D0)
                twin = y + (twin - y) * (LYAPUNOV_D0 / d)
                twin[2] = y[2]
        return S.Block(sections, (y if twin is None else twin)[None], np.array([log_sum]), np.array([n_min]),
                       np.array([np.nan]))
    return advance


def engine_check(point: dict, *, n_transient: int = S.DEFAULT_TRANSIENT, n_periods: int = S.DEFAULT_BLOCK,
                 max_periods: int = S.DEFAULT_MAX_PERIODS, lyapunov: bool = True, theta0: float = -math.pi / 3,
                 engines=("kernel", "mujoco", "exact")) -> dict:
    """One grid point (`point`: {name: value} over `AXES`, the rest `DEFAULTS`) classified on
    the numba kernel, on MuJoCo and on the exact reference ODE by the atlas's rules
    (`analysis.settle`: blocks of n_periods after n_transient, up to max_periods).

    Returns {engine: {'label', 'lyapunov' [1/tau], 'progression' [l per period],
    'min_normal_force' (N / (m g), the last block's), 'periods_used', 'theta_section' (the
    last 4 sections [rad])}}. The exact ODE stops at a lift-off: its label is then
    "left-floor" and its numbers NaN.
    """
    from .reference import NegativeNormalForce

    p = {**DEFAULTS, **point}
    case = make_case({n: float(p[n]) for n in NUMERIC_AXES}, excitation_mode=p["excitation"],
                     normal_force=p["normal_force"])
    rules = S.SettleRules(block=int(n_periods), max_periods=int(max_periods))
    y0 = np.array([[theta0, 0.0, 0.0, 0.0]])
    period_tau = 2 * math.pi / case.excitation.omega
    out = {}
    for engine in engines:
        if engine in ("kernel", "mujoco"):
            advance = block_advance([case], "reference" if engine == "kernel" else "mujoco", workers=1)
        elif engine == "exact":
            advance = _exact_advance(case)
        else:
            raise ValueError(f"engine must be kernel, mujoco or exact, got {engine!r}")
        try:
            r = S.settle(advance, y0, int(n_transient), period_tau, rules, lyapunov=lyapunov, coords=_COLS)[0]
        except NegativeNormalForce:
            out[engine] = {"label": "left-floor", "lyapunov": math.nan, "progression": math.nan,
                           "min_normal_force": math.nan, "periods_used": 0, "theta_section": [math.nan] * 4}
            continue
        used = r.periods_used - int(n_transient)
        out[engine] = {"label": f"period-{r.period}" if r.cls == "periodic" else r.cls,
                       "lyapunov": float(r.lyapunov), "progression": float((r.last[-1, 2] - r.start[2]) / used),
                       "min_normal_force": float(r.min_normal_force), "periods_used": int(r.periods_used),
                       "theta_section": [float(v) for v in r.last[-4:, 0]]}
    return out
