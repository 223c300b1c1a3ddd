"""A gait study written to its folder (`write_study`):

- `summary.json`: the study's record (`pd_mujoco.studies.gaits.GaitStudy`);
- `gait_<design>_<bound>Nm.json`: each optimum with its claimed figures (`claims`: the
  settled start state, the evaluator's per-cycle figures from rest, the motor), its start-up
  cycles ("startup") and provenance, runnable with `run_cycle.py --profile`;
- `front.csv` / `front.png`: best speed against the torque bound, and speed against cost
  of transport (with the NSGA-II fronts when asked), the default gaits marked;
- `gaits.png`: theta(t), motor torque and x(t) of each design's optimum at one bound over
  its last two settled cycles, from its saturated MuJoCo re-run.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ...design.gait_eval import GaitResult
from ...design.study import Level, Study
from ...io import atomic_path, atomic_write
from ..record import write_summary
from .assembly import envelope, finite, gait_file_name, study_record

__all__ = ["write_study", "claims"]


_COLOURS = {"pdc": "tab:blue", "viscoelastic": "tab:red", "series": "tab:green"}


def claims(level: Level) -> dict:
    """The figures a gait file carries for `run_cycle.py` to compare a replay with."""
    r = level.result
    assert r is not None  # a level with an answer
    th, w, v = r.start_state
    return {
        "torque_limit_Nm": level.torque_limit_Nm,
        "motor": level.problem.motor.as_dict(),
        "settled_start_state": {"theta_rad": th, "theta_dot_rad_per_s": w, "x_dot_m_per_s": v},
        "cycles_to_99": r.cycles_to_99,
        "spectral_radius": r.dominant_multiplier,
        "observed_contraction": r.observed_contraction,
        "settled": {
            "speed_m_per_s": r.speed_m_per_s,
            "distance_per_cycle_m": r.distance_per_cycle_m,
            "peak_torque_Nm": r.peak_torque_Nm,
        },
        "from_rest": {
            "cycles": r.from_rest_cycles,
            "speed_m_per_s": r.from_rest_speed_m_per_s,
            "per_cycle_distance_m": list(r.cycle_distances_m),
            "per_cycle_peak_torque_Nm": list(r.cycle_peak_torques_Nm),
            "peak_torque_Nm": r.from_rest_peak_torque_Nm,
        },
        "from_rest_with_startup": level.startup_figures.get("with"),
    }


def _front_rows(study: Study):
    for d, levels in study.levels.items():
        g, r = study.defaults[d]
        yield {"design": d, "kind": "default_eq8", "torque_limit_Nm": "", **_row(r)}
        for lv in levels:
            if lv.result is not None:
                yield {"design": d, "kind": "best", "torque_limit_Nm": lv.torque_limit_Nm, **_row(lv.result)}
            for _, fr in lv.front:
                yield {"design": d, "kind": "front", "torque_limit_Nm": lv.torque_limit_Nm, **_row(fr)}


def _row(r: GaitResult) -> dict:
    return {
        "speed_m_per_s": r.speed_m_per_s,
        "from_rest_speed_m_per_s": r.from_rest_speed_m_per_s,
        "cost_of_transport": finite(r.cost_of_transport),
        "peak_torque_Nm": r.from_rest_peak_torque_Nm,
        "distance_per_cycle_m": r.distance_per_cycle_m,
        "period_s": r.period_s,
        "energy_per_cycle_J": r.energy_per_cycle_J,
        "min_normal_force_N": r.from_rest_min_normal_force_N,
    }


def _plot_front(study: Study, path: Path) -> None:
    import matplotlib
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 5.6))
    ringed = False  # one legend entry for the n.c. rings of all designs
    for d, levels in study.levels.items():
        c = _COLOURS[d]
        pts = [
            (lv.torque_limit_Nm, lv.result.speed_m_per_s, lv.result.from_rest_speed_m_per_s, lv.report.converged)
            for lv in levels
            if lv.result is not None
        ]
        if pts:
            u, v, w, ok = zip(*pts)
            a.plot(u, 100 * np.array(v), "o-", color=c, label=f"{d}: settled")
            a.plot(u, 100 * np.array(w), "s--", color=c, ms=4, alpha=0.7, label=f"{d}: first cycles from rest")
            bad = [(x, y) for x, y, k in zip(u, v, ok) if not k]
            if bad:
                x, y = zip(*bad)
                ring = "n.c. (not converged): the run's independent searches disagree" if not ringed else None
                a.plot(x, 100 * np.array(y), "o", mfc="none", mec="k", ms=11, label=ring)
                ringed = True
            cots = [
                (lv.result.cost_of_transport, lv.result.speed_m_per_s)
                for lv in levels
                if lv.result is not None and math.isfinite(lv.result.cost_of_transport)
            ]
            if cots:
                x, y = zip(*cots)
                b.plot(x, 100 * np.array(y), "o", color=c, ms=7, label=f"{d}: optimum per bound")
        env = envelope(levels)
        if env:
            x, y = zip(*env)
            b.plot(
                x, 100 * np.array(y), ".-", color=c, alpha=0.6, lw=0.8, label=f"{d}: fastest at each cost (all bounds)"
            )
        _, r = study.defaults[d]
        a.plot(
            [r.from_rest_peak_torque_Nm],
            [100 * r.speed_m_per_s],
            "x",
            color=c,
            ms=10,
            mew=2,
            label=f"{d}: default Eq. 8 profile",
        )
        if math.isfinite(r.cost_of_transport):
            b.plot([r.cost_of_transport], [100 * r.speed_m_per_s], "x", color=c, ms=10, mew=2)
    a.set_xlabel("peak motor torque bound [N m]  (x: the default profile's peak torque)")
    a.set_ylabel("mean speed [cm/s]")
    a.set_title(f"best speed under a torque bound ({study.settings['family']} gaits)")
    b.set_xlabel("cost of transport E / ((M + m) g d) [-]")
    b.set_ylabel("mean speed [cm/s]")
    b.set_xscale("log")
    b.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    b.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    b.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # the log axis' minor labels overlap
    b.set_title("speed against cost of transport")
    for ax in (a, b):  # the legends below the axes, where they cover no point
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)


def _plot_gaits(study: Study, path: Path, bound_index: int) -> None:

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    u = study.settings["bounds_Nm"][bound_index]
    for d, levels in study.levels.items():
        lv = levels[bound_index]
        if lv.check is None:
            continue
        tr, torque = lv.check.saturated.trajectory, lv.check.saturated.torque
        t0 = tr.t[-1] - 2 * lv.gait.period  # the last two (settled) cycles
        keep = tr.t >= t0
        c = _COLOURS[d]
        ax[0].plot(tr.t[keep] - t0, tr.theta[keep], color=c, label=d)
        if d == "series":
            ax[0].plot(tr.t[keep] - t0, tr.theta_m[keep], "--", color=c, lw=0.8, label="series: motor angle")
        ax[1].plot(tr.t[keep] - t0, torque[keep], color=c, label=d)
        ax[2].plot(tr.t[keep] - t0, 100 * (tr.x[keep] - tr.x[keep][0]), color=c, label=d)
    for a, lab in zip(ax, ("theta [rad]", "motor torque [N m]", "x [cm]")):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    ax[1].axhline(u, color="k", lw=0.7, ls=":")
    ax[1].axhline(-u, color="k", lw=0.7, ls=":")
    ax[-1].set_xlabel("t [s] (from the start of the last two settled cycles)")
    ax[0].set_title(f"each design's fastest gait at |torque| <= {u:g} N m: re-run in MuJoCo from rest, saturated")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)


def write_study(study: Study, folder: Path, provenance: dict | None = None) -> None:
    """Write the study's files into an existing, empty `folder` (module docstring);
    `provenance` goes into summary.json and each gait file."""
    folder = Path(folder)
    write_summary(folder, study_record(study, provenance))
    for levels in study.levels.values():
        for lv in levels:
            if lv.gait is not None:
                extra: dict = {"startup": lv.startup.to_dict()}
                if provenance is not None:
                    extra["provenance"] = {
                        **provenance,
                        "study": {
                            k: study.settings.get(k) for k in ("objective", "seed", "robust", "budget_per_answer")
                        },
                    }
                lv.gait.save(folder / gait_file_name(lv.design, lv.torque_limit_Nm), claimed=claims(lv), **extra)
            rep = lv.report
            if rep.relaxed_gait is not None and rep.relaxed_speed > (lv.result.speed_m_per_s if lv.result else 0):
                rep.relaxed_gait.save(folder / gait_file_name(lv.design, lv.torque_limit_Nm, relaxed=True))
    rows = list(_front_rows(study))
    with atomic_path(folder / "front.csv") as out_tmp, open(out_tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _plot_front(study, folder / "front.png")
    _plot_gaits(study, folder / "gaits.png", bound_index=len(study.settings["bounds_Nm"]) - 1)
