"""Which joint to build (`scripts/codesign.py`): the joint map, the co-designed joints at
each bound, the resonance rule across bounds and pendulums, their MuJoCo replays; the
study's record (summary.json) and its results page (codesign.md).

`run_codesign` runs it on a `design.joint_map.JointMapSpec`'s computed store and writes,
into the result folder: summary.json, one gait file per
co-designed optimum (gait_<design>_<bound>Nm_codesigned[_mxF | _lxF].json, its joint
under "joint"), map.png (the speed maps, the paper's joint and the optimum marked) and
front.png (speed against cost of transport: co-designed joints, the paper's joint)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..design.codesign import CodesignStart, codesign, fit_start, joint_problem, resonance_rule
from ..design.joint_map import CELL_RESTARTS, CELL_SIGMA, CELL_TOLERANCE, JointMapSpec, open_map
from ..design.library import library
from ..design.mujoco_check import check_setup, mujoco_check
from ..design.optimize import run_searches, speed_cot_front
from ..design.problem import TORQUE_SLACK, ProblemSpec
from ..design.startup import design_startup, startup_figures
from ..io import atomic_path
from ..params import Params
from .pages import cms, figure, num, provenance_block, table
from .record import Record, Run, optional

__all__ = ["CodesignStudy", "run_codesign", "map_summary", "MUJOCO_TOLERANCE"]


#: The MuJoCo replay's bound on the distance per settled cycle against the evaluator's [-];
#: the start-ups' search budget (evaluations; the gait study's: 5,000).
MUJOCO_TOLERANCE = 0.01
STARTUP_BUDGET = 600


def _library_vector(design: str, bound: float, objective: str = "robust") -> np.ndarray | None:
    """The shipped optimum of `design` nearest `bound` (objective's), scaled in time by
    sqrt(its bound / bound) (`library.library_starts`' continuation); None if none."""
    own = [e for e in library() if e.gait.design == design and e.objective == objective]
    if not own:
        return None
    e = min(own, key=lambda e: abs(math.log(e.torque_limit_Nm / bound)))
    from ..targets.curves import scaled_vector

    return scaled_vector(e.gait.family, e.gait.vector(), time=math.sqrt(e.torque_limit_Nm / bound))


def map_summary(ds, spec: JointMapSpec) -> dict:
    """The map's figures for the record: axes, per design the speed, converged, cost of
    transport and period grids (k rows, c columns), the shares of cells done, feasible and
    converged, the best cell and the paper's (centre) cell."""
    out: dict[str, Any] = {"k": spec.k_values, "c": spec.c_values, "torque_limit_Nm": spec.torque_limit_Nm}
    for d in spec.designs:
        sel = ds.sel(design=d)
        speed, done, conv = sel["speed"].values, sel["done"].values, sel["converged"].values
        feasible = done & np.isfinite(speed)
        both_none = done & ~np.isfinite(sel["speed_a"].values) & ~np.isfinite(sel["speed_b"].values)
        best = (
            np.unravel_index(np.nanargmax(np.where(feasible, speed, np.nan)), speed.shape) if feasible.any() else None
        )
        c0 = spec.centre
        out[d] = {
            "speed_m_per_s": speed,
            "converged": conv,
            "cost_of_transport": sel["cost_of_transport"].values,
            "period_s": sel["period_s"].values,
            "cells": int(speed.size),
            "done": int(done.sum()),
            "feasible": int(feasible.sum()),
            "converged_cells": int(conv.sum()),
            "no_gait_either_search": int(both_none.sum()),
            "best": None
            if best is None
            else {
                "i": int(best[0]),
                "j": int(best[1]),
                "k": float(spec.k_values[best[0]]),
                "c": float(spec.c_values[best[1]]),
                "speed_m_per_s": float(speed[best]),
                "converged": bool(conv[best]),
                "gait": sel["gait"].values[best].tolist(),
            },
            "paper_cell": {
                "k": float(spec.k_values[c0]),
                "c": float(spec.c_values[c0]),
                "speed_m_per_s": speed[c0, c0],
            },
        }
    return out


def _startup_speed(gait, result, params: Params, bound: float, motor) -> tuple[Any, float]:
    su = design_startup(gait, result, params, bound, motor, budget=STARTUP_BUDGET)
    return su, float(startup_figures(gait, result, params, bound, motor, su)["with"]["speed_first_cycles_m_per_s"])


def _answer(
    spec: ProblemSpec,
    design: str,
    bound: float,
    best_cell: dict | None,
    map_bound: float,
    *,
    budget: int,
    seed: int,
    client: Any,
    check: bool,
    out: Path,
    tag: str,
) -> dict:
    """One co-designed answer (`design.codesign.codesign`), its rule row, its from-rest speed
    beside the paper's joint's, and its MuJoCo replay; writes its gait file."""
    problem = joint_problem(spec, design, bound)
    p, paper = spec.params, spec.params.replace(rho=1.8, nu=0.6)
    starts = []
    lib = _library_vector(design, bound)
    if lib is not None:
        starts.append(CodesignStart("paper joint, library optimum", tuple(lib), paper.k, paper.c))
    if best_cell is not None:
        from ..targets.curves import scaled_vector

        ref = Params.paper()
        x = scaled_vector("eq8", np.array(best_cell["gait"]), time=math.sqrt(map_bound / bound))
        k = best_cell["k"] * (p.m * p.l) / (ref.m * ref.l)  # the cell's rho at this pendulum
        c = best_cell["c"] * (p.m * p.l**2 * p.omega_n) / (ref.m * ref.l**2 * ref.omega_n)  # its nu
        starts.append(CodesignStart("joint map's best cell", tuple(x), k, c))
        if lib is not None:  # the paper joint's optimum there too, sped up as the joint allows
            starts.append(CodesignStart("joint map's best cell, library optimum", tuple(lib), k, c))
    pdc = _library_vector("pdc", bound) if design == "viscoelastic" else None
    if pdc is not None:
        starts.append(CodesignStart("PDC corner (k = c = 0), library optimum", tuple(pdc), 0.0, 0.0))
    cd = codesign(problem, starts, budget=budget, seed=seed, client=client)
    row: dict[str, Any] = {"design": design, "torque_limit_Nm": bound, "m": p.m, "l": p.l, "tag": tag}
    base = problem.at_joint(paper.k, paper.c)
    first = [base.assess(np.asarray(s.z0)[:-2]).speed for s in cd.report.searches if s.label.startswith("paper joint")]
    row.update(
        paper_joint_start_speed_m_per_s=first[0] if first else None,
        searches=[
            {"start": s.label, "speed_m_per_s": s.speed, "evaluations": s.evaluations} for s in cd.report.searches
        ],
        converged=cd.report.converged,
    )
    if cd.z is None or cd.result is None:
        return {**row, "speed_m_per_s": None}
    k, c = cd.joint
    gait, r = cd.problem.gait(cd.z), cd.result
    row.update(k=k, c=c, speed_m_per_s=cd.speed, nominal_speed_m_per_s=r.speed_m_per_s, period_s=gait.period)
    su, rest = _startup_speed(gait, r, cd.params, bound, spec.motor)
    row.update(
        rule=resonance_rule(p, k, c, gait.period), cost_of_transport=r.cost_of_transport, from_rest_speed_m_per_s=rest
    )
    if lib is not None and tag == "":
        lz = base.encode(lib)
        if (la := base.assess(lz)).result is not None:
            row["paper_joint_from_rest_speed_m_per_s"] = _startup_speed(
                base.gait(lz), la.result, paper, bound, spec.motor
            )[1]
    if check:
        mc = mujoco_check(gait, r, check_setup(gait, cd.params, bound, spec.motor), su.cycles)
        row["mujoco"] = {
            "rel_err_distance": mc.rel_err_distance,
            "peak_torque_over_bound": mc.saturated.peak_torque_Nm / bound,
            "agrees": abs(mc.rel_err_distance) <= MUJOCO_TOLERANCE
            and mc.saturated.peak_torque_Nm <= TORQUE_SLACK * bound,
        }
    name = f"gait_{design}_{bound:.4g}Nm_codesigned{tag}.json"
    with atomic_path(out / name) as tmp:
        gait.save(
            tmp, startup=su.to_dict(), joint={"k": k, "c": c, "torque_limit_Nm": bound, "params": cd.params.as_dict()}
        )
    row["gait_file"] = name
    return row


def run_codesign(
    spec: JointMapSpec,
    store: Path,
    out: Path,
    bounds: Sequence[float],
    *,
    budget: int,
    front_budget: int,
    mass_factors: Sequence[float] = (),
    length_factors: Sequence[float] = (),
    client: Any = None,
    check: bool = True,
    corner: bool = True,
    log: Callable[[str], object] = print,
) -> CodesignStudy:
    """The study on a computed map (module docstring): co-design every design at every bound
    (and at the map's bound for each mass and length factor), the k = c = 0 corner against the
    PDC, the fronts; writes the gait files and figures into `out`; returns the record."""
    summary = map_summary(open_map(store), spec)
    pspec = ProblemSpec(spec.params, robust=True)
    rows, fronts = [], {}
    u0 = spec.torque_limit_Nm
    cases = [(pspec, u, check, "") for u in sorted(bounds)]
    for name, factors in (("m", mass_factors), ("l", length_factors)):
        for f in factors:
            varied = spec.params.replace(**{name: getattr(spec.params, name) * f})
            cases.append((ProblemSpec(varied, robust=True), u0, False, f"_{name}x{f:g}"))
    for d in spec.designs:
        for ps, u, replay, tag in cases:
            log(f"co-design: {d} at {u:g} N m{tag}")
            kw = {"budget": budget, "seed": spec.seed, "client": client, "check": replay, "out": out, "tag": tag}
            rows.append(_answer(ps, d, u, summary[d]["best"], u0, **kw))
        if front_budget:
            log(f"fronts: {d}")
            jp = joint_problem(pspec, d, spec.torque_limit_Nm)
            fixed = pspec.build(d, spec.torque_limit_Nm)
            fronts[d] = {
                key: [
                    [r.speed_m_per_s, r.cost_of_transport]
                    for _, r in speed_cot_front(p, budget=front_budget, seed=spec.seed, client=client)
                ]
                for key, p in (("codesigned", jp), ("paper_joint", fixed))
            }
    record = CodesignStudy(
        params=spec.params.as_dict(),
        settings={
            "map": spec.to_dict(),
            "bounds": sorted(bounds),
            "codesign_budget_per_search": budget,
            "front_budget": front_budget,
            "mass_factors": list(mass_factors),
            "length_factors": list(length_factors),
            "cell_tolerance": CELL_TOLERANCE,
            "mujoco_tolerance": MUJOCO_TOLERANCE,
            "torque_slack": TORQUE_SLACK,
        },
        joint_map=summary,
        answers=rows,
        corner=_corner(spec) if corner and "viscoelastic" in spec.designs else None,
        fronts=fronts,
    )
    _figures(record, out)
    return record


def _corner(spec: JointMapSpec) -> dict:
    """The parallel design at k = c = 0, two cell searches (`joint_map.CELL_SIGMA`, the
    map's budget) from the PDC's library robust and settled optima, against the PDC
    design's robust answer at the map's bound (the library's robust optimum, assessed)."""
    from ..design.search_jobs import SearchJob

    u = spec.torque_limit_Nm
    problem = ProblemSpec(spec.params.pdc(), robust=True).build("viscoelastic", u)
    pdc = [v for v in (_library_vector("pdc", u, o) for o in ("robust", "settled")) if v is not None]
    if not pdc:
        return {"viscoelastic_at_zero_m_per_s": None, "pdc_m_per_s": None, "rel_diff": None}
    seeds = spec.seeds("viscoelastic", 0, 0)
    jobs = [
        SearchJob(problem, f"PDC library {o}", tuple(fit_start(problem, v)), spec.budget, sd, CELL_SIGMA, CELL_RESTARTS)
        for o, v, sd in zip(("robust", "settled"), pdc, seeds)
    ]
    at_zero = max(s.speed for s in run_searches(jobs))
    ref = ProblemSpec(spec.params, robust=True).build("pdc", u)
    ref_speed = ref.assess(fit_start(ref, pdc[0])).speed
    return {"viscoelastic_at_zero_m_per_s": at_zero, "pdc_m_per_s": ref_speed, "rel_diff": at_zero / ref_speed - 1}


_COLOURS = {"viscoelastic": "tab:red", "series": "tab:green"}
_FRONT_LABELS = {"codesigned": "co-designed joint", "paper_joint": "paper's joint"}


def _figures(record: CodesignStudy, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    jm = record.joint_map
    designs = [d for d in ("viscoelastic", "series") if d in jm]
    k, c = np.asarray(jm["k"], dtype=float), np.asarray(jm["c"], dtype=float)
    fig, axes = plt.subplots(1, len(designs), figsize=(6 * len(designs), 4.8), squeeze=False)
    for ax, d in zip(axes[0], designs):
        v = np.array(jm[d]["speed_m_per_s"], dtype=float) * 100
        mesh = ax.pcolormesh(c, k, v, shading="nearest", cmap="viridis")
        conv = np.array(jm[d]["converged"], dtype=bool)
        jj, ii = np.meshgrid(range(len(c)), range(len(k)))
        loose = ~conv & np.isfinite(v)
        ax.plot(c[jj[loose]], k[ii[loose]], ".", color="w", ms=2, label="not converged")
        ax.plot(Params.paper().c, Params.paper().k, "*", color="orange", ms=14, mec="k", label="paper's joint")
        if jm[d]["best"]:
            ax.plot(jm[d]["best"]["c"], jm[d]["best"]["k"], "X", color="r", ms=11, mec="k", label="map optimum")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="damping c [N m s/rad]",
            ylabel="stiffness k [N m/rad]",
            title=f"{d}: best robust speed at {num(jm['torque_limit_Nm'])} N m [cm/s]",
        )
        fig.colorbar(mesh, ax=ax)
        ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    with atomic_path(out / "map.png") as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    if record.fronts:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for d, f in record.fronts.items():
            for key, style in (("codesigned", "-o"), ("paper_joint", "--s")):
                pts = sorted((p for p in f[key] if p[1] is not None), key=lambda p: p[1])
                if pts:
                    ax.plot(
                        [p[1] for p in pts],
                        [100 * p[0] for p in pts],
                        style,
                        ms=3,
                        color=_COLOURS[d],
                        label=f"{d}, {_FRONT_LABELS[key]}",
                    )
        ax.set(xlabel="cost of transport [-]", ylabel="settled speed [cm/s]", title="speed against cost of transport")
        ax.legend(fontsize=7)
        fig.tight_layout()
        with atomic_path(out / "front.png") as tmp:
            fig.savefig(tmp, dpi=90, format="png")
        plt.close(fig)


_INTRO = """\
`scripts/codesign.py` optimises the joint's stiffness k and damping c together with the
gait (`pd_mujoco.design.codesign`, `pd_mujoco.design.joint_map`), under the gait study's
bound and robust rules (the worst speed over the nominal floor and body and mu x 0.8 / 1.2,
M x 0.8 / 1.2, every rule on each). Speeds in cm/s; "paper" is the paper's joint
(k = 0.26487 N m/rad, c = 0.015440 N m s/rad) with the fixed-joint study's shipped optimum.
How the map and the searches work: docs/codesign.md.
"""


@dataclass(frozen=True, kw_only=True)
class CodesignStudy(
    Record,
    kind="codesign",
    page=("codesign.md", "Which joint to build: stiffness and damping co-designed with the gait"),
    intro=_INTRO,
):
    """The co-design study's summary. Fields: provenance; params (SI); settings (the map's
    spec, bounds, budgets, factors, tolerances); joint_map (`map_summary`); answers (one row
    per co-designed answer: design, bound, pendulum m and l, the searches, k, c, speeds
    settled and from rest, beside the paper's joint's, the rule, the MuJoCo replay); corner
    (the parallel design at k = c = 0 against the PDC); fronts ({design: {codesigned,
    paper_joint: [[speed, cost of transport], ...]}})."""

    provenance: dict | None = optional()
    params: dict
    settings: dict
    joint_map: dict
    answers: list
    corner: dict | None = optional()
    fronts: dict

    def section(self, run: Run, here: Path) -> list[str]:
        jm = self.joint_map
        lines = [f"## {run.path.name}", ""] + provenance_block(self.provenance, run.path)
        rows = []
        for d in ("viscoelastic", "series"):
            if d not in jm:
                continue
            m, b = jm[d], jm[d]["best"] or {}
            rows.append(
                [
                    d,
                    f"{m['done']} / {m['cells']}",
                    num(m["feasible"]),
                    num(m["converged_cells"]),
                    f"{num(cms(m['paper_cell']['speed_m_per_s']))} at {num(m['paper_cell']['k'])} / "
                    f"{num(m['paper_cell']['c'])}",
                    num(cms(b.get("speed_m_per_s"))),
                    f"{num(b.get('k'))} / {num(b.get('c'))}",
                ]
            )
        lines += [
            f"**The map** at {num(jm['torque_limit_Nm'])} N m ({len(jm['k'])} x {len(jm['c'])} cells, "
            "k and c logarithmic; the centre cell is the paper's joint for an odd grid; blank on "
            "map.png: not computed or no feasible gait):",
            "",
        ]
        lines += table(
            [
                "design",
                "cells done",
                "feasible",
                "converged",
                "centre cell: speed at k / c",
                "best cell",
                "best k [N m/rad] / c [N m s/rad]",
            ],
            rows,
        )
        lines += ["**Co-designed joints** (the searches' best; gain against the paper's joint's optimum):", ""]
        arows = []
        for a in self.answers:
            paper = a.get("paper_joint_start_speed_m_per_s")
            s = a.get("speed_m_per_s")
            gain = None if (s is None or not paper) else s / paper
            rest, prest = a.get("from_rest_speed_m_per_s"), a.get("paper_joint_from_rest_speed_m_per_s")
            mj = a.get("mujoco") or {}
            arows.append(
                [
                    a["design"],
                    num(a["torque_limit_Nm"]),
                    f"{num(a['m'])} / {num(a['l'])}",
                    num(a.get("k")),
                    num(a.get("c")),
                    num(cms(s)),
                    num(cms(paper)),
                    num(gain),
                    f"{num(cms(rest))} / {num(cms(prest))}",
                    "yes" if a["converged"] else "no",
                    num(a.get("rule", {}).get("k_error")),
                    num(a.get("rule", {}).get("damping_ratio")),
                    "-"
                    if not mj
                    else f"{num(100 * mj['rel_err_distance'])} % / {num(mj['peak_torque_over_bound'], 4)}",
                ]
            )
        lines += table(
            [
                "design",
                "bound [N m]",
                "m [kg] / l [m]",
                "k",
                "c",
                "robust speed",
                "paper's joint",
                "x paper",
                "from rest: co-designed / paper",
                "converged",
                "k / k_res - 1",
                "zeta",
                "MuJoCo: distance err / peak / bound",
            ],
            arows,
        )
        if self.corner:
            lines += [
                "**The k = c = 0 corner**: the parallel design there "
                f"{num(cms(self.corner['viscoelastic_at_zero_m_per_s']))}"
                f" cm/s, the PDC's optimum {num(cms(self.corner['pdc_m_per_s']))} cm/s "
                f"({num(100 * self.corner['rel_diff'])} %).",
                "",
            ]
        for f in run.figures():
            lines += figure(run, f.name, here, f.stem.replace("_", " "))
        return lines
