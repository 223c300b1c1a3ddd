"""The design comparison behind `scripts/optimize_gait.py`: optimise every design at every
torque bound, check each optimum in MuJoCo, and write the result folder.

`run_study` returns a `Study`; `write_study` writes into a folder:
- `summary.json`: per design and bound the optimum (`best`), its MuJoCo re-run
  (`mujoco_check`), the default Eq. 8 gait as reference; `comparison` (speed per design
  and its ratio to the PDC's, per bound); `at_equal_cost_of_transport` (per cost level, each
  design's fastest gait among the optima and front points that cost no more); `paper` (the paper's reported figures, labelled
  as such, for comparison only);
- `gait_<design>_<bound>Nm.json`: each optimum, runnable with `run_cycle.py --profile`;
- `front.csv` / `front.png`: best speed against the torque bound, and speed against cost
  of transport (with the NSGA-II fronts when asked), the default gaits marked;
- `gaits.png`: theta(t), motor torque and x(t) of each design's optimum at one bound,
  from its MuJoCo re-run.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .gait import Gait
from .gait_eval import GaitResult, evaluate
from .metrics import PAPER_SECTION_V, paper_improvements
from .optimize import (MUJOCO_CHECK_TOLERANCE, GaitProblem, MujocoCheck, maximize_speed, mujoco_check,
                       speed_cot_front)
from .params import Params

__all__ = ["Study", "Level", "run_study", "write_study", "gait_file_name"]

_COLOURS = {"pdc": "tab:blue", "viscoelastic": "tab:red", "series": "tab:green"}


def gait_file_name(design: str, bound: float) -> str:
    """File name of the optimum of `design` at torque bound `bound` [N m]."""
    return f"gait_{design}_{bound:.4g}Nm.json"


@dataclass
class Level:
    """One design at one torque bound: the optimum (or None), its MuJoCo check, the
    number of evaluations, and the Pareto front (speed, cost of transport) if asked."""

    design: str
    max_torque_Nm: float
    family: str
    evaluations: int
    gait: Gait | None
    result: GaitResult | None
    check: MujocoCheck | None
    front: list = field(default_factory=list)


@dataclass
class Study:
    """Every design's levels, the default Eq. 8 gait of each design with its result, and
    the settings."""

    params: Params
    levels: dict
    defaults: dict
    settings: dict


def run_study(params: Params, designs, family: str, bounds, *, budget: int, seed: int, workers: int,
              restarts: int = 1, front: bool = False, knots: int = 8, max_motor_speed: float | None = None,
              progress=None) -> Study:
    """Optimise each design at each bound (`maximize_speed`, and `speed_cot_front` with
    `front`), then re-run each optimum in MuJoCo. The bounds go in increasing order, and
    each search also starts from the design's optima at the lower bounds (continuation), so
    a design's best speed never falls as its bound rises.

    Args:
        params: the robot (SI).
        designs: names from `DESIGNS`.
        family: "eq8" or "spline".
        bounds: torque bounds [N m] (run in increasing order, duplicates dropped).
        budget, seed, workers, restarts: per optimisation (see `maximize_speed`).
        front: also compute the NSGA-II front at each bound (same budget).
        knots: spline knots.
        max_motor_speed: series motor-speed bound [rad/s], or None.
        progress: a callable(label, total) returning a callable(done), or None.
    """
    bounds = sorted({float(u) for u in bounds})
    designs = tuple(designs)
    problems = {(d, u): GaitProblem(params, d, family, float(u), knots=knots,
                                    max_motor_speed=max_motor_speed if d == "series" else None)
                for d in designs for u in bounds}  # validates every bound before any work
    levels = {d: [] for d in designs}
    for (d, u), problem in problems.items():  # by design, then by increasing bound
        tick = progress(f"{d} {u:g} N m", budget) if progress else None
        # continuation along the bound: a lower bound's optimum is feasible here too
        below = [problem.encode(lv.gait.vector()) for lv in levels[d] if lv.gait is not None]
        rep = maximize_speed(problem, budget=budget, seed=seed, workers=workers, restarts=restarts,
                             starts=below, on_progress=tick)
        fr = []
        if front:
            tick = progress(f"{d} {u:g} N m front", budget) if progress else None
            fr = speed_cot_front(problem, budget=budget, seed=seed, workers=workers, on_progress=tick)
        check = mujoco_check(rep.gait, rep.result, params) if rep.gait is not None else None
        levels[d].append(Level(d, float(u), family, rep.evaluations, rep.gait, rep.result, check, fr))
    defaults = {}
    for d in designs:
        g = Gait.default(d)
        defaults[d] = (g, evaluate(g, params))
    settings = {"family": family, "budget": budget, "seed": seed, "workers": workers, "restarts": restarts,
                "front": front,
                "knots": knots, "max_motor_speed_rad_per_s": max_motor_speed, "bounds_Nm": [float(u) for u in bounds]}
    return Study(params, levels, defaults, settings)


def _finite(v):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


def _best(level: Level) -> dict | None:
    if level.result is None:
        return None
    r = level.result
    return {"speed_m_per_s": r.speed_m_per_s, "distance_per_cycle_m": r.distance_per_cycle_m,
            "period_s": r.period_s, "peak_torque_Nm": r.peak_torque_Nm,
            "energy_per_cycle_J": r.energy_per_cycle_J, "positive_work_J": r.positive_work_J,
            "cost_of_transport": _finite(r.cost_of_transport), "min_normal_force_N": r.min_normal_force_N,
            "max_abs_theta_rad": r.max_abs_theta_rad, "peak_motor_speed_rad_per_s": r.peak_motor_speed_rad_per_s,
            "backward_slide_m": r.backward_slide_m, "stick_fraction": r.stick_fraction,
            "gait_file": gait_file_name(level.design, level.max_torque_Nm), "parameters": level.gait.parameters}


def summary(study: Study) -> dict:
    """The summary.json object (module docstring)."""
    designs = {}
    for d, levels in study.levels.items():
        g, r = study.defaults[d]
        designs[d] = {
            "levels": [{"max_torque_Nm": lv.max_torque_Nm, "family": lv.family, "evaluations": lv.evaluations,
                        "best": _best(lv), "mujoco_check": lv.check.as_dict() if lv.check else None,
                        "front": [{"speed_m_per_s": fr.speed_m_per_s, "cost_of_transport": _finite(fr.cost_of_transport),
                                   "peak_torque_Nm": fr.peak_torque_Nm} for _, fr in lv.front]}
                       for lv in levels],
            "default_eq8": {"parameters": g.parameters, **r.as_dict()},
        }
    comparison = []
    bounds = study.settings["bounds_Nm"]
    for i, u in enumerate(bounds):
        speeds = {d: (lv[i].result.speed_m_per_s if lv[i].result else None) for d, lv in study.levels.items()}
        pdc = speeds.get("pdc")
        ratios = {d: (s / pdc if (s is not None and pdc) else None) for d, s in speeds.items()}
        comparison.append({"max_torque_Nm": u, "speed_m_per_s": speeds, "speed_ratio_vs_pdc": ratios})
    claims = paper_improvements()
    disagreements = [f"{d} at {lv.max_torque_Nm:g} N m" for d, levels in study.levels.items() for lv in levels
                     if lv.check is not None and not lv.check.agrees]
    return {
        "params": study.params.as_dict(),
        "settings": study.settings,
        "designs": designs,
        "comparison": comparison,
        "at_equal_cost_of_transport": _at_equal_cost(study),
        "mujoco_disagreements": disagreements,
        "mujoco_tolerance": MUJOCO_CHECK_TOLERANCE,
        "paper": {"note": "the paper's reported Section V figures and the ratios they imply (viscoelastic vs PDC, "
                          "heuristic profiles), not ours", **PAPER_SECTION_V,
                  "progression_gain": claims["progression"], "energy_gain": claims["energy"]},
    }


def _front_rows(study: Study):
    for d, levels in study.levels.items():
        g, r = study.defaults[d]
        yield {"design": d, "kind": "default_eq8", "max_torque_Nm": "", **_row(r)}
        for lv in levels:
            if lv.result is not None:
                yield {"design": d, "kind": "best", "max_torque_Nm": lv.max_torque_Nm, **_row(lv.result)}
            for _, fr in lv.front:
                yield {"design": d, "kind": "front", "max_torque_Nm": lv.max_torque_Nm, **_row(fr)}


def _row(r: GaitResult) -> dict:
    return {"speed_m_per_s": r.speed_m_per_s, "cost_of_transport": _finite(r.cost_of_transport),
            "peak_torque_Nm": r.peak_torque_Nm, "distance_per_cycle_m": r.distance_per_cycle_m,
            "period_s": r.period_s, "energy_per_cycle_J": r.energy_per_cycle_J,
            "min_normal_force_N": r.min_normal_force_N}


def _envelope(levels) -> list[tuple[float, float]]:
    """The non-dominated (cost of transport, speed) pairs of every optimum and front point of
    a design, all bounds together, cheapest first."""
    pts = sorted((r.cost_of_transport, r.speed_m_per_s) for lv in levels
                 for r in [lv.result] + [fr for _, fr in lv.front]
                 if r is not None and math.isfinite(r.cost_of_transport) and r.speed_m_per_s > 0)
    out = []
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
            ok = [v for cot, v in _envelope(levels) if cot <= level]
            speeds[d] = max(ok) if ok else None
        rows.append({"cost_of_transport": level, "speed_m_per_s": speeds})
    return rows


def _plot_front(study: Study, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for d, levels in study.levels.items():
        c = _COLOURS[d]
        pts = [(lv.max_torque_Nm, lv.result.speed_m_per_s) for lv in levels if lv.result is not None]
        if pts:
            u, v = zip(*pts)
            a.plot(u, 100 * np.array(v), "o-", color=c, label=f"{d}: optimum")
            cots = [(lv.result.cost_of_transport, lv.result.speed_m_per_s) for lv in levels
                    if lv.result is not None and math.isfinite(lv.result.cost_of_transport)]
            if cots:
                x, y = zip(*cots)
                b.plot(x, 100 * np.array(y), "o", color=c, ms=7, label=f"{d}: optimum per bound")
        env = _envelope(levels)
        if env:
            x, y = zip(*env)
            b.plot(x, 100 * np.array(y), ".-", color=c, alpha=0.6, lw=0.8,
                   label=f"{d}: fastest at each cost (all bounds)")
        _, r = study.defaults[d]
        a.plot([r.peak_torque_Nm], [100 * r.speed_m_per_s], "x", color=c, ms=10, mew=2,
               label=f"{d}: default Eq. 8 profile")
        if math.isfinite(r.cost_of_transport):
            b.plot([r.cost_of_transport], [100 * r.speed_m_per_s], "x", color=c, ms=10, mew=2)
    a.set_xlabel("peak motor torque bound [N m]  (x: the default profile's peak torque)")
    a.set_ylabel("mean speed [cm/s]")
    a.set_title(f"best speed under a torque bound ({study.settings['family']} gaits)")
    b.set_xlabel("cost of transport E / ((M + m) g d) [-]")
    b.set_ylabel("mean speed [cm/s]")
    b.set_xscale("log")
    b.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # the log axis' minor labels overlap
    b.set_title("speed against cost of transport")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_gaits(study: Study, path: Path, bound_index: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    u = study.settings["bounds_Nm"][bound_index]
    for d, levels in study.levels.items():
        lv = levels[bound_index]
        if lv.check is None:
            continue
        tr, torque = lv.check.trajectory, lv.check.torque
        keep = tr.t <= tr.t[0] + 2 * lv.gait.period
        c = _COLOURS[d]
        ax[0].plot(tr.t[keep], tr.theta[keep], color=c, label=d)
        if d == "series":
            ax[0].plot(tr.t[keep], tr.theta_m[keep], "--", color=c, lw=0.8, label="series: motor angle")
        ax[1].plot(tr.t[keep], torque[keep], color=c, label=d)
        ax[2].plot(tr.t[keep], 100 * (tr.x[keep] - tr.x[0]), color=c, label=d)
    for a, lab in zip(ax, ("theta [rad]", "motor torque [N m]", "x [cm]")):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    ax[1].axhline(u, color="k", lw=0.7, ls=":")
    ax[1].axhline(-u, color="k", lw=0.7, ls=":")
    ax[-1].set_xlabel("t [s]")
    ax[0].set_title(f"each design's fastest gait at |torque| <= {u:g} N m: two cycles re-run in MuJoCo")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_study(study: Study, folder: Path) -> None:
    """Write the study's files into an existing, empty `folder` (module docstring)."""
    folder = Path(folder)
    (folder / "summary.json").write_text(json.dumps(summary(study), indent=2, allow_nan=False) + "\n")
    for levels in study.levels.values():
        for lv in levels:
            if lv.gait is not None:
                lv.gait.save(folder / gait_file_name(lv.design, lv.max_torque_Nm))
    rows = list(_front_rows(study))
    with open(folder / "front.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _plot_front(study, folder / "front.png")
    _plot_gaits(study, folder / "gaits.png", bound_index=len(study.settings["bounds_Nm"]) - 1)
