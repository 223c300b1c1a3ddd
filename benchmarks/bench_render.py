"""Frames per second of the whole path (Trajectory -> mp4) against a bare `Renderer` loop.

Both on the same scene, size and camera, with and without shadows, in rounds that
alternate the sides (bare, whole, whole from a fresh renderer, then again):

- bare: a plain default `mujoco.Renderer(model, height, width)` (llvmpipe's default
  threads: nobody in this process sets `LP_NUM_THREADS`), made once before the rounds,
  on the model `TrajectoryRenderer` builds (the same offscreen buffer, shadow map size and
  camera framing); per frame it sets theta, runs `mj_kinematics` + `mj_camlight`, then
  `update_scene` + `render`, nothing else.
- whole: `write_run_video` on one run, timed from the call to the closed, renamed file:
  interpolating the record, the path trace, the text overlays, the writer thread and
  ffmpeg (x264) encoding, ffmpeg's start and its flush of the last frames. The process is
  warm as a program that writes its second video is: mediapy imported, and the renderer
  of the first video kept (`pd_mujoco.viz._gl.lend_renderer`).
- whole, fresh renderer (an information figure): the same after `close_idle()`, so each
  video makes its renderer (MuJoCo's `MjrContext`) and compiles its shaders again, as a
  program's first video does (mediapy's import, ~0.5 s, and EGL's start are not in it).

Target: whole / bare >= 0.9 with and without shadows (the median of the rounds' ratios).

    .venv/bin/python benchmarks/bench_render.py [--frames 60] [--width 640] [--height 480] [--rounds 5]
"""

import tempfile
import time
from pathlib import Path

import mujoco  # noqa: E402
from _common import alternate, conditions, figure, median, parser, ratios, report

from pd_mujoco import Params  # first: settles MUJOCO_GL before mujoco is imported
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.viz import _gl
from pd_mujoco.viz.render import TrajectoryRenderer
from pd_mujoco.viz.video import write_run_video


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds")
    args = ap.parse_args()
    cond = conditions()
    fps = 30.0
    span = (args.frames - 1) / fps  # the video's length [s]; a cycle of the paper's run lasts 3.6 s
    traj = run_cycles(RunSetup(Params.paper(), cycles=1 + int(span // 3.6))).window(0.0, span)
    stride = max(1, len(traj) // args.frames)
    figures = []
    for shadows in (True, False):
        with TrajectoryRenderer(traj, width=args.width, height=args.height, shadows=shadows) as r:
            model = r.model
        bare = mujoco.Renderer(model, args.height, args.width)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)

        def bare_fps() -> float:
            t0 = time.perf_counter()
            for i in range(args.frames):
                data.qpos[2] = traj.theta[min(i * stride, len(traj) - 1)]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_camlight(model, data)
                bare.update_scene(data, "track")
                bare.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
                bare.render()
            return args.frames / (time.perf_counter() - t0)

        def whole_fps(fresh: bool = False) -> float:
            if fresh:
                _gl.close_idle()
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

        bare_fps(), whole_fps()  # warm: the bare renderer's shaders; mediapy, the kept renderer
        got = alternate({"bare": bare_fps, "whole": whole_fps, "fresh": lambda: whole_fps(fresh=True)}, args.rounds)
        bare.close()
        r_, fresh = ratios(got["whole"], got["bare"]), ratios(got["fresh"], got["bare"])
        size = f"{args.width}x{args.height}, {args.frames} frames, shadows {'on' if shadows else 'off'}"
        figures.append(
            figure(
                f"bare Renderer, {size}",
                median(got["bare"]),
                "fps",
                note="rounds " + ", ".join(f"{v:.1f}" for v in got["bare"]),
            )
        )
        figures.append(
            figure(
                f"trajectory -> mp4 / bare Renderer, {size}",
                median(r_),
                "x",
                target=0.9,
                note=f"rounds {', '.join(f'{v:.2f}' for v in r_)}; {median(got['whole']):.1f} fps",
            )
        )
        figures.append(
            figure(
                f"same, renderer made afresh each video, {size}",
                median(fresh),
                "x",
                note=f"rounds {', '.join(f'{v:.2f}' for v in fresh)}; {median(got['fresh']):.1f} fps",
            )
        )
    report("bench_render", figures, cond, not args.no_save)


if __name__ == "__main__":
    main()
