"""The gait library: the five-bound study's optima, shipped with the package (`gaits/`).

Each file is a gait file of `optimize_gait.py` (`Gait.save`): the gait, its claimed figures
(`claims`: the settled start state, speeds, cycles to 99 %, the motor), its start-up cycles
("startup") and its provenance (the command, commit and study settings that found it). The
optimiser warm-starts from it (`library_starts`): a study at a bound the library holds
starts one search from that optimum as it is, and from the neighbouring bounds' optima
scaled in time by sqrt(lo / u) (as the study's own continuation), so that a short run
polishes the study's answer instead of searching for its family again. A library made under
other rules is still a start near its family: each start is slowed or shrunk until it is
feasible (`FIT_SCALINGS`).

`optimize_gait.py library --out gaits RUN...` (`pd_mujoco.studies.gaits.library`) writes it
from saved study folders, the faster of the runs (seeds) for each design, bound and
objective; the files name them: gait_<design>_<bound>Nm_<objective>.json.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..assets import gaits_dir
from ..targets.curves import scaled_vector
from ..targets.gait import Gait

__all__ = ["LibraryGait", "library", "library_starts", "library_file_name", "FIT_SCALINGS"]


@dataclass(frozen=True)
class LibraryGait:
    """One shipped optimum: its gait, bound [N m], objective, start-up cycles, claimed
    settled speed [m/s] and the file it came from."""

    gait: Gait
    torque_limit_Nm: float
    objective: str
    startup: tuple
    speed_m_per_s: float
    path: Path


def library_file_name(design: str, bound: float, objective: str) -> str:
    """gait_<design>_<bound>Nm_<objective>.json."""
    return f"gait_{design}_{bound:.4g}Nm_{objective}.json"


def library(folder: Path | None = None) -> list[LibraryGait]:
    """Every gait of the library folder (`gaits_dir()` if None), sorted by design, objective
    and bound; a malformed file raises ValueError naming it."""
    out = []
    for path in sorted(Path(gaits_dir() if folder is None else folder).glob("gait_*.json")):
        gait = Gait.load(path)
        d = json.loads(path.read_text())
        claimed = Gait.claims_of(d) or {}
        study = (d.get("provenance") or {}).get("study") or {}
        try:
            bound = float(claimed["torque_limit_Nm"])
            speed = float(claimed["settled"]["speed_m_per_s"])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"library gait {str(path)!r} has no claimed torque_limit_Nm and settled speed") from None
        objective = "robust" if study.get("robust") else str(study.get("objective", "settled"))
        out.append(LibraryGait(gait, bound, objective, gait.startup_of(d), speed, path))
    out.sort(key=lambda e: (e.gait.design, e.objective, e.torque_limit_Nm))
    return out


#: Scalings tried, in order, to fit a library gait inside the problem's rules: (time,
#: amplitude) factors, the gait itself first; slower or smaller swings need less torque.
FIT_SCALINGS = ((1.0, 1.0), (1.05, 1.0), (1.0, 0.95), (1.1, 1.0), (1.0, 0.9), (1.1, 0.9), (1.2, 0.8))


def fit_scaled(problem, x: np.ndarray, scalings=FIT_SCALINGS) -> tuple[np.ndarray, tuple[float, float], Any]:
    """(unit-box vector, (time, amplitude), its `Assessment`) of the first of `scalings`
    ((time, amplitude) factors, `curves.scaled_vector`) of the gait vector x that the
    problem (a `GaitProblem`) finds feasible, or of the least violating one if none is."""
    best = None
    for time, amplitude in scalings:
        z = problem.encode(scaled_vector(problem.family, x, time=time, amplitude=amplitude))
        mark = problem.assess(z)
        if best is None or mark.violation < best[2].violation:
            best = (z, (time, amplitude), mark)
        if mark.feasible:
            break
    assert best is not None, "no scalings"
    return best


def _fitted(problem, x: np.ndarray) -> tuple[np.ndarray, str]:
    """`fit_scaled` by `FIT_SCALINGS`: the unit-box vector and a label for the scaling."""
    z, (time, amplitude), _ = fit_scaled(problem, x)
    return z, "" if (time, amplitude) == (1.0, 1.0) else f", fitted time x {time:g} amplitude x {amplitude:g}"


def library_starts(problem, entries: list[LibraryGait] | None = None) -> list[tuple[str, np.ndarray]]:
    """[(label, unit-box vector)] warm starts for `problem` (a `GaitProblem`) from the library:
    for each objective, the shipped optimum of the problem's design and family at its bound,
    and those at the nearest bounds below and above scaled in time by sqrt(bound / u); each
    fitted inside the problem's rules by the first feasible of `FIT_SCALINGS` (a library
    made under other rules, or another motor, is still a start near its family)."""
    entries = library() if entries is None else entries
    u = problem.torque_limit_Nm
    out = []
    for objective in sorted({e.objective for e in entries}):
        own = [
            e
            for e in entries
            if e.gait.design == problem.design and e.gait.family == problem.family and e.objective == objective
        ]
        picked = [(e, 1.0) for e in own if math.isclose(e.torque_limit_Nm, u, rel_tol=1e-9)]
        for side in (
            [e for e in own if e.torque_limit_Nm < u * (1 - 1e-9)][-1:],
            [e for e in own if e.torque_limit_Nm > u * (1 + 1e-9)][:1],
        ):
            picked += [(e, math.sqrt(e.torque_limit_Nm / u)) for e in side]
        for e, scale in picked:
            z, fit = _fitted(problem, scaled_vector(problem.family, e.gait.vector(), time=scale))
            moved = "" if scale == 1.0 else f", time x {scale:.3g}"
            out.append((f"library {objective} {e.torque_limit_Nm:g} N m{moved}{fit}", z))
    return out
