"""mediapy, set up to read and write videos with the ffmpeg that a plain `pip install` brings.

    from pd_mujoco.viz.media import setup_mediapy, mediapy_patched
    mediapy = setup_mediapy()                   # for the rest of the process (idempotent)
    frames = mediapy.read_video("run.mp4")      # (n_frames, height, width, 3) uint8
    mediapy.show_video(frames)                  # in a notebook (fps from frames.metadata)

    with mediapy_patched() as mediapy:          # only inside the block; restored after
        frames = mediapy.read_video("run.mp4")

The set-up does two things to the `mediapy` module and nothing else:

1. Which ffmpeg: if mediapy finds no ffmpeg of its own (none on PATH and none set with
   `mediapy.set_ffmpeg`), it is pointed at the binary that the imageio-ffmpeg wheel ships.
   An ffmpeg the user chose is left alone.
2. Its arguments: for an ffmpeg of 5.1 or later (or a git snapshot without a release
   number), each `-vsync MODE` that mediapy passes is rewritten into `-fps_mode NAME`
   (`fps_mode_args`) in the argument list mediapy hands to its one ffmpeg launcher,
   `mediapy._run_ffmpeg`; older ffmpegs get mediapy's arguments unchanged. Why: see
   docs/rendering.md ("Reading back with mediapy").

Who applies it: `setup_mediapy()` for the whole process; `mediapy_patched()` for a block
(it restores the launcher and the ffmpeg setting it found); `restore_mediapy()` undoes
`setup_mediapy()`. `import pd_mujoco` runs `setup_mediapy()` when `mediapy` is imported
(`pd_mujoco.registration`), so that `mediapy.read_video` works as typed, unless the
environment variable `PD_MUJOCO_MEDIAPY` is "0" (opt out: mediapy is then left untouched
until one of the functions here is called).
"""

from __future__ import annotations

import contextlib
import functools
import re
import subprocess
from collections.abc import Iterable, Iterator
from types import ModuleType

__all__ = ["setup_mediapy", "restore_mediapy", "mediapy_patched", "ffmpeg_version", "fps_mode_args"]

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


def fps_mode_args(args: Iterable[str], version: tuple[int, int] | None) -> list[str]:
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


#: What `setup_mediapy` replaced: (mediapy's own `_run_ffmpeg`, the ffmpeg setting it found),
#: or None while mediapy is as it was.
_saved: tuple | None = None


def setup_mediapy() -> ModuleType:
    """The `mediapy` module, with an ffmpeg it can find and arguments that ffmpeg accepts,
    for the rest of the process (until `restore_mediapy`). Idempotent; see the module docstring."""
    global _saved
    import mediapy

    if _saved is None:
        saved = (mediapy._run_ffmpeg, mediapy._config.ffmpeg_name_or_path)
        if not mediapy.video_is_available():
            import imageio_ffmpeg

            mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
        launch = saved[0]

        @functools.wraps(launch)
        def run_ffmpeg(ffmpeg_args, *a, **kw):
            return launch(fps_mode_args(ffmpeg_args, ffmpeg_version(mediapy._get_ffmpeg_path())), *a, **kw)

        mediapy._run_ffmpeg = run_ffmpeg
        _saved = saved
    return mediapy


def restore_mediapy() -> None:
    """Undo `setup_mediapy`: mediapy's own ffmpeg launcher and ffmpeg setting (no-op if not set up)."""
    global _saved
    if _saved is None:
        return
    import mediapy

    mediapy._run_ffmpeg, ffmpeg = _saved
    mediapy.set_ffmpeg(ffmpeg)
    _saved = None


@contextlib.contextmanager
def mediapy_patched() -> Iterator:
    """`setup_mediapy()` for the block only: yields `mediapy`; on exit mediapy is as it was
    (still set up if it was set up before the block)."""
    was_set_up = _saved is not None
    try:
        yield setup_mediapy()
    finally:
        if not was_set_up:
            restore_mediapy()
