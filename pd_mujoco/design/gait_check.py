"""A gait checked as a robot builder would: its verdict, speeds, stability and start-up on
the nominal floor and body and on every member of a robustness set (`optimize_gait.py
check GAIT.json`).

`check_gait` evaluates the gait under the study's rules (`pd_mujoco.design.problem`) at
each member separately and returns a strict-JSON dict; `check_table` prints it as a short
table. The verdict of each member is the rules' (every constraint within
`VERDICT_TOLERANCE`), and the gait is feasible when every member's verdict is."""

from __future__ import annotations

import math

from ..motor import Motor
from ..params import Params
from ..targets.curves import peak_acceleration
from ..targets.gait import DEFAULT_KNOTS, Gait
from .constraints import VERDICT_TOLERANCE
from .gait_eval import GaitResult
from .problem import ROBUSTNESS_SET, GaitProblem, ProblemSpec, member_label, member_params
from .startup import StartUp, startup_figures

__all__ = ["check_gait", "check_table", "member_figures"]


def _clean(v):
    return v if not isinstance(v, float) or math.isfinite(v) else None


def member_figures(problem: GaitProblem, r: GaitResult, accel: float, params: Params) -> dict:
    """One floor and body's figures of a gait under the problem's rules (strict JSON): its
    evaluation `r` at `params` (accel: the curve's peak acceleration [rad/s^2]) -> speeds
    [m/s], spectral radius, observed contraction, cycles to 99 %, stall torque the motor's
    line needs and peak torque [N m], the constraint values and the verdict ("feasible":
    every constraint within `VERDICT_TOLERANCE`)."""
    g = problem.constraint_values(r, accel, params)
    return {
        "speed_m_per_s": r.speed_m_per_s,
        "from_rest_speed_m_per_s": r.from_rest_speed_m_per_s,
        "spectral_radius": _clean(r.dominant_multiplier),
        "observed_contraction": _clean(r.observed_contraction),
        "cycles_to_99": r.cycles_to_99,
        "stall_torque_Nm": r.from_rest_stall_torque_Nm,
        "peak_torque_Nm": r.from_rest_peak_torque_Nm,
        "feasible": g.verdict,
        "constraints": {n: _clean(v) for n, v in g._asdict().items()},
    }


def check_gait(
    gait: Gait,
    params: Params,
    torque_limit_Nm: float,
    motor: Motor = Motor(),
    members: tuple = ROBUSTNESS_SET,
    startup: tuple = (),
    cycles: int = 10,
) -> dict:
    """The check of one gait (module docstring): {"feasible", "design", "torque_limit_Nm",
    "motor", "members": {label: figures}, "startup": figures from rest with and without the
    start-up (nominal)}."""
    knots = len(gait.parameters["knots"]) if gait.family == "spline" else DEFAULT_KNOTS
    spec = ProblemSpec(params, gait.family, knots=knots, motor=motor, robust_set=tuple(members), cycles=cycles)
    problem = spec.build(gait.design, torque_limit_Nm)
    accel = float(peak_acceleration(gait.table))
    rows = {}
    nominal = None
    for label, pm in [("nominal", params)] + [(member_label(m), member_params(params, m)) for m in members]:
        r = problem.evaluate(gait.table, pm)
        nominal = r if nominal is None else nominal
        row = member_figures(problem, r, accel, pm)
        row["min_normal_force_N"] = r.from_rest_min_normal_force_N
        row["violated"] = problem.constraint_values(r, accel, pm, nominal=False).violated()
        rows[label] = row
    assert nominal is not None
    su = startup_figures(gait, nominal, params, torque_limit_Nm, motor, StartUp(tuple(startup)), cycles)
    return {
        "feasible": all(row["feasible"] for row in rows.values()),
        "design": gait.design,
        "family": gait.family,
        "torque_limit_Nm": torque_limit_Nm,
        "motor": motor.as_dict(),
        "verdict_tolerance": VERDICT_TOLERANCE,
        "members": rows,
        "startup": su,
    }


def check_table(report: dict) -> str:
    """A short table of `check_gait`'s report."""
    head = (
        f"{'member':<10} {'verdict':<10} {'settled':>8} {'rest':>7} {'rho':>6} {'obs':>6} {'to 99%':>6} "
        f"{'peak':>7} {'stall':>7}  violated"
    )
    units = f"{'':<10} {'':<10} {'[cm/s]':>8} {'[cm/s]':>7} {'':>6} {'':>6} {'cycles':>6} {'[N m]':>7} {'[N m]':>7}"
    lines = [
        f"{report['design']} {report['family']} gait, motor stall torque {report['torque_limit_Nm']:g} N m: "
        f"{'FEASIBLE' if report['feasible'] else 'INFEASIBLE'}",
        head,
        units,
    ]
    for label, r in report["members"].items():
        lines.append(
            f"{label:<10} {'feasible' if r['feasible'] else 'no':<10} {100 * r['speed_m_per_s']:>8.3f} "
            f"{100 * r['from_rest_speed_m_per_s']:>7.3f} {r['spectral_radius'] or 0:>6.3f} "
            f"{r['observed_contraction'] if r['observed_contraction'] is not None else math.inf:>6.3f} "
            f"{r['cycles_to_99']:>6d} {r['peak_torque_Nm']:>7.4f} {r['stall_torque_Nm']:>7.4f}  "
            f"{', '.join(r['violated'])}"
        )
    su = report["startup"]
    lines.append(
        f"from rest (nominal): cycles to 99 % {su['without']['cycles_to_99']} without the start-up, "
        f"{su['with']['cycles_to_99']} with its {su['startup_cycles']} cycles; first {su['first_cycles']} cycles "
        f"{100 * su['without']['distance_first_cycles_m']:.2f} / {100 * su['with']['distance_first_cycles_m']:.2f} cm"
    )
    return "\n".join(lines)
