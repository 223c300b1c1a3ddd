"""A floor that is not uniform: tiles of seeded random length and friction along x.

`TiledFloor.generate(seed, ...)` lays tiles from x = -`tile lengths`' upper bound onwards:
each tile's length is uniform in `length_range` [m] (by default 2 to 5 cycles' distance of
the gait, `lengths_for`), its friction mu times a factor uniform in `mu_range` (default
x 0.5 to x 1.5). The last tile runs on for ever, the first one back to -inf.

In MuJoCo the base touches the floor through one explicit contact pair (`skid_floor`,
models/scene.xml), which carries the friction and the contact's own solver settings; a pair
overrides the geoms' friction (MuJoCo's max-of-two-geoms rule does not apply to it). So the
tiles reach the contact as that pair's friction: `apply(model, data)`, called before every
step, writes the friction of the tile under the skid (the base's x) into
`model.pair_friction`; the normal row, its solver settings and the tested contact stay the
same everywhere. The tiles themselves are thin visual boxes on the floor (no collision),
coloured by friction (`colour`: blue for the most slippery, red for the grippiest), which
`build_tiled_model` adds to the scene's `MjSpec` before compiling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ... import checks
from ...params import Params
from .model import CONTACT_PAIR, ContactSettings, Robot, build_spec, initial_state

__all__ = ["TiledFloor", "build_tiled_model", "check_mu_range", "DEFAULT_MU_RANGE", "DEFAULT_LENGTH_CYCLES", "colour"]

#: Friction factors on mu of the tiles, uniform in this range by default.
DEFAULT_MU_RANGE = (0.5, 1.5)
#: Tile lengths in cycles' distance of the gait, uniform in this range by default.
DEFAULT_LENGTH_CYCLES = (2.0, 5.0)
#: Visual tile thickness [m] (their top just above the floor plane).
_TILE_HALF_HEIGHT = 0.0005


def colour(scale: float, mu_range: tuple[float, float]) -> list[float]:
    """RGBA of a tile of friction factor `scale` within `mu_range`: blue (lowest) to red
    (highest)."""
    lo, hi = mu_range
    f = 0.5 if hi <= lo else min(max((scale - lo) / (hi - lo), 0.0), 1.0)
    return [0.2 + 0.7 * f, 0.35, 0.9 - 0.7 * f, 1.0]


@dataclass(frozen=True)
class TiledFloor:
    """Tiles along x (module docstring).

    Attributes:
        edges: (n - 1,) the inner tile boundaries [m], increasing; tile 0 lies below
            edges[0], tile n - 1 above edges[-1].
        scales: (n,) each tile's friction factor on the robot's mu [-], > 0.
        mu_range: the range the factors were drawn from (for the colours).
        seed: the seed it was generated from (None if given by hand).
    """

    edges: np.ndarray
    scales: np.ndarray
    mu_range: tuple[float, float] = DEFAULT_MU_RANGE
    seed: int | None = None

    def __post_init__(self):
        edges = np.asarray(self.edges, dtype=float)
        scales = np.asarray(self.scales, dtype=float)
        if scales.ndim != 1 or edges.shape != (scales.size - 1,):
            raise ValueError(
                f"a tiled floor needs one edge fewer than tiles, got {edges.size} edges, {scales.size} tiles"
            )
        if not (np.all(np.isfinite(scales)) and np.all(scales > 0)):
            raise ValueError(f"tile friction factors must be finite and > 0, got {scales.tolist()!r}")
        if edges.size and not (np.all(np.isfinite(edges)) and np.all(np.diff(edges) > 0)):
            raise ValueError("tile edges must be finite and increasing")
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "scales", scales)

    @staticmethod
    def lengths_for(cycle_distance_m: float, cycles: tuple[float, float] = DEFAULT_LENGTH_CYCLES) -> tuple:
        """Tile lengths [m] of `cycles` (lo, hi) cycles' distance `cycle_distance_m` [m]."""
        checks.positive(cycle_distance_m=cycle_distance_m)
        return (cycles[0] * cycle_distance_m, cycles[1] * cycle_distance_m)

    @classmethod
    def generate(
        cls,
        seed: int,
        length_range: tuple[float, float],
        mu_range: tuple[float, float] = DEFAULT_MU_RANGE,
        extent_m: float = 5.0,
    ) -> TiledFloor:
        """Tiles from -length_range[1] to `extent_m` [m], lengths uniform in `length_range`
        [m], friction factors uniform in `mu_range`, from `numpy.random.default_rng(seed)`."""
        checks.integer(seed=seed, minimum=0)
        lo, hi = checks.positive(tile_length_lo=length_range[0], tile_length_hi=length_range[1])
        if lo > hi:
            raise ValueError(f"tile length range must have lo <= hi, got {length_range!r}")
        mlo, mhi = check_mu_range(*mu_range)
        rng = np.random.default_rng(seed)
        x, edges = -hi, []
        while x < extent_m:
            x += rng.uniform(lo, hi)
            edges.append(x)
        scales = rng.uniform(mlo, mhi, size=len(edges) + 1)
        return cls(np.array(edges), scales, (float(mlo), float(mhi)), int(seed))

    def tile_at(self, x: float) -> int:
        """The index of the tile under x [m]."""
        return int(np.searchsorted(self.edges, x, side="right"))

    def scale_at(self, x: float) -> float:
        """The friction factor under x [m]."""
        return float(self.scales[self.tile_at(x)])

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, mu: float) -> float:
        """Write mu [-] times the factor of the tile under the base into the contact pair's
        friction (both tangent directions); the factor."""
        scale = self.scale_at(float(data.qpos[Robot.QPOS_X]))
        pair = model.pair(CONTACT_PAIR).id
        model.pair_friction[pair, 0] = model.pair_friction[pair, 1] = mu * scale
        return scale

    def add_to_spec(self, spec: mujoco.MjSpec, until_m: float) -> None:
        """Thin visual boxes for the tiles up to `until_m` [m], coloured by friction."""
        bounds = (
            [self.edges[0] - 1.0, *self.edges.tolist(), max(until_m, self.edges[-1] + 1.0)]
            if self.edges.size
            else [-1.0, until_m]
        )
        world = spec.worldbody
        for k in range(len(bounds) - 1):
            a, b = bounds[k], min(bounds[k + 1], until_m)
            if b <= a:
                break
            world.add_geom(
                name=f"tile_{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.5 * (b - a), 0.25, _TILE_HALF_HEIGHT],
                pos=[0.5 * (a + b), 0.0, 0.0],
                rgba=colour(float(self.scales[k]), self.mu_range),
                contype=0,
                conaffinity=0,
            )

    def to_dict(self) -> dict:
        """{"seed", "mu_range", "edges_m", "scales"} (JSON-able)."""
        return {
            "seed": self.seed,
            "mu_range": list(self.mu_range),
            "edges_m": [float(v) for v in self.edges],
            "scales": [float(v) for v in self.scales],
        }


def build_tiled_model(
    params: Params,
    system: str,
    floor: TiledFloor | None,
    *,
    contact: ContactSettings | None = None,
    torque_limit_Nm: float | None = None,
    until_m: float = 5.0,
) -> mujoco.MjModel:
    """`model.build_model` with the floor's tiles drawn on it up to `until_m` [m] (a
    uniform floor if None): the same robot, contact and torque bound (the actuator's
    ctrlrange), keyframe `initial` settled on the contact."""
    spec = build_spec(params, system, contact)
    if floor is not None:
        floor.add_to_spec(spec, until_m)
    if torque_limit_Nm is not None:
        motor = spec.actuator("torque")
        motor.ctrlrange = [-checks.positive(torque_limit_Nm=torque_limit_Nm), torque_limit_Nm]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    model = spec.compile()
    key = model.key("initial").id
    model.key_qpos[key] = initial_state(model, theta=float(model.key_qpos[key][Robot.QPOS_THETA]))[:3]
    return model


def check_mu_range(lo: float, hi: float) -> tuple[float, float]:
    """(lo, hi) of a friction-factor range: both finite, > 0, lo <= hi (ValueError naming it)."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or hi <= 0 or lo > hi:
        raise ValueError(f"mu range must be 0 < LO <= HI, got {lo!r} {hi!r}")
    return float(lo), float(hi)
