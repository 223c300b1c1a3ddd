"""A gait family per design, indexed by speed: the library's robust optimum stretched in time.

Member sigma >= 1 of a family is its base gait (the library's robust optimum of the design
at the bound, `pd_mujoco.design.library`) slowed by sigma: every duration times sigma,
every rate divided by it (`targets.curves.scaled_vector`), the same angles; a chosen
duration that would pass its bound in `targets.gait.EQ8_BOUNDS` stays at the bound (the PDC
optimum's phase V, 0.80 s, reaches T5's 1.5 s at sigma = 1.87), and the solved hold T6
closes the cycle instead. So every member
starts and ends its cycle at rest at the same angle -theta0 (an eq8 gait's cycle boundary):
switching member at a cycle boundary keeps the pendulum's angle and rate continuous (no
torque spike from a jump in the target), and a slower member needs less torque for the
same swing (the inertial torque falls as 1 / sigma^2), so under the bound the family runs
from the robust maximum (sigma = 1) down to a crawl.

The speed map v(sigma) [m/s] (the settled speed), its slope dv/dsigma [m/s] (central
differences, h = `SLOPE_STEP`), the cycle map's velocity multiplier lambda(sigma) (the
derivative of the start velocity's cycle-to-cycle map at its fixed point: 0 when the base
sticks during the cycle, which resets its memory), the fixed point v*(sigma) and the peak
torque and least normal force are all from the fast evaluator
(`pd_mujoco.design.gait_eval.evaluate_table`) at the nominal robot on a uniform floor, on
the grid sigma = 1, 1 + 1/`GRID_PER_UNIT`, ... up to the first member at or below
`SPAN_FLOOR` of the top speed, the last one the curve family can close, or `SIGMA_CAP`. They are computed on
demand (about 0.3 s) and cached in the process (`speed_family`), and stored with every
run that uses them (`SpeedFamily.to_dict` in summary.json); nothing is shipped beside the library.

The inverse map sigma(v) (`member_for`) reads the map's running minimum over sigma, a
decreasing curve (a member on a flat stretch stands for the whole stretch).

`speed_map_on(mu_factor, payload)` is the same map on another uniform floor and body (mu
and the base mass scaled), from the same evaluator: what the family can reach on one tile
of a `TiledFloor` under a payload (its extremes bound any choice of member there)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..params import Params
from ..targets.curves import EQ8_FIELDS, TABLE_PERIOD, scaled_vector
from ..targets.gait import EQ8_BOUNDS, Gait
from .cycles import _NR, _R_DIST, _R_VEND, prescribed_cycle
from .gait_eval import DEFAULT_GRID, evaluate_table, mechanics
from .library import LibraryGait, library
from .problem import ROBUSTNESS_SET, member_params

__all__ = [
    "SpeedFamily",
    "speed_family",
    "SPEED_DESIGNS",
    "GRID_PER_UNIT",
    "SPAN_FLOOR",
    "SPAN_NEEDED",
    "SLOPE_STEP",
    "SIGMA_CAP",
]

#: The designs with a tracked theta(t) gait (a time-stretched series schedule would change
#: the spring's response, not just its pace).
SPEED_DESIGNS = ("viscoelastic", "pdc")
#: Grid members per unit of sigma.
GRID_PER_UNIT = 40
#: The family reaches down to the first member at or below this share of its top speed on
#: the nominal floor: far enough that half the robust maximum is in reach on a tile of
#: mu x 0.5 under a body of M x 0.8, where the speed falls slowly with sigma
#: (`speed_map_on`).
SPAN_FLOOR = 0.1
#: The share of the robust maximum the slowest member should reach (issue 29; `span`).
SPAN_NEEDED = 0.3
#: Step in sigma of the central differences for dv/dsigma.
SLOPE_STEP = 1e-3
#: The slowest member ever tried.
SIGMA_CAP = 4.0


@dataclass(frozen=True)
class SpeedFamily:
    """One design's family of time-stretched gaits at one torque bound (module docstring).

    Attributes:
        base: the library's robust optimum (sigma = 1).
        torque_limit_Nm: the bound [N m] it was designed under.
        sigma: (n,) the grid of stretch factors [-], increasing from 1.
        speed_m_per_s: (n,) v(sigma), settled speed [m/s].
        slope_m_per_s: (n,) dv/dsigma [m/s].
        multiplier: (n,) lambda(sigma), the cycle map's d v_{k+1} / d v_k at its fixed point [-].
        start_velocity_m_per_s: (n,) v*(sigma), the base's velocity at the settled cycle's start.
        peak_torque_Nm: (n,) the settled cycle's peak |u| [N m].
        min_normal_force_N: (n,) its least normal force [N].
        robust_speed_m_per_s: the design's robust maximum: the base's settled speed on the
            worst of the nominal robot and the robustness set's floors and bodies
            (`problem.ROBUSTNESS_SET`: mu x 0.8 / 1.2, M x 0.8 / 1.2) [m/s].
    """

    base: Gait
    torque_limit_Nm: float
    sigma: np.ndarray
    speed_m_per_s: np.ndarray
    slope_m_per_s: np.ndarray
    multiplier: np.ndarray
    start_velocity_m_per_s: np.ndarray
    peak_torque_Nm: np.ndarray
    min_normal_force_N: np.ndarray
    robust_speed_m_per_s: float

    @property
    def design(self) -> str:
        return self.base.design

    @property
    def max_speed_m_per_s(self) -> float:
        """The top of the family: the robust optimum's settled speed [m/s]."""
        return float(self.speed_m_per_s[0])

    @property
    def min_speed_m_per_s(self) -> float:
        """The slowest member's speed [m/s]."""
        return float(np.min(self.speed_m_per_s))

    @property
    def sigma_range(self) -> tuple[float, float]:
        """(1, slowest member's sigma)."""
        return float(self.sigma[0]), float(self.sigma[-1])

    @property
    def span(self) -> tuple[float, float]:
        """(slowest, fastest) member's speed as shares of the robust maximum [-]."""
        return self.min_speed_m_per_s / self.robust_speed_m_per_s, self.max_speed_m_per_s / self.robust_speed_m_per_s

    def member(self, sigma: float) -> Gait:
        """The gait of member sigma (>= 1): the base slowed by sigma (module docstring)."""
        if not (isinstance(sigma, (int, float)) and math.isfinite(sigma) and sigma >= 1.0):
            raise ValueError(f"family parameter sigma must be a number >= 1, got {sigma!r}")
        return _member(self.base, float(sigma))

    def period_s(self, sigma: float) -> float:
        """Member sigma's period [s]: the base's times sigma while no duration is at its
        bound, a little less past that."""
        return self.member(sigma).period

    def speed_at(self, sigma: float) -> float:
        """v(sigma) [m/s], linear between the grid's members."""
        return float(np.interp(sigma, self.sigma, self.speed_m_per_s))

    def multiplier_at(self, sigma: float) -> float:
        """lambda(sigma) [-], linear between the grid's members."""
        return float(np.interp(sigma, self.sigma, self.multiplier))

    def member_for(self, speed_m_per_s: float) -> float:
        """sigma(v): the member whose settled speed is `speed_m_per_s` on the decreasing
        envelope of the map (clipped to the family's range)."""
        envelope = np.minimum.accumulate(self.speed_m_per_s)
        return float(np.interp(-float(speed_m_per_s), -envelope, self.sigma))

    def speed_map_on(self, mu_factor: float, payload: float) -> np.ndarray:
        """(n,) the grid members' settled speeds [m/s] on a uniform floor of mu x
        `mu_factor` under a base mass x `payload` (both > 0; cached per process)."""
        checks.positive(mu_factor=mu_factor, payload=payload)
        return _speed_map_on(self.design, self.torque_limit_Nm, float(mu_factor), float(payload))

    def member_on(self, speed_m_per_s: float, mu_factor: float, payload: float) -> float:
        """sigma(v) on that floor and body (`speed_map_on`; as `member_for`, on the map's
        decreasing envelope, clipped to the family's range)."""
        envelope = np.minimum.accumulate(self.speed_map_on(mu_factor, payload))
        return float(np.interp(-float(speed_m_per_s), -envelope, self.sigma))

    def cycle(self, v0: float, sigma: float) -> tuple[float, float]:
        """The nominal cycle map of member sigma from start velocity v0 [m/s]: (the velocity
        at the cycle's end [m/s], the cycle's mean speed [m/s]) (`cycles.prescribed_cycle`,
        exact stick-slip on the nominal floor)."""
        table = self.member(sigma).table
        res = np.empty(_NR)
        prescribed_cycle(table, _mechanics(self.design), DEFAULT_GRID, float(v0), res)
        return float(res[_R_VEND]), float(res[_R_DIST]) / float(table[TABLE_PERIOD])

    def to_dict(self) -> dict:
        """Strict-JSON dict: the base gait, the bound and the grid's columns."""
        columns = ("sigma", "speed_m_per_s", "slope_m_per_s", "multiplier", "start_velocity_m_per_s")
        out: dict = {"base": self.base.to_dict(), "torque_limit_Nm": self.torque_limit_Nm}
        out.update({k: [float(v) for v in getattr(self, k)] for k in columns})
        out["peak_torque_Nm"] = [float(v) for v in self.peak_torque_Nm]
        out["min_normal_force_N"] = [float(v) for v in self.min_normal_force_N]
        out["robust_speed_m_per_s"] = self.robust_speed_m_per_s
        return out


@functools.lru_cache(maxsize=4096)
def _speed_map_on(design: str, torque_limit_Nm: float, mu_factor: float, payload: float) -> np.ndarray:
    family = speed_family(design, torque_limit_Nm)
    nominal = Params.paper()
    params = nominal.replace(mu=nominal.mu * mu_factor, M=nominal.M * payload)
    out = np.array([evaluate_table(family.member(float(s)).table, design, params).speed_m_per_s for s in family.sigma])
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=4)
def _mechanics(design: str) -> np.ndarray:
    return mechanics(Params.paper(), design)


#: (index in `Gait.vector`, upper bound [s]) of the eq8 durations one chooses.
_EQ8_DURATIONS = tuple((EQ8_FIELDS.index(k), EQ8_BOUNDS[k][1]) for k in ("T1", "T2", "T3", "T5", "T7"))


def _member(base: Gait, sigma: float) -> Gait:
    """`base` slowed by sigma, each eq8 duration held at its bound (ValueError where the
    curve family cannot close the cycle)."""
    x = scaled_vector(base.family, base.vector(), time=sigma)
    if base.family == "eq8":
        for i, top in _EQ8_DURATIONS:
            x[i] = min(x[i], top)
    return Gait.from_vector(base.family, base.design, x)


def _robust_optimum(design: str, torque_limit_Nm: float) -> LibraryGait:
    if design not in SPEED_DESIGNS:
        raise ValueError(f"a speed family's design must be one of {', '.join(SPEED_DESIGNS)}, got {design!r}")
    for entry in library():
        if (
            entry.gait.design == design
            and entry.objective == "robust"
            and math.isclose(entry.torque_limit_Nm, torque_limit_Nm, rel_tol=1e-9)
        ):
            return entry
    bounds = sorted({e.torque_limit_Nm for e in library() if e.gait.design == design and e.objective == "robust"})
    raise ValueError(
        f"the gait library has no robust {design} gait at {torque_limit_Nm!r} N m; it has {', '.join(map(str, bounds))}"
    )


@functools.lru_cache(maxsize=16)
def speed_family(design: str = "viscoelastic", torque_limit_Nm: float = 0.3) -> SpeedFamily:
    """The family of `design` at the bound (module docstring), from the library's robust
    optimum; the grid runs from sigma = 1 to the first member at or below `SPAN_FLOOR` of
    its speed, the last member the curve family can close or `SIGMA_CAP`, members above the
    torque bound left out (`span` says how low it reaches)."""
    entry = _robust_optimum(design, float(torque_limit_Nm))
    params = Params.paper()
    table = entry.gait.table

    def figures(s: float):
        return evaluate_table(_member(entry.gait, s).table, design, params)

    rows = []
    top = None
    for k in range(int(round((SIGMA_CAP - 1.0) * GRID_PER_UNIT)) + 1):
        s = 1.0 + k / GRID_PER_UNIT
        try:  # a member must be a gait of the family (one it can close)
            _member(entry.gait, s + SLOPE_STEP)
        except ValueError:
            break
        r = figures(s)
        top = r.speed_m_per_s if top is None else top
        if r.peak_torque_Nm <= torque_limit_Nm:
            lo, hi = figures(max(1.0, s - SLOPE_STEP)), figures(s + SLOPE_STEP)
            slope = (hi.speed_m_per_s - lo.speed_m_per_s) / (s + SLOPE_STEP - max(1.0, s - SLOPE_STEP))
            rows.append(
                (
                    s,
                    r.speed_m_per_s,
                    slope,
                    r.velocity_multiplier,
                    r.start_state[2],
                    r.peak_torque_Nm,
                    r.min_normal_force_N,
                )
            )
        if r.speed_m_per_s <= SPAN_FLOOR * top:
            break
    if len(rows) < 2:
        raise ValueError(f"the {design} family at {torque_limit_Nm} N m has no member below the bound but its base")
    (sigma, speed, slope, multiplier, start, peak, least) = np.array(rows).T
    robust = min(
        evaluate_table(table, design, p).speed_m_per_s
        for p in (params, *(member_params(params, m) for m in ROBUSTNESS_SET))
    )
    return SpeedFamily(
        entry.gait, float(torque_limit_Nm), sigma, speed, slope, multiplier, start, peak, least, float(robust)
    )
