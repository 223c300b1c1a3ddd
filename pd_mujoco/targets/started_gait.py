"""A gait run from rest: its start-up cycles, then the gait repeated (`StartedGait`, a
`Target`); the start-up's cycles come from `pd_mujoco.design.startup` and travel in gait
files under "startup" (`Gait.startup_of`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .gait import Gait
from .target import CurveFace, Value

__all__ = ["StartedGait"]


@dataclass(frozen=True)
class StartedGait(CurveFace):
    """A gait run from rest with its start-up: the `startup` cycles (`Gait`s of the same
    design, each starting and ending at the gait's start angle at rest), then `gait`
    repeated. A `Target` whose `period` is the repeating gait's; `cycle_edges(n)` gives the
    times [s] at which the first n cycles start and the last one ends, `duration(n)` the
    last of them. `to_dict` is the gait's record with the start-up's parameters under
    "startup"."""

    gait: Gait
    startup: tuple = ()
    edges: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for k, g in enumerate(self.startup):
            if not isinstance(g, Gait) or g.design != self.gait.design or g.family != self.gait.family:
                raise ValueError(
                    f"start-up cycle {k + 1} must be a {self.gait.family} gait of the {self.gait.design} design"
                )
            if abs(g.start[0] - self.gait.start[0]) > 1e-12 or g.start[1] != self.gait.start[1]:
                raise ValueError(
                    f"start-up cycle {k + 1} starts at {g.start[0]!r} rad, not at the gait's {self.gait.start[0]!r} rad"
                )
        lengths = [g.period for g in self.startup]
        # the start-up cycles' start times and the gait's first start [s]
        object.__setattr__(self, "edges", np.concatenate([[0.0], np.cumsum(lengths)]))

    @property
    def period(self) -> float:
        """The repeating gait's period [s]."""
        return self.gait.period

    @property
    def drives(self) -> str:
        return self.gait.drives

    @property
    def design(self) -> str:
        return self.gait.design

    @property
    def start(self) -> tuple[float, float]:
        return self.gait.start

    def cycle_edges(self, cycles: int) -> np.ndarray:
        """(cycles + 1,) the start times [s] of the first `cycles` cycles and the end of the last."""
        k = len(self.startup)
        head = self.edges[: min(cycles, k) + 1]
        tail = head[-1] + self.gait.period * np.arange(1, max(cycles - k, 0) + 1)
        return np.concatenate([head, tail])

    def duration(self, cycles: int) -> float:
        """The time [s] the first `cycles` cycles take."""
        return float(self.cycle_edges(cycles)[-1])

    def reference(self, t: ArrayLike) -> tuple[Value, Value, Value]:
        """(angle, rate, acceleration) at t [s]: the start-up cycle running at t, then the gait."""
        edges = self.edges
        if isinstance(t, float):
            for k, g in enumerate(self.startup):
                if t < edges[k + 1]:
                    return g.reference(t - edges[k])
            return self.gait.reference(t - edges[-1])
        t = np.asarray(t, dtype=float)
        out = [np.array(v, dtype=float) for v in self.gait.reference(t - edges[-1])]
        for k in range(len(self.startup) - 1, -1, -1):
            inside = t < edges[k + 1]
            if np.any(inside):
                part = self.startup[k].reference(t[inside] - edges[k])
                for o, v in zip(out, part):
                    o[inside] = v
        return out[0], out[1], out[2]

    def phase(self, t: ArrayLike) -> int | NDArray[np.int_]:
        """The phase (eq8) of the cycle running at t."""
        times = np.asarray(t, dtype=float)
        if times.ndim == 0:
            at = float(times)
            for k, g in enumerate(self.startup):
                if at < self.edges[k + 1]:
                    return g.phase(at - self.edges[k])
            return self.gait.phase(at - self.edges[-1])
        return np.array([self.phase(float(v)) for v in times.ravel()]).reshape(times.shape)

    def to_dict(self) -> dict:
        """The gait's record plus "startup": [cycle parameters, ...]."""
        return {**self.gait.to_dict(), "startup": [g.parameters for g in self.startup]}
