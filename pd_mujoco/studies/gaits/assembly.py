"""A gait study's summary record assembled from its `pd_mujoco.design.study.Study`.

Per design and bound the answer (`best`: settled, robust and from-rest speeds, the
verdict, the cycle map's spectral radius and observed contraction, cycles to 99 %, the
stall torque the motor's line needs, the active limits, the parameters at a box limit or at
zero, every robustness member's figures and verdict (`robustness`), the start-up and the
first cycles with and without it (`startup`)), every search's best with the spread and the
`converged` flag, its MuJoCo re-run from rest after the start-up (`mujoco_check`; at every
member too with `check_members`: `mujoco_members`), the fastest gait met under the relaxed
rules where it is faster (`relaxed`), and the default Eq. 8 gait as reference;
`comparison` (speed per design and its ratio to the PDC's, per bound);
`at_equal_cost_of_transport`; `paper` (the paper's reported figures, labelled as such, for
comparison only).
"""

from __future__ import annotations

import math

from ...analysis.metrics import PAPER_SECTION_V, paper_improvements
from ...design.constraints import CONSTRAINT_NAMES
from ...design.gait_check import member_figures
from ...design.optimize import OptimumReport
from ...design.problem import (
    MUJOCO_CHECK_CYCLES,
    MUJOCO_CHECK_TOLERANCE,
    SATURATION_TOLERANCE,
    TORQUE_SLACK,
    member_label,
    member_params,
)
from ...design.study import Level, Study
from ...targets.curves import peak_acceleration
from .record import GaitStudy

__all__ = ["study_record", "binding", "gait_file_name", "finite", "envelope", "BINDING", "EQUAL_COST_LEVELS"]


#: A constraint whose value g is above this counts as binding (within 1 % of its limit).
BINDING = -0.01


def gait_file_name(design: str, bound: float, relaxed: bool = False) -> str:
    """File name of the optimum of `design` at torque bound `bound` [N m]."""
    return f"gait_{design}_{bound:.4g}Nm{'_relaxed' if relaxed else ''}.json"


def finite(v):
    """`v` if it is a finite number, else None (JSON has no NaN or Infinity)."""
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


def binding(level: Level) -> list[str]:
    """The constraints at (or within 1 % of; settling 10 %) their limits at the optimum,
    and the parameters at a box limit."""
    a = level.report.best
    assert a is not None and level.gait is not None  # a level with an answer
    out = a.active(-BINDING)
    return out + [f"box: {b}" for b in level.problem.at_box_limit(level.problem.encode(level.gait.vector()))]


def _best(level: Level) -> dict | None:
    if level.result is None:
        return None
    r, a = level.result, level.report.best
    assert a is not None and level.gait is not None  # a result comes with its assessment and gait
    accel = float(peak_acceleration(level.gait.table))
    params = level.problem.params
    members = {"nominal": member_figures(level.problem, r, accel, params)}
    for member in level.problem.robust_set:
        label = member_label(member)
        if label in level.members:
            members[label] = member_figures(level.problem, level.members[label], accel, member_params(params, member))
    return {
        "objective_speed_m_per_s": a.speed,
        "speed_m_per_s": r.speed_m_per_s,
        "robust_speed_m_per_s": min(m["speed_m_per_s"] for m in members.values()),
        "from_rest_speed_m_per_s": r.from_rest_speed_m_per_s,
        "from_rest_cycles": r.from_rest_cycles,
        "startup_loss_m": r.startup_loss_m,
        "verdict": a.verdict,
        "spectral_radius": finite(r.dominant_multiplier),
        "observed_contraction": finite(r.observed_contraction),
        "stability": finite(r.stability),
        "velocity_multiplier": r.velocity_multiplier,
        "cycles_to_99": r.cycles_to_99,
        "approach_cycles_run": r.cycles,
        "distance_per_cycle_m": r.distance_per_cycle_m,
        "period_s": r.period_s,
        "peak_torque_Nm": r.peak_torque_Nm,
        "from_rest_peak_torque_Nm": r.from_rest_peak_torque_Nm,
        "stall_torque_needed_Nm": r.from_rest_stall_torque_Nm,
        "peak_torque_rate_Nm_per_s": r.from_rest_peak_torque_rate_Nm_per_s,
        "peak_motor_speed_rad_per_s": r.from_rest_peak_motor_speed_rad_per_s,
        "peak_motor_accel_rad_per_s2": accel,
        "energy_per_cycle_J": r.energy_per_cycle_J,
        "positive_work_J": r.positive_work_J,
        "cost_of_transport": finite(r.cost_of_transport),
        "min_normal_force_N": r.from_rest_min_normal_force_N,
        "max_abs_theta_rad": r.from_rest_max_abs_theta_rad,
        "backward_slide_m": r.backward_slide_m,
        "stick_fraction": r.stick_fraction,
        "per_cycle_distance_m": list(r.cycle_distances_m),
        "settled_start_state": list(r.start_state),
        "at_box_limit": level.problem.at_box_limit(level.problem.encode(level.gait.vector())),
        "at_zero": level.problem.at_zero(level.problem.encode(level.gait.vector())),
        "active_limits": a.active(-BINDING),
        "binding": binding(level),
        "constraints": dict(zip(CONSTRAINT_NAMES, a.constraints)),
        "robustness": members,
        "startup": {**level.startup_figures, "cycles": level.startup.to_dict()},
        "mujoco_members": {k: c.as_dict() for k, c in level.member_checks.items()},
        "gait_file": gait_file_name(level.design, level.torque_limit_Nm),
        "parameters": level.gait.parameters,
    }


def _searches(rep: OptimumReport) -> list[dict]:
    return [
        {
            "start": s.label,
            "origin": s.origin,
            "seed": s.seed,
            "evaluations": s.evaluations,
            "independent": s.independent,
            "best_speed_m_per_s": finite(s.speed),
            "relaxed_best_speed_m_per_s": finite(s.relaxed_speed),
        }
        for s in rep.searches
    ]


def study_record(study: Study, provenance: dict | None = None) -> GaitStudy:
    """The study's summary record (`GaitStudy`); `provenance`
    (`pd_mujoco.provenance.provenance`) is recorded when given."""
    designs = {}
    for d, levels in study.levels.items():
        g, r = study.defaults[d]
        rows = []
        for lv in levels:
            rep = lv.report
            relaxed = None
            if rep.relaxed_gait is not None and rep.relaxed_speed > (lv.result.speed_m_per_s if lv.result else 0):
                relaxed = {
                    "speed_m_per_s": rep.relaxed_speed,
                    "parameters": rep.relaxed_gait.parameters,
                    "gait_file": gait_file_name(d, lv.torque_limit_Nm, relaxed=True),
                    "note": "the fastest gait the searches met under the relaxed rules (constraints on the "
                    "settled cycle only, settled within the evaluator's cap); it fails the margins",
                }
            rows.append(
                {
                    "torque_limit_Nm": lv.torque_limit_Nm,
                    "family": lv.problem.family,
                    "objective": lv.problem.objective,
                    "evaluations": rep.evaluations,
                    "converged": rep.converged,
                    "refine_rounds": lv.refine_rounds,
                    "start_velocity_cap_m_per_s": lv.problem.max_start_velocity_m_per_s,
                    "uncapped_speed_m_per_s": lv.uncapped_speed,
                    "spread": finite(rep.spread),
                    "searches": _searches(rep),
                    "best": _best(lv),
                    "relaxed": relaxed,
                    "mujoco_check": lv.check.as_dict() if lv.check else None,
                    "front": [
                        {
                            "speed_m_per_s": fr.speed_m_per_s,
                            "cost_of_transport": finite(fr.cost_of_transport),
                            "peak_torque_Nm": fr.peak_torque_Nm,
                        }
                        for _, fr in lv.front
                    ],
                }
            )
        designs[d] = {"levels": rows, "default_eq8": {"parameters": g.parameters, **r.as_dict()}}
    comparison = []
    bounds = study.settings["bounds_Nm"]
    for i, u in enumerate(bounds):
        speeds = {d: (lv[i].speed if lv[i].result else None) for d, lv in study.levels.items()}
        settled = {d: (lv[i].result.speed_m_per_s if lv[i].result else None) for d, lv in study.levels.items()}
        rest = {d: (lv[i].result.from_rest_speed_m_per_s if lv[i].result else None) for d, lv in study.levels.items()}
        conv = {d: lv[i].report.converged for d, lv in study.levels.items()}
        pdc = speeds.get("pdc")
        ratios = {d: (s / pdc if (s is not None and pdc) else None) for d, s in speeds.items()}
        comparison.append(
            {
                "torque_limit_Nm": u,
                "speed_m_per_s": speeds,
                "settled_speed_m_per_s": settled,
                "from_rest_speed_m_per_s": rest,
                "converged": conv,
                "speed_ratio_vs_pdc": ratios,
            }
        )
    claims_ = paper_improvements()
    disagreements = [
        f"{d} at {lv.torque_limit_Nm:g} N m"
        for d, levels in study.levels.items()
        for lv in levels
        if lv.check is not None and not lv.check.agrees
    ]
    return GaitStudy(
        params=study.params.as_dict(),
        settings=study.settings,
        designs=designs,
        comparison=comparison,
        at_equal_cost_of_transport=_at_equal_cost(study),
        mujoco_disagreements=disagreements,
        mujoco_tolerance=MUJOCO_CHECK_TOLERANCE,
        saturation_tolerance=SATURATION_TOLERANCE,
        torque_slack=TORQUE_SLACK,
        mujoco_settled_cycles=MUJOCO_CHECK_CYCLES,
        paper={
            "note": "the paper's reported Section V figures and the ratios they imply (viscoelastic vs PDC, "
            "heuristic profiles), not ours",
            **PAPER_SECTION_V,
            "progression_gain": claims_["progression"],
            "energy_gain": claims_["energy"],
        },
        provenance=provenance,
    )


def envelope(levels) -> list[tuple[float, float]]:
    """The non-dominated (cost of transport, speed) pairs of every optimum and front point of
    a design, all bounds together, cheapest first."""
    pts = sorted(
        (r.cost_of_transport, r.speed_m_per_s)
        for lv in levels
        for r in [lv.result] + [fr for _, fr in lv.front]
        if r is not None and math.isfinite(r.cost_of_transport) and r.speed_m_per_s > 0
    )
    out: list[tuple[float, float]] = []
    for cot, v in pts:
        if not out or v > out[-1][1]:
            out.append((cot, v))
    return out


#: Costs of transport at which the designs' best speeds are compared [-].
EQUAL_COST_LEVELS = (0.6, 0.8, 1.0, 1.5, 2.0, 3.0)


def _at_equal_cost(study: Study) -> list[dict]:
    """Per cost-of-transport level, each design's fastest evaluated gait that costs no more."""
    rows = []
    for level in EQUAL_COST_LEVELS:
        speeds = {}
        for d, levels in study.levels.items():
            ok = [v for cot, v in envelope(levels) if cot <= level]
            speeds[d] = max(ok) if ok else None
        rows.append({"cost_of_transport": level, "speed_m_per_s": speeds})
    return rows
