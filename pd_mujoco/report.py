"""Results pages generated from saved runs, so that a page cannot go stale.

    python scripts/report.py docs/runs/* --out docs/results

A run folder holds the summary a script wrote (`summary.json`, or `crossval.json` for
`scripts/crossval.py`) and its figures. Its `"kind"` picks the page (`PAGES`): every run of
one kind goes onto that kind's page, in the order given. Every number on a page is read
from a summary and printed by `num`; the page starts with each run's provenance (command,
commit, date, machine: `pd_mujoco.provenance`) and links the run's figures.

A study adds its page by registering a builder for its summary's kind:

    @page("gait_study", "gaits.md", "Gait design")
    def _gaits(runs: list[Run], here: Path) -> list[str]:
        ...   # markdown lines from runs[i].summary

Summaries written before `"kind"` was recorded are recognised by their keys (`kind_of`).
"""

from __future__ import annotations

import json
import math
import os
import shlex
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from .io import atomic_write, read_input
from .renames import torque_limit_of

__all__ = ["Run", "Page", "PAGES", "page", "load_run", "kind_of", "num", "build_pages", "SUMMARY_FILES"]

#: File names a run's summary may have, in the order they are looked for.
SUMMARY_FILES = ("summary.json", "crossval.json")


@dataclass(frozen=True)
class Run:
    """One saved run: its folder, its summary (parsed JSON) and the summary's kind."""

    path: Path
    summary: dict
    kind: str

    def figures(self) -> list[Path]:
        """The run's PNG figures, by name."""
        return sorted(self.path.glob("*.png"))


@dataclass(frozen=True)
class Page:
    """A results page: its file name, its title and the builder of its body.

    `build(runs, here)` returns the page's markdown lines after the title; `here` is the
    folder the page is written to (for relative links to the runs' figures)."""

    filename: str
    title: str
    build: Callable[[list[Run], Path], list[str]]


#: kind -> Page.
PAGES: dict[str, Page] = {}


def page(kind: str, filename: str, title: str) -> Callable[[Callable], Callable]:
    """Decorator: register a page builder for runs whose summary has `"kind": kind`."""

    def register(build):
        PAGES[kind] = Page(filename, title, build)
        return build

    return register


def kind_of(summary: dict, filename: str) -> str | None:
    """The summary's `"kind"`, or for a summary without one the kind its keys show."""
    if isinstance(summary.get("kind"), str):
        return summary["kind"]
    if filename == "crossval.json" and "scenarios" in summary:
        return "crossval"
    if {"systems", "profile", "params"} <= set(summary):
        return "run_cycle"
    if {"settings", "values", "windows"} <= set(summary):
        return "bifurcation"
    if {"designs", "comparison", "at_equal_cost_of_transport"} <= set(summary):
        return "gait_study"
    if {"axes", "classes", "done_points", "liftoff"} <= set(summary):
        return "atlas"
    return None


def load_run(path: str | Path) -> Run:
    """The run in folder `path`; one `ValueError` naming the folder if it holds none."""
    path = Path(path)
    if not path.is_dir():
        raise ValueError(f"{str(path)!r} is not a folder")
    for name in SUMMARY_FILES:
        f = path / name
        if f.is_file():
            try:
                summary = json.loads(read_input(f, repr(str(f))))
            except json.JSONDecodeError as e:
                raise ValueError(f"{str(f)!r} is not JSON: {e}") from None
            if not isinstance(summary, dict):
                raise ValueError(f"{str(f)!r} holds no summary object")
            kind = kind_of(summary, name)
            if kind not in PAGES:
                known = ", ".join(sorted(PAGES))
                raise ValueError(f"{str(f)!r}: no results page for runs of kind {kind!r} (pages exist for: {known})")
            return Run(path, summary, kind)
    raise ValueError(f"{str(path)!r} is not a run folder: none of {', '.join(SUMMARY_FILES)} in it")


def num(x: object, digits: int = 3) -> str:
    """The one way a page prints a number: `digits` significant digits ("-" for None)."""
    if x is None:
        return "-"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"not a number: {x!r}")
    if isinstance(x, int):
        return str(x)
    if not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"


def _provenance(run: Run) -> list[str]:
    p = run.summary.get("provenance")
    if not isinstance(p, dict):
        return [
            '!!! warning "How this was obtained: not recorded"',
            f"    `{run.path.name}` was written before runs recorded their command, commit, date and machine.",
            "",
        ]
    lines = [
        '!!! info "How this was obtained"',
        f"    - command: `{p.get('command')}`",
        f"    - commit: `{p.get('commit')}`",
        f"    - date: {p.get('date')}",
        f"    - machine: {p.get('machine')}",
    ]
    versions = p.get("versions") or {}
    if versions:
        lines.append("    - versions: " + ", ".join(f"{k} {v}" for k, v in versions.items() if v))
    return lines + [""]


def _figure(run: Run, name: str, here: Path, caption: str) -> list[str]:
    f = run.path / name
    if not f.is_file():
        return []
    return [f"![{caption}]({Path(os.path.relpath(f, here)).as_posix()})", ""]


def _flags(run: Run, flag: str) -> list[str]:
    """The values given to `flag` in the run's recorded command."""
    command = (run.summary.get("provenance") or {}).get("command", "")
    words = shlex.split(command)
    return [words[i + 1] for i, w in enumerate(words[:-1]) if w == flag]


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "| " + " | ".join("---" for _ in header) + " |",
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]


# --- cross-validation (scripts/crossval.py) ----------------------------------------------
CROSSVAL_COLUMNS = [
    "scenario",
    "theta err [rad]",
    "x err [mm]",
    "x bound [mm]",
    "stick fraction MuJoCo / reference",
    "N err, 99th pct. [N]",
    "steps off the floor",
    "passed",
]


def crossval_row(name: str, s: dict) -> list[str]:
    """One scenario's row of the cross-validation table (`CROSSVAL_COLUMNS`)."""
    return [
        f"`{name}`",
        num(s["max_abs_theta_err_rad"]),
        num(1e3 * s["max_abs_x_err_m"]),
        num(1e3 * s["x_err_bound_m"]),
        f"{num(s['stick_fraction_mujoco'])} / {num(s['stick_fraction_reference'])}",
        num(s["normal_force_err_closed_form_p99_N"]),
        num(s["steps_off_floor_mujoco"]),
        "yes" if s["passed"] else "**no**",
    ]


@page("crossval", "crossval.md", "Cross-validation: MuJoCo against the exact reference")
def _crossval(runs: list[Run], here: Path) -> list[str]:
    lines = [
        "Each scenario runs on MuJoCo and on the exact stick-slip reference ODE",
        "(`pd_mujoco.engines.exact`, newtonian normal force) from the same start. A scenario passes",
        "when theta stays within the theta bound, x within its bound (max(0.1 mm, 0.5 % of the",
        "x range), `pd_mujoco.analysis.crossval.x_bound_m`), and MuJoCo's base keeps the floor at every",
        "step where the reference's does. The normal-force column compares MuJoCo's contact force",
        "with the closed form on MuJoCo's own motion (reported, not asserted). The scenarios and",
        "why each was chosen: `pd_mujoco.analysis.crossval`.",
        "",
    ]
    for run in runs:
        s = run.summary
        contact = _flags(run, "--contact")
        label = "contact " + ", ".join(f"`{c}`" for c in contact) if contact else "the default contact"

        scen = s["scenarios"]
        passed = sum(1 for v in scen.values() if v["passed"])
        lines += [f"## With {label}", ""]
        lines += _provenance(run)
        lines += [
            f"{num(s['periods'])} excitation periods per excited scenario; theta bound "
            f"{num(s['theta_bound_rad'])} rad. {passed} of {len(scen)} scenarios meet the bounds.",
            "",
        ]
        lines += _table(CROSSVAL_COLUMNS, [crossval_row(name, v) for name, v in scen.items()])
        rows = []
        for name, v in scen.items():
            pv = v.get("paper_variant", {})
            if "error" in pv:
                rows.append([f"`{name}`", num(1e3 * v["final_x_reference_m"]), "-", pv["error"]])
            else:
                rows.append(
                    [
                        f"`{name}`",
                        num(1e3 * v["final_x_reference_m"]),
                        num(1e3 * pv["final_x_reference_m"]),
                        num(1e3 * pv["max_abs_x_diff_m"]),
                    ]
                )
        lines += ["The `paper` normal-force variant (SPEC), on the exact engine, beside the newtonian one:", ""]
        lines += _table(["scenario", "final x, newtonian [mm]", "final x, paper [mm]", "max x difference [mm]"], rows)
        lines += _figure(run, "crossval.png", here, "time histories and errors, MuJoCo against the reference")
    return lines


# --- Section V closed loop (scripts/run_cycle.py) -----------------------------------------
def _cm(x):
    return None if x is None else 100 * x


SECTION_V_ROWS = [  # (label, our key, paper key, scale)
    ("distance [cm]", "distance_m", "distance_10_cycles_m", _cm),
    ("max \\|u\\| [N m]", "max_abs_torque_Nm", "max_abs_torque_Nm", None),
    ("max \\|theta\\| [rad]", "max_abs_angle_rad", "max_abs_angle_rad", None),
    ("energy, integral \\|u theta'\\| dt [J]", "energy_J", "energy_10_cycles_J", None),
    ("positive work [J]", "positive_work_J", None, None),
    ("max tracking error [rad]", "max_abs_tracking_err_rad", None, None),
    ("backward slide [cm]", "backward_slide_m", None, _cm),
    ("energy audit residual [J]", "energy_audit_residual_J", None, None),
]


def section_v_rows(summary: dict) -> list[list[str]]:
    """The Section V table: one row per `SECTION_V_ROWS` entry, a column per system, then
    the paper's values (its ten-cycle figures) per system."""
    systems = list(summary["systems"])
    paper = summary.get("paper", {})
    rows = []
    for label, key, paper_key, scale in SECTION_V_ROWS:
        f = scale or (lambda x: x)
        row = [label] + [num(f(summary["systems"][s].get(key))) for s in systems]
        row += [num(f(paper[s][paper_key])) if paper_key and s in paper else "" for s in systems]
        rows.append(row)
    return rows


@page("run_cycle", "section_v.md", "Closed-loop locomotion (the paper's Section V)")
def _section_v(runs: list[Run], here: Path) -> list[str]:
    lines = [
        "`scripts/run_cycle.py` tracks the repaired seven-phase Eq. 8 profile in closed loop",
        "(`pd_mujoco.control.TrackingLaw`) on each system. The paper's columns are its reported",
        "values (ten cycles), quoted for comparison, not computed here.",
        "",
    ]
    for run in runs:
        s = run.summary
        systems = list(s["systems"])
        cycles = {s["systems"][k]["cycles"] for k in systems}
        lines += [
            f"## {', '.join(systems)}: {', '.join(map(str, sorted(cycles)))} cycles, engine {s['engine']}, "
            f"normal force {s['normal_force']}",
            "",
        ]
        lines += _provenance(run)
        header = ["quantity"] + systems + [f"paper: {k}" for k in systems]
        lines += _table(header, section_v_rows(s))
        if "relative_improvements" in s:
            ours = s["relative_improvements"]
            paper = s.get("paper", {})
            pv, pp = paper.get("viscoelastic"), paper.get("pdc")
            theirs = None
            if pv and pp:
                theirs = {
                    "progression": (pv["distance_10_cycles_m"] - pp["distance_10_cycles_m"])
                    / pv["distance_10_cycles_m"],
                    "energy": (pp["energy_10_cycles_J"] - pv["energy_10_cycles_J"]) / pv["energy_10_cycles_J"],
                }
            rows = [
                [name, num(100 * ours[key]), num(100 * theirs[key]) if theirs and key in theirs else ""]
                for name, key in (
                    ("progression, (x_v - x_p) / x_v", "progression"),
                    ("energy saving, (E_p - E_v) / E_v", "energy"),
                    ("torque saving, (u_p - u_v) / u_v", "max_torque"),
                )
            ]
            lines += [
                "The paper's ratios, computed the way it computes them (relative to the viscoelastic",
                "robot's value), in %:",
                "",
            ]
            lines += _table(["ratio", "ours [%]", "paper [%]"], rows)
            same = s.get("same_profile")
            lines += [
                (
                    "Both systems ran the same profile: with the newtonian normal force the base's motion "
                    "depends on theta(t) alone, so the distances agree and the joint changes the torque "
                    "and the energy."
                    if same
                    else "The systems ran different profiles (each its own), as listed below."
                ),
                "",
            ]
        prof_rows = []
        for k, prof in s["profile"].items():
            prof_rows.append(
                [k, ", ".join(f"{name} = {num(v) if isinstance(v, (int, float)) else v}" for name, v in prof.items())]
            )
        lines += ["Profiles run:", ""] + _table(["system", "profile"], prof_rows)
        lines += _figure(run, "fig_one_cycle.png", here, "the first cycle (cf. the paper's Fig. 9)")
        lines += _figure(run, "fig_cycles.png", here, "all cycles (cf. the paper's Fig. 10)")
    return lines


# --- Section IV dynamics (scripts/bifurcation.py) -----------------------------------------
def windows_text(windows: list) -> str:
    """Class windows as one line: "period-1 on [0.15, 1.42] (190 values); ..."."""
    return "; ".join(
        f"{w['class']} on [{num(w['start'], 4)}, {num(w['stop'], 4)}] ({w['count']} values)" for w in windows
    )


@page("bifurcation", "dynamics.md", "Nonlinear dynamics (the paper's Section IV)")
def _dynamics(runs: list[Run], here: Path) -> list[str]:
    lines = [
        "`scripts/bifurcation.py` sweeps one parameter of the open-loop robot and classifies the",
        "stroboscopic section at each value (period-k, quasi-periodic or chaotic, or the base",
        "leaving the floor; `pd_mujoco.analysis`). The paper's windows are those it reports; it",
        "does not say which value it held fixed in each sweep.",
        "",
    ]
    for run in runs:
        s = run.summary
        st = s["settings"]
        param = st.get("param") or _flags(run, "--param")[0]
        values = s["values"]
        lines += [f"## Sweep of {param}: {len(values)} values", ""]
        lines += _provenance(run)
        fixed = ", ".join(f"{k} = {num(v)}" for k, v in (st.get("fixed") or {}).items()) or "the paper's values"
        lines += [
            f"Engine {st.get('engine')}, excitation {st.get('excitation_mode')}, normal force "
            f"{st.get('normal_force')}; {num(st.get('n_transient'))} transient and {num(st.get('n_periods'))} "
            f"sampled periods; fixed: {fixed}.",
            "",
        ]
        lines += _table(
            ["class", "from", "to", "values"],
            [[w["class"], num(w["start"], 4), num(w["stop"], 4), num(w["count"])] for w in s["windows"]],
        )
        paper = s.get("paper_windows")
        if paper:
            lines += [
                "The paper: "
                + "; ".join(f"{k} on [{num(v[0], 4)}, {num(v[1], 4)}]" for k, v in paper.items() if isinstance(v, list))
                + ".",
                "",
            ]
        exps = [v["lyapunov_exponent"] for v in values if v.get("lyapunov_exponent") is not None]
        prog = [abs(v["mean_progression_per_period"]) for v in values]
        facts = [f"largest |mean progression| {num(max(prog))} l per period"]
        if exps:
            facts.insert(0, f"largest Lyapunov exponent over the sweep {num(max(exps))} per unit tau")
        lines += ["Over the sweep: " + "; ".join(facts) + ".", ""]
        if s.get("variants"):
            lines += ["The same sweep under every reading of the paper (excitation x normal force):", ""]
            lines += _table(
                ["excitation", "normal force", "windows found"],
                [[v["excitation_mode"], v["normal_force"], windows_text(v["windows"])] for v in s["variants"]],
            )
        lines += _figure(run, "bifurcation.png", here, f"orbit diagram over {param}")
    return lines


# --- gait design (scripts/optimize_gait.py) -----------------------------------------------
def _cms(x):
    return None if x is None else 100 * x


def gait_rows(summary: dict) -> list[list[str]]:
    """One row per torque bound: each design's settled and from-rest speed [cm/s] ("n.c."
    where its searches did not converge, "none found" where none met the rules), and the
    viscoelastic / PDC settled ratio."""
    designs = list(summary["designs"])
    rows = []
    for c in summary["comparison"]:

        def speed(key, d):
            v = c[key].get(d)
            if v is None:
                return "none found"
            return num(_cms(v)) + ("" if c["converged"].get(d) else " (n.c.)")

        ratio = (c.get("speed_ratio_vs_pdc") or {}).get("viscoelastic")
        rows.append(
            [
                f"{num(torque_limit_of(c))} N m",
                *(speed("settled_speed_m_per_s", d) for d in designs),
                *(speed("from_rest_speed_m_per_s", d) for d in designs),
                num(ratio),
            ]
        )
    return rows


def answer_rows(summary: dict) -> list[list[str]]:
    """One row per (design, bound) answer: the evidence behind it. The best search and the
    best one from a different start [cm/s] and their gap [%], the refinement rounds and
    evaluations it took, the cycle map's spectral radius / the contraction observed from
    rest / cycles to 99 % of settled, the active limits, the robust speed (the slowest
    member of the robustness set) [cm/s] and whether every member is feasible, cycles to
    99 % from rest with the start-up, and the MuJoCo re-run from rest after the start-up
    (distance per cycle against the evaluator [%], peak torque over the bound; the worst over
    the robustness members where they were re-run too)."""
    rows = []
    for d, v in summary["designs"].items():
        for lv in v["levels"]:
            b, u = lv["best"], torque_limit_of(lv)
            if b is None:
                rows.append([d, f"{num(u)} N m", "none found", *["-"] * 8])
                continue
            own = sorted(
                (x for x in lv["searches"] if x.get("independent", True) and x["best_speed_m_per_s"] is not None),
                key=lambda x: -x["best_speed_m_per_s"],
            )
            pair = own[:1] + [x for x in own[1:] if x.get("origin") != own[0].get("origin")][:1]
            speeds = [x["best_speed_m_per_s"] for x in pair]
            two = " / ".join(num(_cms(v)) for v in speeds)
            gap = num(100 * (speeds[0] - speeds[1]) / speeds[0]) if len(speeds) == 2 else "-"
            check = lv.get("mujoco_check") or {}
            members = b.get("robustness") or {}
            startup = b.get("startup") or {}
            replays = [check] + list((b.get("mujoco_members") or {}).values())
            peaks = [c["peak_torque_from_rest_Nm"] / u for c in replays if c.get("peak_torque_from_rest_Nm")]
            rows.append(
                [
                    d,
                    f"{num(u)} N m",
                    f"{two} ({gap} %)" + ("" if lv["converged"] else ", n.c."),
                    f"{num(lv.get('refine_rounds'))} / {num(lv['evaluations'])}",
                    f"{num(b['spectral_radius'], 2)} / {num(b['observed_contraction'], 2)} / {num(b['cycles_to_99'])}",
                    ", ".join(b.get("active_limits") or []) or "-",
                    f"{num(_cms(b['robust_speed_m_per_s']))} "
                    f"({'all feasible' if all(m['feasible'] for m in members.values()) else 'NOT all feasible'})",
                    f"{num((startup.get('with') or {}).get('cycles_to_99'))} ({num(startup.get('startup_cycles'))})",
                    num(100 * check["rel_err_distance"], 2) if check.get("rel_err_distance") is not None else "-",
                    f"{max(peaks):.4f}" if peaks else "-",
                ]
            )
    return rows


def member_rows(summary: dict) -> list[list[str]]:
    """One row per (design, bound) answer: its settled speed [cm/s] at each member of the
    robustness set (nominal first), an infeasible member marked."""
    rows = []
    for d, v in summary["designs"].items():
        for lv in v["levels"]:
            b, u = lv["best"], torque_limit_of(lv)
            if b is None:
                continue
            cells = [
                num(_cms(m["speed_m_per_s"])) + ("" if m["feasible"] else " (infeasible)")
                for m in (b.get("robustness") or {}).values()
            ]
            rows.append([d, f"{num(u)} N m", *cells])
    return rows


@page("gait_study", "gaits.md", "Gait design: which actuation design is fastest?")
def _gaits(runs: list[Run], here: Path) -> list[str]:
    lines = [
        "`scripts/optimize_gait.py` bounds the peak motor torque and lets each design find its",
        "fastest gait (`pd_mujoco.design.study`; how it works: the studies page). Speeds in cm/s;",
        '"n.c.": the best search and the best one from a different start disagree by more than the',
        "tolerance (1 % pdc and viscoelastic, 2 % series).",
        "",
        "Against the paper: the paper optimises no gait; it reports the viscoelastic robot ahead of",
        "the PDC under its one Section V profile. Here each design has its own fastest gait under",
        "the same torque bound: a last-column ratio above 1 agrees with the paper in direction, and",
        "the first-cycles columns show the start from rest, which the paper's comparison does not",
        "cover. The reasoning and the departures: the studies page.",
        "",
    ]
    for run in runs:
        s = run.summary
        st = s["settings"]
        designs = list(s["designs"])
        limits = [
            f"{num(st[k])} {unit}"
            for k, unit in (("max_motor_speed_rad_per_s", "rad/s"), ("max_motor_accel_rad_per_s2", "rad/s^2"))
            if st.get(k)
        ]
        motor = st.get("motor") or {}
        if motor:
            w0 = motor.get("no_load_speed_rad_per_s")
            limits = [
                f"DC motor {'with no torque-speed line' if w0 is None else f'{num(w0)} rad/s no-load'}, "
                f"{num(1000 * motor.get('rise_time_s', 0))} ms torque rise"
            ] + limits
        more = (f", motor limits {' and '.join(limits)}" if limits else "") + (
            f", seed {st.get('seed')}" if st.get("seed") else ""
        )
        robust = "robust " if st.get("robust") else ""
        lines += [
            f"## {st.get('family')} gaits, {robust}{st.get('objective')} objective, {st.get('rules')} rules{more}",
            "",
        ]
        lines += _provenance(run)
        budgets = ", ".join(f"{d} {num(b)}" for d, b in (st.get("budget_per_answer") or {}).items())
        lines += [
            f"Budget per answer (evaluations): {budgets}; seed {num(st.get('seed'))}; "
            f"{num(st.get('restarts'))} restarts; wall time {num(st.get('wall_time_s'))} s.",
            "",
        ]
        header = (
            ["peak torque bound"]
            + [f"{d} settled" for d in designs]
            + [f"{d}, first {num(st.get('from_rest_cycles'))} cycles" for d in designs]
            + ["viscoelastic / pdc (settled)"]
        )
        lines += _table(header, gait_rows(s))
        ratios = [
            c["speed_ratio_vs_pdc"]["viscoelastic"]
            for c in s["comparison"]
            if (c.get("speed_ratio_vs_pdc") or {}).get("viscoelastic") is not None
        ]
        if ratios:
            lines += [
                f"The viscoelastic design's settled speed is {num(min(ratios))} to {num(max(ratios))} x the "
                f"PDC's over these bounds.",
                "",
            ]
        lines += [
            f"The {num(st.get('from_rest_cycles'))}-cycle columns are the same optima's mean speed over their first "
            "cycles from rest (the objective's own column is the one it maximised; the other need not rise with "
            "the bound).",
            "",
            "The evidence behind each answer: the best search and the best one from a different start "
            "(cm/s, their gap), the refinement rounds and evaluations, the cycle map's spectral radius at its "
            "fixed point / the contraction observed on the approach from rest / the cycles to 99 % of the "
            "settled distance per cycle (a figure, not a rule), the active limits (constraints within 1 % of "
            "their limit: the motor's torque-speed line `torque`, its slew `torque_rate`, ...), the robust speed "
            "(the slowest member of the robustness set, every member under the same rules), the cycles to 99 % "
            "from rest with the start-up (its cycles), and the MuJoCo re-run from rest after the start-up with "
            "the bound as the actuator's ctrlrange and the motor's line and slew in the controller (settled "
            "distance per cycle against the evaluator; peak motor torque over the bound, the worst of the "
            "nominal and any robustness members re-run).",
            "",
        ]
        lines += _table(
            [
                "design",
                "bound",
                "best two starts [cm/s]",
                "rounds / evaluations",
                "spectral radius / observed / cycles to 99 %",
                "active limits",
                "robust speed [cm/s]",
                "to 99 % with start-up (its cycles)",
                "MuJoCo distance err [%]",
                "MuJoCo peak / bound",
            ],
            answer_rows(s),
        )
        labels = list(
            (next((lv["best"] for v in s["designs"].values() for lv in v["levels"] if lv["best"]), None) or {}).get(
                "robustness", {}
            )
        )
        if labels:
            lines += ["Each answer's settled speed on every floor and body of the robustness set [cm/s]:", ""]
            lines += _table(["design", "bound", *labels], member_rows(s))
        dis = s.get("mujoco_disagreements") or []
        lines += [
            f"MuJoCo re-runs from rest that disagree with the evaluator by more than "
            f"{num(100 * s['mujoco_tolerance'])} %: " + (", ".join(dis) if dis else "none") + ".",
            "",
        ]
        lines += _figure(run, "front.png", here, "speed against the torque bound and against cost of transport")
        lines += _figure(run, "gaits.png", here, "each design's fastest gait, re-run in MuJoCo")
    lines += _seed_comparison(runs)
    return lines


def seed_rows(a: dict, b: dict) -> list[list[str]]:
    """One row per (design, bound) of two runs of the same study with different seeds: each
    run's answer [cm/s] (n.c. marked: not converged within its run), b's over a's minus one
    [%], the faster of the two, and whether the two agree within the design's convergence
    tolerance (`design.problem.CONVERGED_TOLERANCE`): the answer a different run would give."""
    from .design.problem import CONVERGED_TOLERANCE  # the one tolerance; imported here, report stays light

    rows = []
    for d, v in a["designs"].items():
        for la, lb in zip(v["levels"], b["designs"][d]["levels"]):
            va, vb = (lv["best"]["objective_speed_m_per_s"] if lv["best"] else None for lv in (la, lb))
            cell = [
                "none found" if x is None else num(_cms(x)) + ("" if lv["converged"] else " (n.c.)")
                for x, lv in ((va, la), (vb, lb))
            ]
            found = [x for x in (va, vb) if x is not None]
            best = max(found, default=None)
            diff, agree = "-", False
            if va is not None and vb is not None:
                diff = num(100 * (vb / va - 1), 2)
                agree = abs(vb - va) <= CONVERGED_TOLERANCE[d] * max(va, vb)
            rows.append(
                [
                    d,
                    f"{num(torque_limit_of(la))} N m",
                    *cell,
                    diff,
                    "none found" if best is None else num(_cms(best)),
                    "yes" if agree else ("-" if best is None else "**no**"),
                ]
            )
    return rows


def _seed_comparison(runs: list[Run]) -> list[str]:
    """Where two saved runs differ only in their seed: their answers side by side."""
    key = (
        "family",
        "objective",
        "rules",
        "robust",
        "budget_per_answer",
        "bounds_Nm",
        "max_motor_speed_rad_per_s",
        "max_motor_accel_rad_per_s2",
        "motor",
    )
    lines: list[str] = []
    for i, a in enumerate(runs):
        for b in runs[i + 1 :]:
            sa, sb = a.summary["settings"], b.summary["settings"]
            if sa.get("seed") == sb.get("seed") or any(sa.get(k) != sb.get(k) for k in key):
                continue
            lines += [
                f"## The same study with seeds {sa.get('seed')} and {sb.get('seed')}, "
                f"{'robust ' if sa.get('robust') else ''}{sa.get('objective')} objective",
                "",
                "The searches' seeds are the only difference: what a different run of the same command gives. "
                "The seeds agree where their answers are within the convergence tolerance (1 % pdc and "
                "viscoelastic, 2 % series); where they do not, the slower run missed what the faster one found "
                "(often a whole family), and the faster answer is a lower bound.",
                "",
            ]
            lines += _table(
                [
                    "design",
                    "bound",
                    f"seed {sa.get('seed')}",
                    f"seed {sb.get('seed')}",
                    "difference [%]",
                    "faster",
                    "seeds agree",
                ],
                seed_rows(a.summary, b.summary),
            )
    return lines


# --- parameter atlas (scripts/atlas.py info --json) ---------------------------------------
def atlas_rows(summary: dict) -> list[list[str]]:
    """One row per class: its points and its share of the done points [%]."""
    done = summary["done_points"]
    return [
        [name, num(n), num(100 * n / done) if done else "-"]
        for name, n in sorted(summary["classes"].items(), key=lambda kv: -kv[1])
    ]


@page("atlas", "atlas.md", "Parameter atlas: where non-period-1 motion lives")
def _atlas(runs: list[Run], here: Path) -> list[str]:
    lines = [
        "`scripts/atlas.py run` classifies the settled motion at every point of a grid over",
        "(h, omega, rho, nu) (`pd_mujoco.atlas`); each run folder holds the store's",
        "`atlas.py info --json` (`summary.json`) and its figures.",
        "",
        "Against the paper: the paper reports a window of chaos at its parameters (rho 1.8,",
        "nu 0.6); the class counts below show how little non-period-1 motion stays on the floor",
        "once orbits have settled, and where it lives instead (low rho or nu). The point-by-point",
        "comparison with the paper's windows, checked on three engines: the studies page.",
        "",
    ]
    for run in runs:
        s = run.summary
        axes = ", ".join(f"{k} ({len(v)} values, {num(min(v))} to {num(max(v))})" for k, v in s["axes"].items())
        lines += [f"## {' x '.join(str(len(v)) for v in s['axes'].values())} = {num(s['points'])} points", ""]
        lines += _provenance(run)
        pu = s.get("periods_used") or {}
        lines += [
            f"Axes: {axes}. {num(s['done_points'])} of {num(s['points'])} points done; "
            f"{num(pu.get('mean'))} periods per point on average (max {num(pu.get('max'))}).",
            "",
        ]
        lines += _table(["class", "points", "share [%]"], atlas_rows(s))
        for f in run.figures():
            lines += _figure(run, f.name, here, f.stem.replace("_", " "))
    return lines


def build_pages(run_dirs: Iterable[str | Path | Run], out_dir: str | Path) -> list[Path]:
    """Write one page per kind among the runs in `run_dirs` (folders, or `Run`s read by
    `load_run`) into `out_dir`; the pages' paths.

    All runs are read (and refused, one `ValueError`) before any page is written; a summary
    with a field of the wrong type or missing is refused (one `ValueError` naming the runs)."""
    runs = [d if isinstance(d, Run) else load_run(d) for d in run_dirs]
    if not runs:
        raise ValueError("no run folders given")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for kind, pg in PAGES.items():
        mine = [r for r in runs if r.kind == kind]
        if not mine:
            continue
        try:
            body = pg.build(mine, out_dir)
        except (TypeError, KeyError, AttributeError, IndexError, ValueError) as e:
            where = ", ".join(repr(str(r.path)) for r in mine)
            raise ValueError(
                f"{where}: a {kind} summary with a field missing or of the wrong type ({type(e).__name__}: {e})"
            ) from None
        sources = ", ".join(f"`{Path(os.path.relpath(r.path, out_dir)).as_posix()}`" for r in mine)
        text = (
            "\n".join(
                [
                    f"# {pg.title}",
                    "",
                    f"<!-- Generated by scripts/report.py from {sources}; do not edit: rerun it. -->",
                    "",
                    *body,
                ]
            ).rstrip()
            + "\n"
        )
        path = out_dir / pg.filename
        atomic_write(path, text)
        written.append(path)
    return written
