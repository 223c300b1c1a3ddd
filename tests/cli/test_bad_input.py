"""Bad invocations of every script: exit status 2, one line on stderr naming the bad value,
no traceback, and nothing left behind (not even a hidden staging folder or lock).

Then the cases that need a run: Ctrl-C (exit status 130, one line), two runs taking the
same --out at once, and a MuJoCo run whose base leaves the floor (kept, with a warning and
the intervals in summary.json).
"""

import functools
import hashlib
import importlib.util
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
from pd_mujoco.engines.exact import NegativeNormalForce
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.excitation import Excitation
from pd_mujoco.targets.gait import Gait
from pd_mujoco.trajectory import CSV_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
VIOLENT = {"P1": 25, "T1": 0.03, "T2": 0.02, "T3": 0.03}  # theta' = 25 rad/s: m l theta'^2 = 9.4 N > (M + m) g
BIF = ("--transient", "2", "--periods", "2", "--num", "2", "--no-variants")

# (script, arguments, a piece of the message: the bad value or flag it names)
CASES = [
    # run_cycle.py
    ("run_cycle", ["--cycles", "0"], "--cycles"),
    ("run_cycle", ["--cycles", "two"], "'two'"),
    ("run_cycle", ["--cycles", "100000000"], "--cycles = 100000000"),
    ("run_cycle", ["--param", "mu=-1"], "mu"),
    ("run_cycle", ["--param", "k=nan"], "nan"),
    ("run_cycle", ["--param", "bogus=1"], "bogus"),
    ("run_cycle", ["--param", "mu"], "NAME=VALUE"),
    ("run_cycle", ["--profile", "missing.json"], "missing.json"),
    ("run_cycle", ["--profile", "bad.json"], "bad.json"),
    ("run_cycle", ["--profile", "neg.json"], "P1"),
    ("run_cycle", ["--normal-force", "paper"], "--engine exact"),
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
    ("run_cycle", ["--system", "pdc", "--engine", "exact", "--profile", "violent.json"], "leaves the floor"),
    ("run_cycle", ["--system", "viscoelastic", "--param", "c=100"], "--param nu = 3886"),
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
    # bifurcation.py
    ("bifurcation", ["--param", "mu", "--start", "-0.1", "--stop", "0.1", *BIF], "mu"),
    ("bifurcation", ["--param", "M", "--start", "0", "--stop", "1", *BIF], "--start (M) = 0.0"),
    ("bifurcation", ["--param", "mu", "--start", "nan", "--stop", "nan", *BIF], "--start"),
    ("bifurcation", ["--param", "mu", "--start", "0", "--stop", "inf", *BIF], "--stop"),
    (
        "bifurcation",
        ["--map", "--start", "0.5", "--stop", "1", "--omega-start", "0", "--omega-stop", "1", "--omega-num", "2", *BIF],
        "--omega-start (omega) = 0.0",
    ),
    ("bifurcation", ["--param", "h", "--fixed", "h=1", *BIF], "--fixed h"),
    ("bifurcation", ["--map", "--fixed", "omega=1", *BIF], "--fixed omega"),
    ("bifurcation", ["--map", "--param", "mu", *BIF], "--param mu"),
    ("bifurcation", ["--param", "bogus", *BIF], "bogus"),
    ("bifurcation", ["--param", "mu", *BIF], "--start and --stop"),
    ("bifurcation", ["--param", "h", "--start", "1", "--stop", "0.5", *BIF], "--reverse"),
    ("bifurcation", ["--num", "0", "--transient", "2", "--periods", "2"], "--num"),
    ("bifurcation", ["--omega-num", "0", "--map", *BIF], "--omega-num"),
    ("bifurcation", ["--param", "h", "--transient", "2", "--periods", "1", "--num", "2"], "--periods"),
    ("bifurcation", ["--threads", "0", *BIF], "--threads"),
    ("bifurcation", ["--history", "abc", *BIF], "--history"),
    ("bifurcation", ["--param", "mu", "--start", "0.01", "--stop", "0.1", "--history", "-1", *BIF], "--history = -1.0"),
    ("bifurcation", ["--fixed", "mu=abc", *BIF], "abc"),
    ("bifurcation", ["--fixed", "mu=nan", *BIF], "--fixed mu"),
    ("bifurcation", ["--contact", "timestep=0.001", *BIF], "--engine mujoco"),
    ("bifurcation", ["--engine", "mujoco", "--normal-force", "paper", *BIF], "newtonian"),
    (
        "bifurcation",
        ["--engine", "mujoco", "--contact", "timestep=0.2", "--contact", "solref_timeconst=0.4", *BIF],
        "cannot carry",
    ),
    ("bifurcation", ["--engine", "mujoco", "--fixed", "c=100", *BIF], "nu = 3886"),
    ("bifurcation", ["--transient", "2", "--periods", "100000000000", "--num", "2"], "--periods = 100000000000"),
    ("bifurcation", ["--transient", "2", "--periods", "1000000", "--num", "100000"], "memory"),
    ("bifurcation", ["--out", "done", *BIF], "exists"),
    ("bifurcation", ["--out", "afile", "--force", *BIF], "is a file"),
    ("run_cycle", ["--profile", "gait_bad.json"], "missing"),
    ("run_cycle", ["--profile", "gait_series.json", "--system", "pdc"], "series gait"),
    ("run_cycle", ["--system", "series"], "series gait"),
    ("run_cycle", ["--video-size", "abc", "--video", "x.mp4"], "--video-size 'abc'"),
    ("run_cycle", ["--video-fps", "0", "--video", "x.mp4"], "--video-fps = 0.0"),
    ("run_cycle", ["--video-fps", "nan", "--video", "x.mp4"], "nan"),
    ("run_cycle", ["--video-fps", "24"], "without --video it does nothing"),  # a flag that would be ignored
    ("run_cycle", ["--video-size", "320x240"], "--video-size sets the --video file's frames"),
    # optimize_gait.py
    ("optimize_gait", ["--torque-limit", "-1"], "--torque-limit = -1.0"),
    ("optimize_gait", ["--torque-limit", "nan"], "nan"),
    ("optimize_gait", ["--design", "legs"], "legs"),
    ("optimize_gait", ["--family", "wave"], "wave"),
    ("optimize_gait", ["--knots", "6"], "with --family eq8 it does nothing"),  # a flag that would be ignored
    ("optimize_gait", ["--budget", "0"], "--budget"),
    ("optimize_gait", ["--budget", "legs=100"], "legs"),
    ("optimize_gait", ["--budget", "series=many"], "series=many"),
    ("optimize_gait", ["--restarts", "0"], "--restarts"),
    ("optimize_gait", ["--seed", "-1"], "--seed"),
    ("optimize_gait", ["--knots", "2", "--family", "spline"], "knots"),
    ("optimize_gait", ["--param", "mu=-1"], "mu"),
    ("optimize_gait", ["--max-motor-speed", "0"], "--max-motor-speed"),
    ("optimize_gait", ["--objective", "fast"], "--objective"),
    ("optimize_gait", ["--rules", "loose"], "--rules"),
    ("optimize_gait", ["--max-motor-accel", "0"], "max_motor_accel"),
    ("optimize_gait", ["--max-motor-accel", "nan"], "nan"),
    ("optimize_gait", ["--periods", "0"], "--periods"),
    ("optimize_gait", ["--cycles", "0"], "--cycles = 0"),
    ("optimize_gait", ["--scheduler", "tcp://127.0.0.1:1", "--workers", "1"], "--workers sets the size"),
    # optimize_gait.py: the motor, the library, and its check and library sub-commands
    ("optimize_gait", ["--no-load-speed", "0"], "--no-load-speed must be a number > 0, got 0.0"),
    ("optimize_gait", ["--no-load-speed", "nan"], "nan"),
    ("optimize_gait", ["--rise-time", "-1"], "--rise-time"),
    ("optimize_gait", ["--library", "missing"], "--library 'missing' is not a folder"),
    ("optimize_gait", ["--library", "badlib"], "gait_bad.json"),
    ("optimize_gait", ["check", "missing.json"], "missing.json"),
    ("optimize_gait", ["check", "bad.json"], "bad.json"),
    ("optimize_gait", ["check", "gait_series.json"], "claims no torque_limit_Nm"),
    ("optimize_gait", ["check", "gait_series.json", "--torque-limit", "-1"], "--torque-limit = -1.0"),
    ("optimize_gait", ["check", "gait_series.json", "--torque-limit", "0.4", "--mu-scale", "0"], "--mu-scale"),
    ("optimize_gait", ["check", "gait_series.json", "--torque-limit", "0.4", "--mass-scale", "-1"], "--mass-scale"),
    ("optimize_gait", ["check", "gait_series.json", "--torque-limit", "0.4", "--rise-time", "-1"], "--rise-time"),
    ("optimize_gait", ["check", "gait_series.json", "--torque-limit", "0.4", "--cycles", "0"], "--cycles = 0"),
    ("optimize_gait", ["check", "gait_badstart.json", "--torque-limit", "0.4"], "start-up cycle 1"),
    ("optimize_gait", ["library", "--out", "new", "good"], "--out 'new' is not a folder"),
    ("optimize_gait", ["library", "--out", "done", "afile"], "'afile' has no summary.json"),
    ("optimize_gait", ["library", "--out", "done", "good"], "is not a gait study folder"),
    ("run_cycle", ["--profile", "gait_badstart.json", "--start", "rest"], "start-up cycle 1"),
    ("run_cycle", ["--start", "sideways"], "--start"),
    ("run_cycle", ["--start", "settled", "--cycles", "1"], "--start settled needs a gait file"),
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
    ("render_video", ["--cycles", "1", "--system", "series", "--out", "v.mp4"], "--run DIR"),
    ("render_video", ["--run", "empty", "--out", "v.mp4"], "summary.json"),
    ("render_video", ["--cycles", "1", "--out", "old.mp4"], "exists"),
    ("render_video", ["--cycles", "1", "--out", "/proc/pd_mujoco/v.mp4"], "/proc/pd_mujoco"),
    # report.py
    ("report", ["nowhere"], "'nowhere' is not a folder"),
    ("report", ["done"], "'done' is not a run folder"),
    ("report", ["bad_run"], "is not JSON"),
]

# Issue 22: nothing lost through --force, resources refused from the flags, physical extremes,
# atlas through run_main, videos claimed before the run, misleading or missing messages.
ATLAS = ["run", "--axis", "h=0.5,1", "--transient", "2", "--periods", "8", "--max-periods", "16"]
CASES += [
    # --force replaces only a result folder (one with the marker): the precious files survive
    ("run_cycle", ["--out", ".", "--force"], "is the current folder"),
    ("run_cycle", ["--out", "..", "--force"], "is a folder above the current one"),
    ("run_cycle", ["--out", "home", "--force"], "is the home folder"),
    ("run_cycle", ["--out", "done", "--force"], "not a pd_mujoco result folder"),
    ("crossval", ["--out", "/", "--force"], "is the root folder"),
    ("crossval", ["--out", "done", "--force"], "not a pd_mujoco result folder"),
    ("bifurcation", ["--out", ".", "--force", *BIF], "is the current folder"),
    ("bifurcation", ["--out", "done", "--force", *BIF], "not a pd_mujoco result folder"),
    ("optimize_gait", ["--out", "done", "--force"], "not a pd_mujoco result folder"),
    ("optimize_gait", ["--out", "..", "--force"], "is a folder above the current one"),
    ("atlas", [*ATLAS, "--force", "--out", "done"], "not a pd_mujoco result folder"),
    ("atlas", [*ATLAS, "--force", "--out", "."], "is the current folder"),
    ("atlas", [*ATLAS, "--force", "--out", "afile"], "is a file"),
    ("atlas", [*ATLAS, "--out", "/proc/a.zarr"], "cannot write in folder '/proc'"),
    # --video follows the folder rule, before the run
    ("run_cycle", ["--video", "old.mp4"], "exists; pass --force"),
    ("run_cycle", ["--video", "/proc/v.mp4"], "cannot write in folder '/proc'"),
    ("run_cycle", ["--video", "dangling.mp4"], "symbolic link"),
    ("render_video", ["--cycles", "1", "--out", "dangling.mp4", "--force"], "symbolic link"),
    ("render_video", ["--cycles", "1", "--out", "dir.mp4", "--force"], "'dir.mp4' is a directory"),
    # resources, from the flags alone
    ("render_video", ["--cycles", "1", "--fps", "1e9", "--out", "v.mp4"], "--fps = 1000000000.0"),
    ("render_video", ["--cycles", "1", "--width", "100000", "--out", "v.mp4"], "--width = 100000"),
    ("render_video", ["--cycles", "100000", "--out", "v.mp4"], "--cycles = 100000"),
    ("optimize_gait", ["--workers", "100000"], "cores"),
    ("optimize_gait", ["--restarts", "1000000"], "--restarts = 1000000"),
    ("optimize_gait", ["--restarts", "50", "--budget", "10"], "--budget 10"),
    ("bifurcation", ["--num", "100000000", "--transient", "2", "--periods", "2"], "--num = 100000000"),
    ("bifurcation", ["--map", "--num", "100000", "--omega-num", "100000", *BIF[:4]], "--omega-num = 100000"),
    (
        "bifurcation",
        ["--map", "--num", "100000", "--omega-num", "10000", "--transient", "2", "--periods", "1000"],
        "memory",
    ),
    ("bifurcation", ["--threads", "100000", *BIF], "cores"),
    ("atlas", [*ATLAS, "--workers", "1000", "--out", "new.zarr"], "cores"),
    ("atlas", ["run", "--axis", "h=0.5:1:10000000000", "--out", "new.zarr"], "--axis h NUM"),
    (
        "atlas",
        ["run", "--axis", "h=0.5:1:100000", "--axis", "nu=0:0.6:100000", "--out", "new.zarr"],
        "the grid's points",
    ),
    ("atlas", [*ATLAS, "--starts", "3", "--seed", "-1", "--out", "new.zarr"], "--seed = -1"),
    ("atlas", [*ATLAS, "--connect-timeout", "nan", "--out", "new.zarr"], "--connect-timeout"),
    ("atlas", [*ATLAS, "--connect-timeout", "-1", "--out", "new.zarr"], "--connect-timeout = -1.0"),
    # the atlas's block has its own row (--periods (atlas)): bifurcation's 2 periods are too few
    (
        "atlas",
        ["run", "--axis", "h=0.5,1", "--periods", "7", "--out", "new.zarr"],
        "--periods = 7 is out of range: an integer in [8, ",
    ),
    ("atlas", ["check", "--at", "h=0.8", "--periods", "7"], "--periods = 7 is out of range"),
    # values the engines cannot represent: the physical reason, before a model is built
    ("run_cycle", ["--param", "g=1e5"], "--param g = 100000.0"),
    ("run_cycle", ["--param", "g=1e6"], "MuJoCo's soft floor contact"),
    ("run_cycle", ["--param", "M=1e-9"], "--param M = 1e-09"),
    ("run_cycle", ["--param", "m=1e308"], "--param m = 1e+308"),
    ("optimize_gait", ["--param", "g=1e5"], "--param g"),
    ("optimize_gait", ["--param", "M=1e-9"], "--param M"),
    ("bifurcation", ["--param", "h", "--start", "1e6", "--stop", "1e6", "--num", "1", *BIF[:4]], "--start (h)"),
    ("bifurcation", ["--fixed", "rho=1e9", *BIF], "--fixed rho = 1000000000.0"),
    ("bifurcation", ["--fixed", "nu=1e9", *BIF], "--fixed nu"),
    ("bifurcation", ["--fixed", "lambda_=1e-9", *BIF], "--fixed lambda_"),
    ("atlas", ["run", "--axis", "h=1e9", "--out", "new.zarr"], "--axis h = 1000000000.0"),
    ("atlas", ["run", "--axis", "nu=1e9", "--out", "new.zarr"], "--axis nu"),
    # messages that name the flag and the file
    ("atlas", ["check", "--at", "h=abc"], "--at 'h=abc'"),
    ("atlas", ["plot", "missing.zarr", "--x", "h", "--y", "nu", "--out", "dir.png"], "is a folder"),
    ("atlas", ["plot", "missing.zarr", "--x", "h", "--y", "nu", "--out", "/proc/f.png"], "cannot write in folder"),
    ("atlas", ["plot", "missing.zarr", "--x", "h", "--y", "nu", "--out", "f.png"], "missing.zarr"),
    ("render_video", ["--cycles", "1", "--stills", "abc", "--out", "v.mp4"], "--stills 'abc'"),
    ("render_video", ["--run", "truncated", "--out", "v.mp4"], "trajectory_viscoelastic.csv"),
    ("render_video", ["--run", "nanrows", "--out", "v.mp4"], "non-finite"),
    ("run_cycle", ["--profile", "derived.json"], "'period'"),
    ("crossval", ["--contact", "solimp=nan,0.95,0.001,0.5,2"], "not finite"),
    ("crossval", ["--contact", "timestep=nan"], "not finite"),
]

# Issue 34: the second fuzz's findings
CASES += [
    # 2. report.py: --out is a result folder like every command's
    ("report", ["good", "--out", "done"], "not a pd_mujoco result folder"),
    ("report", ["good", "--out", "empty"], "exists; pass --force"),
    ("report", ["good", "--out", "link", "--force"], "symbolic link"),
    ("report", ["good", "--out", "afile"], "is a file"),
    ("report", ["wrongtype", "--out", "new"], "wrong type"),
    # 4. runs far beyond the machine: refused up front, with the estimate
    (
        "bifurcation",
        ["--num", "30000", "--transient", "1000000", "--periods", "2", "--no-variants"],
        "would take at least",
    ),
    (
        "atlas",
        ["run", "--axis", "h=0.1:2:100000", "--transient", "1000000", "--out", "new.zarr"],
        "would take at least",
    ),
    # 6. input files: regular files only, read with a size cap
    ("run_cycle", ["--profile", "/dev/zero"], "'/dev/zero' is not a regular file"),
    ("run_cycle", ["--profile", "fifo.json"], "'fifo.json' is not a regular file"),
    ("run_cycle", ["--profile", "real"], "'real' is not a regular file"),
    ("run_cycle", ["--profile", "huge.json"], "larger than"),
    ("run_cycle", ["--profile", "latin1.json"], "not UTF-8"),
    ("report", ["fifo_run", "--out", "new"], "is not a run folder"),
    # 7. the motor-angle excitation does nothing on a robot without a joint
    ("bifurcation", ["--system", "pdc", *BIF], "--system pdc: the motor-angle excitation"),
    ("bifurcation", ["--fixed", "k=0", "c=0", *BIF], "would do nothing"),
    ("bifurcation", ["--system", "pdc", "--excitation", "torque", "--variants", *BIF[:-1]], "--variants"),
    # 8. an empty profile object is no profile
    ("run_cycle", ["--profile", "empty.json"], "an empty object"),
    ("run_cycle", ["--profile", "empty_system.json"], "an empty object"),
    # 9. conflicting overrides
    ("run_cycle", ["--param", "rho=1", "k=0.5"], "rho fixes k"),
    ("run_cycle", ["--param", "M=0.5", "M=0.6"], "M is given twice"),
    ("run_cycle", ["--param", "M=0.5", "--param", "M=0.6"], "M is given twice"),
    ("bifurcation", ["--fixed", "nu=0.1", "c=0.01", *BIF], "nu fixes c"),
    ("atlas", [*ATLAS, "--fixed", "mu=0.1", "mu=0.2", "--out", "new.zarr"], "mu is given twice"),
    ("optimize_gait", ["--param", "lambda_=5", "M=1"], "lambda_ fixes M"),
    # 12. messages that name what was given
    ("crossval", ["--periods", "-inf"], "--periods must be a finite number, got -inf"),
    ("bifurcation", ["--transient", "-nan", "--periods", "2", "--num", "2"], "--transient"),
    ("crossval", ["--out", ""], "--out '': an empty path"),
    ("run_cycle", ["--out="], "--out '': an empty path"),
    ("report", ["good", "--out", "a" * 300], "is too long"),
    ("crossval", ["--out", "a" * 240], "is too long"),
    ("render_video", ["--cycles", "1", "--out", "v" * 250 + ".mp4"], "is too long"),
    ("bifurcation", ["--history", "", *BIF], "--history '': no values given"),
    ("bifurcation", ["--omega-num", "3", *BIF], "without --map it does nothing"),
    ("atlas", [*ATLAS, "--engine", "mujoco", "--steps-per-period", "64", "--out", "new.zarr"], "--steps-per-period"),
    (
        "atlas",
        [*ATLAS, "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "0.5", "--out", "new.zarr"],
        "cannot reach the Dask scheduler 'tcp://127.0.0.1:1' in 0.5 s: ",
    ),
]

# Issue 29: track_speed.py (its own tests: tests/cli/test_track_speed.py)
CASES += [
    ("track_speed", ["--command", "9@0"], "9 cm/s is outside"),  # above the family's range
    ("track_speed", ["--mu-range", "1.5", "0.5"], "mu range must be 0 < LO <= HI, got 1.5 0.5"),
    ("track_speed", ["--mu-range", "0", "1"], "mu range must be 0 < LO <= HI"),
    ("track_speed", ["--payload", "0"], "--payload = 0.0 is out of range: (0, 10]"),
    ("track_speed", ["--noise", "-1"], "--noise = -1.0 is out of range: [0, 100] mm"),
    ("track_speed", ["--cycles", "0"], "--cycles = 0 is out of range: an integer in [1, 10000]"),
    ("track_speed", ["--cycles", "100000000"], "--cycles = 100000000 is out of range"),  # beyond hours
    ("track_speed", ["--gain", "50"], "--gain = 50.0 is out of range"),
    ("track_speed", ["--batch", "0"], "--batch = 0 is out of range"),
    ("track_speed", ["--floor-seed", "-1"], "--floor-seed = -1 is out of range"),
    ("codesign", ["--out", "cd", "--grid", "1"], "--grid must be an integer >= 2"),
    ("codesign", ["--out", "cd", "--torque-limit", "-1"], "--torque-limit must be positive"),
    ("codesign", ["--out", "cd", "--span", "0.5"], "span must be above 1"),
    ("codesign", ["--out", "cd", "--workers", "0"], "--workers must be an integer >= 1"),
    ("codesign", ["--out", "cd", "--budget", "0"], "--budget must be an integer >= 10"),
    ("codesign", ["--out", "cd", "--mass-factors", "-1"], "--mass-factors must be positive"),
    ("codesign", ["--out", "cd", "--designs", "pdc"], "invalid choice: 'pdc'"),
]

#: The --out each script gets when the row names none (run_cycle's is optional).
DEFAULT_OUT = {
    "run_cycle": ["--out", "new"],
    "crossval": ["--out", "new"],
    "bifurcation": ["--out", "new"],
    "optimize_gait": ["--out", "new"],
    "atlas": [],
    "render_video": [],
    "report": ["--out", "new"],
    "track_speed": ["--out", "new"],
}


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
    Gait.default("pdc").save(folder / "gait_badstart.json", startup=[{"P1": 1}])
    (folder / "badlib").mkdir()
    (folder / "badlib" / "gait_bad.json").write_text(json.dumps({"family": "eq8", "design": "pdc", "parameters": {}}))
    (folder / "bad_run").mkdir()
    (folder / "bad_run" / "summary.json").write_text("{")
    (folder / "home").mkdir()
    (folder / "home" / "precious.txt").write_text("a user's file\n")
    (folder / "dangling.mp4").symlink_to("nowhere.mp4")
    (folder / "dir.mp4").mkdir()
    (folder / "dir.png").mkdir()
    os.mkfifo(folder / "fifo.json")
    (folder / "fifo_run").mkdir()
    os.mkfifo(folder / "fifo_run" / "summary.json")
    with open(folder / "huge.json", "wb") as f:
        f.truncate(65 * 2**20)  # sparse: takes no disk
    (folder / "latin1.json").write_bytes(b'{"P1": 1.0, "note": "\xe9"}')
    (folder / "empty.json").write_text("{}")
    (folder / "empty_system.json").write_text(json.dumps({"viscoelastic": {}}))
    (folder / "good").mkdir()
    summary = json.loads((ROOT / "docs" / "runs" / "section_v" / "summary.json").read_text())
    (folder / "good" / "summary.json").write_text(json.dumps(summary))
    summary["systems"]["pdc"]["distance_m"] = "far"
    (folder / "wrongtype").mkdir()
    (folder / "wrongtype" / "summary.json").write_text(json.dumps(summary))
    (folder / "derived.json").write_text(json.dumps({"P1": 5.0, "period": 123.0}))
    columns = list(CSV_COLUMNS.values())
    row = ",".join(["0.5"] * len(columns))
    for name, rows in (("truncated", [row, row[: len(row) // 2]]), ("nanrows", [row, row.replace("0.5", "nan", 3)])):
        (folder / name).mkdir()
        (folder / name / "summary.json").write_text(json.dumps({"params": Params.paper().as_dict()}))
        for system in ("viscoelastic", "pdc"):
            (folder / name / f"trajectory_{system}.csv").write_text("\n".join([",".join(columns), *rows]) + "\n")


def _snapshot(folder: Path) -> list:
    """Every entry under folder, hidden ones included, with its file's content hash."""
    return sorted(
        (
            str(p.relative_to(folder)),
            p.is_symlink(),
            p.is_dir(),
            hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() and not p.is_symlink() else None,
        )
        for p in folder.rglob("*")
    )


def _run(script, args, cwd, **kw):
    return subprocess.run(
        [sys.executable, str(SCRIPTS / f"{script}.py"), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        **kw,
    )


@functools.cache
def _script(name):
    spec = importlib.util.spec_from_file_location(f"script_{name}", SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run_here(script, argv, capsys) -> tuple[int, str]:
    """The script's main in this process (as `python script.py argv` runs it, less the
    interpreter's start): (exit status, stderr). An exception that escapes is a traceback."""
    capsys.readouterr()
    try:
        rc = _script(script).main(argv)
    except SystemExit as e:  # argparse, and the scripts' own early exits
        rc = e.code
    return rc, capsys.readouterr().err


def _argv(script, args):
    if script == "optimize_gait" and args[:1] in (["check"], ["library"]):  # sub-commands: no result folder
        return list(args)
    argv = list(args) if "--out" in args else [*args, *DEFAULT_OUT[script]]
    if script == "run_cycle":
        argv += ["--cycles", "1", "--quiet"] if "--cycles" not in argv else ["--quiet"]
    return argv


@pytest.mark.slow
@pytest.mark.parametrize("script,args,names", CASES, ids=[f"{c[0]}:{' '.join(c[1])}"[:80] for c in CASES])
def test_bad_invocation_is_one_line_exit_2_and_leaves_nothing(tmp_path, monkeypatch, capsys, script, args, names):
    _setup(tmp_path)
    monkeypatch.chdir(tmp_path)
    if "home" in args:
        monkeypatch.setenv("HOME", str(tmp_path / "home"))
    before = _snapshot(tmp_path)
    rc, err = _run_here(script, _argv(script, args), capsys)
    lines = err.splitlines()
    assert rc == 2, (rc, err[-2000:])
    assert len(lines) == 1, err[-2000:]
    assert "Traceback" not in err and lines[0].startswith(f"{script}.py: error: ")
    assert names in lines[0], lines[0]
    assert _snapshot(tmp_path) == before  # nothing left, nothing lost (no MUJOCO_LOG.TXT either)
    assert (tmp_path.parent / tmp_path.name).is_dir()  # "--out .." did not take the parent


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


def _wait_for_workers(proc, n, timeout=120.0):
    """Until `proc` has `n` Dask worker processes (forked by multiprocessing's fork server)."""
    import psutil

    end = time.monotonic() + timeout
    while True:
        workers = []
        for c in psutil.Process(proc.pid).children(recursive=True):
            try:
                if "multiprocessing" in " ".join(c.cmdline()):  # the fork server and its workers
                    workers.append(c)
            except psutil.Error:  # a short-lived helper process already gone
                pass
        if len(workers) >= n + 1:
            return
        assert proc.poll() is None and time.monotonic() < end, "the workers never started"
        time.sleep(0.1)


@pytest.mark.parametrize(
    "script,args,delay",
    [
        ("run_cycle", ["--cycles", "50", "--system", "pdc", "--quiet"], 0.3),
        ("crossval", ["--periods", "50"], 0.3),
        ("bifurcation", ["--param", "h", "--num", "40", "--transient", "400", "--periods", "400"], 0.3),
        # long enough for its worker processes to be running
        ("optimize_gait", ["--design", "series", "--budget", "100000", "--workers", "2", "--quiet"], 4.0),
    ],
)
@pytest.mark.slow
def test_ctrl_c_is_one_line_exit_130_and_nothing_written(tmp_path, script, args, delay):
    """Ctrl-C as a terminal sends it: to the whole process group (worker processes too)."""

    def interruptible_group():
        _interruptible()
        os.setpgrp()

    proc = subprocess.Popen(
        [sys.executable, str(SCRIPTS / f"{script}.py"), *args, "--out", "run"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=interruptible_group,
    )
    _wait_for(tmp_path / ".run.lock", proc)  # the folder is claimed: the run is under way
    if script == "optimize_gait":  # a Ctrl-C while the local cluster starts is ignored (pd_mujoco.executor)
        _wait_for_workers(proc, 2)
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip() and "sweep:" not in line]  # not the progress bar
    assert lines == [f"{script}.py: interrupted; nothing written"], err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_two_runs_with_the_same_out_one_wins_the_other_is_refused(tmp_path):
    cmd = [
        sys.executable,
        str(SCRIPTS / "run_cycle.py"),
        "--cycles",
        "1",
        "--system",
        "pdc",
        "--quiet",
        "--out",
        "same",
    ]
    procs = [
        subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)
    ]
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


@pytest.mark.slow
def test_run_that_leaves_the_floor_is_kept_with_a_warning_and_its_intervals(tmp_path):
    (tmp_path / "violent.json").write_text(json.dumps(VIOLENT))
    r = _run(
        "run_cycle",
        ["--cycles", "1", "--system", "pdc", "--quiet", "--profile", "violent.json", "--out", "run"],
        tmp_path,
    )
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
        run_cycles(RunSetup(Params.paper(), cycles=1, system="pdc", engine="exact"), Profile.from_dict(VIOLENT))
    assert starts[0] == pytest.approx(exact.value.time, abs=2e-3)


# --- issue 22: locks, damaged stores, signals to the whole group, orphans ---------------------


def _group(cmd, cwd, **kw):
    """Start cmd as a terminal starts a job: its own process group, Ctrl-C not ignored."""

    def interruptible_group():
        _interruptible()
        os.setpgrp()

    return subprocess.Popen(
        cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible_group, **kw
    )


def _tracebackless_lines(err: str) -> list:
    assert "Traceback" not in err, err
    return [line for line in err.splitlines() if line.strip() and not line.startswith(("atlas:", "dask:"))]


@pytest.mark.slow
def test_two_atlas_runs_on_one_store_the_second_is_refused_the_first_completes(tmp_path):
    cmd = [sys.executable, str(SCRIPTS / "atlas.py"), *ATLAS, "--workers", "1", "--out", "a.zarr"]
    first = _group(cmd, tmp_path)
    _wait_for(tmp_path / ".a.zarr.lock", first)
    second = subprocess.run([*cmd, "--force"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert second.returncode == 2 and _tracebackless_lines(second.stderr) == second.stderr.splitlines()
    assert len(second.stderr.splitlines()) == 1 and "another run" in second.stderr, second.stderr
    out, err = first.communicate(timeout=180)
    assert first.returncode == 0, err
    from pd_mujoco.atlas.store import atlas_info

    assert atlas_info(tmp_path / "a.zarr")["done_points"] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr"]  # no lock left


def _small_store(path):
    from pd_mujoco.atlas.spec import AtlasSpec, parse_axis
    from pd_mujoco.atlas.store import run_atlas

    spec = AtlasSpec(axes=[parse_axis("h=0.6,0.8,1.0,1.2")], n_transient=2, n_periods=8, max_periods=16, chunk_points=2)
    run_atlas(spec, path)
    return spec


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["deleted", "truncated"])
def test_resume_on_a_damaged_store_recomputes_what_is_damaged(tmp_path, capsys, damage):
    from pd_mujoco.atlas.store import atlas_info, open_atlas, run_atlas

    store = tmp_path / "a.zarr"
    spec = _small_store(store)
    intact = open_atlas(store).load()
    victim = store / "theta_section" / "1.0"
    if damage == "deleted":
        victim.unlink()
    else:
        victim.write_bytes(victim.read_bytes()[:10])
    with pytest.raises(ValueError, match=r"1 chunk\(s\) marked done are missing or unreadable"):
        atlas_info(store)  # info and plot refuse, in one line, instead of misreporting or failing
    rc, err = _run_here("atlas", ["plot", str(store), "--x", "h", "--y", "h", "--out", str(tmp_path / "f.png")], capsys)
    assert rc == 2 and len(err.splitlines()) == 1 and "--resume" in err, err
    warned = []
    run_atlas(spec, store, resume=True, warn=warned.append)
    assert len(warned) == 1 and "computing them again" in warned[0]
    healed = open_atlas(store).load()
    assert np.array_equal(healed["theta_section"].values, intact["theta_section"].values, equal_nan=True)
    assert atlas_info(store)["done_points"] == 4
    # a reader that closes the pipe early ends the command quietly
    r = subprocess.run(
        f"'{sys.executable}' '{SCRIPTS / 'atlas.py'}' info '{store}' | head -c 1",
        shell=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.stderr == "", r.stderr


@pytest.mark.parametrize(
    "script,args,wait,line",
    [
        (
            "render_video",
            [
                "--cycles",
                "1",
                "--system",
                "pdc",
                "--width",
                "160",
                "--height",
                "120",
                "--fps",
                "240",
                "--no-shadows",
                "--out",
                "v.mp4",
            ],
            ".v.*.tmp.mp4",
            "render_video.py: interrupted; nothing written",
        ),
        (
            "atlas",
            [
                "run",
                "--axis",
                "h=0.5:1:4",
                "--transient",
                "300",
                "--periods",
                "300",
                "--workers",
                "1",
                "--chunk-points",
                "1",
                "--out",
                "a.zarr",
            ],
            "a.zarr",
            "atlas.py: interrupted; the chunks written are kept: continue with the same command and --resume",
        ),
    ],
)
@pytest.mark.slow
def test_ctrl_c_to_the_group_during_encoding_and_on_dask_workers(tmp_path, script, args, wait, line):
    """ffmpeg and the Dask workers get the terminal's SIGINT too: still one line, exit 130."""
    proc = _group([sys.executable, str(SCRIPTS / f"{script}.py"), *args], tmp_path)
    end = time.monotonic() + 120
    while not list(tmp_path.glob(wait)):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"{wait} never appeared"
        time.sleep(0.05)
    time.sleep(0.3)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert _tracebackless_lines(err) == [line], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ([] if script == "render_video" else ["a.zarr"])


def _children(pid: int) -> list:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.slow
def test_optimize_gait_workers_die_when_the_parent_is_killed(tmp_path):
    proc = _group(
        [
            sys.executable,
            str(SCRIPTS / "optimize_gait.py"),
            "--design",
            "series",
            "--budget",
            "100000",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "run",
        ],
        tmp_path,
    )
    _wait_for(tmp_path / ".run.lock", proc)
    end = time.monotonic() + 60
    while len(workers := [p for p in _children(proc.pid) if _alive(p)]) < 2:
        assert proc.poll() is None and time.monotonic() < end, "the pool never started"
        time.sleep(0.1)
    proc.kill()  # SIGKILL: no cleanup in the parent at all
    proc.communicate(timeout=30)
    end = time.monotonic() + 5
    while any(_alive(p) for p in workers) and time.monotonic() < end:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers), "worker processes outlived their parent"


def test_a_blown_up_point_is_diverged_with_null_numbers_in_strict_json(tmp_path):
    """Inside the ranges the kernel's fixed step can still blow up: nu = 100 at omega = 0.05
    (a step of 2.5 tau against a damping time of 0.01 tau). Its own class, no numbers."""
    import argparse

    from pd_mujoco.analysis import orbit_diagram

    d = orbit_diagram("nu", [0.6, 100.0], fixed={"omega": 0.05}, n_transient=2, n_periods=4)
    assert [c["class"] for c in d.classes][1] == "diverged" and d.classes[0]["class"] != "diverged"
    assert np.isnan(d.progression[1]) and np.isfinite(d.progression[0])
    args = argparse.Namespace(
        lyapunov=False,
        transient=2,
        periods=4,
        engine="kernel",
        excitation="motor_angle",
        normal_force="newtonian",
        system="viscoelastic",
    )
    from pd_mujoco.cli import bifurcation

    bifurcation._write_diagram(d, None, tmp_path, args, [], None)
    text = (tmp_path / "summary.json").read_text()
    summary = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))
    assert summary["values"][1]["class"] == "diverged" and summary["values"][1]["mean_progression_per_period"] is None
    assert any(w["class"] == "diverged" for w in summary["windows"])
    rows = [r for r in (tmp_path / "bifurcation.csv").read_text().splitlines()[1:] if ",diverged," in r]
    assert rows and all("nan" not in r.lower() for r in rows)


# --- issue 34: --force keeps what the package did not write ------------------------------------


def test_report_without_out_is_refused_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "good").mkdir()
    (tmp_path / "good" / "summary.json").write_text((ROOT / "docs" / "runs" / "section_v" / "summary.json").read_text())
    rc, err = _run_here("report", ["good"], capsys)
    assert rc == 2 and len(err.splitlines()) == 1 and "--out" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good"]  # no docs/results made here


def test_force_keeps_the_files_a_user_added_to_a_result_folder(tmp_path, capsys):
    good = tmp_path / "good"
    good.mkdir()
    (good / "summary.json").write_text((ROOT / "docs" / "runs" / "section_v" / "summary.json").read_text())
    out = tmp_path / "pages"
    assert _run_here("report", [str(good), "--out", str(out)], capsys)[0] == 0
    (out / "user_notes.txt").write_text("mine\n")
    (out / "section_v.md").write_text("stale page\n")  # the package's own file: replaced
    rc, err = _run_here("report", [str(good), "--out", str(out), "--force"], capsys)
    assert rc == 0, err
    assert (out / "user_notes.txt").read_text() == "mine\n"
    assert (out / "section_v.md").read_text().startswith("# ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good", "pages"]  # no old folder, no lock left
    # a user's file whose name the new folder uses too is kept under another name
    (out / "section_v.md.user").write_text("x\n")
    from pd_mujoco.folders import carry_user_entries

    new = tmp_path / "new"
    new.mkdir()
    (new / "user_notes.txt").write_text("the package's\n")
    assert sorted(carry_user_entries(out, new)) == ["section_v.md.user", "user_notes.txt.kept"]
    assert (new / "user_notes.txt.kept").read_text() == "mine\n"


def test_a_folder_set_aside_by_a_killed_swap_gives_its_user_files_to_the_new_one(tmp_path):
    """SIGKILL between the swap and the removal of the old folder: the next claim carries the
    user's file over before removing the old folder."""
    from pd_mujoco.folders import claim_folder, write_marker

    new, old = tmp_path / "run", tmp_path / ".run.old-abc"
    for folder in (new, old):
        folder.mkdir()
        (folder / "summary.json").write_text("{}")
        write_marker(folder)
    (old / "user_notes.txt").write_text("mine\n")
    claim_folder(new, force=True).release()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert (new / "user_notes.txt").read_text() == "mine\n"


# --- issue 34: the Python API refuses what the command line refuses ---------------------------


@pytest.mark.parametrize(
    "build,field",
    [
        (lambda: Params.paper().replace(M=1e12), "Params.M"),
        (lambda: Params.paper().replace(mu=5), "Params.mu"),
        (lambda: Params.paper().replace(g=1e12), "Params.g"),
        (lambda: Params.paper().replace(l=1e-4), "Params.l"),
        (lambda: Params.paper().replace(M=0.005, m=1.0), "Params.lambda_"),
        (lambda: Params.paper().replace(k=1e4 - 1, m=1e-3, l=0.01), "Params.rho"),
        (lambda: Excitation(h=-1), "Excitation.h"),
        (lambda: Excitation(h=0), "Excitation.h"),
        (lambda: Excitation(omega=1e3), "Excitation.omega"),
    ],
)
def test_the_api_refuses_values_outside_the_ranges_naming_the_field(build, field):
    with pytest.raises(ValueError, match=rf"^{field} = .* is out of range"):
        build()


@pytest.mark.parametrize(
    "inputs,message",
    [
        (lambda t: (float("nan"), 0.0, 0.0), "u = nan"),
        (lambda t: (0.0, float("nan"), 0.0), "theta_m = nan"),
        (lambda t: (0.0, 0.0, float("inf")), "theta_m_dot = inf"),
        (lambda t: (0.0, 0.0), "three numbers"),
        (lambda t: ("a", 0.0, 0.0), "three numbers"),
    ],
)
def test_the_exact_engine_refuses_inputs_that_are_not_three_finite_numbers(inputs, message):
    """Item 5: it used to spin forever on a NaN input (the step control never converges)."""
    from pd_mujoco.engines.exact import simulate_reference

    with pytest.raises(ValueError, match=message):
        simulate_reference(RunSetup(Params.paper(), duration=1.0), inputs=inputs)
