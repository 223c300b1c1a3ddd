"""mp4 writing end to end: write_run_video, scripts/render_video.py, run_cycle.py --video."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.viz.video import write_run_video

ROOT = Path(__file__).resolve().parents[2]
W, H, FPS = 160, 120, 10.0


def _decode(path):
    """(meta, frames (n, h, w, 3)) decoded by ffmpeg (imageio-ffmpeg's reader)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in reader])
    return meta, frames


def _expected_frames(duration, fps):
    return math.floor(duration * fps + 1e-9) + 1


@pytest.fixture(scope="module")
def runs():
    from pd_mujoco.engines.mujoco.run import simulate_mujoco
    from pd_mujoco.targets.excitation import Excitation

    p = Params.paper()
    e = Excitation(h=1.0, omega=1.7)
    inputs = lambda t: e.inputs(t, p)  # noqa: E731
    return {
        "viscoelastic": simulate_mujoco(RunSetup(p, duration=0.8), inputs=inputs, record_every=20),
        "pdc": simulate_mujoco(RunSetup(p, duration=0.5, system="pdc"), record_every=20),
    }


def _script(*args, cwd=ROOT):
    return subprocess.run([sys.executable, *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300)


def test_single_view_mp4_decodes_with_count_size_fps(runs, tmp_path):
    path = write_run_video(
        {"viscoelastic": runs["viscoelastic"]}, tmp_path / "one.mp4", fps=FPS, width=W, height=H, shadows=False
    )
    meta, frames = _decode(path)
    assert meta["fps"] == pytest.approx(FPS)
    assert frames.shape == (_expected_frames(runs["viscoelastic"].duration, FPS), H, W, 3)
    assert frames.std() > 10 and np.abs(frames[0].astype(int) - frames[-1]).max() > 50
    assert [p.name for p in tmp_path.iterdir()] == ["one.mp4"]  # no temporary left


@pytest.mark.slow
def test_composite_is_side_by_side_of_the_longer_run(runs, tmp_path):
    path = write_run_video(runs, tmp_path / "both.mp4", fps=FPS, width=2 * W, height=H, camera="side", shadows=False)
    meta, frames = _decode(path)
    longest = max(r.duration for r in runs.values())
    assert frames.shape == (_expected_frames(longest, FPS), H, 2 * W, 3)
    left, right = frames[:, :, :W].astype(int), frames[:, :, W:].astype(int)
    # The viscoelastic robot swings under its excitation; the unforced PDC swings freely:
    # the panels differ, and the PDC panel freezes once its (shorter) record ends.
    assert np.abs(left - right).max() > 50
    n_pdc = _expected_frames(runs["pdc"].duration, FPS)
    tail = right[n_pdc:]
    body = (slice(H // 4, None),)  # below the overlay text (its clock keeps running)
    # codec noise only: the input frames are static there, but x264 leaves a few pixels of
    # thin lines (the path trace) tens of levels off; a moving pendulum moves many more
    moved = np.abs(tail[:, body[0]] - tail[:1, body[0]]).max(axis=-1) > 8
    assert moved.mean() < 0.005


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(width=161), "width"),
        (dict(height=-2), "height"),
        (dict(width=0), "width"),
        (dict(camera="top"), "camera"),
        (dict(fps=0), "fps"),
    ],
)
def test_bad_arguments_refused_before_writing(runs, tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        write_run_video(runs, tmp_path / "bad.mp4", **{"width": W, "height": H, **kw})
    assert not list(tmp_path.iterdir())


def test_unwritable_path_refused(runs, tmp_path):
    with pytest.raises(ValueError, match="missing"):
        write_run_video(runs, tmp_path / "missing" / "x.mp4", width=W, height=H)
    assert not list(tmp_path.iterdir())


def _run_folder(runs, folder: Path) -> Path:
    """A run_cycle.py-style folder (summary.json + trajectory CSVs) from our own runs."""
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"params": runs["viscoelastic"].params.as_dict()}))
    for system, tr in runs.items():
        tr.to_csv(folder / f"trajectory_{system}.csv")
    return folder


@pytest.mark.slow
def test_script_renders_a_run_folder(runs, tmp_path):
    folder = _run_folder(runs, tmp_path / "run")
    out = tmp_path / "video.mp4"
    done = _script(
        "scripts/render_video.py",
        "--run",
        folder,
        "--out",
        out,
        "--width",
        2 * W,
        "--height",
        H,
        "--fps",
        FPS,
        "--no-shadows",
        "--stills",
        "0.2",
    )
    assert done.returncode == 0, done.stderr
    meta, frames = _decode(out)
    assert frames.shape == (_expected_frames(max(r.duration for r in runs.values()), FPS), H, 2 * W, 3)
    assert sorted(p.name for p in tmp_path.glob("video_*.png")) == [
        "video_pdc_t0.200s.png",
        "video_viscoelastic_t0.200s.png",
    ]


@pytest.mark.parametrize(
    "args, bad",
    [
        (["--width", "161"], "161"),
        (["--height", "0"], "0"),
        (["--camera", "top"], "top"),
        (["--system", "cart"], "cart"),
        (["--out", "/nonexistent-dir/v.mp4"], "/nonexistent-dir"),
        (["--fps", "fast"], "fast"),
        (["--system", "series"], "trajectory_series.csv"),
    ],
)
@pytest.mark.slow
def test_script_bad_input_one_line_exit_2(runs, tmp_path, args, bad):
    folder = _run_folder(runs, tmp_path / "run")
    argv = ["--run", folder, "--out", tmp_path / "v.mp4", "--width", W, "--height", H, *args]
    done = _script("scripts/render_video.py", *argv)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and bad in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_script_refuses_to_overwrite_without_force(runs, tmp_path):
    folder = _run_folder(runs, tmp_path / "run")
    out = tmp_path / "v.mp4"
    out.write_bytes(b"keep")
    done = _script("scripts/render_video.py", "--run", folder, "--out", out, "--width", W, "--height", H)
    assert done.returncode == 2 and "--force" in done.stderr
    assert out.read_bytes() == b"keep"


@pytest.mark.slow
def test_run_cycle_video_end_to_end(tmp_path):
    """B's run_cycle.py --video: its own run folder, and the mp4 of the same run."""
    out, video = tmp_path / "run", tmp_path / "cycle.mp4"
    done = _script(
        "scripts/run_cycle.py",
        "--cycles",
        "1",
        "--system",
        "viscoelastic",
        "--out",
        out,
        "--video",
        video,
        "--video-size",
        f"{W}x{H}",
        "--video-fps",
        FPS,
        "--quiet",
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    from pd_mujoco.trajectory import Trajectory

    traj = Trajectory.from_csv(out / "trajectory_viscoelastic.csv", Params(**summary["params"]))
    meta, frames = _decode(video)
    assert meta["fps"] == pytest.approx(FPS) and frames.shape[0] == _expected_frames(traj.duration, FPS)
    assert frames.shape[1:] == (H, W, 3)
