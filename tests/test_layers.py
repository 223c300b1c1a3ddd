"""The wings' order is enforced: `lint-imports` (pyproject's [tool.importlinter], run by
`make lint`) keeps the package's layers and fails on a module importing from a layer above
its own, checked on a temporary copy of the package with one upward import added."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LINT = Path(sys.executable).with_name("lint-imports")


def _lint(cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(LINT), "--no-cache"], cwd=cwd, capture_output=True, text=True, timeout=300)


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "pd_mujoco", tmp_path / "pd_mujoco", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path / "pd_mujoco"


def test_the_package_keeps_its_layers():
    done = _lint(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


@pytest.mark.parametrize(
    "module,upward",
    [
        ("params.py", "from .design import problem"),  # a base module reaching up to a wing
        ("engines/exact.py", "from ..control import TrackingLaw"),  # one wing up
        ("viz/render.py", "from ..envs import suite"),  # a sibling the layers keep apart
    ],
)
def test_an_upward_import_breaks_the_contract(tmp_path, module, upward):
    package = _copy(tmp_path)
    assert _lint(tmp_path).returncode == 0  # the copy itself keeps them
    with open(package / module, "a") as f:
        f.write(f"\n{upward}  # noqa\n")
    done = _lint(tmp_path)
    assert done.returncode == 1 and "BROKEN" in done.stdout, done.stdout + done.stderr
    name = "pd_mujoco." + module.removesuffix(".py").replace("/", ".")
    assert name in done.stdout
