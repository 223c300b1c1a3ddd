"""mediapy on the videos pd_mujoco writes: read back (frame count, size, fps, pixels) and
shown, with the ffmpeg that imageio-ffmpeg bundles and no ffmpeg on PATH."""

import json
import math
import os
import re
import shutil
import subprocess
import sys

import imageio_ffmpeg
import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.viz.media import ffmpeg_version, fps_mode_args
from pd_mujoco.viz.video import write_run_video

W, H, FPS = 160, 120, 10.0


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """(path, frame count) of a 0.8 s Eq. 7 run of the viscoelastic robot, as written by render."""
    p = Params.paper()
    e = Excitation(h=1.0, omega=1.7)
    run = simulate_mujoco(RunSetup(p, duration=0.8), inputs=lambda t: e.inputs(t, p), record_every=20)
    path = write_run_video(
        {"viscoelastic": run}, tmp_path_factory.mktemp("media") / "run.mp4", fps=FPS, width=W, height=H, shadows=False
    )
    return path, math.floor(run.duration * FPS + 1e-9) + 1


def _no_ffmpeg_path() -> dict:
    """Environment whose PATH has no ffmpeg (a fresh machine's), only the interpreter's folder."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join(
        d for d in env.get("PATH", "").split(os.pathsep) if d and not os.path.exists(os.path.join(d, "ffmpeg"))
    )
    assert shutil.which("ffmpeg", path=env["PATH"]) is None
    return env


@pytest.mark.slow
def test_mediapy_reads_and_shows_our_video_with_the_bundled_ffmpeg(video, tmp_path):
    path, n_frames = video
    program = f"""
import base64, json, re
import numpy as np
from pd_mujoco.viz.media import setup_mediapy
mediapy = setup_mediapy()
frames = mediapy.read_video({str(path)!r})
html = mediapy.show_video(frames, return_html=True)
shown = mediapy.decompress_video(base64.b64decode(re.search(r'base64,([^"]+)"', html).group(1)))
np.save({str(tmp_path / "frames.npy")!r}, frames)
print(json.dumps({{"ffmpeg": mediapy._config.ffmpeg_name_or_path, "fps": frames.metadata.fps,
                  "shape": frames.shape, "shown": shown.shape}}))
"""
    done = subprocess.run(
        [sys.executable, "-c", program],
        cwd=tmp_path,
        env=_no_ffmpeg_path(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["ffmpeg"] == imageio_ffmpeg.get_ffmpeg_exe()
    assert out["fps"] == pytest.approx(FPS)
    assert tuple(out["shape"]) == tuple(out["shown"]) == (n_frames, H, W, 3)
    # the same pixels as ffmpeg decodes through imageio-ffmpeg's own reader
    reader = imageio_ffmpeg.read_frames(str(path))
    next(reader)
    decoded = np.stack([np.frombuffer(b, np.uint8).reshape(H, W, 3) for b in reader])
    np.testing.assert_array_equal(np.load(tmp_path / "frames.npy"), decoded)


def test_vsync_becomes_fps_mode_from_ffmpeg_5_1_on():
    args = ["-i", "in.mp4", "-vf", "select=1", "-vsync", "0", "-f", "null", "-"]
    new = ["-i", "in.mp4", "-vf", "select=1", "-fps_mode", "passthrough", "-f", "null", "-"]
    assert fps_mode_args(args, (9, 0)) == new
    assert fps_mode_args(args, None) == new  # a git snapshot counts as new
    assert fps_mode_args(args, (5, 1)) == new
    assert fps_mode_args(args, (5, 0)) == args
    assert fps_mode_args(["-vsync", "vfr", "-"], (7, 1)) == ["-fps_mode", "vfr", "-"]


def test_bundled_ffmpeg_version_is_read_from_its_banner():
    release = re.match(r"n?(\d+)\.(\d+)", imageio_ffmpeg.get_ffmpeg_version())
    expected = (int(release.group(1)), int(release.group(2))) if release else None
    assert ffmpeg_version(imageio_ffmpeg.get_ffmpeg_exe()) == expected


@pytest.mark.slow
def test_mediapy_reads_and_shows_our_video_after_import_pd_mujoco(video, tmp_path):
    """As a user types it: import pd_mujoco (before or after mediapy), then mediapy's own
    read_video and show_video, with no ffmpeg on PATH and no setup call."""
    path, n_frames = video
    for order in ("import pd_mujoco, mediapy", "import mediapy, pd_mujoco"):
        program = f"""{order}
frames = mediapy.read_video({str(path)!r})
html = mediapy.show_video(frames, return_html=True)
print(frames.shape, frames.metadata.fps, "<video" in html)
"""
        done = subprocess.run(
            [sys.executable, "-c", program],
            cwd=tmp_path,
            env=_no_ffmpeg_path(),
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, (order, done.stderr)
        assert done.stdout.split() == [f"({n_frames:d},", f"{H},", f"{W},", "3)", str(FPS), "True"], done.stdout


def test_import_pd_mujoco_imports_neither_mediapy_nor_gymnasium():
    program = "import sys, pd_mujoco; print('mediapy' in sys.modules, 'gymnasium' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.split() == ["False", "False"], done.stderr


def test_mediapy_patched_restores_mediapy_as_it_found_it():
    program = """
import os
os.environ["PD_MUJOCO_MEDIAPY"] = "0"
import pd_mujoco, mediapy
from pd_mujoco.viz.media import mediapy_patched, setup_mediapy, restore_mediapy
own, ffmpeg = mediapy._run_ffmpeg, mediapy._config.ffmpeg_name_or_path
with mediapy_patched() as m:
    inside = m._run_ffmpeg is not own and m._config.ffmpeg_name_or_path != ffmpeg
after = mediapy._run_ffmpeg is own and mediapy._config.ffmpeg_name_or_path == ffmpeg
setup_mediapy(); setup_mediapy()
wrapped_once = mediapy._run_ffmpeg.__wrapped__ is own
restore_mediapy()
print(inside, after, wrapped_once, mediapy._run_ffmpeg is own)
"""
    done = subprocess.run(
        [sys.executable, "-c", program], env=_no_ffmpeg_path(), capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True", "True", "True"]
