"""The public imports of the flat layout keep working for one release (issue 21's move).

Every old module path is a shim: importing it warns (DeprecationWarning, naming the new
path) and gives the new module itself, so monkeypatching through the old name patches the
real module. The README's quick start as it stood before the move runs unchanged.
"""

import importlib
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHIMS = sorted(p for p in (ROOT / "pd_mujoco").rglob("*.py") if "# one-house shim" in p.read_text())

#: The README's quick start before the move, verbatim.
OLD_QUICK_START = """
from pd_mujoco import Params
from pd_mujoco.excitation import Excitation
from pd_mujoco.simulate import simulate_mujoco
from pd_mujoco.reference import simulate_reference
from pd_mujoco.control import run_cycles
from pd_mujoco.metrics import run_metrics
from pd_mujoco.profile import Profile

params = Params.paper()                               # M = 0.5 kg, m = 0.05 kg, l = 0.3 m, mu = 0.01
excitation = Excitation(h=1.0, omega=1.7)             # Section IV: theta_m = -h cos(omega tau)
inputs = lambda t: excitation.inputs(t, params)
mj = simulate_mujoco(params, 2.0, inputs=inputs)      # MuJoCo: a Trajectory record
ref = simulate_reference(params, 2.0, inputs=inputs)  # the exact stick-slip ODE, same record type
print(f"x after 2 s: MuJoCo {mj.distance:.5f} m, reference {ref.distance:.5f} m")
profile = Profile.designed_for(params)                # the repaired Eq. 8 profile, seconds
run = run_cycles(params, profile, cycles=1, system="pdc")   # Section V closed loop
print(run_metrics(run, profile).summary()["distance_m"])
"""


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def test_there_are_shims_for_the_old_paths():
    names = {_module_name(p) for p in SHIMS}
    assert {"pd_mujoco.reference", "pd_mujoco.simulate", "pd_mujoco.profile", "pd_mujoco.model"} <= names


@pytest.mark.parametrize("path", SHIMS, ids=_module_name)
def test_an_old_path_warns_and_is_the_new_module(path):
    old = _module_name(path)
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    messages = [str(w.message) for w in caught if issubclass(w.category, DeprecationWarning)]
    assert any(old in m and "deprecated" in m for m in messages), messages
    if module.__name__ == old:  # a split module: the shim re-exports the parts' public names
        assert module.__all__ and all(
            getattr(module, n).__module__ != old for n in module.__all__ if hasattr(getattr(module, n), "__module__")
        )
    else:  # a moved module: the old name is the new module itself
        assert module.__name__.startswith("pd_mujoco.") and sys.modules[old] is module


def test_the_old_quick_start_runs_unchanged(tmp_path):
    done = subprocess.run(
        [sys.executable, "-W", "ignore::DeprecationWarning", "-c", OLD_QUICK_START],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "x after 2 s" in done.stdout
