"""Co-design: the joint's stiffness k and damping c optimised together with the gait, for
the parallel (viscoelastic) and series designs, under the gait study's bound and robust rules.

**The problem.** `JointProblem` is the robust `GaitProblem` of one design at one bound
with two more unit-box variables, the joint: z = (gait's z, z_k, z_c), with

    k = k_max (G^z_k - 1) / (G - 1),   c = c_max (G^z_c - 1) / (G - 1),   G = `JOINT_DECADES`-th power of 10

so that z = 0 is no spring (no damper), the map is about linear near 0 and logarithmic over
the upper decades, and z = 1 is `k_max` = `JOINT_SPAN` x the paper's k (likewise c). The
parallel design's k = c = 0 corner is the PDC. Each candidate is assessed by the plain
problem at its joint (`GaitProblem.assess`: every rule, every floor and body of the set).

**Searches.** `codesign` runs BIPOP-CMA-ES searches (`optimize.run_searches`) of the joint
problem from a few (label, gait vector, k, c) starts, e.g. the fixed-joint study's optimum
at the paper's joint (so the answer is at least that study's), the joint map's best cell,
and the PDC's optimum at k = c = 0, each fitted into the rules at its joint and then sped
up in time until they bind (`fit_start`); the answer is the fastest, converged when the
best two searches from different starts agree within `CONVERGED_TOLERANCE` (`optimize.combine`).

**The rule.** `resonance_rule`: the upright pendulum on the joint's spring oscillates at
sqrt((k - m g l) / (m l^2)) = omega_n sqrt(rho - 1); the rule "the spring is tuned to the
gait" predicts k_res = m g l + m l^2 (2 pi / T)^2 for a gait of period T, and the joint's
damping ratio is zeta = c / (2 sqrt((k - m g l) m l^2)).

The spring's rest angle is not a variable: the parallel joint's rest angle theta_r adds the
constant torque -k theta_r to the motor's, and the series joint's is the motor angle's
offset; neither is in the evaluator's model (SPEC: rest at upright), so adding it is a
model change, not a search variable (docs/codesign.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..params import Params
from ..targets.curves import scaled_vector
from ..targets.gait import DESIGNS, Gait
from .constraints import Assessment
from .gait_eval import GaitResult
from .library import FIT_SCALINGS, fit_scaled
from .optimize import OptimumReport, Search, combine, run_searches
from .problem import GaitProblem, ProblemSpec
from .search_jobs import SEED_MODULUS, SearchJob

__all__ = [
    "JointProblem",
    "CodesignStart",
    "Codesign",
    "codesign",
    "joint_problem",
    "resonance_rule",
    "fit_start",
    "CELL_FIT_SCALINGS",
    "SPEED_UP_TIMES",
    "JOINT_SPAN",
    "JOINT_DECADES",
    "CODESIGN_SIGMA",
]


#: The joint's range: k and c from 0 to this many times the paper's (the issue asks >= 20).
JOINT_SPAN = 30.0


#: Decades of the joint's logarithmic stretch (module docstring): z = 0.5 is about 1 / 30
#: of z = 1, i.e. about the paper's joint.
JOINT_DECADES = 3.0


#: The co-design searches' initial step (unit-box units): local searches from good starts.
CODESIGN_SIGMA = 0.05


_G = 10.0**JOINT_DECADES


@dataclass(frozen=True)
class JointProblem(GaitProblem):
    """A `GaitProblem` whose last two unit-box variables are the joint's k and c (module
    docstring). k_max [N m/rad], c_max [N m s/rad]: the top of each range (> 0)."""

    k_max: float = 1.0
    c_max: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        checks.positive(k_max=self.k_max, c_max=self.c_max)
        object.__setattr__(self, "lower", np.append(self.lower, (0.0, 0.0)))
        object.__setattr__(self, "upper", np.append(self.upper, (1.0, 1.0)))

    @property
    def names(self) -> tuple:
        return tuple(super().names) + ("k", "c")

    def joint(self, z: ArrayLike) -> tuple[float, float]:
        """(k [N m/rad], c [N m s/rad]) of a unit-box vector (its last two entries)."""
        zk, zc = np.clip(np.asarray(z, dtype=float)[-2:], 0.0, 1.0)
        return float(self.k_max * (_G**zk - 1) / (_G - 1)), float(self.c_max * (_G**zc - 1) / (_G - 1))

    def joint_z(self, k: float, c: float) -> tuple[float, float]:
        """Inverse of `joint`: the unit-box (z_k, z_c) of k, c (clipped into the box)."""
        k, c = checks.non_negative(k=k, c=c)
        zk = math.log1p(k * (_G - 1) / self.k_max) / math.log(_G)
        zc = math.log1p(c * (_G - 1) / self.c_max) / math.log(_G)
        return min(zk, 1.0), min(zc, 1.0)

    def at_joint(self, k: float, c: float) -> GaitProblem:
        """The plain problem of this design, bound and rules with the joint k, c."""
        shared = {f.name: getattr(self, f.name) for f in fields(GaitProblem) if f.init}
        return GaitProblem(**{**shared, "params": self.params.replace(k=k, c=c)})

    def encode_joint(self, x: ArrayLike, k: float, c: float) -> np.ndarray:
        """The unit-box vector of the gait vector x (`Gait.vector` order) at the joint k, c."""
        return np.append(self.at_joint(k, c).encode(x), self.joint_z(k, c))

    def decode(self, z: ArrayLike) -> np.ndarray:
        """The gait's parameter vector followed by k and c (SI)."""
        z = np.asarray(z, dtype=float)
        return np.append(super().decode(z)[:-2], self.joint(z))

    def encode(self, x: ArrayLike) -> np.ndarray:
        """Inverse of `decode`: x = (gait vector, k, c)."""
        x = np.asarray(x, dtype=float)
        return self.encode_joint(x[:-2], float(x[-2]), float(x[-1]))

    def gait(self, z: ArrayLike) -> Gait:
        return Gait.from_vector(self.family, self.design, self.decode(z)[:-2])

    def start(self) -> np.ndarray:
        """The design's default gait at the problem's own joint (params.k, params.c)."""
        return self.encode_joint(
            Gait.default(self.design, self.family, self.knots).vector(), self.params.k, self.params.c
        )

    def assess(self, z: ArrayLike) -> Assessment:
        """The plain problem's assessment of the gait part of z at z's joint."""
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        return self.at_joint(*self.joint(z)).assess(z[:-2])


def joint_problem(spec: ProblemSpec, design: str, torque_limit_Nm: float, span: float = JOINT_SPAN) -> JointProblem:
    """The co-design problem of `design` at the bound [N m]: spec's (robust) rules, k and c
    from 0 to `span` x the paper's values at spec's pendulum (rho 1.8, nu 0.6 at its m, l, g)."""
    checks.positive(span=span)
    paper = spec.params.replace(rho=Params.paper().nondimensional().rho, nu=Params.paper().nondimensional().nu)
    shared = {f.name: getattr(spec, f.name) for f in fields(spec)}
    return JointProblem(
        design=design, torque_limit_Nm=torque_limit_Nm, k_max=span * paper.k, c_max=span * paper.c, **shared
    )


@dataclass(frozen=True)
class CodesignStart:
    """A start of the co-design: a label, a gait vector (`Gait.vector` order) and a joint
    (k [N m/rad], c [N m s/rad])."""

    label: str
    vector: tuple
    k: float
    c: float


@dataclass(frozen=True)
class Codesign:
    """A co-designed answer: the problem, the searches' `OptimumReport` (its gait, speed,
    `converged`), the best unit-box vector, and the joint it found."""

    problem: JointProblem
    report: OptimumReport
    z: np.ndarray | None

    @property
    def joint(self) -> tuple[float, float]:
        """(k [N m/rad], c [N m s/rad]) of the answer (NaN if none was feasible)."""
        return (math.nan, math.nan) if self.z is None else self.problem.joint(self.z)

    @property
    def params(self) -> Params:
        """The robot with the co-designed joint."""
        k, c = self.joint
        return self.problem.params.replace(k=k, c=c)

    @property
    def speed(self) -> float:
        """The robust settled speed [m/s] (-inf if none)."""
        return self.report.best.speed if self.report.best is not None else -math.inf

    @property
    def result(self) -> GaitResult | None:
        return self.report.result


#: (time, amplitude) scalings a neighbour's optimum is fitted with, in order: finer in time
#: than the library's `FIT_SCALINGS` (a neighbour's joint is one grid step away, so its
#: optimum is nearly feasible), then those.
CELL_FIT_SCALINGS = tuple((1.0 + t, 1.0) for t in (0.0, 0.005, 0.01, 0.02, 0.035, 0.05, 0.075)) + FIT_SCALINGS[3:]


#: Time factors a fitted start is sped up by, relative to its fit (`fit_start`): a gait
#: with slack under its joint's rules runs faster until one binds.
SPEED_UP_TIMES = (0.99, 0.98, 0.97, 0.96, 0.95, 0.94, 0.93, 0.92, 0.9, 0.88, 0.85, 0.82, 0.8)


def fit_start(problem: GaitProblem, x: np.ndarray) -> np.ndarray:
    """The unit-box vector of the gait vector x (d,) fitted into `problem`'s rules: the first
    of `CELL_FIT_SCALINGS` that it finds feasible (the least violating one if none is), then,
    if feasible, sped up in time: the fastest feasible of `SPEED_UP_TIMES` (their time
    factors on the fitted gait) if faster. Another joint leaves a gait slack under the
    bound that no slowing fit uses: e.g. the viscoelastic 0.45 N m library robust optimum
    at k = 0.56 N m/rad, c = 0.0021 N m s/rad runs 5.4 % faster, robust, at time x 0.92
    (6.89 against 6.54 cm/s)."""
    z, _, mark = fit_scaled(problem, x, CELL_FIT_SCALINGS)
    if not mark.feasible:
        return z
    fitted, speed = problem.decode(z), mark.speed
    for time in SPEED_UP_TIMES:
        zz = problem.encode(scaled_vector(problem.family, fitted, time=time))
        a = problem.assess(zz)
        if a.feasible and a.speed > speed:
            z, speed = zz, a.speed
    return z


def _seeds(seed: int, design: str, bound: float, n: int) -> list[int]:
    key = int(np.float64(bound).view(np.uint64))
    root = np.random.SeedSequence(seed, spawn_key=(DESIGNS.index(design), key, 7))
    return [int(child.generate_state(1)[0]) % SEED_MODULUS + 1 for child in root.spawn(n)]


def _fitted_start(problem: JointProblem, start: CodesignStart) -> np.ndarray:
    """The start's unit-box vector, its gait fitted into the rules at its joint."""
    gait_z = fit_start(problem.at_joint(start.k, start.c), np.asarray(start.vector, dtype=float))
    return np.append(gait_z, problem.joint_z(start.k, start.c))


def codesign(
    problem: JointProblem,
    starts: Sequence[CodesignStart],
    *,
    budget: int,
    seed: int = 0,
    client: Any = None,
    restarts: int = 4,
) -> Codesign:
    """Co-design (module docstring): one search from each start, `budget` evaluations each,
    seeds from `SeedSequence(seed, spawn_key=(design, bound, 7))`; on `client` if given."""
    checks.integer(budget=budget, minimum=2)
    if not starts:
        raise ValueError("codesign needs at least one start")
    seeds = _seeds(seed, problem.design, problem.torque_limit_Nm, len(starts))
    jobs = [
        SearchJob(problem, s.label, tuple(_fitted_start(problem, s)), budget, sd, CODESIGN_SIGMA, restarts)
        for s, sd in zip(starts, seeds)
    ]
    searches: list[Search] = run_searches(jobs, client=client)
    report = combine(problem, searches)
    found = [s for s in searches if s.best is not None]
    z = max(found, key=lambda s: s.speed).z if found else None
    return Codesign(problem, report, None if z is None else np.asarray(z))


def resonance_rule(params: Params, k: float, c: float, period_s: float) -> dict:
    """The resonance rule at a joint (k [N m/rad], c [N m s/rad]) and gait period [s]:
    {'omega_gait' (2 pi / T) [rad/s], 'omega_spring' (sqrt((k - m g l) / (m l^2)), NaN
    for k <= m g l) [rad/s], 'k_resonant' (m g l + m l^2 omega_gait^2) [N m/rad],
    'k_error' (k / k_resonant - 1), 'rho', 'nu', 'damping_ratio' (NaN for k <= m g l)}."""
    checks.positive(period_s=period_s)
    mgl, inertia = params.m * params.g * params.l, params.m * params.l**2
    omega_gait = 2 * math.pi / period_s
    stiff = k - mgl
    omega_spring = math.sqrt(stiff / inertia) if stiff > 0 else math.nan
    k_res = mgl + inertia * omega_gait**2
    nd = params.replace(k=k, c=c).nondimensional()
    return {
        "omega_gait": omega_gait,
        "omega_spring": omega_spring,
        "k_resonant": k_res,
        "k_error": k / k_res - 1.0,
        "rho": nd.rho,
        "nu": nd.nu,
        "damping_ratio": c / (2 * math.sqrt(stiff * inertia)) if stiff > 0 else math.nan,
    }
