"""Bad invocations of every script: exit status 2, one line on stderr naming the bad value,
no traceback, and nothing left behind (not even a hidden staging folder or lock).

Then the cases that need a run: Ctrl-C (exit status 130, one line), two runs taking the
same --out at once, and a MuJoCo run whose base leaves the floor (kept, with a warning and
the intervals in summary.json).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.control import run_cycles
from pd_mujoco.gait import Gait
from pd_mujoco.profile import Profile
from pd_mujoco.reference import NegativeNormalForce

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ROOT / "scripts"
VIOLENT = {"P1": 25, "T1": 0.03, "T2": 0.02, "T3": 0.03}  # theta' = 25 rad/s: m l theta'^2 = 9.4 N > (M + m) g
BIF = ("--transient", "2", "--periods", "2", "--num", "2", "--no-variants")

# (script, arguments, a piece of the message: the bad value or flag it names)
CASES = [
    # run_cycle.py
    ("run_cycle", ["--cycles", "0"], "--cycles"),
    ("run_cycle", ["--cycles", "two"], "'two'"),
    ("run_cycle", ["--cycles", "100000000"], "memory"),
    ("run_cycle", ["--param", "mu=-1"], "mu"),
    ("run_cycle", ["--param", "k=nan"], "nan"),
    ("run_cycle", ["--param", "bogus=1"], "bogus"),
    ("run_cycle", ["--param", "mu"], "NAME=VALUE"),
    ("run_cycle", ["--profile", "missing.json"], "missing.json"),
    ("run_cycle", ["--profile", "bad.json"], "bad.json"),
    ("run_cycle", ["--profile", "neg.json"], "P1"),
    ("run_cycle", ["--normal-force", "paper"], "--engine reference"),
    ("run_cycle", ["--engine", "bullet"], "bullet"),
    ("run_cycle", ["--video", "run.avi"], ".mp4"),
    ("run_cycle", ["--video", "nowhere/run.mp4"], "nowhere"),
    ("run_cycle", ["--out", "afile"], "is a file"),
    ("run_cycle", ["--out", "afile", "--force"], "is a file"),
    ("run_cycle", ["--out", "afile/sub"], "is a file"),
    ("run_cycle", ["--out", "done"], "exists"),
    ("run_cycle", ["--out", "link", "--force"], "symbolic link"),
    ("run_cycle", ["--out", "/proc/pd_mujoco/run"], "cannot create folder '/proc/pd_mujoco'"),
    ("run_cycle", ["--out", "/proc/run"], "cannot write in folder '/proc'"),
    ("run_cycle", ["--system", "pdc", "--engine", "reference", "--profile", "violent.json"], "leaves the floor"),
    ("run_cycle", ["--system", "viscoelastic", "--param", "c=100"], "diverged at t ="),
    # crossval.py
    ("crossval", ["--periods", "0"], "--periods"),
    ("crossval", ["--periods", "nan"], "nan"),
    ("crossval", ["--periods", "1e-5"], "two MuJoCo steps"),
    ("crossval", ["--contact", "timestep=0.2", "--contact", "solref_timeconst=0.4"], "cannot carry"),
    ("crossval", ["--contact", "bogus=1"], "bogus"),
    ("crossval", ["--contact", "timestep=fast"], "'fast'"),
    ("crossval", ["--contact", "cone=square"], "square"),
    ("crossval", ["--contact", "preset=bogus"], "bogus"),
    ("crossval", ["--contact", "solimp=0.9"], "solimp"),
    ("crossval", ["--contact", "timestep=0.01"], "solref_timeconst"),
    ("crossval", ["--out", "afile", "--force"], "is a file"),
    ("crossval", ["--out", "link", "--force"], "symbolic link"),
    ("crossval", ["--out", "done"], "exists"),
    ("crossval", ["--out", "/proc/run"], "cannot write in folder '/proc'"),
    ("crossval", ["--out", "nowhere/run"], "does not exist"),
    # bifurcation.py
    ("bifurcation", ["--param", "mu", "--start", "-0.1", "--stop", "0.1", *BIF], "mu"),
    ("bifurcation", ["--param", "M", "--start", "0", "--stop", "1", *BIF], "Params.M"),
    ("bifurcation", ["--param", "mu", "--start", "nan", "--stop", "nan", *BIF], "--start"),
    ("bifurcation", ["--param", "mu", "--start", "0", "--stop", "inf", *BIF], "--stop"),
    ("bifurcation", ["--map", "--start", "0.5", "--stop", "1", "--omega-start", "0", "--omega-stop", "1",
                     "--omega-num", "2", *BIF], "omega = 0.0"),
    ("bifurcation", ["--param", "h", "--fixed", "h=1", *BIF], "--fixed h"),
    ("bifurcation", ["--map", "--fixed", "omega=1", *BIF], "--fixed omega"),
    ("bifurcation", ["--map", "--param", "mu", *BIF], "--param mu"),
    ("bifurcation", ["--param", "bogus", *BIF], "bogus"),
    ("bifurcation", ["--param", "mu", *BIF], "--start and --stop"),
    ("bifurcation", ["--param", "h", "--start", "1", "--stop", "0.5", *BIF], "--reverse"),
    ("bifurcation", ["--num", "0", "--transient", "2", "--periods", "2"], "--num"),
    ("bifurcation", ["--omega-num", "0", "--map", *BIF], "--omega-num"),
    ("bifurcation", ["--param", "h", "--transient", "2", "--periods", "1", "--num", "2"], "--periods"),
    ("bifurcation", ["--workers", "0", *BIF], "--workers"),
    ("bifurcation", ["--history", "abc", *BIF], "--history"),
    ("bifurcation", ["--param", "mu", "--start", "0.01", "--stop", "0.1", "--history", "-1", *BIF], "--history -1.0"),
    ("bifurcation", ["--fixed", "mu=abc", *BIF], "abc"),
    ("bifurcation", ["--fixed", "mu=nan", *BIF], "--fixed mu"),
    ("bifurcation", ["--contact", "timestep=0.001", *BIF], "--engine mujoco"),
    ("bifurcation", ["--engine", "mujoco", "--normal-force", "paper", *BIF], "newtonian"),
    ("bifurcation", ["--engine", "mujoco", "--contact", "timestep=0.2", "--contact", "solref_timeconst=0.4", *BIF],
     "cannot carry"),
    ("bifurcation", ["--engine", "mujoco", "--fixed", "c=100", *BIF], "MuJoCo diverged at t ="),
    ("bifurcation", ["--transient", "2", "--periods", "100000000000", "--num", "2"], "memory"),
    ("bifurcation", ["--out", "done", *BIF], "exists"),
    ("bifurcation", ["--out", "afile", "--force", *BIF], "is a file"),
    ("run_cycle", ["--profile", "gait_bad.json"], "missing"),
    ("run_cycle", ["--profile", "gait_series.json", "--system", "pdc"], "series gait"),
    ("run_cycle", ["--system", "series"], "series gait"),
    # optimize_gait.py
    ("optimize_gait", ["--max-torque", "0.01"], "infeasible"),
    ("optimize_gait", ["--max-torque", "-1"], "positive"),
    ("optimize_gait", ["--max-torque", "nan"], "nan"),
    ("optimize_gait", ["--design", "legs"], "legs"),
    ("optimize_gait", ["--family", "wave"], "wave"),
    ("optimize_gait", ["--budget", "0"], "--budget"),
    ("optimize_gait", ["--restarts", "0"], "--restarts"),
    ("optimize_gait", ["--seed", "-1"], "--seed"),
    ("optimize_gait", ["--knots", "2", "--family", "spline"], "knots"),
    ("optimize_gait", ["--param", "mu=-1"], "mu"),
    ("optimize_gait", ["--max-motor-speed", "0"], "motor speed"),
    ("optimize_gait", ["--out", "done"], "exists"),
    ("optimize_gait", ["--out", "afile", "--force"], "is a file"),
    ("optimize_gait", ["--out", "/proc/run"], "cannot write in folder '/proc'"),
    # atlas.py (its own tests hold the full table; these run it as a user would)
    ("atlas", ["run", "--axis", "zeta=0:1:3", "--out", "new.zarr"], "zeta"),
    ("atlas", ["run", "--axis", "h=1:0.5:3", "--out", "new.zarr"], "reversed"),
    ("atlas", ["run", "--axis", "h=0.5:1:3", "--fixed", "h=1", "--out", "new.zarr"], "both swept"),
    ("atlas", ["run", "--axis", "mu=-0.1,0.01", "--out", "new.zarr"], "mu = -0.1"),
    ("atlas", ["run", "--axis", "h=0.5:1:3", "--out", "done"], "done"),
    ("atlas", ["info", "missing.zarr"], "missing.zarr"),
    # render_video.py
    ("render_video", ["--cycles", "1", "--out", "v.avi"], ".mp4"),
    ("render_video", ["--cycles", "1", "--width", "641", "--out", "v.mp4"], "641"),
    ("render_video", ["--cycles", "1", "--height", "0", "--out", "v.mp4"], "height"),
    ("render_video", ["--cycles", "1", "--fps", "0", "--out", "v.mp4"], "fps"),
    ("render_video", ["--cycles", "1", "--camera", "top", "--out", "v.mp4"], "top"),
    ("render_video", ["--cycles", "1", "--system", "cart", "--out", "v.mp4"], "cart"),
    ("render_video", ["--run", "empty", "--out", "v.mp4"], "summary.json"),
    ("render_video", ["--cycles", "1", "--out", "old.mp4"], "exists"),
    ("render_video", ["--cycles", "1", "--out", "/proc/pd_mujoco/v.mp4"], "/proc/pd_mujoco"),
    # report.py
    ("report", ["nowhere"], "'nowhere' is not a folder"),
    ("report", ["done"], "'done' is not a run folder"),
    ("report", ["bad_run"], "is not JSON"),
]

#: The --out each script gets when the row names none (run_cycle's is optional).
DEFAULT_OUT = {"run_cycle": ["--out", "new"], "crossval": ["--out", "new"], "bifurcation": ["--out", "new"],
               "optimize_gait": ["--out", "new"], "atlas": [], "render_video": [], "report": []}


def _setup(folder: Path) -> None:
    (folder / "afile").write_text("not a folder\n")
    (folder / "real").mkdir()
    (folder / "link").symlink_to("real")
    (folder / "done").mkdir()
    (folder / "done" / "keep.txt").write_text("an earlier result\n")
    (folder / "empty").mkdir()
    (folder / "old.mp4").write_bytes(b"an earlier video")
    (folder / "bad.json").write_text("{")
    (folder / "neg.json").write_text(json.dumps({"P1": -1}))
    (folder / "violent.json").write_text(json.dumps(VIOLENT))
    (folder / "gait_bad.json").write_text(json.dumps({"family": "eq8", "design": "pdc", "parameters": {"P1": 1}}))
    Gait.default("series").save(folder / "gait_series.json")
    (folder / "bad_run").mkdir()
    (folder / "bad_run" / "summary.json").write_text("{")


def _snapshot(folder: Path) -> list:
    """Every entry under folder, hidden ones included, with file contents."""
    return sorted((str(p.relative_to(folder)), p.is_symlink(), p.is_dir(),
                   p.read_bytes() if p.is_file() and not p.is_symlink() else None) for p in folder.rglob("*"))


def _run(script, args, cwd, **kw):
    return subprocess.run([sys.executable, str(SCRIPTS / f"{script}.py"), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120, **kw)


@pytest.mark.parametrize("script,args,names", CASES, ids=[f"{c[0]}:{' '.join(c[1])}"[:80] for c in CASES])
def test_bad_invocation_is_one_line_exit_2_and_leaves_nothing(tmp_path, script, args, names):
    _setup(tmp_path)
    before = _snapshot(tmp_path)
    argv = list(args) if "--out" in args else [*args, *DEFAULT_OUT[script]]
    if script == "run_cycle":
        argv += ["--cycles", "1", "--quiet"] if "--cycles" not in argv else ["--quiet"]
    r = _run(script, argv, tmp_path)
    lines = r.stderr.splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(lines) == 1, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and lines[0].startswith(f"{script}.py: error: ")
    assert names in lines[0], lines[0]
    assert _snapshot(tmp_path) == before


def test_the_table_covers_every_script_with_40_cases():
    assert len(CASES) >= 40
    assert {c[0] for c in CASES} == {p.stem for p in SCRIPTS.glob("*.py") if not p.stem.startswith("_")}


# --- runs that get going -------------------------------------------------------------------

def _interruptible():
    """In the child: take SIGINT's default action back. A shell that runs the suite in the
    background starts it with SIGINT ignored, and Python then never raises KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(path: Path, proc, timeout=60.0):
    end = time.monotonic() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.05)


@pytest.mark.parametrize("script,args,delay", [
    ("run_cycle", ["--cycles", "50", "--system", "pdc", "--quiet"], 0.3),
    ("crossval", ["--periods", "50"], 0.3),
    ("bifurcation", ["--param", "h", "--num", "40", "--transient", "400", "--periods", "400"], 0.3),
    # long enough for its worker processes to be running
    ("optimize_gait", ["--design", "series", "--budget", "100000", "--workers", "2", "--quiet"], 4.0),
])
def test_ctrl_c_is_one_line_exit_130_and_nothing_written(tmp_path, script, args, delay):
    """Ctrl-C as a terminal sends it: to the whole process group (worker processes too)."""
    def interruptible_group():
        _interruptible()
        os.setpgrp()

    proc = subprocess.Popen([sys.executable, str(SCRIPTS / f"{script}.py"), *args, "--out", "run"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible_group)
    _wait_for(tmp_path / ".run.lock", proc)  # the folder is claimed: the run is under way
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip() and "sweep:" not in line]  # not the progress bar
    assert lines == [f"{script}.py: interrupted; nothing written"], err
    assert list(tmp_path.iterdir()) == []


def test_two_runs_with_the_same_out_one_wins_the_other_is_refused(tmp_path):
    cmd = [sys.executable, str(SCRIPTS / "run_cycle.py"), "--cycles", "1", "--system", "pdc", "--quiet", "--out", "same"]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    codes = sorted(rc for rc, _ in results)
    assert codes == [0, 2], results
    err = next(e for rc, e in results if rc == 2).splitlines()
    assert len(err) == 1 and "exists" in err[0] and "Traceback" not in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same"]  # no lock, no staging folder left
    summary = json.loads((tmp_path / "same" / "summary.json").read_text())
    assert list(summary["systems"]) == ["pdc"]
    for p in procs:
        p.stdout.close()
        p.stderr.close()


def test_run_that_leaves_the_floor_is_kept_with_a_warning_and_its_intervals(tmp_path):
    (tmp_path / "violent.json").write_text(json.dumps(VIOLENT))
    r = _run("run_cycle", ["--cycles", "1", "--system", "pdc", "--quiet", "--profile", "violent.json", "--out", "run"],
             tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("run_cycle.py: warning: pdc: the base left the floor"), lines
    lift = json.loads((tmp_path / "run" / "summary.json").read_text())["systems"]["pdc"]["liftoff"]
    table = np.genfromtxt(tmp_path / "run" / "trajectory_pdc.csv", delimiter=",", names=True)
    off = table["normal_force_N"] <= 0
    assert lift["rows_off_floor"] == int(off.sum()) > 0
    starts = [a for a, _ in lift["intervals_s"]]
    # each interval starts on a row without floor force, right after one with it
    i = np.flatnonzero(np.diff(off.astype(int)) == 1) + 1
    assert starts == pytest.approx(list(table["t_s"][i]), abs=1e-9)
    # the exact reference, on the same closed loop, loses the floor at the same instant
    with pytest.raises(NegativeNormalForce) as exact:
        run_cycles(Params.paper(), Profile.from_dict(VIOLENT), 1, system="pdc", engine="reference")
    assert starts[0] == pytest.approx(exact.value.time, abs=2e-3)
