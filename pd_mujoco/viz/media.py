"""mediapy, set up to read and write videos with the ffmpeg that a plain `pip install` brings.

    from pd_mujoco.viz.media import setup_mediapy
    mediapy = setup_mediapy()
    frames = mediapy.read_video("run.mp4")      # (n_frames, height, width, 3) uint8
    mediapy.show_video(frames)                  # in a notebook (fps from frames.metadata)

`setup_mediapy()` does two things, once per process, and returns the `mediapy` module:

1. Which ffmpeg: if mediapy finds no ffmpeg of its own (none on PATH and none set with
   `mediapy.set_ffmpeg`), it is pointed at the binary that the imageio-ffmpeg wheel ships,
   so that no system package is needed. An ffmpeg the user chose is left alone.
2. Its arguments: mediapy 1.2.7 (the latest release) reads videos with `-vsync 0` and
   `-vsync vfr`. FFmpeg deprecated `-vsync` in 5.1 for `-fps_mode` and removed it in 9.0,
   which is what imageio-ffmpeg 0.8 bundles (n9.0.2), so there `mediapy.read_video` fails
   with "Unable to parse video header: ffmpeg version n9.0.2 ... Unrecognized option
   'vsync'" (the version banner is just the start of ffmpeg's error output; the header
   parse fails because ffmpeg stopped at the option). For an ffmpeg of 5.1 or later, or a
   git snapshot without a release number, the adapter rewrites `-vsync MODE` into
   `-fps_mode MODE` (numeric modes by name: 0 passthrough, 1 cfr, 2 vfr, -1 auto; FFmpeg 9
   accepts only the names) in the argument list mediapy hands to its one ffmpeg launcher,
   `mediapy._run_ffmpeg`. Older ffmpegs get mediapy's arguments unchanged. The fix upstream
   is google/mediapy pull request 88 (open, unreleased); when a mediapy release stops
   passing `-vsync`, the rewrite finds nothing to do.

Pinning imageio-ffmpeg below 0.7 (ffmpeg 7.1, which still accepts `-vsync`) would not
help a user whose own ffmpeg on PATH is 9.x, so the adapter is the fix.
"""

from __future__ import annotations

import functools
import re
import subprocess

__all__ = ["setup_mediapy", "ffmpeg_version", "fps_mode_args"]

#: `-vsync` values and their `-fps_mode` names.
_FPS_MODES = {"0": "passthrough", "1": "cfr", "2": "vfr", "-1": "auto"}
#: The first FFmpeg release with `-fps_mode`.
_FPS_MODE_SINCE = (5, 1)


@functools.cache
def ffmpeg_version(ffmpeg: str) -> tuple[int, int] | None:
    """(major, minor) of the ffmpeg executable `ffmpeg`, from `ffmpeg -version`.

    None for a build without a release number (a git snapshot, "ffmpeg version N-12345-g...").
    Release builds read "ffmpeg version 6.1.1-3ubuntu5" or "ffmpeg version n9.0.2-17-g...".
    """
    first = subprocess.run([ffmpeg, "-version"], capture_output=True, text=True, check=True).stdout.split("\n")[0]
    m = re.match(r"ffmpeg version n?(\d+)\.(\d+)", first)
    return (int(m.group(1)), int(m.group(2))) if m else None


def fps_mode_args(args, version: tuple[int, int] | None) -> list[str]:
    """ffmpeg arguments `args` with each `-vsync MODE` as `-fps_mode NAME` if `version` has it.

    `version` is `ffmpeg_version(...)`; None (a snapshot) counts as new.
    """
    args = list(args)
    if version is not None and version < _FPS_MODE_SINCE:
        return args
    out = []
    it = iter(args)
    for a in it:
        if a == "-vsync":
            mode = next(it)
            out += ["-fps_mode", _FPS_MODES.get(mode, mode)]
        else:
            out.append(a)
    return out


_ready = False


def setup_mediapy():
    """The `mediapy` module, with an ffmpeg it can find and arguments that ffmpeg accepts.

    Idempotent; see the module docstring. Importing mediapy takes about 0.5 s (it loads
    matplotlib and IPython), which is why `import pd_mujoco` does not do it.
    """
    global _ready
    import mediapy

    if not _ready:
        if not mediapy.video_is_available():
            import imageio_ffmpeg

            mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
        launch = mediapy._run_ffmpeg

        @functools.wraps(launch)
        def run_ffmpeg(ffmpeg_args, *a, **kw):
            return launch(fps_mode_args(ffmpeg_args, ffmpeg_version(mediapy._get_ffmpeg_path())), *a, **kw)

        mediapy._run_ffmpeg = run_ffmpeg
        _ready = True
    return mediapy
