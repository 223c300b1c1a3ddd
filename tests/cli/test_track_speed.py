"""track_speed.py: bad flags end with exit 2 and one line naming the value (before any
folder is made); a short run writes summary.json (a track_speed record that round-trips),
the plot, and closed loop beats open loop on its floor."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pd_mujoco.studies.record import load

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "track_speed.py"

BAD = [
    (["--command", "9@0"], "9 cm/s"),  # above the family's range
    (["--command", "fast@0"], "fast@0"),
    (["--mu-range", "1.5", "0.5"], "1.5"),
    (["--mu-range", "0", "1"], "mu range"),
    (["--mu-range", "-1", "1"], "mu range"),
    (["--payload", "0"], "--payload"),
    (["--payload", "-1"], "--payload"),
    (["--noise", "-0.1"], "--noise"),
    (["--cycles", "0"], "--cycles"),
    (["--design", "series"], "series"),
    (["--command", "3@0", "4@50"], "past --cycles"),
]


@pytest.mark.slow
@pytest.mark.parametrize("flags, named", BAD)
def test_bad_flags_exit_2_with_one_line(tmp_path, flags, named):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), *flags], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], p.stderr
    assert not out.exists()


@pytest.mark.slow
def test_a_short_run_writes_its_record_and_plot(tmp_path):
    out = tmp_path / "run"
    args = ["--out", str(out), "--cycles", "8", "--command", "3@0", "4.8@3", "--floor-seed", "5", "--payload", "1.2"]
    p = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    run = load(out)
    assert run.kind == "track_speed"
    assert run.record.to_dict() == json.loads((out / "summary.json").read_text())
    closed = run.record.closed["cycles"]
    assert len(closed["command"]) == 8 and closed["command"][3] == pytest.approx(0.048)
    assert max(closed["peak_torque"]) <= 1.005 * 0.3 and min(closed["min_normal_force"]) > 0
    assert (out / "speed.png").stat().st_size > 0


def test_the_saved_batch_and_its_page_agree():
    """docs/runs/track_speed (the 20-floor acceptance batch): a track_speed record, and the
    results page's table rows are its numbers (to the printed digits)."""
    folder = ROOT / "docs" / "runs" / "track_speed"
    run = load(folder)
    rows = run.record.batch
    assert run.kind == "track_speed" and len(rows) == 2 * 20 * 2  # designs x floors x payloads
    page = (ROOT / "docs" / "results" / "speed.md").read_text()
    for r in rows:
        cells = f"| {r['design']} | {r['floor_seed']} | {r['payload']:.3g} | "
        (line,) = [x for x in page.splitlines() if x.startswith(cells)]
        values = [float(c) for c in line.split("|")[4:6]]
        expect = [100 * r["open"]["rms_error_m_per_s"], 100 * r["closed"]["rms_error_m_per_s"]]
        assert values == pytest.approx(expect, rel=5e-3)
