"""Per-cycle and total figures of merit of a closed-loop run (Section V's table, and more).

All integrals are trapezoidal over the trajectory's samples. Per cycle k the window is
[k T, (k + 1) T] of the target's period T (the samples on the shared boundary count in both).
The target is any `pd_mujoco.targets.target.Target`: the motor is the pendulum's drive when
the target drives the pendulum angle, the viscoelastic joint when it drives the motor angle.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy import trapezoid

from ..targets.target import MOTOR, Target, check_target
from ..trajectory import Trajectory
from .energy import energy_audit

__all__ = [
    "motor_torque_and_speed",
    "paper_improvements",
    "CycleMetrics",
    "RunMetrics",
    "run_metrics",
    "TRACKING_SETTLE_S",
    "PAPER_SECTION_V",
    "relative_improvements",
    "comparison_table",
]

#: Tracking figures ignore the first 50 ms of a run (the tracking bound applies from there) [s].
TRACKING_SETTLE_S = 0.05


@dataclass(frozen=True)
class CycleMetrics:
    """Figures of one window of a run.

    Attributes:
        distance_m: x(end) - x(start) [m].
        max_abs_torque_Nm: max |motor torque| [N m] (u; the joint's torque for a motor-angle
            target, `motor_torque_and_speed`).
        max_abs_angle_rad: max |theta| [rad].
        energy_J: integral |motor torque x motor speed| dt [J] (SPEC's energy consumption;
            u theta' unless a motor-angle target).
        positive_work_J: integral max(motor torque x motor speed, 0) dt [J].
        tracking_rms_rad_per_s: RMS of theta' - theta_d' [rad/s] (after TRACKING_SETTLE_S;
            theta_m for a motor-angle target, which follows its schedule by construction).
        max_abs_tracking_err_rad: max |theta - theta_d| [rad] (after TRACKING_SETTLE_S).
        backward_slide_m: distance the base slid backwards (sum of its decreases of x) [m].
        stationary_fraction: share of the restoring-stroke samples (`profile.restoring`: the
            Eq. 8 phases V-VII, or where a gait's curve falls) with |x'| < 1e-4 m/s [-].
    """

    distance_m: float
    max_abs_torque_Nm: float
    max_abs_angle_rad: float
    energy_J: float
    positive_work_J: float
    tracking_rms_rad_per_s: float
    max_abs_tracking_err_rad: float
    backward_slide_m: float
    stationary_fraction: float


@dataclass(frozen=True)
class RunMetrics:
    """A whole run: totals (`total`, over the full run), one `CycleMetrics` per cycle, and
    the energy audit's residual [J] (actuator work minus the energy changes and losses)."""

    cycles: int
    total: CycleMetrics
    per_cycle: tuple[CycleMetrics, ...]
    energy_audit_residual_J: float
    engine: str

    def summary(self) -> dict:
        """The `summary.json` entry of one system (`run_cycle.py`'s per-system keys)."""
        t = self.total
        return {
            "cycles": self.cycles,
            "distance_m": t.distance_m,
            "distance_per_cycle_m": [c.distance_m for c in self.per_cycle],
            "max_abs_torque_Nm": t.max_abs_torque_Nm,
            "max_abs_angle_rad": t.max_abs_angle_rad,
            "energy_J": t.energy_J,
            "positive_work_J": t.positive_work_J,
            "tracking_rms_rad_per_s": t.tracking_rms_rad_per_s,
            "max_abs_tracking_err_rad": t.max_abs_tracking_err_rad,
            "energy_audit_residual_J": self.energy_audit_residual_J,
            "backward_slide_m": t.backward_slide_m,
            "stationary_fraction_restoring": t.stationary_fraction,
            "per_cycle": [asdict(c) for c in self.per_cycle],
            "engine": self.engine,
        }


def motor_torque_and_speed(traj: Trajectory, profile: Target) -> tuple[np.ndarray, np.ndarray]:
    """(torque [N m], speed [rad/s]) of the motor along traj, both (n,): u and theta' when
    the target drives the pendulum; when it drives the motor angle (a series gait, a
    motor-angle excitation) the joint's k (theta_m - theta) + c (theta_m' - theta') and
    theta_m'."""
    if profile.drives == MOTOR:
        p = traj.params
        return p.k * (traj.theta_m - traj.theta) + p.c * (traj.theta_m_dot - traj.theta_dot), traj.theta_m_dot
    return traj.u, traj.theta_dot


def _window_metrics(traj: Trajectory, profile: Target, sel: np.ndarray, t0_run: float) -> CycleMetrics:
    torque, speed = motor_torque_and_speed(traj, profile)
    t, th, w, u, x, xd, w_motor = (
        a[sel] for a in (traj.t, traj.theta, traj.theta_dot, torque, traj.x, traj.x_dot, speed)
    )
    power = u * w_motor
    # The curve the motor follows: theta for a tracked target, theta_m for a schedule.
    followed = (traj.theta_m[sel], traj.theta_m_dot[sel]) if profile.drives == MOTOR else (th, w)
    th_d, w_d, _ = profile.reference(t - t0_run)
    settled = (t - t0_run) >= TRACKING_SETTLE_S
    err = np.abs(followed[0] - th_d)[settled]
    rate_err = (followed[1] - w_d)[settled]
    restoring = np.asarray(profile.restoring(t - t0_run))
    return CycleMetrics(
        distance_m=float(x[-1] - x[0]),
        max_abs_torque_Nm=float(np.max(np.abs(u))),
        max_abs_angle_rad=float(np.max(np.abs(th))),
        energy_J=float(trapezoid(np.abs(power), t)),
        positive_work_J=float(trapezoid(np.maximum(power, 0.0), t)),
        tracking_rms_rad_per_s=float(np.sqrt(np.mean(rate_err**2))) if rate_err.size else 0.0,
        max_abs_tracking_err_rad=float(np.max(err)) if err.size else 0.0,
        backward_slide_m=float(-np.sum(np.minimum(np.diff(x), 0.0))),
        stationary_fraction=float(np.mean(np.abs(xd[restoring]) < 1e-4)) if restoring.any() else 1.0,
    )


def run_metrics(traj: Trajectory, profile: Target, cycles: int | None = None) -> RunMetrics:
    """Per-cycle and total metrics of a run following `profile` from traj.t[0].

    Args:
        traj: the closed-loop record (either engine).
        profile: the `Target` it followed (time 0 of the target = traj.t[0]).
        cycles: number of whole cycles to report; all the whole cycles in traj if None.
    """
    check_target(profile, "profile")
    if len(traj) < 2:
        raise ValueError(f"trajectory has {len(traj)} samples; need at least 2")
    t0 = float(traj.t[0])
    half = 0.5 * float(np.min(np.diff(traj.t)))  # boundaries are matched to half a sample
    span = traj.t[-1] - t0 + half
    if hasattr(profile, "cycle_edges"):  # a gait with its start-up: cycles of their own lengths
        n = 1
        while profile.cycle_edges(n + 1)[-1] <= span:
            n += 1
        whole = n if profile.cycle_edges(1)[-1] <= span else 0
        edges = profile.cycle_edges(max(whole, 1))
    else:
        whole = int(np.floor(span / profile.period))
        edges = profile.period * np.arange(whole + 1)
    cycles = whole if cycles is None else cycles
    if not (isinstance(cycles, int) and 1 <= cycles <= whole):
        raise ValueError(f"cycles must be an integer in [1, {whole}] for this {traj.duration!r} s run, got {cycles!r}")
    per_cycle = tuple(
        _window_metrics(traj, profile, (traj.t >= t0 + edges[k] - half) & (traj.t <= t0 + edges[k + 1] + half), t0)
        for k in range(cycles)
    )
    total = _window_metrics(traj, profile, np.ones(len(traj), dtype=bool), t0)
    return RunMetrics(
        cycles=cycles,
        total=total,
        per_cycle=per_cycle,
        energy_audit_residual_J=float(energy_audit(traj).residual_J),
        engine=traj.engine,
    )


#: The paper's reported Section V results (SPEC table) -- the paper's numbers, for
#: comparison only, never our output. Distances for one and ten cycles [m], torque [N m],
#: angle [rad], ten-cycle energy [J].
PAPER_SECTION_V = {
    "viscoelastic": {
        "distance_1_cycle_m": 0.0415,
        "distance_10_cycles_m": 0.415278,
        "max_abs_torque_Nm": 0.4582,
        "max_abs_angle_rad": 1.2059,
        "energy_10_cycles_J": 0.5525,
    },
    "pdc": {
        "distance_1_cycle_m": 0.035,
        "distance_10_cycles_m": 0.349335,
        "max_abs_torque_Nm": 0.5037,
        "max_abs_angle_rad": 1.2775,
        "energy_10_cycles_J": 0.6435,
    },
}


def relative_improvements(viscoelastic: dict, pdc: dict) -> dict[str, float | None]:
    """The paper's two ratios from two `summary()`-like dicts [-].

    As the paper computes them (its 15.88 % and 16.46 %), both relative to the
    viscoelastic value: progression (x_v - x_p) / x_v and energy (E_p - E_v) / E_v; also
    the torque saving (u_p - u_v) / u_v. A ratio whose viscoelastic value is 0 (a robot that
    does not move, say) is None: it has no value.
    """

    def ratio(key: str, sign: float) -> float | None:
        v = viscoelastic[key]
        return None if v == 0 else sign * (pdc[key] - v) / v

    return {
        "progression": ratio("distance_m", -1.0),
        "energy": ratio("energy_J", 1.0),
        "max_torque": ratio("max_abs_torque_Nm", 1.0),
    }


def paper_improvements() -> dict[str, float | None]:
    """`relative_improvements` of the paper's own ten-cycle figures (its +15.88 % progression
    and +16.46 % energy claims, recomputed from its reported values)."""
    pv, pp = PAPER_SECTION_V["viscoelastic"], PAPER_SECTION_V["pdc"]
    return relative_improvements(
        {
            "distance_m": pv["distance_10_cycles_m"],
            "energy_J": pv["energy_10_cycles_J"],
            "max_abs_torque_Nm": pv["max_abs_torque_Nm"],
        },
        {
            "distance_m": pp["distance_10_cycles_m"],
            "energy_J": pp["energy_10_cycles_J"],
            "max_abs_torque_Nm": pp["max_abs_torque_Nm"],
        },
    )


def comparison_table(systems: dict[str, dict]) -> str:
    """A text table of our runs (`summary()` dicts by system) beside the paper's values.

    Columns: ours per system, our relative improvement (if both systems ran), then the
    paper's viscoelastic, PDC and improvement. The paper's 10-cycle figures sit beside
    ours whatever our cycle count; the first-cycle distance is compared separately.
    """
    names = [s for s in ("viscoelastic", "pdc", "series") if s in systems]
    both = "viscoelastic" in names and "pdc" in names
    paper = PAPER_SECTION_V
    paper_imp = paper_improvements()
    ours_imp = relative_improvements(systems["viscoelastic"], systems["pdc"]) if both else {}
    n = systems[names[0]]["cycles"]
    rows = [
        (
            "progression, first cycle [cm]",
            lambda s: 100 * s["distance_per_cycle_m"][0],
            lambda k: 100 * paper[k]["distance_1_cycle_m"],
            None,
        ),
        (
            f"progression, {n} cycles (paper: 10) [cm]",
            lambda s: 100 * s["distance_m"],
            lambda k: 100 * paper[k]["distance_10_cycles_m"],
            "progression",
        ),
        ("max |u| [N m]", lambda s: s["max_abs_torque_Nm"], lambda k: paper[k]["max_abs_torque_Nm"], "max_torque"),
        ("max |theta| [rad]", lambda s: s["max_abs_angle_rad"], lambda k: paper[k]["max_abs_angle_rad"], None),
        (
            f"energy, {n} cycles (paper: 10) [J]",
            lambda s: s["energy_J"],
            lambda k: paper[k]["energy_10_cycles_J"],
            "energy",
        ),
        ("positive work [J]", lambda s: s["positive_work_J"], None, None),
        ("backward slide [cm]", lambda s: 100 * s["backward_slide_m"], None, None),
        ("base still in the restoring stroke [%]", lambda s: 100 * s["stationary_fraction_restoring"], None, None),
        ("tracking max |theta - theta_d| [rad]", lambda s: s["max_abs_tracking_err_rad"], None, None),
        ("tracking RMS theta' err [rad/s]", lambda s: s["tracking_rms_rad_per_s"], None, None),
        ("energy audit residual [J]", lambda s: s["energy_audit_residual_J"], None, None),
    ]
    head = (
        ["quantity"]
        + [f"ours {k}" for k in names]
        + (["ours gain"] if both else [])
        + ["paper viscoel.", "paper PDC", "paper gain"]
    )
    lines = []
    for label, ours, pap, imp in rows:
        cells = [label] + [f"{ours(systems[k]):.6g}" for k in names]
        if both:
            value = ours_imp[imp] if imp else None
            cells.append("" if value is None else f"{100 * value:+.2f} %")
        if pap is not None:
            cells += [f"{pap('viscoelastic'):.6g}", f"{pap('pdc'):.6g}"]
        else:
            cells += ["", ""]
        value = paper_imp[imp] if imp else None
        cells.append("" if value is None else f"{100 * value:+.2f} %")
        lines.append(cells)
    widths = [max(len(r[i]) for r in [head] + lines) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
    return "\n".join([fmt(head), "  ".join("-" * w for w in widths)] + [fmt(r) for r in lines])
