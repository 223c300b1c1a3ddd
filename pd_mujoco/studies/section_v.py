"""The paper's Section V closed loop (`scripts/run_cycle.py`): its record (summary.json of
a run folder), its result folder (`write_folder`: the record, the trajectories of
`pd_mujoco.runs` and the two figures) and its results page (section_v.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..analysis.metrics import PAPER_SECTION_V, motor_torque_and_speed
from ..io import atomic_write
from ..runs import save_run
from ..targets.target import MOTOR
from .pages import figure, num, provenance_block, table
from .record import Record, Run, optional, write_summary

__all__ = ["SectionV", "SECTION_V_ROWS", "section_v_rows", "paper_section_v", "write_folder", "plot_cycles"]


def paper_section_v() -> dict:
    """The paper's reported Section V values, labelled as such (the record's `paper`)."""
    return {"note": "the paper's reported Section V values (SPEC table), not ours", **PAPER_SECTION_V}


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


def section_v_rows(record: SectionV) -> list[list[str]]:
    """The Section V table: one row per `SECTION_V_ROWS` entry, a column per system, then
    the paper's values (its ten-cycle figures) per system."""
    systems = list(record.systems)
    paper = record.paper
    rows = []
    for label, key, paper_key, scale in SECTION_V_ROWS:
        f = scale or (lambda x: x)
        row = [label] + [num(f(record.systems[s].get(key))) for s in systems]
        row += [num(f(paper[s][paper_key])) if paper_key and s in paper else "" for s in systems]
        rows.append(row)
    return rows


#: The page's opening paragraphs (`page`), line for line.
_INTRO = """\
`scripts/run_cycle.py` tracks the repaired seven-phase Eq. 8 profile in closed loop
(`pd_mujoco.control.TrackingLaw`) on each system. The paper's columns are its reported
values (ten cycles), quoted for comparison, not computed here.
"""


@dataclass(frozen=True, kw_only=True)
class SectionV(
    Record, kind="run_cycle", page=("section_v.md", "Closed-loop locomotion (the paper's Section V)"), intro=_INTRO
):
    """One `run_cycle.py` run: each system tracking its profile in closed loop.

    Fields: provenance; params (M, m, l, g, mu, k, c in SI); profile ({label: target
    record}); paper (`paper_section_v`); systems ({label: `run_metrics(...).summary()` with
    its lift-off}: distances [m], torques [N m], energies [J], ...); engine; normal_force;
    start ("rest" or "settled"); and where they apply: claimed (the gait file's claimed
    figures), replay_vs_claim (the replay against them), relative_improvements and
    same_profile (both systems run: the paper's ratios, and whether they ran one
    profile)."""

    provenance: dict | None
    params: dict
    profile: dict
    paper: dict = field(default_factory=paper_section_v)
    systems: dict
    engine: str
    normal_force: str
    start: str
    claimed: dict | None = optional()
    replay_vs_claim: dict | None = optional()
    relative_improvements: dict | None = optional()
    same_profile: bool | None = optional()

    def section(self, run: Run, here: Path) -> list[str]:
        lines: list[str] = []
        systems = list(self.systems)
        cycles = {self.systems[k]["cycles"] for k in systems}
        lines += [
            f"## {', '.join(systems)}: {', '.join(map(str, sorted(cycles)))} cycles, engine {self.engine}, "
            f"normal force {self.normal_force}",
            "",
        ]
        lines += provenance_block(self.provenance, run.path)
        header = ["quantity"] + systems + [f"paper: {k}" for k in systems]
        lines += table(header, section_v_rows(self))
        if self.relative_improvements is not None:
            lines += _ratios(self.relative_improvements, self.paper, self.same_profile)
        prof_rows = []
        for k, prof in self.profile.items():
            prof_rows.append(
                [
                    k,
                    ", ".join(f"{name} = {num(v) if isinstance(v, (int, float)) else v}" for name, v in prof.items()),
                ]
            )
        lines += ["Profiles run:", ""] + table(["system", "profile"], prof_rows)
        lines += figure(
            run,
            "fig_one_cycle.png",
            here,
            "The first cycle (cf. the paper's Fig. 9): the robots' theta and x coincide (the wide line under "
            "the dashed one), as both track the same profile; the motor torque (bottom) is where they differ.",
            alt="the first cycle (cf. the paper's Fig. 9)",
        )
        lines += figure(
            run,
            "fig_cycles.png",
            here,
            "All cycles (cf. the paper's Fig. 10): theta and x stay the same for both robots cycle after "
            "cycle, the same distance per cycle; only the torque differs.",
            alt="all cycles (cf. the paper's Fig. 10)",
        )
        return lines


def _ratios(ours: dict, paper: dict, same: Any) -> list[str]:
    """The paper's ratios, ours beside the paper's (computed from its reported values)."""
    pv, pp = paper.get("viscoelastic"), paper.get("pdc")
    theirs = None
    if pv and pp:
        theirs = {
            "progression": (pv["distance_10_cycles_m"] - pp["distance_10_cycles_m"]) / pv["distance_10_cycles_m"],
            "energy": (pp["energy_10_cycles_J"] - pv["energy_10_cycles_J"]) / pv["energy_10_cycles_J"],
        }
    rows = [
        [
            name,
            "-" if ours[key] is None else num(100 * ours[key]),
            num(100 * theirs[key]) if theirs and key in theirs else "",
        ]
        for name, key in (
            ("progression, (x_v - x_p) / x_v", "progression"),
            ("energy saving, (E_p - E_v) / E_v", "energy"),
            ("torque saving, (u_p - u_v) / u_v", "max_torque"),
        )
    ]
    lines = [
        "The paper's ratios, computed the way it computes them (relative to the viscoelastic",
        "robot's value), in %:",
        "",
    ]
    lines += table(["ratio", "ours [%]", "paper [%]"], rows)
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
    return lines


def write_folder(folder: Path, record: SectionV, trajs: dict, profiles: dict) -> None:
    """Write a run's files into an existing, empty `folder`: the trajectories and profiles
    (`pd_mujoco.runs.save_run`), `record` (summary.json) and the two figures (`plot_cycles`)."""
    save_run(folder, trajs, profiles)
    write_summary(folder, record)
    plot_cycles(trajs, profiles, Path(folder) / "fig_one_cycle.png", Path(folder) / "fig_cycles.png")


def plot_cycles(trajs: dict, profiles: dict, path_one: Path, path_all: Path) -> None:
    """fig_one_cycle.png (`path_one`: the first cycle, cf. the paper's Fig. 9) and
    fig_cycles.png (`path_all`: every cycle, cf. Fig. 10) of the runs `trajs` ({system:
    `Trajectory`}) of `profiles` ({system: the target it tracked}): theta, theta' beside the
    target's rate, x and the motor torque against t."""
    import matplotlib.pyplot as plt

    colours = {"viscoelastic": "tab:red", "pdc": "tab:blue", "series": "tab:green"}
    # the robots' theta(t) and x(t) coincide under one profile: a wide line under a dashed one
    lines: dict[str, dict[str, Any]] = {
        "viscoelastic": {"lw": 3.0, "alpha": 0.6},
        "pdc": {"lw": 1.2, "ls": "--"},
        "series": {"lw": 1.2, "ls": ":"},
    }
    for path, one in ((path_one, True), (path_all, False)):
        fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
        for s, tr in trajs.items():
            keep = tr.t <= profiles[s].period if one else slice(None)
            t = tr.t[keep]
            ax[0].plot(t, tr.theta[keep], color=colours[s], label=s, **lines[s])
            ax[1].plot(t, tr.theta_dot[keep], color=colours[s], label=f"{s}", **lines[s])
            ax[1].plot(
                t,
                profiles[s].velocity(t),
                "--",
                color="k",
                lw=0.8,
                label=f"{s} motor-angle rate" if profiles[s].drives == MOTOR else f"{s} target",
            )
            ax[2].plot(t, 100 * tr.x[keep], color=colours[s], label=s, **lines[s])
            ax[3].plot(t, motor_torque_and_speed(tr, profiles[s])[0][keep], color=colours[s], label=s)
        for a, lab in zip(ax, ("theta [rad]", "theta' [rad/s]", "x [cm]", "motor torque [N m]")):
            a.set_ylabel(lab)
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="best")
        ax[-1].set_xlabel("t [s]")
        ax[0].set_title(
            "closed loop, first cycle (cf. paper Fig. 9)" if one else "closed loop, all cycles (cf. paper Fig. 10)"
        )
        fig.tight_layout()
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
        plt.close(fig)
