"""Render a locomotion run to mp4 (and optional PNG stills), off-screen.

    render_video.py --run DIR --out run.mp4           # a run_cycle.py --out DIR folder
    render_video.py --cycles 3 --out fresh.mp4        # run afresh (Eq. 8 profile, closed loop)
    render_video.py --cycles 3 --contact preset=precise --out fresh.mp4   # with other contact settings

`--system both` (default) draws the viscoelastic robot and the PDC side by side; `--system series`
draws the series-gait run of a `run_cycle.py --profile SERIES_GAIT.json --out DIR` folder. Bad sizes
(odd, or outside the table of ranges of `pd_mujoco.checks`), an unknown camera or system, an
existing --out without --force, a symbolic link, an unwritable path, or a recorded run with
non-finite rows end with one line on stderr and exit status 2, and nothing is written.
--out is locked while it is written (a second run onto it is refused). Ctrl-C or SIGTERM:
one line, exit status 130; the video and each still appear whole or not at all. On a
terminal (not with --quiet) a fresh run (--cycles) shows a progress bar per system, and the
video one of its frames.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

from pd_mujoco import checks
from pd_mujoco.cli.exits import command, progress_bar, step_progress
from pd_mujoco.cli.parsing import CONTACT_FIELDS, OneLineParser, add_name_values, contact_settings
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.mujoco.model import ContactSettings
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.folders import claim_file, note_written
from pd_mujoco.params import SYSTEMS, Params
from pd_mujoco.runs import RUN_LABELS, load_run
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.target import Target
from pd_mujoco.viz import render, video

matplotlib.use("Agg")  # a command writes files and never opens a window


def _parse(argv):
    ap = OneLineParser(prog="render_video.py", description=__doc__.splitlines()[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", type=Path, help="folder written by run_cycle.py --out DIR")
    src.add_argument("--cycles", type=int, help="run afresh: N cycles of the Eq. 8 profile in closed loop")
    ap.add_argument(
        "--system",
        default="both",
        help="viscoelastic, pdc, both (side by side) or series (a --run folder of a series gait)",
    )
    ap.add_argument("--camera", default="track", help=f"one of {', '.join(render.CAMERAS)}")
    ap.add_argument("--fps", type=float, default=30.0, help="frames per second")
    ap.add_argument("--width", type=int, default=640, help="video width [px], even")
    ap.add_argument("--height", type=int, default=480, help="video height [px], even")
    ap.add_argument("--out", type=Path, required=True, help="the .mp4 to write")
    ap.add_argument("--stills", default="", help="comma-separated times [s] of PNG stills, written beside --out")
    ap.add_argument("--no-trace", action="store_true", help="do not draw the base's path")
    ap.add_argument("--no-shadows", action="store_true", help="skip shadows (faster on a CPU-only Mesa)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing --out")
    ap.add_argument("--quiet", action="store_true", help="no progress bar (none either when stderr is not a terminal)")
    add_name_values(
        ap, "--contact", help="--cycles: override a ContactSettings field of the run: " + ", ".join(CONTACT_FIELDS)
    )
    return ap.parse_args(argv)


def _stills(text: str) -> list[float]:
    try:
        return [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"--stills {text!r}: expected comma-separated times in seconds") from None


def _fresh_run(cycles: int, systems, contact: ContactSettings, quiet: bool) -> tuple[dict, Target]:
    """Each system's fresh run (the paper's robot tracking the Eq. 8 profile designed for it,
    MuJoCo, closed loop), with a progress bar per system: ({system: Trajectory}, profile)."""
    params = Params.paper()
    profile = Profile.designed_for(params)
    trajectories = {}
    for system in systems:
        with progress_bar(total=1, desc=system, unit="step", delay=1.0, leave=False, quiet=quiet) as bar:
            setup = RunSetup(params, cycles=cycles, system=system, contact=contact)
            trajectories[system] = run_cycles(setup, profile, on_step=step_progress(bar))
    return trajectories, profile


@command("render_video.py")
def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    systems = {"both": SYSTEMS, **{s: (s,) for s in RUN_LABELS}}.get(args.system)
    if systems is None:
        raise ValueError(f"--system must be viscoelastic, pdc, both or series, got {args.system!r}")
    if args.system == "series" and args.run is None:
        raise ValueError(
            "--system series needs --run DIR (a run_cycle.py run of a series gait file); --cycles "
            "runs the Eq. 8 profile, which drives the pendulum"
        )
    if args.contact and args.run is not None:
        raise ValueError("--contact sets the contact of a fresh run (--cycles); a --run folder has run already")
    contact = contact_settings(args.contact)
    for flag in ("--fps", "--width", "--height") + (("--cycles",) if args.cycles is not None else ()):
        checks.in_range(flag, getattr(args, flag[2:]))
    render.check_video_args(args.out, fps=args.fps, width=args.width, height=args.height, camera=args.camera)
    stills = _stills(args.stills)
    out = claim_file(args.out, force=args.force, suffix=".mp4")
    if args.run is not None:
        trajectories, profile = load_run(args.run, systems)
    else:
        trajectories, profile = _fresh_run(args.cycles, systems, contact, args.quiet)
    for system, traj in trajectories.items():  # checked before any file is written
        bad = [t for t in stills if not traj.t[0] <= t <= traj.t[-1]]
        if bad:
            raise ValueError(f"--stills time {bad[0]!r} s is outside the {system} run [0, {traj.t[-1]:.3f}] s")
    view = dict(camera=args.camera, trace=not args.no_trace, shadows=not args.no_shadows)
    with progress_bar(total=1, desc="video", unit="frame", delay=1.0, leave=False, quiet=args.quiet) as bar:
        video.write_run_video(
            trajectories,
            out.path,
            fps=args.fps,
            width=args.width,
            height=args.height,
            profile=profile,
            on_frame=step_progress(bar),
            **view,
        )
    out.release()
    note_written(args.out)
    for traj in trajectories.values() if stills else ():
        video.write_stills(
            traj,
            stills,
            out.path.parent,
            prefix=out.path.stem,
            width=args.width,
            height=args.height,
            profile=profile,
            **view,
        )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
