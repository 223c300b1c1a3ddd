"""The library changes no process-wide setting behind a caller's back: the numba thread count
is scoped to the call that sets it, and no module picks a matplotlib backend at import (only
the commands in pd_mujoco/cli/ do, for themselves)."""

import subprocess
import sys

import numba
import numpy as np
import pytest

from pd_mujoco.analysis.bifurcation import make_case
from pd_mujoco.atlas.compute import warm_kernel
from pd_mujoco.engines import kernel_runs as KR
from pd_mujoco.engines.sweeps import SweepOptions, block_advance, run_kernel


def test_numba_threads_are_restored_after_every_entry():
    before = numba.get_num_threads()
    cases = [make_case({"h": 1.0, "omega": 1.7})]
    run_kernel(cases, SweepOptions(1, 2, workers=1))
    block_advance(cases, "kernel", workers=1)(
        np.array([0]), np.array([[-1.0, 0.0, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0, 0.0]]), 2, False
    )
    warm_kernel()
    with KR.threads(1):
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == before


@pytest.mark.slow
def test_no_library_module_sets_a_matplotlib_backend_at_import():
    code = (
        "import matplotlib; b = matplotlib.get_backend(); "
        "import pd_mujoco.analysis.plots, pd_mujoco.atlas.plots, pd_mujoco.studies.gaits.files, "
        "pd_mujoco.analysis.crossval, pd_mujoco.viz.render; "
        "assert matplotlib.get_backend() == b, (b, matplotlib.get_backend()); print(b)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"MPLBACKEND": "svg", "PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl"},
    )
    assert done.returncode == 0, done.stderr[-1500:]
    assert done.stdout.strip().lower() == "svg"
