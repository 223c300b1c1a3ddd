"""`SweepOptions`, the one description of a sweep both engines read."""

import math

import numpy as np
import pytest

from pd_mujoco.analysis import make_case
from pd_mujoco.engines.sweeps import SweepOptions, run_kernel, run_mujoco


def test_options_refuse_starts_with_continuation_and_a_wrong_shape():
    with pytest.raises(ValueError, match="initial_states and continuation exclude each other"):
        SweepOptions(1, 2, continuation=True, initial_states=np.zeros((1, 4)))
    cases = [make_case({"h": 1.0, "omega": 1.7})]
    bad = SweepOptions(1, 2, initial_states=np.zeros((2, 4)))
    for run in (run_kernel, run_mujoco):
        with pytest.raises(ValueError, match=r"initial_states must be a finite \(1, 4\) array, got shape \(2, 4\)"):
            run(cases, bad)


def test_explicit_rest_starts_equal_the_theta0_start_on_both_engines():
    """Rest at theta0 given as initial_states is the same run as the theta0 start (the kernel
    to the bit; MuJoCo to its soft contact's settling, which starts from the keyframe both ways)."""
    cases = [make_case({"h": h, "omega": 1.7}) for h in (0.8, 1.0)]
    theta0 = -math.pi / 4
    rest = np.array([[theta0, 0.0, 0.0, 0.0]] * 2)
    for run, tol in ((run_kernel, 0.0), (run_mujoco, 1e-9)):
        default = run(cases, SweepOptions(2, 3, theta0=theta0)).sections
        given = run(cases, SweepOptions(2, 3, initial_states=rest)).sections  # theta0 left at -pi/3
        np.testing.assert_allclose(given, default, rtol=0, atol=tol)
