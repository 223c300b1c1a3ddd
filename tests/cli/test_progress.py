"""Progress bars (issue 32, item 5): on a terminal the long commands draw a tqdm bar with its
estimate on stderr; into a file or a pipe, or with --quiet, they draw nothing. The speed
study's hooks tell each cycle and each course."""

import fcntl
import os
import pty
import select
import shutil
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest
from test_bad_input import _run_here

from pd_mujoco.cli.exits import progress_bar

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"

#: Runs of a few seconds each on the compiled loop (the bars wait 1 s before they draw): the
#: script, its arguments and the label of the bar it must draw.
RUNS = {
    "run_cycle": ("run_cycle", ["--cycles", "40", "--system", "pdc", "--out", "run"], "pdc: "),
    "bifurcation": (
        "bifurcation",
        ["--param", "h", "--num", "32", "--transient", "2000", "--periods", "800", "--no-variants", "--out", "b"],
        "h sweep: ",
    ),
    "render_video": (
        "render_video",
        [
            "--cycles",
            "30",
            "--system",
            "pdc",
            "--width",
            "64",
            "--height",
            "48",
            "--fps",
            "1",
            "--no-shadows",
            "--out",
            "v.mp4",
        ],
        "pdc: ",
    ),
    # the video of a recorded run (PREPARED): its frames
    "render_video --run": (
        "render_video",
        [
            "--run",
            "run",
            "--system",
            "pdc",
            "--width",
            "64",
            "--height",
            "48",
            "--fps",
            "8",
            "--no-shadows",
            "--out",
            "v.mp4",
        ],
        "video: ",
    ),
    "track_speed": ("track_speed", ["--cycles", "24", "--out", "run"], "viscoelastic: "),  # the loops' cycles
    "track_speed --batch": (
        "track_speed",
        ["--batch", "1", "--cycles", "6", "--workers", "1", "--out", "run"],
        "batch, 1 worker(s): ",  # its courses
    ),
}

#: What a run needs beside it, made first (quietly, without a terminal): script and arguments.
PREPARED = {"render_video --run": ("run_cycle", ["--cycles", "4", "--system", "pdc", "--quiet", "--out", "run"])}


def _under_pty(argv: list, cwd: Path, timeout: float = 300.0) -> tuple[int, str]:
    """(exit status, what the command wrote) of `argv` with stdout and stderr on a
    pseudo-terminal of 24 x 100 characters (a size of 0 x 0 would make tqdm draw nothing)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, env=env)
    os.close(slave)
    chunks, end = [], time.monotonic() + timeout
    try:
        while time.monotonic() < end:
            if select.select([master], [], [], 1.0)[0]:
                try:
                    data = os.read(master, 65536)
                except OSError:  # EIO: the terminal's last writer is gone
                    break
                if not data:
                    break
                chunks.append(data)
            elif proc.poll() is not None:
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        os.close(master)
    return proc.returncode, b"".join(chunks).decode(errors="replace")


def _is_bar(text: str, label: str) -> bool:
    """A tqdm bar of `label` with an estimate: 'label:  40%|###   | 8/20 [00:03<00:05, 2.1it/s]'."""
    return any(piece.startswith(label) and "%|" in piece and "<" in piece for piece in text.split("\r"))


@pytest.mark.slow
@pytest.mark.parametrize("run", RUNS)
def test_a_long_command_draws_a_bar_on_a_terminal_and_nothing_into_a_pipe(tmp_path, monkeypatch, capsys, run):
    script, args, label = RUNS[run]
    (tmp_path / "tty").mkdir()
    if run in PREPARED:
        monkeypatch.chdir(tmp_path / "tty")
        assert _run_here(*PREPARED[run], capsys)[0] == 0
    shutil.copytree(tmp_path / "tty", tmp_path / "pipe")
    rc, text = _under_pty([sys.executable, str(SCRIPTS / f"{script}.py"), *args], tmp_path / "tty")
    assert rc == 0, text[-2000:]
    assert _is_bar(text, label), text[-2000:]
    monkeypatch.chdir(tmp_path / "pipe")
    rc, err = _run_here(script, args, capsys)  # stderr is pytest's capture: no terminal
    assert rc == 0, err[-2000:]
    assert "%|" not in err and "\r" not in err, err[-2000:]


@pytest.mark.slow
def test_quiet_draws_no_bar_even_on_a_terminal(tmp_path):
    _, args, label = RUNS["bifurcation"]
    rc, text = _under_pty([sys.executable, str(SCRIPTS / "bifurcation.py"), *args, "--quiet"], tmp_path)
    assert rc == 0 and not _is_bar(text, label) and "%|" not in text, text[-2000:]


def test_progress_bar_draws_nothing_into_a_file(capsys):
    with progress_bar(total=3, desc="sweep", mininterval=0) as bar:
        for _ in range(3):
            bar.update(1)
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_the_speed_loops_tell_each_cycle_and_a_batch_each_course():
    from pd_mujoco.studies.speed import batch, compare, course_of

    told = []
    compare(course_of("viscoelastic", 0.3, None, 3, 0, (0.5, 1.5), 1.0, 0.0), 0.5, progress=lambda *t: told.append(t))
    assert told == [(i, 6) for i in range(7)]  # each cycle of the open, then the closed loop as it begins; the end
    told.clear()
    batch(["viscoelastic"], 0.3, None, 2, [0], (0.5, 1.5), [0.8, 1.2], 0.0, 0.5, progress=lambda *t: told.append(t))
    assert told == [(1, 2), (2, 2)]
