"""scripts/atlas.py: run / info / plot end to end, and bad input refused in one line with exit
status 2 and no store left behind."""

import importlib.util
import json
import socket
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.atlas.store import open_atlas

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "atlas.py"
_spec = importlib.util.spec_from_file_location("atlas_script", SCRIPT)
atlas_script = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(atlas_script)


def _main(capsys, *argv):
    try:
        rc = atlas_script.main(list(argv))
    except SystemExit as e:  # argparse
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # nothing listens there once the socket closes


@pytest.mark.parametrize(
    "args, words",
    [
        (["--axis", "zeta=0:1:3"], "zeta"),
        (["--axis", "h=1:0.5:3"], "reversed"),
        (["--axis", "h=0.5:1:0"], "empty"),
        (["--axis", "h=0.5:0.5:3"], "empty"),
        (["--axis", "h=0.5:1:x"], "NUM"),
        (["--axis", "nu=0.6,0.2"], "increase"),
        (["--axis", "excitation=sideways"], "sideways"),
        (["--axis", "h=0.5:1:3", "--fixed", "h=1"], "both swept"),
        (["--axis", "h=0.5:1:3", "--axis", "h=1,2"], "twice"),
        (["--axis", "mu=-0.1,0.01"], "mu = -0.1"),
        (["--axis", "lambda_=0,1"], "lambda_ = 0.0"),
        (["--axis", "omega=0:1:3"], "omega = 0.0"),
        (["--axis", "h=0.5:1:3", "--fixed", "nu=-1"], "fixed nu = -1.0"),
        (["--axis", "h=0.5:1:3", "--engine", "mujoco", "--fixed", "normal_force=paper"], "MuJoCo"),
        (["--axis", "h=0.5:1:3", "--starts", "0"], "starts"),
        (["--axis", "h=0.5:1:3", "--periods", "1"], "--periods"),
        (["--axis", "h=0.5:1:3", "--periods", "50", "--max-periods", "20"], "max_periods (20)"),
        ([], "at least one --axis"),
    ],
)
def test_bad_input_one_line_exit_2_no_store(capsys, tmp_path, args, words):
    store = tmp_path / "a.zarr"
    rc, out, err = _main(capsys, "run", *args, "--out", str(store))
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and words in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_unreachable_scheduler_one_line_exit_2_no_store(capsys, tmp_path):
    address = f"tcp://127.0.0.1:{_closed_port()}"
    rc, out, err = _main(
        capsys,
        "run",
        "--axis",
        "h=0.5:1:2",
        "--scheduler",
        address,
        "--connect-timeout",
        "1",
        "--out",
        str(tmp_path / "a.zarr"),
    )
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and address in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_run_info_plot_resume_checks(capsys, tmp_path):
    store = tmp_path / "a.zarr"
    flags = [
        "--axis",
        "h=0.6:1.5:3",
        "--axis",
        "nu=0,0.6",
        "--transient",
        "10",
        "--periods",
        "10",
        "--max-periods",
        "20",
        "--workers",
        "1",
        "--out",
        str(store),
    ]
    rc, out, err = _main(capsys, "run", *flags)
    assert rc == 0, err
    assert "dashboard http://127.0.0.1:" in err and "pt/s" not in err  # the link; no bar off a terminal
    ds = open_atlas(store).load()
    assert ds["class"].dims == ("h", "nu") and ds["theta_section"].dims == ("h", "nu", "section")
    rc, out, err = _main(capsys, "info", str(store))
    assert rc == 0 and "6 of 6 points done" in out and "classes:" in out
    # the settled and the start-up lift-off shares apart, and the cost per point
    ds = open_atlas(store).load()
    n = ds["class"].size
    left = int((ds["min_normal_force"].values < 0).sum())
    startup = int((np.isfinite(ds["first_liftoff"].values) & (ds["min_normal_force"].values >= 0)).sum())
    assert (
        f"settled orbit leaves the floor {100 * left / n:.1f} %; lifts off at start-up only, then settles on the "
        f"floor {100 * startup / n:.1f} %"
    ) in out
    assert f"periods per point: mean {ds['periods_used'].values.mean():.0f}" in out
    rc, out, err = _main(capsys, "info", str(store), "--json")
    assert rc == 0 and "NaN" not in out and json.loads(out)["liftoff"]["settled"] == left / n
    assert json.loads(out)["kind"] == "atlas"  # report.py makes the atlas page of it
    # --resume with other settings, or other axes: one line, the store untouched
    for other in (["--periods", "12"], ["--axis", "rho=1,2"]):
        rc, out, err = _main(capsys, "run", *flags, *other, "--resume")
        assert rc == 2 and len(err.strip().splitlines()) == 1 and "--resume" in err, err
    rc, out, err = _main(capsys, "run", *flags, "--resume")  # nothing missing: nothing to do
    assert rc == 0, err
    png = tmp_path / "f.png"
    rc, out, err = _main(capsys, "plot", str(store), "--x", "h", "--y", "nu", "--out", str(png))
    assert rc == 0 and png.stat().st_size > 5000, err
    for bad, words in (
        (["--x", "rho", "--y", "nu"], "rho"),
        (["--x", "h", "--y", "nu", "--at", "h=1"], "--at h"),
        (["--x", "h", "--y", "h"], "both"),
    ):
        rc, out, err = _main(capsys, "plot", str(store), *bad, "--out", str(tmp_path / "g.png"))
        assert rc == 2 and len(err.strip().splitlines()) == 1 and words in err, err
    assert not (tmp_path / "g.png").exists()
    rc, out, err = _main(capsys, "plot", str(store), "--x", "h", "--y", "nu", "--out", str(png))
    assert rc == 2 and "--force" in err


def test_check_one_point_on_kernel_and_exact_reference(capsys):
    rc, out, err = _main(
        capsys,
        "check",
        "--at",
        "h=0.8",
        "nu=0.4",
        "--transient",
        "10",
        "--periods",
        "8",
        "--max-periods",
        "8",
        "--engines",
        "kernel,exact",
    )
    assert rc == 0, err
    rows = {line.split()[0]: line.split() for line in out.splitlines()[2:]}
    assert set(rows) == {"kernel", "exact"}
    assert rows["kernel"][1] == rows["exact"][1]  # the same class
    assert rows["kernel"][5] == rows["exact"][5] == "18"  # periods used: the transient and one block
    theta_k = [float(v) for v in rows["kernel"][6:]]
    theta_e = [float(v) for v in rows["exact"][6:]]
    assert max(abs(a - b) for a, b in zip(theta_k, theta_e)) <= 1e-3  # printed to 4 decimals
    rc, out, err = _main(capsys, "check", "--at", "h=1", "--engines", "kernel,euler")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "euler" in err


def test_the_old_engine_word_reference_is_refused(capsys, tmp_path):
    store = tmp_path / "a.zarr"
    rc, _, err = _main(capsys, "run", "--axis", "h=0.6,1.0", "--engine", "reference", "--out", str(store))
    assert rc == 2 and "invalid choice: 'reference'" in err
    assert not store.exists()
