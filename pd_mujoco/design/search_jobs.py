"""The searches of a gait study, planned before any runs: each one a `SearchJob` (problem,
start, budget, seed, step size, restarts), its seed drawn from one root
`numpy.random.SeedSequence` so that no two searches of a study share a random stream.

**Seeds.** A study's root seed s is the entropy of a `SeedSequence`; each stage of each
answer has its own child, addressed by the spawn key (design, bound, stage, round) (the
design's place in `DESIGNS`, the bound's IEEE-754 bit pattern, the `Stage`, the refinement
round), and search k of that stage takes the child's k-th spawned child. Nothing in a key
depends on the other answers, so adding or dropping a bound or a design leaves every other
stage's seeds as they were (their starts may still change: the continuation starts come
from the neighbouring bounds' optima), and search k's seed does not depend on how many
searches its stage has. pycma takes an int: `generate_state(1)` mod (2^31 - 1) + 1, as 0
would read as "unseeded"; pycma runs BIPOP restart r on seed + r. Distinct children have
independent streams; two of the 31-bit ints coincide with probability about n^2 / 2^32
for n searches (3e-4 for the at most 1,182 of a 12-bound, three-design study), and two
searches' restart ranges meet with about 2 restarts + 1 times that, which `study_seeds`
lets a test rule out for a given root seed (tests/design/test_search_jobs.py: seeds 0, 1
and 12345).

The saved studies (docs/runs/gait_study*) were made with the seeds of before (1000 seed +
k + 1 and offsets per stage): the same --seed now starts other searches."""

from __future__ import annotations

import enum
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..targets.curves import scaled_vector
from ..targets.gait import DESIGNS, Gait
from .problem import START_PERIODS, GaitProblem

__all__ = [
    "SearchJob",
    "Stage",
    "stage_seeds",
    "study_seeds",
    "stage_jobs",
    "search_jobs",
    "start_points",
    "START_AMPLITUDES",
    "SEED_MODULUS",
]


#: pycma seeds lie in 1 .. SEED_MODULUS (0 is pycma's "unseeded"; numpy's legacy seeding,
#: which BIPOP's small runs draw from, takes up to 2^32 - 1, restarts included).
SEED_MODULUS = 2**31 - 1


class Stage(enum.Enum):
    """A study's stages of searches for one answer (`pd_mujoco.design.study`): `EXPLORE`,
    up the bound (the default, period, library and lower-bound starts; `maximize_speed`'s
    searches), `DOWN`, from the next higher bound's optimum, and `REFINE`, the local
    searches from the fastest starts' bests (in rounds), and `STARTABLE`, the searches under
    a cap on the settled start velocity (`pd_mujoco.design.startable`, in rounds)."""

    EXPLORE = 0
    DOWN = 1
    REFINE = 2
    STARTABLE = 3


def _bound_key(bound: float) -> int:
    """The bound's IEEE-754 bit pattern: distinct for distinct bounds, whatever their spacing."""
    return int(np.float64(checks.positive(bound=bound)).view(np.uint64))


def stage_seeds(seed: int, design: str, bound: float, stage: Stage, n: int, round: int = 0) -> tuple[int, ...]:
    """The pycma seeds (each in 1 .. `SEED_MODULUS`) of the first n searches of one stage
    of one answer (module docstring): seed, the study's root seed (>= 0); design, one of
    `DESIGNS`; bound, the torque bound [N m]; round, the refinement round (0 otherwise)."""
    checks.integer(seed=seed, minimum=0)
    checks.one_of(DESIGNS, design=design)
    checks.instance(Stage, stage=stage)
    checks.integer(n=n, minimum=0)
    checks.integer(round=round, minimum=0)
    root = np.random.SeedSequence(seed, spawn_key=(DESIGNS.index(design), _bound_key(bound), stage.value, round))
    return tuple(int(child.generate_state(1)[0]) % SEED_MODULUS + 1 for child in root.spawn(n))


def study_seeds(
    seed: int,
    designs: Iterable[str],
    bounds: Iterable[float],
    *,
    explore: int,
    down: int = 2,
    refine: Sequence[int] = (),
    startable: Sequence[int] = (),
) -> dict[tuple[str, float, Stage, int], tuple[int, ...]]:
    """Every seed a study can draw, {(design, bound, stage, round): seeds}: `explore`
    searches up the bound and `down` from the higher bound per answer (none down at the
    highest bound), refine[r] searches in refinement round r and startable[r] in round r
    of the capped searches. A study's searches take
    their stage's first seeds, so distinct seeds here mean distinct seeds in any run of
    that plan with at most these many searches per stage."""
    bounds = sorted({float(u) for u in bounds})
    out = {}
    for d in designs:
        for i, u in enumerate(bounds):
            out[(d, u, Stage.EXPLORE, 0)] = stage_seeds(seed, d, u, Stage.EXPLORE, explore)
            if i < len(bounds) - 1:
                out[(d, u, Stage.DOWN, 0)] = stage_seeds(seed, d, u, Stage.DOWN, down)
            for r, n in enumerate(refine):
                out[(d, u, Stage.REFINE, r)] = stage_seeds(seed, d, u, Stage.REFINE, n, r)
            for r, n in enumerate(startable):
                out[(d, u, Stage.STARTABLE, r)] = stage_seeds(seed, d, u, Stage.STARTABLE, n, r)
    return out


@dataclass(frozen=True)
class SearchJob:
    """One independent BIPOP-CMA-ES search (`optimize.run_searches`): its problem, the
    start's label and unit-box vector z0 (d,) (clipped into the box, kept as a tuple), its
    evaluations, pycma seed, initial step size (unit-box units), BIPOP restart limit, and
    the label of the start it descends from (`origin`; its own label if None)."""

    problem: GaitProblem
    label: str
    z0: tuple[float, ...]
    budget: int
    seed: int
    sigma0: float = 0.2
    restarts: int = 9
    origin: str | None = None

    def __post_init__(self):
        z0 = np.clip(np.asarray(self.z0, dtype=float), 0.0, 1.0)
        if z0.shape != (self.problem.dimension,):
            raise ValueError(
                f"z0 of search {self.label!r} has shape {z0.shape}, the problem has {self.problem.dimension} variables"
            )
        object.__setattr__(self, "z0", tuple(float(v) for v in z0))
        checks.integer(budget=self.budget, minimum=1)
        checks.integer(seed=self.seed, minimum=1)
        checks.positive(sigma0=self.sigma0)
        checks.integer(restarts=self.restarts, minimum=0)


def stage_jobs(
    problem: GaitProblem,
    seed: int,
    stage: Stage,
    starts: Sequence[tuple[str, ArrayLike]],
    budget: int,
    *,
    round: int = 0,
    sigma0: float = 0.2,
    restarts: int = 9,
    origins: Sequence[str | None] | None = None,
) -> list[SearchJob]:
    """One stage's searches of `problem`: one from each (label, unit-box vector) of
    `starts`, `budget` evaluations each, seeded by `stage_seeds` (root `seed`) in order;
    origins[k] (None: its label) is the start search k descends from."""
    seeds = stage_seeds(seed, problem.design, problem.torque_limit_Nm, stage, len(starts), round)
    origins = [None] * len(starts) if origins is None else list(origins)
    return [
        SearchJob(problem, label, tuple(np.asarray(z, dtype=float)), budget, s, sigma0, restarts, o)
        for (label, z), s, o in zip(starts, seeds, origins)
    ]


#: Amplitude factors tried, largest first, to fit a stretched start inside the constraints.
START_AMPLITUDES = (1.0, 0.8, 0.64, 0.5, 0.4, 0.32, 0.25)


def start_points(problem: GaitProblem, periods: Sequence[float] = START_PERIODS) -> list[tuple[str, np.ndarray]]:
    """[(label, unit-box vector)]: the default gait, and that gait stretched in time to each
    period of `periods` [s], each (the default too) with its angles scaled by the largest
    factor of `START_AMPLITUDES` that makes it feasible (the least violating one if none
    does), clipped into the box: a faster swing needs a smaller one under the same bound.
    Choosing costs up to len(START_AMPLITUDES) evaluations per start, outside the budget."""
    g = Gait.default(problem.design, problem.family, problem.knots)
    out = []
    for label, time in [("default", 1.0)] + [(f"period {T:g} s", T / g.period) for T in periods]:
        best = None
        for a in START_AMPLITUDES:
            z = problem.encode(scaled_vector(problem.family, g.vector(), time=time, amplitude=a))
            mark = problem.assess(z)
            if best is None or mark.violation < best[0]:
                best = (mark.violation, z, a)
            if mark.feasible:
                break
        assert best is not None  # START_AMPLITUDES is not empty
        out.append((label if best[2] == 1.0 else f"{label}, x {best[2]:g}", best[1]))
    return out


def search_jobs(
    problem: GaitProblem,
    budget: int,
    seed: int,
    *,
    starts: Sequence[tuple[str, ArrayLike]] = (),
    periods: Sequence[float] = START_PERIODS,
    sigma0: float = 0.2,
    searches: int | None = None,
    restarts: int = 9,
) -> list[SearchJob]:
    """The `Stage.EXPLORE` searches of one answer: one from each `start_points` entry and
    each extra (label, z) of `starts`, sharing `budget` evaluations equally, seeded from
    the root `seed` (`stage_seeds`). `searches` keeps only that many of the start points
    (the extra starts are always kept); `restarts` is each search's BIPOP restart limit."""
    points: list[tuple[str, ArrayLike]] = list(start_points(problem, periods))
    if searches is not None:
        points = points[:searches]
    points += list(starts)
    share = max(budget // len(points), 1)
    return stage_jobs(problem, seed, Stage.EXPLORE, points, share, sigma0=sigma0, restarts=restarts)
