"""One record type for a run of either engine (MuJoCo or the reference ODE).

Every consumer (metrics, energy audit, analysis, rendering, scripts) reads a `Trajectory`,
whichever engine made it. All arrays have shape (n,), sampled at the times `t`, and every
row is one consistent instant: the state, the inputs applied from it, and the contact
forces at it.

Two events are part of the record, not left for the reader to find:

- **lift-off**: `liftoff_intervals` are the stretches where the floor carries nothing
  (normal force <= 0). MuJoCo simulates a hop; the reference ODE stops at the first one
  (`pd_mujoco.engines.exact.NegativeNormalForce`), so its records have none.
- **divergence**: `divergence` is None, or the `Divergence` (time, what) at which a run
  stopped because its state became NaN, infinite or huge; the record ends just before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .io import atomic_write, read_table
from .params import Params

__all__ = ["Trajectory", "Divergence", "FIELDS", "CSV_COLUMNS", "State"]

#: The sampled fields, in order, with their units.
FIELDS = {
    "t": "s",
    "theta": "rad",
    "theta_dot": "rad/s",
    "x": "m",
    "x_dot": "m/s",
    "u": "N m",
    "theta_m": "rad",
    "theta_m_dot": "rad/s",
    "normal_force": "N",
    "friction": "N",
    "stick": "bool",
}

#: CSV column name of each field (the trajectory CSV; unit in the name).
CSV_COLUMNS = {
    "t": "t_s",
    "theta": "theta_rad",
    "theta_dot": "theta_dot_rad_per_s",
    "x": "x_m",
    "x_dot": "x_dot_m_per_s",
    "u": "u_Nm",
    "theta_m": "theta_m_rad",
    "theta_m_dot": "theta_m_dot_rad_per_s",
    "normal_force": "normal_force_N",
    "friction": "friction_N",
    "stick": "stick",
}


class State(NamedTuple):
    """The robot's state at one instant, engine-independent (what a control law reads).

    Fields: t [s], theta [rad], theta_dot [rad/s], x [m], x_dot [m/s], stick (bool: the
    base is in static friction).
    """

    t: float
    theta: float
    theta_dot: float
    x: float
    x_dot: float
    stick: bool


@dataclass(frozen=True)
class Divergence:
    """Where a run blew up.

    Attributes:
        time: simulated time of the step that produced the bad value [s].
        what: what became NaN, infinite or huge, in words (e.g. "the pendulum rate theta'").
    """

    time: float
    what: str

    def __str__(self) -> str:
        return f"the simulation diverged at t = {self.time:.6g} s: {self.what}"

    def as_dict(self) -> dict:
        return {"time_s": self.time, "what": self.what}


@dataclass
class Trajectory:
    """A sampled run of the robot.

    Attributes (arrays of shape (n,)):
        t: time [s].
        theta, theta_dot: pendulum angle [rad] (0 upright) and rate [rad/s].
        x, x_dot: base position [m] and velocity [m/s].
        u: motor torque on the pendulum [N m].
        theta_m, theta_m_dot: motor-side angle [rad] and rate [rad/s] of the joint.
        normal_force: floor's vertical force on the base [N].
        friction: floor's horizontal force on the base, along +x [N].
        stick: True where the base sticks (static friction).
    Metadata:
        params: the parameters the run used (k = c = 0 for the PDC).
        system: "viscoelastic" or "pdc".
        engine: "mujoco" or "exact" (`pd_mujoco.engines.ENGINES`).
        switch_times: stick/slip switch instants [s] (the reference locates them; empty
            for MuJoCo, whose contact has no discrete mode).
        divergence: None, or the `Divergence` that ended the run early.
        info: free-form extras (e.g. the profile, the excitation).
    Derived: `liftoff_intervals`, `liftoff_summary()`.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    u: np.ndarray
    theta_m: np.ndarray
    theta_m_dot: np.ndarray
    normal_force: np.ndarray
    friction: np.ndarray
    stick: np.ndarray
    params: Params
    system: str = "viscoelastic"
    engine: str = "mujoco"
    switch_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    divergence: Divergence | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        n = None
        for name in FIELDS:
            dtype = bool if name == "stick" else float
            arr = np.asarray(getattr(self, name), dtype=dtype)
            if arr.ndim != 1:
                raise ValueError(f"Trajectory.{name} must be one-dimensional, got shape {arr.shape}")
            if n is None:
                n = arr.shape[0]
            elif arr.shape[0] != n:
                raise ValueError(f"Trajectory.{name} has {arr.shape[0]} samples, t has {n}")
            setattr(self, name, arr)
        self.switch_times = np.asarray(self.switch_times, dtype=float)

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def duration(self) -> float:
        """`t[-1] - t[0]` [s]."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    @property
    def distance(self) -> float:
        """Net base travel `x[-1] - x[0]` [m]."""
        return float(self.x[-1] - self.x[0]) if len(self) else 0.0

    @property
    def liftoff_intervals(self) -> np.ndarray:
        """(k, 2) [start, end] times [s] of the stretches off the floor (normal force <= 0).

        start is the first row without floor force, end the first row with it again (the
        last row's time when the run ends off the floor)."""
        off = self.normal_force <= 0
        if not off.any():
            return np.zeros((0, 2))
        edges = np.diff(np.concatenate(([0], off.astype(np.int8), [0])))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        ends = self.t[np.minimum(stops, len(self) - 1)]
        return np.column_stack((self.t[starts], ends))

    def liftoff_summary(self) -> dict:
        """JSON-ready: intervals_s (list of [start, end]), time_off_floor_s, rows_off_floor."""
        iv = self.liftoff_intervals
        return {
            "intervals_s": iv.tolist(),
            "time_off_floor_s": float(np.sum(iv[:, 1] - iv[:, 0])),
            "rows_off_floor": int(np.count_nonzero(self.normal_force <= 0)),
        }

    def window(self, t0: float, t1: float) -> Trajectory:
        """The samples with t0 <= t <= t1 (same metadata)."""
        keep = (self.t >= t0) & (self.t <= t1)
        return self._select(keep)

    def _select(self, keep) -> Trajectory:
        kwargs = {name: getattr(self, name)[keep] for name in FIELDS}
        return Trajectory(
            **kwargs,
            params=self.params,
            system=self.system,
            engine=self.engine,
            switch_times=self.switch_times,
            divergence=self.divergence,
            info=dict(self.info),
        )

    def to_csv(self, path: str | Path, extra: dict[str, np.ndarray] | None = None) -> None:
        """Write the record as CSV with unit-suffixed columns (`CSV_COLUMNS`), atomically.

        Args:
            path: file to write; it appears whole or not at all (temporary name + rename).
            extra: more (n,) columns by CSV name, placed after theta_dot_rad_per_s, e.g.
                {"theta_d_rad": ..., "theta_dot_d_rad_per_s": ...} for a tracking run.
        """
        cols = {CSV_COLUMNS[name]: getattr(self, name) for name in FIELDS}
        extra = dict(extra or {})
        for name, arr in extra.items():
            if np.shape(arr) != (len(self),):
                raise ValueError(f"extra column {name!r} has shape {np.shape(arr)}, expected ({len(self)},)")
        order = list(cols)
        at = order.index("theta_dot_rad_per_s") + 1
        order[at:at] = list(extra)
        cols.update(extra)
        table = np.column_stack([np.asarray(cols[c], dtype=float) for c in order])
        atomic_write(
            path, lambda tmp: np.savetxt(tmp, table, delimiter=",", header=",".join(order), comments="", fmt="%.12g")
        )

    @classmethod
    def from_csv(
        cls, path: str | Path, params: Params, system: str = "viscoelastic", engine: str = "mujoco"
    ) -> Trajectory:
        """Read a CSV written by `to_csv`; columns it does not know go to `info["columns"]`.
        A damaged file is one `ValueError` naming it (`pd_mujoco.io.read_table`)."""
        path = Path(path)
        header, table = read_table(path, repr(str(path)))
        by_csv = {v: k for k, v in CSV_COLUMNS.items()}
        missing = [c for c in CSV_COLUMNS.values() if c not in header]
        if missing:
            raise ValueError(f"{path}: missing column(s) {', '.join(missing)}")
        kwargs: dict[str, Any] = {}
        extra: dict[str, np.ndarray] = {}
        for j, name in enumerate(header):
            if name in by_csv:
                kwargs[by_csv[name]] = table[:, j]
            else:
                extra[name] = table[:, j]
        kwargs["stick"] = kwargs["stick"] > 0.5
        return cls(**kwargs, params=params, system=system, engine=engine, info={"columns": extra})

    def as_array(self) -> np.ndarray:
        """(n, 11) float array with the columns of `FIELDS`, in order."""
        return np.column_stack([getattr(self, name).astype(float) for name in FIELDS])

    @classmethod
    def from_array(cls, table: np.ndarray, params: Params, **metadata: Any) -> Trajectory:
        """Inverse of `as_array`: an (n, 11) array with the columns of `FIELDS`, in order
        (stick: > 0.5 is True); `metadata` as the constructor's (system, engine, ...)."""
        table = np.asarray(table, dtype=float)
        if table.ndim != 2 or table.shape[1] != len(FIELDS):
            raise ValueError(f"a trajectory table must have shape (n, {len(FIELDS)}), got {table.shape}")
        columns = dict(zip(FIELDS, table.T))
        columns["stick"] = columns["stick"] > 0.5
        return cls(**columns, params=params, **metadata)
