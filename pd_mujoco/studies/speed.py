"""Speed on command (`scripts/track_speed.py`, issue 29): open loop against the cycle-to-
cycle controller on tiled floors, its summary record (summary.json, kind "track_speed"),
the batch over seeded floors and payloads (on `pd_mujoco.executor`), the plot, and the
results page (speed.md).

One course: the command, the floor (seed, mu range), payload and encoder noise; open loop
and closed loop run on the same floor (`design.speed_control.run_course`). A batch runs the
courses of every floor seed x payload x design, each on a worker, and on each course the
floor oracle too (`design.speed_control.FloorOracle`: it knows the tile under the base and
the payload), the bound on what knowing the floor would buy.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..design.speed_control import (
    Course,
    CourseRun,
    CourseStepper,
    FloorOracle,
    OpenLoop,
    SpeedCommand,
    SpeedController,
    drive,
    run_course,
)
from ..design.speed_family import SpeedFamily, speed_family
from ..engines.mujoco.floor import TiledFloor
from .pages import figure, num, provenance_block, table
from .record import Record, Run

__all__ = [
    "TrackSpeed",
    "course_of",
    "compare",
    "batch",
    "plot_course",
    "default_command",
    "course_stats",
    "segment_errors",
]


def default_command(family: SpeedFamily, cycles: int) -> SpeedCommand:
    """Steps between 50 % and 90 % of the robust maximum: 50 % from cycle 0, 90 % from a
    third of the run, 70 % from two thirds."""
    v = family.robust_speed_m_per_s
    third = max(1, cycles // 3)
    return SpeedCommand(((0, 0.5 * v, 0), (third, 0.9 * v, 0), (2 * third, 0.7 * v, 0)))


def course_of(
    design: str,
    torque_limit_Nm: float,
    command: SpeedCommand | None,
    cycles: int,
    floor_seed: int | None,
    mu_range: tuple[float, float],
    payload: float,
    noise_m: float,
) -> Course:
    """The `Course` of one run (floor_seed None: a uniform floor); the tiles 2-5 cycles'
    distance of the fastest member long."""
    family = speed_family(design, torque_limit_Nm)
    command = default_command(family, cycles) if command is None else command
    floor = None
    if floor_seed is not None:
        reach = 1.2 * cycles * family.max_speed_m_per_s * family.period_s(family.sigma_range[1]) + 0.5
        length = TiledFloor.lengths_for(family.max_speed_m_per_s * family.base.period)
        floor = TiledFloor.generate(floor_seed, length, mu_range, extent_m=reach)
    return Course(family, command, cycles, floor, payload, noise_m, seed=0 if floor_seed is None else floor_seed)


def course_stats(course: Course, run: CourseRun) -> dict:
    """RMS speed error [m/s], final distance error [m], segment means (their errors as
    shares of the command), peak torque [N m] and least normal force [N] of a run."""
    segs = run.segment_means(course.command)
    errors = segment_errors(segs)
    return {
        "rms_error_m_per_s": run.rms_error(),
        "distance_error_m": run.distance_m - run.commanded_distance_m,
        "segments": segs,
        "worst_segment_error": max(errors) if errors else None,
        "peak_torque_Nm": float(np.max(run.peak_torque)),
        "min_normal_force_N": float(np.min(run.min_normal_force)),
    }


def compare(
    course: Course, gain: float, oracle: bool = False, progress: Callable[[int, int], None] | None = None
) -> dict:
    """Open and closed loop on the course (and, if `oracle`, the floor oracle): {"open":
    ..., "closed": ..., ["oracle": ...]}, each its `course_stats` and per-cycle columns, and
    the wall time [s]. `progress(i, n)`, if given, is told the cycles run so far, i of the
    n the loops run in all (e.g. `pd_mujoco.cli.exits.step_progress`'s bar)."""
    start = time.perf_counter()
    out: dict[str, Any] = {}
    loops = 3 if oracle else 2
    policies: list[tuple[str, OpenLoop | SpeedController]] = [
        ("open", OpenLoop(course.family)),
        ("closed", SpeedController(course.family, gain)),
    ]
    for j, (name, policy) in enumerate(policies):
        run = run_course(course, policy, on_step=_cycle_progress(progress, j * course.cycles, loops * course.cycles))
        out[name] = {**course_stats(course, run), "cycles": run.to_dict()}
    if oracle:
        stepper = CourseStepper(course, _cycle_progress(progress, 2 * course.cycles, loops * course.cycles))
        run = drive(stepper, FloorOracle(stepper))
        out["oracle"] = {**course_stats(course, run), "cycles": run.to_dict()}
    if progress is not None:
        progress(loops * course.cycles, loops * course.cycles)
    out["wall_s"] = time.perf_counter() - start
    return out


def _cycle_progress(
    progress: Callable[[int, int], None] | None, before: int, total: int
) -> Callable[[int, Any, Any], None] | None:
    """A `CourseStepper` `on_step(cycle, model, data)` that tells `progress(before + k,
    total)` once a cycle, as cycle k (0-based) begins (None without `progress`)."""
    if progress is None:
        return None
    begun = [-1]

    def on_step(k: int, model: Any, data: Any) -> None:
        if k != begun[0]:
            begun[0] = k
            progress(before + k, total)

    return on_step


def _batch_job(args: tuple) -> dict:
    design, bound, command, cycles, seed, mu_range, payload, noise_m, gain = args
    course = course_of(design, bound, command, cycles, seed, mu_range, payload, noise_m)
    result = compare(course, gain, oracle=True)
    for side in ("open", "closed", "oracle"):
        result[side].pop("cycles")
    return {"design": design, "floor_seed": seed, "payload": payload, **result}


def batch(
    designs: list[str],
    torque_limit_Nm: float,
    command: SpeedCommand | None,
    cycles: int,
    seeds: list[int],
    mu_range: tuple[float, float],
    payloads: list[float],
    noise_m: float,
    gain: float,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Every design x floor seed x payload course of `command` (`default_command` if None),
    open loop, closed loop and the floor oracle (`compare`, per-cycle columns left out), on the Dask `client`'s
    workers (here, in turn, if None). `progress(i, n)`, if given, is told as the i-th of
    the n courses ends (in whatever order they end)."""
    jobs = [
        (d, torque_limit_Nm, command, cycles, s, mu_range, p, noise_m, gain)
        for d in designs
        for s in seeds
        for p in payloads
    ]
    tell = progress or (lambda i, n: None)
    if client is None:
        rows = []
        for j in jobs:
            rows.append(_batch_job(j))
            tell(len(rows), len(jobs))
        return rows
    from distributed import as_completed

    futures = client.map(_batch_job, jobs, pure=False)
    for done, _ in enumerate(as_completed(futures), start=1):
        tell(done, len(jobs))
    return client.gather(futures)


def plot_course(result: dict, floor_scales: list, path: Path, title: str) -> None:
    """Commanded and measured speed per cycle, open and closed loop, over the friction of
    the tile under the base (PNG)."""
    import matplotlib.pyplot as plt

    fig, (ax, floor_ax) = plt.subplots(2, 1, figsize=(8, 5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    closed = result["closed"]["cycles"]
    n = np.arange(1, len(closed["command"]) + 1)
    ax.step(n, 100 * np.array(closed["command"]), where="mid", color="k", label="commanded")
    for side, colour in (("open", "tab:orange"), ("closed", "tab:blue")):
        c = result[side]["cycles"]
        ax.plot(n, 100 * np.array(c["speed"]), "o-", ms=3, color=colour, label=f"{side} loop")
    ax.set_ylabel("speed per cycle [cm/s]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    floor_ax.bar(n, floor_scales, width=1.0, color="tab:brown", alpha=0.6)
    floor_ax.set_ylabel("mu factor")
    floor_ax.set_xlabel("cycle")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: The results page's opening paragraphs (`Record.page`), line for line.
_INTRO = """\
`scripts/track_speed.py` runs a commanded speed on a floor of tiles of random friction, with
a payload and encoder noise, open loop (the member of the speed family for the command) and
closed loop (the cycle-to-cycle controller of `pd_mujoco.design.speed_control`; derivation
in [the speed docs](../speed.md)); a batch also runs the floor oracle, which knows the tile
under the base and the payload (a bound, not a controller a robot could run). Speeds in
cm/s; segment errors: the worst command segment's mean speed from its third cycle, off the
command, in %.
"""

#: The results table's columns (the oracle's, in a batch).
_HEADER = [
    "design",
    "floor",
    "payload",
    "RMS open",
    "RMS closed",
    "closed / open",
    "segment open [%]",
    "segment closed [%]",
    "distance err open [cm]",
    "distance err closed [cm]",
    "peak torque [N m]",
    "least N [N]",
]
_ORACLE_HEADER = ["oracle / open", "segment oracle [%]"]


def _table_rows(rows: list[dict]) -> list[list[str]]:
    out = []
    for r in rows:
        o, c = r["open"], r["closed"]
        row = [
            r["design"],
            num(r["floor_seed"]),
            num(r["payload"]),
            num(100 * o["rms_error_m_per_s"]),
            num(100 * c["rms_error_m_per_s"]),
            num(c["rms_error_m_per_s"] / o["rms_error_m_per_s"]),
            num(100 * (o["worst_segment_error"] or math.nan)),
            num(100 * (c["worst_segment_error"] or math.nan)),
            num(100 * o["distance_error_m"]),
            num(100 * c["distance_error_m"]),
            num(c["peak_torque_Nm"]),
            num(c["min_normal_force_N"]),
        ]
        if "oracle" in r:
            q = r["oracle"]
            row += [
                num(q["rms_error_m_per_s"] / o["rms_error_m_per_s"]),
                num(100 * (q["worst_segment_error"] or math.nan)),
            ]
        out.append(row)
    return out


@dataclass(frozen=True, kw_only=True)
class TrackSpeed(Record, kind="track_speed", page=("speed.md", "Speed on command (issue 29)"), intro=_INTRO):
    """A `track_speed.py` run.

    Fields: provenance; settings (design, torque bound, cycles, command, floor seed(s), mu
    range, payload(s), noise, gain); family (`SpeedFamily.to_dict`); floor (the tiles,
    `TiledFloor.to_dict`, or None; single runs); open, closed (single runs: `course_stats`
    and per-cycle columns; None in a batch); batch (per course: design, floor seed,
    payload, open, closed, wall_s; or None); wall_s (a batch's wall time per worker count
    [s], or the single run's)."""

    provenance: dict | None
    settings: dict
    family: dict
    floor: dict | None
    open: dict | None
    closed: dict | None
    batch: list | None
    wall_s: dict

    def section(self, run: Run, here: Path) -> list[str]:
        st = self.settings
        seeds = st["floor_seed"] if isinstance(st["floor_seed"], list) else [st["floor_seed"]]
        kind = f"{len(self.batch)} courses" if self.batch else "one course"
        lines = [
            f"## {kind}: floors {num(seeds[0])}-{num(seeds[-1])}, mu x {num(st['mu_range'][0])}-"
            f"{num(st['mu_range'][1])}",
            "",
        ]
        lines += provenance_block(self.provenance, run.path)
        lines += [
            f"Bound {num(st['torque_limit_Nm'])} N m, {num(st['cycles'])} cycles, encoder noise "
            f"{num(1000 * st['noise_m'])} mm, gain {num(st['gain'])}; " + _command_text(st["command"]),
            "",
        ]
        if self.batch:
            lines += table(_HEADER + _ORACLE_HEADER * ("oracle" in self.batch[0]), _table_rows(self.batch))
            lines += _batch_summary(self.batch, float(st["torque_limit_Nm"]))
            walls = ", ".join(f"{k} worker(s) {num(v)} s" for k, v in self.wall_s.items())
            lines += [f"Wall time of the batch: {walls}.", ""]
        else:
            assert self.open is not None and self.closed is not None
            row = {"design": st["design"], "floor_seed": st["floor_seed"], "payload": st["payload"]}
            lines += table(_HEADER, _table_rows([{**row, "open": self.open, "closed": self.closed}]))
        return lines + figure(run, "speed.png", here, "commanded and measured speed per cycle, open and closed loop")


def _command_text(command: list | None) -> str:
    if command is None:
        return "the default command: 50 %, from a third of the run 90 %, from two thirds 70 % of the robust maximum."
    steps = ", ".join(
        f"{num(100 * c['speed_m_per_s'])} cm/s from cycle {num(c['start_cycle'])}"
        + (f" (ramp {num(c['ramp_cycles'])})" if c["ramp_cycles"] else "")
        for c in command
    )
    return f"command: {steps}."


def segment_errors(segments: list[dict]) -> list[float]:
    """|mean / command - 1| [-] of each command segment (`CourseRun.segment_means`) that
    has a mean."""
    return [abs(g["mean_m_per_s"] / g["command_m_per_s"] - 1) for g in segments if g["mean_m_per_s"] is not None]


def _batch_summary(rows: list[dict], bound: float) -> list[str]:
    lines = []
    sides = ("open", "closed", "oracle") if "oracle" in rows[0] else ("open", "closed")
    for design in sorted({r["design"] for r in rows}):
        mine = [r for r in rows if r["design"] == design]
        figures = []
        for side in sides:
            ratio = [r[side]["rms_error_m_per_s"] / r["open"]["rms_error_m_per_s"] for r in mine]
            seg = [e for r in mine for e in segment_errors(r[side]["segments"])]
            within = sum(1 for v in seg if v <= 0.03)
            text = f"{side}: segments within 3 % {within} of {len(seg)} (median {num(100 * float(np.median(seg)))} %)"
            if side != "open":
                halved = sum(1 for v in ratio if v <= 0.5)
                text += (
                    f", RMS error / open loop's median {num(float(np.median(ratio)))}, at most 0.5 on {halved} of "
                    f"{len(mine)} courses"
                )
            figures.append(text)
        peak = max(max(r[side]["peak_torque_Nm"] for side in sides) for r in mine)
        least = min(min(r[side]["min_normal_force_N"] for side in sides) for r in mine)
        lines.append(
            f"- **{design}**: {'; '.join(figures)}; peak torque {num(peak)} N m ({num(peak / bound)} x the bound); "
            f"least normal force {num(least)} N."
        )
    return [*lines, ""]
