"""Files of recorded runs: mp4 videos of one run or of two side by side, and PNG stills,
drawn by `pd_mujoco.viz.render.TrajectoryRenderer`.

Videos are written with mediapy as `pd_mujoco.viz.media.setup_mediapy` sets it up: ffmpeg
from `PATH` or else the binary that the imageio-ffmpeg wheel ships (no system package
needed), x264 at its "superfast" preset: on the 2-core CPU machine "veryfast" (a third
less encoding time than the default "medium" at about its file size) left a 300-frame
video without shadows at 0.88 x a bare `Renderer` loop's rate, "superfast" at 0.94 (0.92
with shadows; 5 alternating rounds each, load about 2), for files about 2.3 x larger
(70-80 kB per 60 frames at 640x480). Files appear whole or not at all (written under a
temporary name, then renamed).

Rendering and encoding overlap: `write_video` hands each frame to a writer thread (through
a queue of `QUEUE_FRAMES`), which feeds ffmpeg's pipe while the next frames render; ffmpeg
encodes in its own process. The renderer waits only when the queue is full.

Where the time goes (640x480, the 2-core CPU machine, Mesa llvmpipe): a frame takes 35-40
ms of CPU to render without shadows (80-95 ms with), spread by llvmpipe over both cores,
and 4.5-5.5 ms to encode. So x264 runs on `x264_threads()` threads, one per 4 cores (at
least one): its default, 1.5 per core, spends a sixth more CPU on the same file, CPU the
renderer would have used (60-frame videos at 0.83 x a bare `Renderer` loop's rate with the
default against 0.94 with one thread, medians of 6 alternating rounds at a load of 3-5).
One thread encodes ~200 frames per second, above a CPU renderer's rate; a GPU may render
faster, so machines with more cores get more threads (a rule not measured: no GPU here). The renderer is kept between
videos (`pd_mujoco.viz._gl.lend_renderer`): making it again costs 0.3-0.4 s. Rendering
in worker processes (one single-threaded llvmpipe each, `LP_NUM_THREADS=1`) was measured
and not taken: one llvmpipe thread spends no less CPU per frame than two without shadows
(37-53 against 34-44 ms) and 10-20 % less with them (76-94 against 86-110 ms), while a
worker takes 1.3 s to start (imports 0.7 s, renderer 0.35 s, first frame's shaders 0.3
s), as long as a whole 60-frame video takes to write.
"""

from __future__ import annotations

import math
import os
import queue
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_path, atomic_write
from ..runs import RUN_LABELS
from ..targets.target import Target
from ..trajectory import Trajectory
from .render import TrajectoryRenderer, check_video_args, frame_times

__all__ = [
    "write_video",
    "write_run_video",
    "write_stills",
    "x264_threads",
    "SYSTEM_LABELS",
    "QUEUE_FRAMES",
    "X264_PRESET",
    "CORES_PER_X264_THREAD",
]

#: Frames rendered ahead of the encoder at most.
QUEUE_FRAMES = 8
#: x264's speed preset for the videos written here.
X264_PRESET = "superfast"
#: Cores per x264 thread (see the module docstring).
CORES_PER_X264_THREAD = 4

#: Panel labels of the composite, by run label (`pd_mujoco.runs.RUN_LABELS`).
SYSTEM_LABELS = {"viscoelastic": "viscoelastic", "pdc": "PDC", "series": "series"}


def _ensure_ffmpeg():
    """mediapy, as `pd_mujoco.viz.media.setup_mediapy` sets it up (an ffmpeg it can use)."""
    from .media import setup_mediapy

    return setup_mediapy()


def x264_threads() -> int:
    """x264's threads: one per `CORES_PER_X264_THREAD` cores this process may run on, at least 1."""
    return max(1, len(os.sched_getaffinity(0)) // CORES_PER_X264_THREAD)


def write_video(frames: Iterable[np.ndarray], path: str | Path, *, fps: float, width: int, height: int) -> Path:
    """Stream (height, width, 3) uint8 frames into an h264 mp4 at `path`, atomically.

    Args:
        frames: iterable of images; each must have the given size, and is encoded after
            it is yielded (by the writer thread): yield a new array each time, not one
            buffer refilled.
        path: .mp4 file; written under a temporary name and renamed when complete.
        fps: frame rate [1/s]. width, height: frame size [px], even.

    Returns:
        The path written.
    """
    check_video_args(path, fps=fps, width=width, height=height)
    path = Path(path)
    mediapy = _ensure_ffmpeg()
    with atomic_path(path) as tmp:
        x264 = ["-preset", X264_PRESET, "-threads", str(x264_threads())]
        with mediapy.VideoWriter(tmp, shape=(height, width), fps=fps, ffmpeg_args=x264) as writer:
            pending: queue.Queue = queue.Queue(maxsize=QUEUE_FRAMES)
            failed: list[BaseException] = []

            def feed() -> None:  # the writer thread: frames into ffmpeg's pipe, None ends
                while (image := pending.get()) is not None:
                    if not failed:
                        try:
                            writer.add_image(image)
                        except BaseException as error:  # handed to the rendering thread
                            failed.append(error)

            feeder = threading.Thread(target=feed, name="video-writer", daemon=True)
            feeder.start()
            try:
                for image in frames:
                    if image.shape != (height, width, 3):
                        raise ValueError(f"frame of shape {image.shape}, expected {(height, width, 3)}")
                    if failed:
                        break
                    pending.put(image)
            finally:
                pending.put(None)
                feeder.join()
            if failed:
                raise failed[0]
    return path


def _panel_widths(width: int, n: int) -> list[int]:
    """Split `width` into n even panel widths (the last takes the remainder)."""
    each = (width // n) // 2 * 2
    if each <= 0:
        raise ValueError(f"width {width} is too small for {n} panels")
    return [each] * (n - 1) + [width - each * (n - 1)]


def write_run_video(
    trajectories: dict[str, Trajectory],
    path: str | Path,
    *,
    fps: float = 30,
    width: int = 640,
    height: int = 480,
    camera: str = "track",
    profile: Target | None = None,
    trace: bool = True,
    shadows: bool = True,
    on_frame: Callable[[int, int], None] | None = None,
) -> Path:
    """Write an mp4 of one run (one view) or of two systems side by side (labelled panels).

    Args:
        trajectories: {run label: Trajectory} (`pd_mujoco.runs.RUN_LABELS`: a system, or
            "series"); one entry -> one view, two -> a composite, in `RUN_LABELS` order
            (viscoelastic on the left, PDC on the right), each width/2 wide.
        path: the .mp4 to write (atomically).
        fps: frame rate [1/s]; the frame count is floor(longest duration * fps) + 1 (a
            shorter run holds its last pose).
        width, height: size of the whole video [px], positive and even.
        camera: "track" or "side".
        profile: optional `pd_mujoco.targets.target.Target` (its `phase(t)` is overlaid).
        trace: draw the base's path. shadows: render shadows (slow on a CPU-only Mesa).
        on_frame: optional `on_frame(i, n)`, called as frame i of n (1-based) is handed to
            the encoder (e.g. `pd_mujoco.cli.exits.step_progress`'s bar).

    Returns:
        The path written.
    """
    check_video_args(path, fps=fps, width=width, height=height, camera=camera)
    if not isinstance(trajectories, dict) or not 1 <= len(trajectories) <= 2:
        raise ValueError(
            f"trajectories must be a dict of one or two runs, got {type(trajectories).__name__} "
            f"of {len(trajectories) if hasattr(trajectories, '__len__') else '?'}"
        )
    unknown = [s for s in trajectories if s not in RUN_LABELS]
    if unknown:
        raise ValueError(f"unknown run label {unknown[0]!r}; known: {RUN_LABELS}")
    systems = [s for s in RUN_LABELS if s in trajectories]  # viscoelastic on the left, PDC on the right
    widths = _panel_widths(width, len(systems))
    t0 = min(float(trajectories[s].t[0]) for s in systems)
    t1 = max(float(trajectories[s].t[-1]) for s in systems)
    times = frame_times(t1 - t0, fps, t0)
    renderers = []
    try:
        for system, w in zip(systems, widths):
            renderers.append(
                TrajectoryRenderer(
                    trajectories[system],
                    width=w,
                    height=height,
                    camera=camera,
                    trace=trace,
                    profile=profile,
                    label=SYSTEM_LABELS[system] if len(systems) > 1 else None,
                    shadows=shadows,
                )
            )

        def frames() -> Iterator[np.ndarray]:
            for i, t in enumerate(times, start=1):
                views = [r.frame(t) for r in renderers]
                yield views[0] if len(views) == 1 else np.concatenate(views, axis=1)
                if on_frame is not None:
                    on_frame(i, len(times))

        return write_video(frames(), path, fps=fps, width=width, height=height)
    finally:
        for r in renderers:
            r.close()


def write_stills(
    trajectory: Trajectory, times: Iterable[float], directory: str | Path, *, prefix: str = "still", **view: Any
) -> list[Path]:
    """Write PNG stills of a run at the given times [s]; return their paths.

    Files are named `<prefix>_<system>_t<time>s.png` in `directory` (which must exist);
    each is written atomically. `view` goes to `TrajectoryRenderer`.
    """
    directory = Path(directory)
    if not directory.is_dir() or not os.access(directory, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write stills into {str(directory)!r}: not an existing writable folder")
    times = np.atleast_1d(np.asarray(times, dtype=float))
    t_lo, t_hi = float(trajectory.t[0]), float(trajectory.t[-1])
    bad = [t for t in times if not (math.isfinite(t) and t_lo <= t <= t_hi)]
    if bad:
        raise ValueError(f"still time {bad[0]!r} s is outside the run [{t_lo}, {t_hi}] s")
    mediapy = _ensure_ffmpeg()
    paths = []
    with TrajectoryRenderer(trajectory, **view) as r:
        for t in times:
            path = directory / f"{prefix}_{trajectory.system}_t{t:.3f}s.png"
            image = r.frame(float(t))
            atomic_write(path, lambda tmp: mediapy.write_image(tmp, image))
            paths.append(path)
    return paths
