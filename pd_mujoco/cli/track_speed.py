"""Speed on command: open loop against the cycle-to-cycle controller on a tiled floor.

    python scripts/track_speed.py --out DIR [--design viscoelastic] [--command 2.7@0 4.9@12]
        [--floor-seed N] [--mu-range LO HI] [--payload X] [--noise SIGMA] [--cycles N] [--video]
    python scripts/track_speed.py --out DIR --batch 20 [--payload 0.8 1.2] [--design viscoelastic pdc]
        [--workers 1 2]

--command SPEED@CYCLE[+RAMP] ...: cm/s from that cycle on (reached over RAMP cycles; a step
without); default: 50 % of the design's robust maximum, 90 % from a third of the run, 70 %
from two thirds. --noise: the encoder's standard deviation per reading [mm]. One run writes
summary.json (per cycle: commanded, measured and true speed, the family parameter sigma,
peak torque, least normal force), speed.png and, with --video, speed.mp4 of the closed loop.
--batch N runs floor seeds --floor-seed.. +N-1 x every --payload x every --design, both loops, through
`pd_mujoco.executor` with each --workers count in turn (the wall time of each recorded) and
tabulates RMS speed error and final distance error. On a terminal (not with --quiet) each
stage shows a progress bar: the loops' cycles, the batch's courses, the video's cycles and
its encoding. Bad flags end with one line and exit 2.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import matplotlib

from pd_mujoco.checks import in_range
from pd_mujoco.cli.exits import command, progress_bar, step_progress
from pd_mujoco.cli.parsing import OneLineParser
from pd_mujoco.design.speed_control import DEFAULT_GAIN, SpeedCommand
from pd_mujoco.design.speed_family import SPEED_DESIGNS, speed_family
from pd_mujoco.engines.mujoco.floor import DEFAULT_MU_RANGE, check_mu_range
from pd_mujoco.folders import claim_folder, staged_folder
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.record import write_summary
from pd_mujoco.studies.speed import TrackSpeed, batch, compare, course_of, plot_course

matplotlib.use("Agg")

PROG = "track_speed.py"


def _parse(argv):
    ap = OneLineParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="result folder")
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    ap.add_argument("--design", nargs="+", default=["viscoelastic"], choices=SPEED_DESIGNS)
    ap.add_argument("--torque-limit", type=float, default=0.3, help="the bound [N m] of the library gait")
    ap.add_argument(
        "--command",
        nargs="+",
        metavar="SPEED@CYCLE",
        help="cm/s from that cycle (0-based) on (default: 50 %% of the design's robust maximum, 90 %% from a third "
        "of the run, 70 %% from two thirds)",
    )
    ap.add_argument("--floor-seed", type=int, default=0, help="seed of the tiles (a batch: its first floor's)")
    ap.add_argument("--mu-range", nargs=2, type=float, default=list(DEFAULT_MU_RANGE), metavar=("LO", "HI"))
    ap.add_argument(
        "--payload", nargs="+", type=float, default=None, help="base mass factor(s) (default 1; batch 0.8 1.2)"
    )
    ap.add_argument("--noise", type=float, default=0.2, help="encoder noise per reading [mm]")
    ap.add_argument("--cycles", type=int, default=36)
    ap.add_argument("--gain", type=float, default=DEFAULT_GAIN, help="the controller's integral gain K")
    ap.add_argument("--video", action="store_true", help="an mp4 of the closed loop (one run)")
    ap.add_argument(
        "--batch", type=int, default=None, metavar="N", help="N floors, seeds --floor-seed onwards (default: one run)"
    )
    ap.add_argument("--workers", nargs="+", type=int, default=[1], help="worker counts of the batch")
    ap.add_argument("--quiet", action="store_true", help="no progress bar (none either when stderr is not a terminal)")
    return ap, ap.parse_args(argv)


def _command(items, cycles: int) -> SpeedCommand | None:
    if not items:
        return None
    segs = []
    for item in items:
        try:
            speed, _, when = item.partition("@")
            start, _, ramp = when.partition("+")
            segs.append((int(start), float(speed) / 100.0, int(ramp) if ramp else 0))
        except ValueError:
            raise ValueError(f"--command {item!r}: expected SPEED@CYCLE or SPEED@CYCLE+RAMP (cm/s, cycles)") from None
    command = SpeedCommand(tuple(segs))
    if segs[-1][0] >= cycles:
        raise ValueError(f"--command starts a segment at cycle {segs[-1][0]}, past --cycles {cycles}")
    return command


def _check(args) -> None:
    in_range("--cycles", args.cycles)
    check_mu_range(*args.mu_range)
    for p in args.payload or []:
        in_range("--payload", p)
    in_range("--noise", args.noise)
    in_range("--gain", args.gain)
    if args.batch is not None:
        in_range("--batch", args.batch)
    if args.batch is None and (len(args.design) > 1 or len(args.payload or [1.0]) > 1):
        raise ValueError("several --design or --payload values need --batch N")
    if args.batch is not None and args.video:
        raise ValueError("--video records one run; leave it out of --batch")
    in_range("--seed", args.floor_seed, label="--floor-seed")


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    _, args = _parse(argv)
    _check(args)
    cmd = _command(args.command, args.cycles)
    families = {d: speed_family(d, args.torque_limit) for d in args.design}
    if cmd is not None:
        for d, fam in families.items():
            for _, v, _ in cmd.segments:
                if not fam.min_speed_m_per_s <= v <= fam.max_speed_m_per_s:
                    raise ValueError(
                        f"--command speed {100 * v:.4g} cm/s is outside the {d} family's range "
                        f"{100 * fam.min_speed_m_per_s:.3g}-{100 * fam.max_speed_m_per_s:.3g} cm/s"
                    )
    noise_m = args.noise / 1000.0
    mu_range = (float(args.mu_range[0]), float(args.mu_range[1]))
    seeds = list(range(args.floor_seed, args.floor_seed + (args.batch or 1)))
    out = claim_folder(args.out, force=args.force)
    settings = {
        "design": args.design[0] if args.batch is None else args.design,
        "torque_limit_Nm": args.torque_limit,
        "cycles": args.cycles,
        "command": None if cmd is None else cmd.to_dict(),
        "floor_seed": args.floor_seed if args.batch is None else seeds,
        "mu_range": list(mu_range),
        "payload": (args.payload or [1.0])[0] if args.batch is None else (args.payload or [0.8, 1.2]),
        "noise_m": noise_m,
        "gain": args.gain,
    }
    family = families[args.design[0]]
    with staged_folder(out) as tmp:
        if args.batch is not None:
            from pd_mujoco.executor import dask_client

            rows, walls = None, {}
            for n in args.workers:
                start = time.perf_counter()
                with (
                    dask_client(workers=n, log=None) as client,
                    progress_bar(total=1, desc=f"batch, {n} worker(s)", unit="course", quiet=args.quiet) as bar,
                ):
                    rows = batch(
                        args.design,
                        args.torque_limit,
                        cmd,
                        args.cycles,
                        seeds,
                        mu_range,
                        settings["payload"],
                        noise_m,
                        args.gain,
                        client,
                        progress=step_progress(bar),
                    )
                walls[str(n)] = time.perf_counter() - start
                print(f"batch of {len(rows)} courses on {n} worker(s): {walls[str(n)]:.1f} s")
            record = TrackSpeed(
                provenance=provenance(PROG, argv),
                settings=settings,
                family=family.to_dict(),
                floor=None,
                open=None,
                closed=None,
                batch=rows,
                wall_s=walls,
            )
            write_summary(tmp, record)
            _plot_one(args, cmd, mu_range, noise_m, tmp)
        else:
            course = course_of(
                args.design[0],
                args.torque_limit,
                cmd,
                args.cycles,
                args.floor_seed,
                mu_range,
                settings["payload"],
                noise_m,
            )
            result = _compare(course, args, args.design[0])
            record = TrackSpeed(
                provenance=provenance(PROG, argv),
                settings=settings,
                family=family.to_dict(),
                floor=None if course.floor is None else course.floor.to_dict(),
                open=result["open"],
                closed=result["closed"],
                batch=None,
                wall_s={"run": result["wall_s"]},
            )
            write_summary(tmp, record)
            plot_course(result, result["closed"]["cycles"]["floor_scale"], tmp / "speed.png", _title(course))
            if args.video:
                _video(course, args.gain, tmp / "speed.mp4", args.quiet)
            for side in ("open", "closed"):
                r = result[side]
                worst = "-" if r["worst_segment_error"] is None else f"{100 * r['worst_segment_error']:.1f} %"
                print(
                    f"{side:6s} loop: RMS speed error {100 * r['rms_error_m_per_s']:.3f} cm/s, distance error "
                    f"{100 * r['distance_error_m']:+.2f} cm, worst segment {worst}, "
                    f"peak torque {r['peak_torque_Nm']:.3f} N m, least N {r['min_normal_force_N']:.2f} N"
                )
    print(f"wrote {Path(args.out) / 'summary.json'}")
    return 0


def _title(course) -> str:
    seed = "uniform floor" if course.floor is None else f"floor seed {course.floor.seed}"
    return f"{course.family.design}, {seed}, payload x {course.payload:g}"


def _compare(course, args, desc: str) -> dict:
    """`compare` on `course` with a bar of its cycles, open and closed loop (`desc`: its label)."""
    with progress_bar(total=1, desc=desc, unit="cycle", delay=1.0, leave=False, quiet=args.quiet) as bar:
        return compare(course, args.gain, progress=step_progress(bar))


def _plot_one(args, cmd, mu_range, noise_m, tmp: Path) -> None:
    """The batch's plot: its first course (first floor and payload) run again with columns."""
    payload = (args.payload or [0.8, 1.2])[0]
    course = course_of(args.design[0], args.torque_limit, cmd, args.cycles, args.floor_seed, mu_range, payload, noise_m)
    result = _compare(course, args, "plot")
    plot_course(result, result["closed"]["cycles"]["floor_scale"], tmp / "speed.png", _title(course))


def _video(course, gain: float, path: Path, quiet: bool) -> None:
    """The closed loop as an mp4 (every 33rd step, ~60 frames/s of simulated time), the
    tiles coloured by friction, with an overlay: the cycle, its command, the last cycle's
    speed and the friction factor under the base; a bar of its cycles (not `quiet`)."""
    import mujoco
    import numpy as np
    from PIL import Image, ImageDraw

    from pd_mujoco.design.speed_control import SpeedController, run_course
    from pd_mujoco.viz.video import write_video

    frames: list = []
    state: dict = {"n": 0, "k": -1, "x0": 0.0, "t": 0.0, "last": None}
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.distance, cam.azimuth, cam.elevation = 1.2, 90.0, -10.0

    def on_step(k, model, data):
        x = float(data.qpos[0])
        if k != state["k"]:  # a new cycle: the one before's speed
            if state["k"] >= 0:
                state["last"] = (x - state["x0"]) / state["t"]
            state.update(k=k, x0=x)
            tell(k, course.cycles)
        state["t"] = float(data.time)
        if "renderer" not in state:
            state["renderer"] = mujoco.Renderer(model, 360, 640)
            cam.trackbodyid = model.body("base").id
        state["n"] += 1
        if state["n"] % 33:
            return
        state["renderer"].update_scene(data, cam)
        image = Image.fromarray(state["renderer"].render())
        last = "-" if state["last"] is None else f"{100 * state['last']:.2f}"
        scale = 1.0 if course.floor is None else course.floor.scale_at(x)
        text = (
            f"cycle {k + 1}   command {100 * course.command.at(k):.2f} cm/s   last cycle {last} cm/s   mu x {scale:.2f}"
        )
        ImageDraw.Draw(image).text((10, 10), text, fill=(20, 20, 20))
        frames.append(np.asarray(image))

    with progress_bar(total=1, desc="video", unit="cycle", delay=1.0, leave=False, quiet=quiet) as bar:
        tell = step_progress(bar)
        run_course(course, SpeedController(course.family, gain), on_step=on_step)
        tell(course.cycles, course.cycles)
    encoding = progress_bar(iterable=frames, desc="encoding", unit="frame", delay=1.0, leave=False, quiet=quiet)
    write_video(encoding, path, fps=60, width=640, height=360)


if __name__ == "__main__":
    sys.exit(main())
