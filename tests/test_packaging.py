"""The built package: sdist and wheel carry models/, profiles/ and scripts/, and the wheel
installed on its own (no checkout on the path) builds both systems, runs a cycle and has
working commands.

The sdist is built with the environment's setuptools, the wheel from that sdist by
`pip wheel --no-deps` (in pip's isolated build environment, as a user's `pip install`
does), and installed with `pip install --no-deps --target` into a fresh folder.
"""

from __future__ import annotations

import configparser
import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from pd_mujoco import Params
from pd_mujoco.targets.eq8 import Profile

ROOT = Path(__file__).resolve().parent.parent
#: Every test here builds or installs the wheel (a minute or more in all): `make test` runs them.
pytestmark = pytest.mark.slow
#: The checkout's folders that the package installs as pd_mujoco/<name>, with their files.
DATA = {"models": "*.xml", "profiles": "*.json", "gaits": "*.json", "scripts": "*.py"}
#: Commands declared in pyproject.toml for scripts being written on other branches.
PENDING_SCRIPTS: set[str] = set()


def _run(argv, **kw):
    done = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=300, **kw)
    assert done.returncode == 0, f"{argv} failed:\n{done.stdout}\n{done.stderr}"
    return done


def _expected_package_files() -> set[str]:
    """Every file the wheel must have under pd_mujoco/, from the checkout."""
    names = {p.relative_to(ROOT).as_posix() for p in (ROOT / "pd_mujoco").rglob("*.py")}
    for folder, pattern in DATA.items():
        names |= {f"pd_mujoco/{folder}/{p.name}" for p in (ROOT / folder).glob(pattern)}
    return names


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(sdist, wheel, target folder) built from a copy of the checkout."""
    tmp = tmp_path_factory.mktemp("package")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "_pd_mujoco_hooks.py", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    for name in ("pd_mujoco", *DATA):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    dist = tmp / "dist"
    _run([sys.executable, "-c", f"from setuptools import build_meta; build_meta.build_sdist({str(dist)!r})"], cwd=src)
    (sdist,) = dist.glob("*.tar.gz")
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--wheel-dir", dist, sdist], cwd=tmp)
    (wheel,) = dist.glob("*.whl")
    target = tmp / "target"
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", target, wheel], cwd=tmp)
    return sdist, wheel, target


def _elsewhere(pythonpath: Path) -> dict:
    """Environment for a subprocess that sees `pythonpath` only, not the checkout."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(pythonpath)
    env.setdefault("MUJOCO_GL", "egl")
    return env


@pytest.mark.slow
def test_sdist_and_wheel_carry_models_profiles_and_scripts(built):
    sdist, wheel, _ = built
    with tarfile.open(sdist) as tar:
        in_sdist = {name.split("/", 1)[1] for name in tar.getnames() if "/" in name}
    for folder, pattern in DATA.items():
        files = {f"{folder}/{p.name}" for p in (ROOT / folder).glob(pattern)}
        assert files and files <= in_sdist, f"sdist lacks {sorted(files - in_sdist)}"
    with zipfile.ZipFile(wheel) as whl:
        in_wheel = {n for n in whl.namelist() if n.startswith("pd_mujoco/")}
    expected = _expected_package_files()
    assert "pd_mujoco/models/scene.xml" in expected and "pd_mujoco/profiles/paper_setting.json" in expected
    assert in_wheel == expected, f"missing {sorted(expected - in_wheel)}, extra {sorted(in_wheel - expected)}"


def test_wheel_metadata_names_the_license(built):
    _, wheel, _ = built
    with zipfile.ZipFile(wheel) as whl:
        (meta,) = [n for n in whl.namelist() if n.endswith(".dist-info/METADATA")]
        text = whl.read(meta).decode()
        licenses = [whl.read(n).decode() for n in whl.namelist() if n.endswith(".dist-info/licenses/LICENSE")]
    assert "License-Expression: Apache-2.0" in text.splitlines()
    assert len(licenses) == 1 and "Apache License" in licenses[0]


@pytest.mark.slow
def test_installed_wheel_builds_both_systems_and_runs_a_cycle_from_elsewhere(built, tmp_path):
    _, _, target = built
    program = f"""
import json, math, pathlib
import mujoco, pd_mujoco
from pd_mujoco import Params, build_model
from pd_mujoco.control import run_cycles
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import Profile
target, checkout = pathlib.Path({str(target)!r}), pathlib.Path({str(ROOT)!r})
here = pathlib.Path(pd_mujoco.__file__).resolve()
assert target in here.parents and checkout not in here.parents, here
assert target in pd_mujoco.model_path().parents, pd_mujoco.model_path()
viewer_model = mujoco.MjModel.from_xml_path(str(pd_mujoco.model_path()))
Profile.from_dict(json.loads(pd_mujoco.profile_path().read_text())["pdc"])
out = {{"nq_scene": viewer_model.nq}}
for system in ("viscoelastic", "pdc"):
    setup = RunSetup(Params.paper(), cycles=1, system=system)
    tr = run_cycles(setup, model=build_model(Params.paper(), system))
    out[system] = [float(tr.t[-1]), float(tr.x[-1] - tr.x[0])]
print(json.dumps(out))
"""
    done = _run([sys.executable, "-c", program], cwd=tmp_path, env=_elsewhere(target))
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["nq_scene"] == 3
    period = Profile.designed_for(Params.paper()).period
    for system in ("viscoelastic", "pdc"):
        duration, distance = out[system]
        assert duration == pytest.approx(period, abs=1e-3)
        assert distance > 0.0  # one cycle of the gait moves the base forward


def test_wheel_imported_as_a_zip_finds_its_models(built, tmp_path):
    _, wheel, _ = built
    program = """
import pathlib, pd_mujoco
assert ".whl" in pd_mujoco.__file__, pd_mujoco.__file__
path = pd_mujoco.model_path()
assert path.is_file() and ".whl" not in str(path), path
for system in ("viscoelastic", "pdc"):
    pd_mujoco.build_model(system=system)
print("ok")
"""
    assert _run([sys.executable, "-c", program], cwd=tmp_path, env=_elsewhere(wheel)).stdout.strip() == "ok"


def _commands(wheel: Path) -> dict[str, str]:
    """The wheel's console scripts: command -> module under pd_mujoco.cli."""
    with zipfile.ZipFile(wheel) as whl:
        (name,) = [n for n in whl.namelist() if n.endswith(".dist-info/entry_points.txt")]
        parser = configparser.ConfigParser()
        parser.read_string(whl.read(name).decode())
    commands = dict(parser["console_scripts"])
    for cmd, entry in commands.items():
        assert entry.startswith("pd_mujoco.cli.") and entry.endswith(":main"), (cmd, entry)
    return {cmd: entry.split(":")[0].rsplit(".", 1)[1] for cmd, entry in commands.items()}


def _scripts() -> set[str]:
    return {p.stem for p in (ROOT / "scripts").glob("*.py") if p.stem != "__init__"}


def test_every_script_has_a_command_and_every_command_a_script(built):
    modules = set(_commands(built[1]).values())
    assert _scripts() <= modules, f"scripts without a command: {sorted(_scripts() - modules)}"
    assert modules - _scripts() <= PENDING_SCRIPTS, f"commands without a script: {sorted(modules - _scripts())}"


@pytest.mark.slow
def test_installed_commands_run_from_elsewhere(built, tmp_path):
    _, wheel, target = built
    env = _elsewhere(target)
    procs = {
        cmd: subprocess.Popen(
            [str(target / "bin" / cmd), "--help"],
            cwd=tmp_path,
            env=env,
            text=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for cmd, module in _commands(wheel).items()
        if module in _scripts()
    }
    assert {"pd-run-cycle", "pd-crossval", "pd-bifurcation", "pd-render-video"} <= set(procs)
    for cmd, proc in procs.items():
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0 and "usage:" in out, f"{cmd} --help:\n{out}\n{err}"


@pytest.mark.slow
def test_gymnasium_make_works_in_a_fresh_venv_with_no_import_of_pd_mujoco(built, tmp_path):
    """The acceptance command, as typed, in a fresh venv holding the wheel: its .pth registers
    the ids when gymnasium is imported, and imports neither pd_mujoco nor mujoco at start-up.

    The venv gets the wheel alone (pip --target into its site-packages, so the .pth there
    is processed as for `pip install`); the dependencies come from this environment's
    site-packages as a plain path line, so that environment's own .pth files (its editable
    pd_mujoco) are not run."""
    _, wheel, _ = built
    import sysconfig
    import venv

    fresh = tmp_path / "fresh"
    venv.EnvBuilder(with_pip=False).create(fresh)
    python = fresh / "bin" / "python"
    site_packages = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"]).stdout.strip())
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", site_packages, wheel])
    assert (site_packages / "_pd_mujoco_hooks.pth").is_file()
    (site_packages / "zz_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"MUJOCO_GL": "egl"}
    startup = _run(
        [
            python,
            "-c",
            "import sys; print(sorted({'pd_mujoco', 'mujoco', 'gymnasium', '_pd_mujoco_hooks'} & set(sys.modules)))",
        ],
        cwd=tmp_path,
        env=env,
    )
    assert startup.stdout.strip() == "['_pd_mujoco_hooks']"
    _run([python, "-c", "import gymnasium as g; g.make('pd_mujoco/Locomote-v0')"], cwd=tmp_path, env=env)
    speed = "import gymnasium as g; g.make('pd_mujoco/TrackSpeed-v0').reset(seed=0)"  # issue 29
    _run([python, "-c", speed], cwd=tmp_path, env=env)
    where = _run(
        [
            python,
            "-c",
            "import gymnasium as g, pd_mujoco; e = g.make('pd_mujoco/TrackProfile-v0'); print(pd_mujoco.__file__)",
        ],
        cwd=tmp_path,
        env=env,
    )
    assert Path(where.stdout.strip()).is_relative_to(site_packages)
