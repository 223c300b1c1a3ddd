"""scripts/run_cycle.py end to end, in a temporary folder: files, keys, bad flags."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from pd_mujoco.params import PARAM_FIELDS

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "run_cycle.py"
SYSTEM_KEYS = (
    "cycles",
    "distance_m",
    "distance_per_cycle_m",
    "max_abs_torque_Nm",
    "max_abs_angle_rad",
    "energy_J",
    "positive_work_J",
    "tracking_rms_rad_per_s",
    "max_abs_tracking_err_rad",
    "energy_audit_residual_J",
    "engine",
)
CSV_KEYS = (
    "t_s",
    "theta_rad",
    "theta_dot_rad_per_s",
    "theta_d_rad",
    "theta_dot_d_rad_per_s",
    "x_m",
    "x_dot_m_per_s",
    "u_Nm",
    "normal_force_N",
    "friction_N",
    "stick",
)


def _run(*args, cwd):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_one_cycle_end_to_end(tmp_path):
    out = tmp_path / "run"
    r = _run("--cycles", "1", "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for name in (
        "summary.json",
        "trajectory_viscoelastic.csv",
        "trajectory_pdc.csv",
        "fig_one_cycle.png",
        "fig_cycles.png",
    ):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert set(s["params"]) == set(PARAM_FIELDS)
    assert {"params", "profile", "paper", "systems"} <= set(s)
    for system in ("viscoelastic", "pdc"):
        entry = s["systems"][system]
        assert all(k in entry for k in SYSTEM_KEYS)
        assert entry["cycles"] == 1 and len(entry["distance_per_cycle_m"]) == 1 and entry["distance_m"] > 0
        with open(out / f"trajectory_{system}.csv") as f:
            rows = list(csv.DictReader(f))
        assert all(k in rows[0] for k in CSV_KEYS)
        assert float(rows[-1]["x_m"]) == pytest.approx(entry["distance_m"], rel=1e-6)
    # an existing folder is not overwritten without --force
    r2 = _run("--cycles", "1", "--out", str(out), "--quiet", cwd=tmp_path)
    assert r2.returncode == 2 and "--force" in r2.stderr


@pytest.mark.slow
def test_per_system_profile_file(tmp_path):
    prof = tmp_path / "p.json"
    prof.write_text(json.dumps({"pdc": {"theta_max": 1.0}}))
    out = tmp_path / "run"
    r = _run("--cycles", "1", "--system", "pdc", "--profile", str(prof), "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert list(s["systems"]) == ["pdc"] and s["profile"]["pdc"]["theta_max"] == 1.0


@pytest.mark.parametrize(
    "args, word",
    [
        (["--cycles", "zero"], "--cycles"),
        (["--cycles", "0"], "--cycles"),
        (["--system", "cart"], "--system"),
        (["--param", "mu=abc"], "mu=abc"),
        (["--param", "bogus=1"], "bogus"),
        (["--param", "M=-1"], "--param M"),
        (["--engine", "bullet"], "--engine"),
        (["--normal-force", "paper"], "--engine exact"),
        (["--profile", "missing.json"], "missing.json"),
        (["--video-size", "65x48", "--video", "v.mp4"], "must be even"),
        (["--bogus"], "--bogus"),
    ],
)
@pytest.mark.slow
def test_bad_flag_one_line_exit_2_no_folder(tmp_path, args, word):
    out = tmp_path / "run"
    r = _run(*args, "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def _decode(path):
    """(meta, frames (n, h, w, 3)) decoded by ffmpeg (imageio-ffmpeg's reader)."""
    import imageio_ffmpeg
    import numpy as np

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in reader])


@pytest.mark.slow
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
def test_gait_file_with_video_for_every_design(tmp_path, design):
    """run_cycle.py --profile GAIT.json --video: the run of the gait's own design (a series
    gait as the "series" run on the viscoelastic model), its mp4, and (series) render_video.py
    --system series of the folder it wrote."""
    import math

    from pd_mujoco.targets.curves import scaled_vector
    from pd_mujoco.targets.gait import Gait

    default = Gait.default(design)  # the eq8 gait: the video overlays its phases
    gait = Gait.from_vector("eq8", design, scaled_vector("eq8", default.vector(), time=0.5))
    gait_file, out, video = tmp_path / "gait.json", tmp_path / "run", tmp_path / "gait.mp4"
    gait.save(gait_file)
    r = _run(
        "--profile",
        str(gait_file),
        "--cycles",
        "1",
        "--out",
        str(out),
        "--video",
        str(video),
        "--video-size",
        "64x48",
        "--video-fps",
        "10",
        "--quiet",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert list(s["systems"]) == [design] and Gait.from_dict(s["profile"][design]) == gait
    assert s["start"] == "rest" and (out / f"trajectory_{design}.csv").is_file()
    meta, frames = _decode(video)
    assert meta["fps"] == pytest.approx(10) and frames.shape[1:] == (48, 64, 3)
    assert frames.shape[0] == math.floor(gait.period * 10 + 1e-9) + 1 and frames.std() > 10
    if design == "series":  # the folder reads back: render_video.py --system series
        again = tmp_path / "again.mp4"
        r = subprocess.run(
            [
                sys.executable,
                str(ROOT / "scripts" / "render_video.py"),
                "--run",
                str(out),
                "--system",
                "series",
                "--out",
                str(again),
                "--width",
                "64",
                "--height",
                "48",
                "--fps",
                "10",
                "--no-shadows",
            ],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert r.returncode == 0, r.stderr
        assert _decode(again)[1].shape == frames.shape
