"""Main job: the closed-loop Eq. 8 locomotion of the viscoelastic robot and the PDC (Section V).

With no arguments: ten cycles of each system at the paper's parameters, both tracking the
default profile (`Profile.designed_for(Params.paper())`), on MuJoCo; prints one table beside the
paper's reported values and writes runs/run_cycle-<timestamp>/ with summary.json,
trajectory_<system>.csv and the plots fig_one_cycle.png (like the paper's Fig. 9) and
fig_cycles.png (like Fig. 10).

  --profile FILE.json   one profile object (both systems), or {"viscoelastic": {...},
                        "pdc": {...}} (each system its own; a missing one takes the default),
                        or a gait file of scripts/optimize_gait.py (pd_mujoco.targets.gait: its own
                        design; a pdc or viscoelastic gait may also run on --system both,
                        a series gait drives the motor angle open loop)
  --start rest|settled  where a run starts: from rest, or (a gait file of optimize_gait.py)
                        at the settled start state it carries (default: settled for a gait
                        file, rest for an Eq. 8 profile). A gait file's run is saturated at
                        its torque bound, and its claimed figures (the settled cycle's, or
                        the per-cycle distances from rest) print beside the replayed ones.
  --param NAME=VALUE    any Params field (M m l g mu k c) or lambda_ rho nu; repeatable
  --contact NAME=VALUE  a ContactSettings field of the MuJoCo model (e.g. timestep=0.00025) or
                        preset=NAME, as crossval.py's; repeatable (its timestep is the run's)
  --video FILE.mp4      also render the run (frame size --video-size WIDTHxHEIGHT, rate
                        --video-fps), the target's phase overlaid where it has phases
Bad flags or values (each numeric one within `pd_mujoco.checks.RANGES`, a robot the engines
cannot represent refused with the reason), a run whose memory or disk need exceeds what is
available, an existing --video without --force, a run that diverges, or (--engine
exact) a base that leaves the floor: one line on stderr, exit status 2, no output
folder. --force replaces only a folder this package wrote (never ., .., the home folder).
Ctrl-C or SIGTERM: one line, exit status 130. A MuJoCo run whose base leaves the floor is kept, with a warning line
and the lift-off intervals in summary.json.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

from pd_mujoco import Params, checks
from pd_mujoco.analysis.metrics import comparison_table, relative_improvements, run_metrics
from pd_mujoco.cli.exits import command, progress_bar, warn
from pd_mujoco.cli.parsing import (
    CONTACT_FIELDS,
    OneLineParser,
    add_name_values,
    add_run_folder_flags,
    contact_settings,
    param_overrides,
    run_folder,
)
from pd_mujoco.control import TRACKING_ENGINES, run_cycles
from pd_mujoco.design.mujoco_check import rest_state
from pd_mujoco.engines.exact import NORMAL_FORCES, NegativeNormalForce
from pd_mujoco.engines.mujoco.run import ROW_BYTES, SimulationDiverged
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.folders import claim_file, claim_folder, note_written, staged_folder
from pd_mujoco.io import read_input
from pd_mujoco.motor import Motor
from pd_mujoco.params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS, SYSTEMS
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.section_v import SectionV, write_folder
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.gait import Gait, design_system
from pd_mujoco.targets.records import target_from_dict
from pd_mujoco.targets.started_gait import StartedGait
from pd_mujoco.targets.target import PENDULUM

matplotlib.use("Agg")  # a command writes files and never opens a window

#: Memory per recorded row and system [bytes]: the record, plus the CSV table (13 columns)
#: and the two profile columns while it is written.
BYTES_PER_ROW = ROW_BYTES + 15 * 8
#: Disk per recorded row and system in trajectory_<system>.csv (13 numbers as repr) [bytes].
CSV_BYTES_PER_ROW = 13 * 24


def _parse(argv):
    ap = OneLineParser(prog="run_cycle.py", description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=10, help="cycles per system (default 10)")
    ap.add_argument(
        "--system", choices=("viscoelastic", "pdc", "series", "both"), help="default: both, or a gait file's own design"
    )
    add_name_values(ap, "--param", help=f"override a parameter: {', '.join(PARAM_FIELDS + NONDIMENSIONAL_FIELDS)}")
    add_name_values(ap, "--contact", help="override a ContactSettings field: " + ", ".join(CONTACT_FIELDS))
    ap.add_argument("--profile", type=Path, help="profile JSON (one object, or one per system)")
    ap.add_argument(
        "--start",
        choices=("rest", "settled"),
        help="start from rest or at a gait file's settled start state (default: settled for a gait "
        "file, rest for an Eq. 8 profile)",
    )
    ap.add_argument(
        "--engine",
        choices=TRACKING_ENGINES,
        default="mujoco",
        help="mujoco or exact (the stick-slip ODE)",
    )
    ap.add_argument(
        "--normal-force",
        choices=NORMAL_FORCES,
        default="newtonian",
        help="normal-force variant (SPEC); 'paper' needs --engine exact",
    )
    add_run_folder_flags(ap, "run_cycle", "replace an existing output folder (and --video file)")
    ap.add_argument(
        "--video-size",
        default=None,
        metavar="WIDTHxHEIGHT",
        help="--video frame size [px], each even (default 640x480)",
    )
    ap.add_argument("--video-fps", type=float, default=None, help="--video frames per second (default 30)")
    ap.add_argument(
        "--video",
        type=Path,
        metavar="FILE.mp4",
        help="also render the run to this video (refused if it exists, unless --force)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress bar, no table")
    return ap, ap.parse_args(argv)


def _load_target(d, where: str):
    """The target a --profile object records: a `Gait` (a gait object) or a `Profile` (an
    Eq. 8 profile object)."""
    if d == {}:  # would silently run the default profile
        raise ValueError(f"--profile {where}: an empty object names no profile parameter")
    try:
        return target_from_dict(d)
    except ValueError as e:
        raise ValueError(f"--profile {where}: {e}") from None


def _claims(path: Path | None) -> dict | None:
    """The claimed figures a gait file of optimize_gait.py carries, or None."""
    if path is None:
        return None
    d = _read_profile(path)
    return Gait.claims_of(d) if Gait.is_gait_dict(d) else None


def _read_profile(path: Path):
    """The JSON of --profile, read as an input file (`io.read_input`: a regular file, capped)."""
    try:
        return json.loads(read_input(path, f"--profile {str(path)!r}"))
    except json.JSONDecodeError as e:
        raise ValueError(f"--profile {str(path)!r}: {e}") from None


def _profiles(path: Path | None, system: str | None) -> dict:
    """{run label: Target}; the labels are systems, or "series" for a series gait."""
    if path is None:
        if system == "series":
            raise ValueError("--system series needs --profile with a series gait file (scripts/optimize_gait.py)")
        default = Profile.designed_for(Params.paper())
        return {s: default for s in (SYSTEMS if system in (None, "both") else (system,))}
    d = _read_profile(path)
    where = repr(str(path))
    if Gait.is_gait_dict(d):
        gait = _load_target(d, where)
        if system in (None, gait.design):
            return {gait.design: gait}
        if gait.design == "series" or system == "series":
            raise ValueError(f"--profile {where} is a {gait.design} gait; it cannot run as --system {system}")
        return {s: gait for s in (SYSTEMS if system == "both" else (system,))}
    systems = SYSTEMS if system in (None, "both") else (system,)
    if "series" in systems:
        raise ValueError(f"--system series needs a series gait file, and {where} is an Eq. 8 profile")
    if isinstance(d, dict) and set(d) & set(SYSTEMS):
        unknown = sorted(set(d) - set(SYSTEMS))
        if unknown:
            raise ValueError(f"--profile {where}: unknown system {unknown[0]!r}")
        return {s: _load_target(d[s], where) if s in d else Profile.designed_for(Params.paper()) for s in systems}
    return {s: _load_target(d, where) for s in systems}


def _video_frames(size: str, fps) -> dict:
    """{"width", "height", "fps"} of --video-size WIDTHxHEIGHT and --video-fps, each within
    `checks.RANGES` (and the sizes even, as h264 needs)."""
    width, sep, height = size.partition("x")
    if not sep or not width.strip().isdigit() or not height.strip().isdigit():
        raise ValueError(f"--video-size {size!r}: expected WIDTHxHEIGHT in pixels, e.g. 640x480")
    frames = {
        "width": checks.in_range("--width", int(width), label="--video-size width"),
        "height": checks.in_range("--height", int(height), label="--video-size height"),
        "fps": checks.in_range("--fps", fps, label="--video-fps"),
    }
    odd = [k for k in ("width", "height") if frames[k] % 2]
    if odd:
        raise ValueError(f"--video-size {odd[0]} = {frames[odd[0]]} must be even (h264 needs even sizes)")
    return frames


def replay_vs_claim(claimed: dict, distances: list, peak: float, start: str, startup: bool = False) -> dict:
    """The replay's per-cycle distances and peak torque beside the optimiser's claim: the
    settled distance per cycle (start settled) or the per-cycle distances from rest (after
    the gait's start-up cycles, if it ran them)."""
    if start == "settled":
        want = [claimed["settled"]["distance_per_cycle_m"]] * len(distances)
        want_peak = claimed["settled"]["peak_torque_Nm"]
    else:
        rest = (claimed.get("from_rest_with_startup") if startup else None) or claimed["from_rest"]
        rest = rest["per_cycle_distance_m"]
        n = min(len(rest), len(distances))
        distances, want = distances[:n], rest[:n]
        want_peak = max(claimed["from_rest"]["per_cycle_peak_torque_Nm"][:n])
    err = [(d - w) / abs(w) if w else None for d, w in zip(distances, want)]
    return {
        "start": start,
        "claimed_distance_per_cycle_m": want,
        "replayed_distance_per_cycle_m": list(distances),
        "rel_err_per_cycle": err,
        "max_abs_rel_err": max((abs(e) for e in err if e is not None), default=None),
        "claimed_peak_torque_Nm": want_peak,
        "replayed_peak_torque_Nm": peak,
    }


def replay_table(cmp: dict) -> str:
    """The replay beside the claim, one line per cycle."""
    lines = [
        f"replay from {cmp['start']} against the optimiser's claim:",
        f"{'cycle':>5} {'claimed [cm]':>13} {'replayed [cm]':>14} {'error':>8}",
    ]
    for k, (w, d, e) in enumerate(
        zip(cmp["claimed_distance_per_cycle_m"], cmp["replayed_distance_per_cycle_m"], cmp["rel_err_per_cycle"]), 1
    ):
        lines.append(f"{k:>5} {100 * w:>13.4f} {100 * d:>14.4f} {'' if e is None else f'{100 * e:+.2f}%':>8}")
    lines.append(
        f"peak torque: claimed {cmp['claimed_peak_torque_Nm']:.4f} N m, replayed "
        f"{cmp['replayed_peak_torque_Nm']:.4f} N m"
    )
    return "\n".join(lines)


@command("run_cycle.py")
def main(argv: list[str] | None = None) -> int:
    _, args = _parse(argv)
    checks.in_range("--cycles", args.cycles)
    params = param_overrides(args.param)
    contact = contact_settings(args.contact)
    profiles = _profiles(args.profile, args.system)
    systems = tuple(profiles)
    own = len(systems) == 1 and isinstance(profiles[systems[0]], Gait) and profiles[systems[0]].design == systems[0]
    claimed = _claims(args.profile) if own else None  # a claim holds for the gait's own design only
    gait_file = any(isinstance(pr, Gait) for pr in profiles.values())
    start = args.start or ("settled" if gait_file and claimed is not None else "rest")
    if start == "settled" and claimed is None:
        raise ValueError(
            "--start settled needs a gait file of optimize_gait.py run on its own design (it "
            "carries the settled start state); "
            f"{'--profile ' + repr(str(args.profile)) if args.profile else 'the default profile'}"
            f"{' on --system ' + args.system if args.system else ''} has none; use --start rest"
        )
    if args.normal_force != "newtonian" and args.engine != "exact":
        raise ValueError(
            f"--normal-force {args.normal_force} needs --engine exact (MuJoCo computes the newtonian normal force)"
        )
    rows = sum(args.cycles * profiles[s].period / contact.timestep + 1 for s in systems)
    period = max(profiles[s].period for s in systems)
    checks.check_memory(
        rows * BYTES_PER_ROW,
        f"--cycles {args.cycles} of a {period:.4g} s profile period ({rows:.4g} rows)",
        "run fewer cycles or a shorter period",
    )
    for flag, value in (("--video-size", args.video_size), ("--video-fps", args.video_fps)):
        if value is not None and args.video is None:
            raise ValueError(f"{flag} sets the --video file's frames; without --video it does nothing")
    frames = _video_frames(args.video_size or "640x480", 30.0 if args.video_fps is None else args.video_fps)
    video = None
    if args.video is not None:
        video = claim_file(args.video, force=args.force, flag="--video", suffix=".mp4")
    out = claim_folder(run_folder(args, "run_cycle"), force=args.force)
    checks.check_disk(
        rows * CSV_BYTES_PER_ROW, out.path.parent, f"--cycles {args.cycles} ({rows:.4g} CSV rows)", "run fewer cycles"
    )  # a refusal releases the claim (run_main)

    trajs, summaries = {}, {}
    for s in systems:
        prof = profiles[s]
        if not args.quiet:
            print(
                f"{s}: profile "
                + ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in prof.to_dict().items())
            )
        bar = None if args.quiet else progress_bar(total=1, desc=s, unit="step", delay=1.0, leave=False)

        def on_step(i, n, bar=bar):
            if bar is not None and i > bar.n:
                bar.total = n
                bar.update(i - bar.n)

        motor = None
        if isinstance(prof, Gait):
            if start == "settled":
                assert claimed is not None  # checked above: --start settled needs a claim
                st = claimed["settled_start_state"]
                start_state = (st["theta_rad"], st["theta_dot_rad_per_s"], 0.0, st["x_dot_m_per_s"])
            else:
                start_state = rest_state(prof)
                startup = prof.startup_of(_read_profile(args.profile)) if args.profile else ()
                if startup:  # from rest, the gait's start-up cycles first
                    prof = profiles[s] = StartedGait(prof, startup)
            if claimed and claimed.get("motor") and prof.drives == PENDULUM:
                motor = Motor.from_dict(claimed["motor"])
        else:
            start_state = None
        bound = claimed.get("torque_limit_Nm") if (claimed and prof.drives == PENDULUM) else None
        setup = RunSetup(
            params,
            cycles=args.cycles,
            system=design_system(s),
            contact=contact,
            torque_limit_Nm=bound,
            motor=motor,
            start=start_state,
            normal_force=args.normal_force,
            engine=args.engine,
        )
        try:
            tr = run_cycles(setup, prof, on_step=on_step)
        except NegativeNormalForce as e:
            raise ValueError(f"{s}: {e} (the exact engine stops there; --engine mujoco simulates the hop)") from None
        except SimulationDiverged as e:
            raise ValueError(f"{s}: {e}") from None
        finally:
            if bar is not None:
                bar.close()
        tr.info["cycles"] = args.cycles
        trajs[s] = tr
        summaries[s] = run_metrics(tr, prof, args.cycles).summary()
        summaries[s]["liftoff"] = tr.liftoff_summary()
        iv = tr.liftoff_intervals
        if len(iv):
            warn(
                "run_cycle.py",
                f"{s}: the base left the floor {len(iv)} time(s), {tr.liftoff_summary()['time_off_floor_s']:.4g} s "
                f"in all, first at t = {iv[0, 0]:.4g} s (MuJoCo simulated the hops; intervals in summary.json)",
            )

    s0, both = systems[0], set(systems) == set(SYSTEMS)
    record = SectionV(
        provenance=provenance("run_cycle.py", argv),
        params=params.as_dict(),
        profile={s: profiles[s].to_dict() for s in systems},
        systems=summaries,
        engine=args.engine,
        normal_force=args.normal_force,
        start=start,
        claimed=claimed,
        replay_vs_claim=None
        if claimed is None
        else replay_vs_claim(
            claimed,
            summaries[s0]["distance_per_cycle_m"],
            summaries[s0]["max_abs_torque_Nm"],
            start,
            startup=isinstance(profiles[s0], StartedGait),
        ),
        relative_improvements=relative_improvements(summaries["viscoelastic"], summaries["pdc"]) if both else None,
        same_profile=profiles["viscoelastic"] == profiles["pdc"] if both else None,
    )

    with staged_folder(out) as tmp:
        write_folder(tmp, record, trajs, profiles)

    if video is not None:
        from pd_mujoco.viz.video import write_run_video

        write_run_video(
            {design_system(s): tr for s, tr in trajs.items()}, video.path, profile=profiles[systems[0]], **frames
        )
        video.release()
        note_written(args.video)

    if not args.quiet:
        print(comparison_table(summaries))
        if record.replay_vs_claim is not None:
            print(replay_table(record.replay_vs_claim))
        if record.same_profile:
            print(
                "Both systems ran the same profile: with the newtonian normal force the base's motion depends "
                "on theta(t) alone, so equal distances are expected; the joint changes torque and energy."
            )
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
