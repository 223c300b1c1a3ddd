"""Frames per second of the whole path (Trajectory -> mp4) against bare Renderer.render.

Both on the same scene, size and camera, in one run: the baseline poses the model and
calls `mujoco.Renderer.update_scene` + `render` only; the whole path adds interpolation,
the path trace, text overlays, and h264 encoding through mediapy's ffmpeg.

    .venv/bin/python benchmarks/bench_render.py [--frames 60] [--width 640] [--height 480]
"""

import argparse
import tempfile
import time
from pathlib import Path

import mujoco  # noqa: E402

from pd_mujoco import Params  # first: settles MUJOCO_GL before mujoco is imported
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.viz.render import TrajectoryRenderer
from pd_mujoco.viz.video import write_run_video


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    args = ap.parse_args()
    fps = 30.0
    traj = run_cycles(RunSetup(Params.paper(), cycles=1))
    traj = traj.window(0.0, (args.frames - 1) / fps)
    for shadows in (True, False):
        with TrajectoryRenderer(traj, width=args.width, height=args.height, shadows=shadows) as r:
            r.frame(0.0)  # warm up (context, shadow map)
            bare = mujoco.Renderer(r.model, args.height, args.width)
            data = mujoco.MjData(r.model)
            mujoco.mj_resetDataKeyframe(r.model, data, 0)
            mujoco.mj_forward(r.model, data)
            bare.update_scene(data, "track")
            bare.render()
            t0 = time.perf_counter()
            for i in range(args.frames):
                data.qpos[2] = traj.theta[min(i * 66, len(traj) - 1)]
                mujoco.mj_kinematics(r.model, data)
                mujoco.mj_camlight(r.model, data)
                bare.update_scene(data, "track")
                bare.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
                bare.render()
            bare_fps = args.frames / (time.perf_counter() - t0)
            bare.close()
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
            whole_fps = args.frames / (time.perf_counter() - t0)
        print(
            f"{args.width}x{args.height} shadows={shadows!s:5}: bare Renderer.render {bare_fps:7.1f} fps, "
            f"trajectory->mp4 {whole_fps:7.1f} fps, ratio whole/bare {whole_fps / bare_fps:.2f}"
        )


if __name__ == "__main__":
    main()
