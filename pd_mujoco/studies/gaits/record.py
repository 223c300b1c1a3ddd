"""The gait study's summary record (`scripts/optimize_gait.py`'s summary.json): every
design at every torque bound (`pd_mujoco.studies.gaits.assembly` builds it from a
`pd_mujoco.design.study.Study`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..record import Record, Run, optional

__all__ = ["GaitStudy", "best_two"]


def best_two(level: dict) -> list[dict]:
    """The fastest independent search of a recorded (design, bound) answer that found a
    feasible gait, and the fastest one from a different start, as far as they exist (the
    pair `converged` compares, `pd_mujoco.design.optimize.best_two`).

    Derived here, the one place, from the recorded searches, because the saved summaries
    do not record the pair: "a different start" is a different `origin` (a search's start
    vector is not recorded, so two starts clipped onto the same box corner count as two)."""
    own = sorted(
        (x for x in level["searches"] if x.get("independent", True) and x["best_speed_m_per_s"] is not None),
        key=lambda x: -x["best_speed_m_per_s"],
    )
    return own[:1] + [x for x in own[1:] if x.get("origin") != own[0].get("origin")][:1]


@dataclass(frozen=True, kw_only=True)
class GaitStudy(Record, kind="gait_study", page=("gaits.md", "Gait design: which actuation design is fastest?")):
    """Every design's fastest gait at every torque bound (`assembly` module docstring).

    Fields: params (SI); settings (the study's: family, budget_per_answer, seed,
    objective, rules, bounds_Nm, motor, ...); designs ({design: {"levels": one answer per
    bound, "default_eq8": the default gait's figures}}); comparison (per bound: speeds
    [m/s] per design, converged, the ratio to the PDC's); at_equal_cost_of_transport;
    mujoco_disagreements (the answers whose MuJoCo re-run disagrees); mujoco_tolerance,
    saturation_tolerance, torque_slack [-] and mujoco_settled_cycles (the rules the check
    used); paper (the paper's figures, labelled); provenance (when recorded)."""

    params: dict
    settings: dict
    designs: dict
    comparison: list
    at_equal_cost_of_transport: list
    mujoco_disagreements: list
    mujoco_tolerance: float
    saturation_tolerance: float
    torque_slack: float
    mujoco_settled_cycles: int
    paper: dict
    provenance: dict | None = optional()

    @classmethod
    def page(cls, runs: list[Run], here: Path) -> list[str]:
        from .page import gaits_page  # the page module reads this one's records

        return gaits_page(runs, here)
