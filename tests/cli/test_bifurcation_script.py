"""scripts/bifurcation.py end to end: outputs, and bad input refused with exit status 2."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "bifurcation.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_small_sweep_writes_all_outputs(tmp_path):
    out = tmp_path / "bif"
    r = _run(
        "--param",
        "h",
        "--start",
        "0.3",
        "--stop",
        "0.9",
        "--num",
        "3",
        "--transient",
        "5",
        "--periods",
        "4",
        "--lyapunov",
        "--history",
        "0.3",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert [v["value"] for v in s["values"]] == pytest.approx([0.3, 0.6, 0.9])
    for v in s["values"]:
        assert set(v) >= {"value", "class", "period", "mean_progression_per_period", "lyapunov_exponent"}
    assert sum(w["count"] for w in s["windows"]) == 3
    assert s["paper_windows"] is not None
    # the comparison with the paper covers every reading: both excitations, both normal forces
    readings = {(v["excitation_mode"], v["normal_force"]) for v in s["variants"]}
    assert readings == {(e, n) for e in ("motor_angle", "torque") for n in ("newtonian", "paper")}
    own = next(v for v in s["variants"] if (v["excitation_mode"], v["normal_force"]) == ("motor_angle", "newtonian"))
    assert own["windows"] == s["windows"]
    rows = (out / "bifurcation.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 3 * 5  # header + (periods + 1) sections per value
    npz = np.load(out / "bifurcation.npz")
    assert npz["sections"].shape == (3, 5, 4)
    for png in ("bifurcation.png", "history_0.3.png"):
        assert (out / png).stat().st_size > 1000
    again = _run("--param", "omega", "--num", "2", "--transient", "1", "--periods", "2", "--out", str(out))
    assert again.returncode == 2 and "exists" in again.stderr


@pytest.mark.parametrize(
    "args, word",
    [
        (["--num", "0"], "--num"),
        (["--start", "2", "--stop", "1"], "--reverse"),
        (["--param", "zeta"], "zeta"),
        (["--param", "mu"], "--start"),
        (["--fixed", "omega=abc"], "abc"),
        (["--num", "many"], "many"),
        (["--contact", "cone=pyramidal"], "--engine mujoco"),
        (["--engine", "mujoco", "--contact", "foo=1"], "foo"),
        (["--engine", "mujoco", "--contact", "timestep=0.01"], "solref_timeconst"),
    ],
)
@pytest.mark.slow
def test_bad_input_one_line_and_status_2(tmp_path, args, word):
    out = tmp_path / "never"
    r = _run(*args, "--out", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_omega_defaults_to_the_papers_range(tmp_path):
    out = tmp_path / "w"
    r = _run("--param", "omega", "--num", "2", "--transient", "2", "--periods", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert [v["value"] for v in s["values"]] == pytest.approx([0.15, 3.1])


@pytest.mark.slow
def test_map_writes_grid_of_classes_and_progression(tmp_path):
    out = tmp_path / "map"
    r = _run(
        "--map",
        "--start",
        "0.5",
        "--stop",
        "1.6",
        "--num",
        "3",
        "--omega-start",
        "1.2",
        "--omega-stop",
        "2.5",
        "--omega-num",
        "2",
        "--transient",
        "60",
        "--periods",
        "4",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    npz = np.load(out / "map.npz")
    assert npz["h"].shape == (3,) and npz["omega"].shape == (2,)
    assert npz["period"].shape == npz["progression"].shape == npz["classes"].shape == (2, 3)
    s = json.loads((out / "summary.json").read_text())
    assert np.array(s["class"]).shape == (2, 3)
    assert s["class"][0][0] == "period-1"  # h = 0.5, omega = 1.2: a period-one orbit on the floor
    assert s["class"][0][2] == "left-floor"  # h = 1.6, omega = 1.2: the base lifts off
    assert (out / "map.png").stat().st_size > 1000


@pytest.mark.slow
def test_mujoco_engine_takes_other_contact_settings(tmp_path):
    out = tmp_path / "euler"
    r = _run(
        "--engine",
        "mujoco",
        "--contact",
        "integrator=Euler",
        "--contact",
        "timestep=0.002",
        "--contact",
        "solref_timeconst=0.01",
        "--param",
        "h",
        "--start",
        "0.5",
        "--stop",
        "1.0",
        "--num",
        "2",
        "--transient",
        "10",
        "--periods",
        "4",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    settings = json.loads((out / "summary.json").read_text())["settings"]
    assert settings["contact"]["integrator"] == "Euler" and settings["contact"]["timestep"] == 0.002
    assert "Euler" in settings["integrator"]


def test_the_old_engine_word_reference_is_refused(tmp_path, capsys):
    """`--engine reference` (the kernel's word before the engine vocabulary) is gone: the
    package was never released, so one clear argparse line, exit 2, nothing written."""
    from pd_mujoco.cli import bifurcation

    with pytest.raises(SystemExit) as stop:
        bifurcation.main(["--param", "h", "--num", "2", "--engine", "reference", "--out", str(tmp_path / "old")])
    assert stop.value.code == 2 and "invalid choice: 'reference'" in capsys.readouterr().err
    assert not (tmp_path / "old").exists()
