"""--force is transactional and every command stops on SIGINT / SIGTERM (issue 34).

The old result folder (or atlas store) stays whole until the new one is complete: an
interrupted or crashed `--force` run leaves it exactly as it was, and nothing beside it (no
lock, no staging folder). Runs whose compiled loops would take hours stop on the signal.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pd_mujoco.folders import write_marker

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"


def _snapshot(folder: Path) -> list:
    """Every entry under folder, hidden ones included, with file contents."""
    return sorted(
        (str(p.relative_to(folder)), p.is_dir(), p.read_bytes() if p.is_file() else None) for p in folder.rglob("*")
    )


def _group(cmd, cwd):
    """Start cmd as a terminal starts a job: its own process group, SIGINT not ignored."""

    def interruptible_group():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.setpgrp()

    return subprocess.Popen(
        cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible_group
    )


def _wait_for(tmp_path: Path, pattern: str, proc, timeout=120.0):
    end = time.monotonic() + timeout
    while not list(tmp_path.glob(pattern)):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"{pattern} never appeared"
        time.sleep(0.05)


def _wait_for_cpu(proc, seconds: float, timeout: float = 300.0) -> None:
    """Wait until `proc` has run `seconds` of CPU time (its imports take about 2.2 s of it
    on this machine, whatever the load): a run with no file to show it is under way is then
    in its loop, not still importing."""
    ticks = os.sysconf("SC_CLK_TCK")
    end = time.monotonic() + timeout
    while True:
        fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / ticks >= seconds:
            return
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"the run never reached {seconds} s of CPU time"
        time.sleep(0.1)


def _old_result_folder(path: Path) -> None:
    path.mkdir()
    (path / "summary.json").write_text('{"an": "earlier run"}\n')
    write_marker(path)


def _old_store(path: Path) -> None:
    from pd_mujoco.atlas.spec import AtlasSpec, parse_axis
    from pd_mujoco.atlas.store import run_atlas

    spec = AtlasSpec(axes=[parse_axis("h=0.6,0.8,1.0,1.2")], n_transient=2, n_periods=8, max_periods=16, chunk_points=2)
    run_atlas(spec, path)


LONG_ATLAS = [
    "run",
    "--axis",
    "h=0.5:1:40",
    "--transient",
    "3000",
    "--periods",
    "300",
    "--chunk-points",
    "1",
    "--workers",
    "1",
]

#: (script, arguments of a run that takes minutes or more, its output, what shows it is under way)
RUNS = [
    ("run_cycle", ["--cycles", "2000", "--system", "pdc", "--quiet", "--out", "run"], "run", ".run.lock"),
    ("crossval", ["--periods", "2000", "--out", "run"], "run", ".run.lock"),
    (
        "bifurcation",
        ["--param", "h", "--num", "40", "--transient", "4000", "--periods", "4000", "--out", "run"],
        "run",
        ".run.lock",
    ),
    (
        "optimize_gait",
        ["--design", "series", "--budget", "100000", "--workers", "1", "--quiet", "--out", "run"],
        "run",
        ".run.lock",
    ),
    ("atlas", [*LONG_ATLAS, "--out", "a.zarr"], "a.zarr", ".a.zarr.tmp-*"),
    (
        "render_video",
        ["--cycles", "200", "--system", "pdc", "--width", "160", "--height", "120", "--no-shadows", "--out", "v.mp4"],
        "v.mp4",
        ".v.mp4.lock",
    ),
]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("script,args,out,under_way", RUNS, ids=[r[0] for r in RUNS])
def test_an_interrupted_force_run_leaves_the_old_output_whole(tmp_path, script, args, out, under_way, sig):
    if script == "atlas":
        _old_store(tmp_path / out)
    elif out.endswith(".mp4"):
        (tmp_path / out).write_bytes(b"an earlier video")
    else:
        _old_result_folder(tmp_path / out)
    before = _snapshot(tmp_path)
    proc = _group([sys.executable, str(SCRIPTS / f"{script}.py"), *args, "--force"], tmp_path)
    _wait_for(tmp_path, under_way, proc)
    time.sleep(1.0)
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("atlas:", "dask:"))]
    assert "Traceback" not in err and len(lines) == 1 and "interrupted" in lines[0], err
    assert _snapshot(tmp_path) == before  # the old output as it was, nothing beside it


@pytest.mark.slow
def test_a_crashed_force_atlas_run_leaves_the_old_store_whole(tmp_path):
    from pd_mujoco.atlas.spec import AtlasSpec, parse_axis
    from pd_mujoco.atlas.store import atlas_info, run_atlas

    store = tmp_path / "a.zarr"
    _old_store(store)
    before = _snapshot(tmp_path)

    def crash(points):
        raise RuntimeError("a worker died")

    spec = AtlasSpec(axes=[parse_axis("h=0.5,0.7,0.9")], n_transient=2, n_periods=8, max_periods=16, chunk_points=1)
    with pytest.raises(RuntimeError, match="a worker died"):
        run_atlas(spec, store, force=True, progress=crash)
    assert _snapshot(tmp_path) == before
    # and a --force run that completes replaces it
    run_atlas(spec, store, force=True)
    assert atlas_info(store)["points"] == 3 and sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr"]


@pytest.mark.slow
def test_an_interrupted_new_atlas_store_keeps_its_chunks_for_resume(tmp_path):
    """Without --force (a new store) the store goes in place at once: --resume continues it."""
    proc = _group([sys.executable, str(SCRIPTS / "atlas.py"), *LONG_ATLAS, "--out", "a.zarr"], tmp_path)
    _wait_for(tmp_path, "a.zarr/done/.zarray", proc)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "--resume" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr"]


#: Runs whose compiled loops would take hours (the kernel in this process, on its threads,
#: or on Dask worker processes), and what shows they are under way.
HOURS = [
    (
        "bifurcation",
        ["--param", "h", "--num", "3", "--transient", "1000000", "--periods", "1000000", "--out", "o"],
        "*.lock",
    ),
    ("atlas", ["check", "--at", "h=1", "--transient", "1000000", "--engines", "kernel"], None),
    ("atlas", ["run", "--axis", "h=0.5,1", "--transient", "1000000", "--workers", "1", "--out", "a.zarr"], "a.zarr"),
]


def _group_alive(pgid: int) -> bool:
    return bool(subprocess.run(["pgrep", "-g", str(pgid)], capture_output=True).stdout.split())


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("script,args,under_way", HOURS, ids=["bifurcation", "atlas-check", "atlas-run"])
def test_a_run_that_would_take_hours_stops_on_the_signal(tmp_path, script, args, under_way, sig):
    proc = _group([sys.executable, str(SCRIPTS / f"{script}.py"), *args], tmp_path)
    if under_way is not None:
        _wait_for(tmp_path, under_way, proc)
    else:
        _wait_for_cpu(proc, 4.0)
    time.sleep(5.0 if script == "atlas" else 3.0)  # well into the compiled loop
    assert proc.poll() is None
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("atlas:", "dask:"))]
    lines = [line for line in lines if "warning: " not in line]  # the estimate of a long run
    assert "Traceback" not in err and len(lines) == 1 and "interrupted" in lines[0], err
    end = time.monotonic() + 30
    while _group_alive(proc.pid):  # worker processes, the fork server: gone too
        assert time.monotonic() < end, "processes of the run outlived it"
        time.sleep(0.1)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == (["a.zarr"] if args[-1] == "a.zarr" else []), left
