"""Frames per second of the whole path (Trajectory -> mp4) against a bare `Renderer` loop.

Both on the same scene, size and camera, with and without shadows, in rounds that
alternate the two: the bare loop poses the model and calls `mujoco.Renderer.update_scene`
+ `render` only; the whole path (`write_run_video`) adds interpolation, the path trace,
the text overlays and h264 encoding (a writer thread feeds ffmpeg while the next frames
render). Target: whole / bare >= 0.9 with and without shadows.

    .venv/bin/python benchmarks/bench_render.py [--frames 60] [--width 640] [--height 480] [--rounds 3]
"""

import tempfile
import time
from pathlib import Path

import mujoco  # noqa: E402
from _common import alternate, conditions, figure, median, parser, ratios, report

from pd_mujoco import Params  # first: settles MUJOCO_GL before mujoco is imported
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.viz.render import TrajectoryRenderer
from pd_mujoco.viz.video import write_run_video


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds")
    args = ap.parse_args()
    cond = conditions()
    fps = 30.0
    traj = run_cycles(RunSetup(Params.paper(), cycles=1))
    traj = traj.window(0.0, (args.frames - 1) / fps)
    figures = []
    for shadows in (True, False):
        with TrajectoryRenderer(traj, width=args.width, height=args.height, shadows=shadows) as r:
            r.frame(0.0)  # warm up (context, shadow map)
            model = r.model
        bare = mujoco.Renderer(model, args.height, args.width)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)

        def bare_fps() -> float:
            t0 = time.perf_counter()
            for i in range(args.frames):
                data.qpos[2] = traj.theta[min(i * 66, len(traj) - 1)]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                bare.update_scene(data, "track")
                bare.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
                bare.render()
            return args.frames / (time.perf_counter() - t0)

        def whole_fps() -> float:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                write_run_video(
                    {"viscoelastic": traj},
                    Path(tmp) / "bench.mp4",
                    fps=fps,
                    width=args.width,
                    height=args.height,
                    shadows=shadows,
                )
                return args.frames / (time.perf_counter() - t0)

        bare_fps()
        got = alternate({"bare": bare_fps, "whole": whole_fps}, args.rounds)
        bare.close()
        r_ = ratios(got["whole"], got["bare"])
        size = f"{args.width}x{args.height}, shadows {'on' if shadows else 'off'}"
        figures.append(figure(f"bare Renderer, {size}", median(got["bare"]), "fps"))
        figures.append(
            figure(
                f"trajectory -> mp4 / bare Renderer, {size}",
                median(r_),
                "x",
                target=0.9,
                note=f"rounds {min(r_):.2f}-{max(r_):.2f}; {median(got['whole']):.1f} fps",
            )
        )
    report("bench_render", figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
