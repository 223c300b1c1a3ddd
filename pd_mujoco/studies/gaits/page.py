"""The gait design page (gaits.md) from saved gait studies (`GaitStudy` records)."""

from __future__ import annotations

from pathlib import Path

from ...design.problem import CONVERGED_TOLERANCE
from ..pages import cms, figure, num, provenance_block, table
from ..record import Run
from .record import GaitStudy, best_two

__all__ = ["gaits_page", "gait_rows", "answer_rows", "member_rows", "seed_rows"]


def gait_rows(record: GaitStudy) -> list[list[str]]:
    """One row per torque bound: each design's settled and from-rest speed [cm/s] ("n.c."
    where its searches did not converge, "none found" where none met the rules), and the
    viscoelastic / PDC settled ratio."""
    designs = list(record.designs)
    rows = []
    for c in record.comparison:

        def speed(key, d):
            v = c[key].get(d)
            if v is None:
                return "none found"
            return num(cms(v)) + ("" if c["converged"].get(d) else " (n.c.)")

        ratio = (c.get("speed_ratio_vs_pdc") or {}).get("viscoelastic")
        rows.append(
            [
                f"{num(c['torque_limit_Nm'])} N m",
                *(speed("settled_speed_m_per_s", d) for d in designs),
                *(speed("from_rest_speed_m_per_s", d) for d in designs),
                num(ratio),
            ]
        )
    return rows


def answer_rows(record: GaitStudy) -> list[list[str]]:
    """One row per (design, bound) answer: the evidence behind it. The best search and the
    best one from a different start [cm/s] and their gap [%], the refinement rounds and
    evaluations it took, the cycle map's spectral radius / the contraction observed from
    rest / cycles to 99 % of settled, the active limits, the robust speed (the slowest
    member of the robustness set) [cm/s] and whether every member is feasible, cycles to
    99 % from rest with the start-up, and the MuJoCo re-run from rest after the start-up
    (distance per cycle against the evaluator [%], peak torque over the bound; the worst over
    the robustness members where they were re-run too)."""
    rows = []
    for d, v in record.designs.items():
        for lv in v["levels"]:
            b, u = lv["best"], lv["torque_limit_Nm"]
            if b is None:
                rows.append([d, f"{num(u)} N m", "none found", *["-"] * 8])
                continue
            speeds = [x["best_speed_m_per_s"] for x in best_two(lv)]
            two = " / ".join(num(cms(v)) for v in speeds)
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
                    f"{num(cms(b['robust_speed_m_per_s']))} "
                    f"({'all feasible' if all(m['feasible'] for m in members.values()) else 'NOT all feasible'})",
                    f"{num((startup.get('with') or {}).get('cycles_to_99'))} ({num(startup.get('startup_cycles'))})",
                    num(100 * check["rel_err_distance"], 2) if check.get("rel_err_distance") is not None else "-",
                    f"{max(peaks):.4f}" if peaks else "-",
                ]
            )
    return rows


def member_rows(record: GaitStudy) -> list[list[str]]:
    """One row per (design, bound) answer: its settled speed [cm/s] at each member of the
    robustness set (nominal first), an infeasible member marked."""
    rows = []
    for d, v in record.designs.items():
        for lv in v["levels"]:
            b, u = lv["best"], lv["torque_limit_Nm"]
            if b is None:
                continue
            cells = [
                num(cms(m["speed_m_per_s"])) + ("" if m["feasible"] else " (infeasible)")
                for m in (b.get("robustness") or {}).values()
            ]
            rows.append([d, f"{num(u)} N m", *cells])
    return rows


def gaits_page(runs: list[Run], here: Path) -> list[str]:
    """The gait design page's lines (`Record.page`): each run's tables, then the runs that
    differ only in their seed side by side."""
    lines = [
        "`scripts/optimize_gait.py` bounds the peak motor torque and lets each design find its",
        "fastest gait (`pd_mujoco.design.study`; how it works: the studies page). Speeds in cm/s;",
        '"n.c." (not converged): two independent searches for the answer disagree by more than the',
        "tolerance (1 % pdc and viscoelastic, 2 % series), so it is a lower bound. In one run's tables",
        "the two are its best search and its best one from a different start; in the seed tables below,",
        "the two seeds' answers (as in the README).",
        "",
        "Against the paper: the paper optimises no gait; it reports the viscoelastic robot ahead of",
        "the PDC under its one Section V profile. Here each design has its own fastest gait under",
        "the same torque bound: a last-column ratio above 1 agrees with the paper in direction, and",
        "the first-cycles columns show the start from rest, which the paper's comparison does not",
        "cover. The reasoning and the departures: the studies page.",
        "",
    ]
    for run in runs:
        s = run.record
        assert isinstance(s, GaitStudy)
        st = s.settings
        designs = list(s.designs)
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
        lines += provenance_block(s.provenance, run.path)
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
        lines += table(header, gait_rows(s))
        ratios = [
            c["speed_ratio_vs_pdc"]["viscoelastic"]
            for c in s.comparison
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
        lines += table(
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
            (next((lv["best"] for v in s.designs.values() for lv in v["levels"] if lv["best"]), None) or {}).get(
                "robustness", {}
            )
        )
        if labels:
            lines += ["Each answer's settled speed on every floor and body of the robustness set [cm/s]:", ""]
            lines += table(["design", "bound", *labels], member_rows(s))
        dis = s.mujoco_disagreements
        lines += [
            f"MuJoCo re-runs from rest that disagree with the evaluator by more than "
            f"{num(100 * s.mujoco_tolerance)} %: " + (", ".join(dis) if dis else "none") + ".",
            "",
        ]
        bound = f"{st['bounds_Nm'][-1]:g}"
        lines += figure(
            run,
            "front.png",
            here,
            "Left: each design's best settled speed (solid) and first-cycles speed from rest (dashed) "
            "against the torque bound; a black ring marks an n.c. answer (a lower bound), a cross each "
            "design's default Eq. 8 profile. Right: the same optima against cost of transport (log axis): "
            "up and to the left is better.",
            alt="speed against the torque bound and against cost of transport",
        )
        lines += figure(
            run,
            "gaits.png",
            here,
            f"Each design's fastest gait at the {bound} N m bound, the last two settled cycles of its "
            "MuJoCo re-run from rest: the torque stays inside the dotted bound lines, and x(t) shows "
            "how far each design goes per cycle.",
            alt="each design's fastest gait, re-run in MuJoCo",
        )
    lines += _seed_comparison(runs)
    return lines


def seed_rows(a: GaitStudy, b: GaitStudy) -> list[list[str]]:
    """One row per (design, bound) of two runs of the same study with different seeds: each
    run's answer [cm/s] (n.c. marked: not converged within its run), b's over a's minus one
    [%], the faster of the two, and whether the two agree within the design's convergence
    tolerance (`design.problem.CONVERGED_TOLERANCE`): the answer a different run would give."""
    rows = []
    for d, v in a.designs.items():
        for la, lb in zip(v["levels"], b.designs[d]["levels"]):
            va, vb = (lv["best"]["objective_speed_m_per_s"] if lv["best"] else None for lv in (la, lb))
            cell = [
                "none found" if x is None else num(cms(x)) + ("" if lv["converged"] else " (n.c.)")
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
                    f"{num(la['torque_limit_Nm'])} N m",
                    *cell,
                    diff,
                    "none found" if best is None else num(cms(best)),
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
    studies = [r.record for r in runs if isinstance(r.record, GaitStudy)]
    for i, a in enumerate(studies):
        for b in studies[i + 1 :]:
            sa, sb = a.settings, b.settings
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
            lines += table(
                [
                    "design",
                    "bound",
                    f"seed {sa.get('seed')}",
                    f"seed {sb.get('seed')}",
                    "difference [%]",
                    "faster",
                    "seeds agree",
                ],
                seed_rows(a, b),
            )
    return lines
