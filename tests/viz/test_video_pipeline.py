"""The pipelined video path: frames reach ffmpeg in order through the writer thread (a run's
video tells `on_frame` of each in turn), a failure on either side stops the file from
appearing, and the path trace is the one segment from the least to the greatest x the base
has reached."""

import threading

import mujoco
import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.viz import video
from pd_mujoco.viz.media import setup_mediapy
from pd_mujoco.viz.render import TrajectoryRenderer
from pd_mujoco.viz.video import write_run_video, write_video

W, H = 96, 64


def _frames(n):
    """Frames whose whole image is grey level 10 k (k = 0 .. n - 1): each one tells its index."""
    for k in range(n):
        yield np.full((H, W, 3), 10 * k, dtype=np.uint8)


def test_frames_arrive_in_order(tmp_path):
    path = write_video(_frames(12), tmp_path / "ramp.mp4", fps=10, width=W, height=H)
    back = setup_mediapy().read_video(str(path))
    assert len(back) == 12
    levels = back[..., 0].reshape(12, -1).mean(axis=1)
    np.testing.assert_allclose(levels, 10 * np.arange(12), atol=3)


def test_a_failing_frame_source_leaves_no_file_and_no_thread(tmp_path):
    def broken():
        yield from _frames(3)
        raise RuntimeError("renderer failed")

    with pytest.raises(RuntimeError, match="renderer failed"):
        write_video(broken(), tmp_path / "broken.mp4", fps=10, width=W, height=H)
    assert not list(tmp_path.iterdir())
    assert not any(t.name == "video-writer" for t in threading.enumerate())


def test_a_bad_frame_is_refused_naming_its_shape(tmp_path):
    frames = [np.zeros((H, W, 3), np.uint8), np.zeros((H, W + 2, 3), np.uint8)]
    with pytest.raises(ValueError, match=r"frame of shape \(64, 98, 3\)"):
        write_video(frames, tmp_path / "bad.mp4", fps=10, width=W, height=H)
    assert not list(tmp_path.iterdir())


def test_trace_spans_the_least_to_the_greatest_x_so_far():
    params = Params.paper()
    run = simulate_mujoco(RunSetup(params, duration=2.0), inputs=lambda t: Excitation().inputs(t, params))
    t = 1.5
    upto = run.t <= t
    low, high = run.x[upto].min(), run.x[upto].max()
    assert high - low > 1e-4  # the base has moved both ways or one way: a segment to see
    with TrajectoryRenderer(run, width=W, height=H, shadows=False) as r:
        scene = r._scene(t, trace=False)
        bare = scene.ngeom
        scene = r._scene(t, trace=True)
        assert scene.ngeom == bare + 1
        line = scene.geoms[scene.ngeom - 1]
        assert line.type == mujoco.mjtGeom.mjGEOM_LINE
        x_t = float(np.interp(t, run.t, run.x))
        a, b = min(low, x_t), max(high, x_t)
        # a line connector starts at its first point and runs its length along its axis
        assert line.pos[0] == pytest.approx(a, abs=1e-7)
        assert line.size[2] == pytest.approx(b - a, rel=1e-5)
        assert line.mat.reshape(3, 3)[0, 2] == pytest.approx(1.0)


def test_on_frame_is_told_each_frame_of_the_file_in_turn(tmp_path):
    params = Params.paper()
    run = simulate_mujoco(RunSetup(params, duration=0.5), inputs=lambda t: Excitation().inputs(t, params))
    told = []
    path = write_run_video(
        {run.system: run},
        tmp_path / "v.mp4",
        fps=10,
        width=W,
        height=H,
        shadows=False,
        on_frame=lambda i, n: told.append((i, n)),
    )
    frames = len(setup_mediapy().read_video(str(path)))
    assert frames > 1 and told == [(i, frames) for i in range(1, frames + 1)]


@pytest.mark.parametrize(("cores", "threads"), [(1, 1), (2, 1), (7, 1), (8, 2), (16, 4)])
def test_x264_gets_one_thread_per_four_cores(monkeypatch, cores, threads):
    monkeypatch.setattr(video.os, "sched_getaffinity", lambda pid: set(range(cores)))
    assert video.x264_threads() == threads
