"""scripts/crossval.py end to end on the default contact: MuJoCo within the contact goal's
bounds of the reference ODE; the default's creep of a symmetric slip orbit within its bound."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.analysis.crossval import CREEP_BOUND_L, SCENARIOS, THETA_BOUND_RAD, symmetric_orbit_creep, x_bound_m
from pd_mujoco.engines.mujoco.model import ContactSettings
from pd_mujoco.engines.setup import RunSetup

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "crossval.py"
FIELDS = (
    "max_abs_theta_err_rad",
    "max_abs_x_err_m",
    "x_range_m",
    "final_x_mujoco_m",
    "final_x_reference_m",
    "stick_fraction_mujoco",
    "stick_fraction_reference",
    "steps_off_floor_mujoco",
    "normal_force_err_closed_form_p99_N",
    "normal_force_err_closed_form_max_N",
    "passed",
)


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def crossval_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cv") / "run"
    proc = _run("--out", out, "--periods", 10)  # the default contact, as the README's command
    return out, proc


@pytest.mark.slow
def test_mujoco_matches_the_reference_in_every_scenario(crossval_dir):
    out, proc = crossval_dir
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "crossval.json").read_text())
    assert (out / "crossval.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    scen = summary["scenarios"]
    assert list(scen) == [s.name for s in SCENARIOS] and len(scen) >= 9
    assert THETA_BOUND_RAD == 1e-3 and x_bound_m(0.0) == 1e-4 and x_bound_m(0.1) == pytest.approx(5e-4)
    for name, s in scen.items():
        assert all(f in s for f in FIELDS), name
        assert s["periods"] >= 10 and s["duration_s"] >= 3.0
        assert s["max_abs_theta_err_rad"] <= THETA_BOUND_RAD, name
        assert s["max_abs_x_err_m"] <= max(1e-4, 0.005 * s["x_range_m"]), name
        assert s["steps_off_floor_mujoco"] == 0 and s["min_normal_force_mujoco_N"] > 0, name
        # The normal force is smooth: on MuJoCo's own motion it follows the closed form.
        assert s["normal_force_err_closed_form_p99_N"] < 0.02, name
        assert s["passed"] is True
        assert "final_x_reference_m" in s["paper_variant"] or "error" in s["paper_variant"]
    # The set covers the regimes it claims.
    assert scen["stick_mu0.3"]["stick_fraction_reference"] > 0.8
    assert scen["slip_mu0.001"]["stick_fraction_reference"] < 0.01
    assert scen["pdc_torque"]["system"] == "pdc"
    # Free releases at the paper's values, at low joint damping and at mu = 0.3.
    free = {n: s for n, s in scen.items() if s["excitation"] is None}
    assert sorted(free) == ["free_low_damping", "free_mu0.3", "free_paper"]
    assert free["free_low_damping"]["params"]["c"] == 0.0016 and free["free_mu0.3"]["params"]["mu"] == 0.3
    assert free["free_mu0.3"]["stick_fraction_reference"] == 1.0 and free["free_low_damping"]["x_range_m"] > 0.04
    assert not list(out.parent.glob(".run.*")), "temporary folder left behind"
    # the settings MuJoCo ran with are recorded (JSON: solimp as a list)
    assert summary["contact"] == json.loads(json.dumps(dataclasses.asdict(ContactSettings())))


@pytest.mark.slow
def test_existing_folder_refused_and_bad_flags(crossval_dir, tmp_path):
    out, _ = crossval_dir
    before = (out / "crossval.json").read_text()
    for args in (
        ("--out", out),
        ("--out", tmp_path / "x", "--periods", "-3"),
        ("--out", tmp_path / "x", "--bogus"),
        ("--out", tmp_path / "x", "--contact", "cone=round"),
        ("--out", tmp_path / "x", "--contact", "stiffness=3"),
        ("--out", tmp_path / "x", "--contact", "timestep=fast"),
        ("--out", tmp_path / "x", "--contact", "preset=bogus"),
        ("--out", tmp_path / "x", "--contact", "solimp=0.9,0.95"),
    ):
        proc = _run(*args)
        assert proc.returncode == 2, args
        assert len(proc.stderr.strip().splitlines()) == 1 and "crossval.py: error" in proc.stderr
    assert (out / "crossval.json").read_text() == before
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
@pytest.mark.parametrize("mu, h, omega", [(0.01, 1.0, 1.1), (0.1, 1.0, 1.1), (0.3, 1.4, 1.7)])
def test_mujoco_keeps_the_floor_where_the_reference_does(mu, h, omega):
    """Where the exact normal force stays above 5 % of the weight, the default contact's must
    stay positive at every step. These are slip-heavy cases where a sliding MuJoCo contact
    pushes the base up (the overdamped preset, the old default, loses the floor here)."""
    from pd_mujoco import Params
    from pd_mujoco.engines.exact import simulate_reference
    from pd_mujoco.engines.mujoco.run import simulate_mujoco
    from pd_mujoco.targets.excitation import Excitation

    p, ex = Params.paper().replace(mu=mu), Excitation(h, omega)
    duration = 10 * ex.period(p)
    ref = simulate_reference(RunSetup(p, duration=duration), inputs=lambda t: ex.inputs(t, p))
    mj = simulate_mujoco(RunSetup(p, duration=duration), inputs=lambda t: ex.inputs(t, p))
    assert ref.normal_force.min() > 0.05 * (p.M + p.m) * p.g
    assert np.all(mj.normal_force > 0), f"{np.sum(mj.normal_force <= 0)} steps without contact"


@pytest.mark.slow
def test_the_default_contact_creeps_within_its_bound_on_a_symmetric_orbit():
    """On the slip orbit at h = 1, omega = 2.4 the exact model (the compiled kernel) does not
    progress: its orbit is mirror-symmetric over half a period. MuJoCo's default contact
    breaks that symmetry (models/README.md, the known limit): its creep must stay within the
    stated bound, and the mirrored start creeps the other way (the model itself is
    mirror-symmetric; the drift is the contact's, not a bias of the scene)."""
    from pd_mujoco.analysis import SweepOptions, make_case, run_kernel, run_mujoco

    creep = symmetric_orbit_creep()
    assert abs(creep) <= CREEP_BOUND_L
    case = make_case({"h": 1.0, "omega": 2.4})
    exact = run_kernel([case], SweepOptions(200, 8)).sections[0, :, 2]  # settled (at period 50 it still drifts 4e-7 l)
    assert abs(exact[-1] - exact[0]) / 8 < 1e-9
    # the mirrored start: theta0 = +pi/3 with the forcing half a period on (its inputs negated:
    # an Excitation's h is positive)
    from pd_mujoco.engines.sweeps import Case
    from pd_mujoco.targets.excitation import Excitation

    class HalfPeriodOn(Excitation):
        def inputs(self, t, params):
            return tuple(-v for v in super().inputs(t, params))

    mirrored_case = Case(case.params, HalfPeriodOn(1.0, 2.4))
    mirrored = run_mujoco([mirrored_case], SweepOptions(50, 8, theta0=math.pi / 3)).sections[0, :, 2]
    assert (mirrored[-1] - mirrored[0]) / 8 == pytest.approx(-creep, rel=1e-6, abs=1e-12)


def test_settings_the_model_cannot_run_are_refused_before_any_scenario_runs():
    from pd_mujoco.analysis.crossval import check_settings
    from pd_mujoco.engines.mujoco.model import ContactSettings

    with pytest.raises(ValueError, match="scenario paper: MuJoCo cannot run these contact settings: the floor"):
        check_settings(1, contact=ContactSettings(timestep=0.2, solref_timeconst=0.4))
    with pytest.raises(ValueError, match="fewer than two MuJoCo steps"):
        check_settings(1e-5)
    with pytest.raises(ValueError, match="periods must be a finite number, got nan"):
        check_settings(float("nan"))
    assert set(check_settings(0.1)) == {s.name for s in SCENARIOS}


@pytest.mark.slow
def test_a_stiff_contact_that_lets_the_base_hop_is_kept_with_warnings(tmp_path):
    """A stiff critically damped contact at MuJoCo's usual impedance (the overdamped preset's
    0.9-0.95) lets the base leave the floor: the frictional rows push it up in proportion to
    the impedance (models/README.md). The run is kept, each scenario that hopped gets one
    warning line and its intervals in crossval.json."""
    out = tmp_path / "cv"
    proc = _run(
        "--out",
        out,
        "--periods",
        0.3,
        "--contact",
        "preset=overdamped",
        "--contact",
        "solref_timeconst=0.002",
        "--contact",
        "solref_dampratio=1",
    )
    assert proc.returncode == 1, proc.stderr  # kept, but a scenario that leaves the floor fails its check
    scen = json.loads((out / "crossval.json").read_text())["scenarios"]
    hopped = [name for name, s in scen.items() if s["liftoff_mujoco"]["intervals_s"]]
    assert hopped, "the stiff contact kept the floor everywhere"
    warnings = proc.stderr.splitlines()
    assert [w.split(": ")[2] for w in warnings] == hopped
    assert all(w.startswith("crossval.py: warning: ") and "left the floor" in w for w in warnings)
    for name in hopped:
        lift = scen[name]["liftoff_mujoco"]
        assert lift["rows_off_floor"] >= len(lift["intervals_s"]) and lift["time_off_floor_s"] >= 0
