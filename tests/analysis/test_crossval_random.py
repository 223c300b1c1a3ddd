"""MuJoCo against the exact engine on random valid parameter sets (issue 34): each within the
crossval's bounds, stopped at a documented lift-off (and within the bounds before it), or
refused with the reason; `benchmarks/bench_crossval_random.py` draws and checks the sets.

Eight sets of seed 0 missed the bounds before (docs/contact.md, "Random parameter sets"):
the ball's fixed 1e-9 kg m^2 inertia on centimetre rods, the friction's time not scaled with a
fast robot's contact, the frictional rows' leak under a light base; they are within now, and
set 13 (a 6 kg ball snapping a 0.18 kg base, its floor giving 5e-3 l) is refused up front.
"""

import math
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import THETA_BOUND_RAD, x_bound_m
from pd_mujoco.checks import RANGES
from pd_mujoco.engines.mujoco.model import BALL_INERTIA_SHARE, build_model
from pd_mujoco.targets.excitation import Excitation

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_crossval_random as bench  # noqa: E402

SEED = 0
PERIODS = 2.0
#: The seeded sets run here: 1 to 6 of seed 0, and those that missed the bounds before (set 0 is
#: two periods of 155 s, about a minute of wall time alone; the benchmark runs it).
SETS = (1, 2, 3, 4, 5, 6, 11, 13, 16, 20, 29)
#: The sets refused up front, each with its reason: set 4 by its rate (a step below 10 us), set
#: 13 by the floor's give under the start's load.
REFUSED = {
    4: "the robot's fastest rate is 1528 1/s",
    13: "under the start's load MuJoCo's floor gives 0.00503 of the rod's length, beyond 0.0005",
}


def _assert_documented(r: dict) -> None:
    assert r["documented"], r
    assert r["outcome"] in ("passed", "lift-off", "refused"), r
    if r["outcome"] == "refused":  # check_settings' reason: the robot's rate, or a contact MuJoCo cannot build
        assert r["reason"].startswith("scenario ") and len(r["reason"]) > 40, r
    if "theta_err_rad" in r:  # a compared run (all of it, or up to 0.9 of the time to lift-off)
        assert r["theta_err_rad"] <= THETA_BOUND_RAD and r["x_err_m"] <= r["x_bound_m"], r


def test_x_bound_scales_with_the_rod():
    assert x_bound_m(0.0) == x_bound_m(0.0, 0.3) == 1e-4  # the paper's robot: unchanged
    assert x_bound_m(0.0, 6.0) == pytest.approx(2e-3) and x_bound_m(0.0, 0.03) == pytest.approx(1e-5)
    assert x_bound_m(1.0, 6.0) == pytest.approx(5e-3)  # 0.5 % of the range where that is larger


def test_the_ball_is_a_point_on_any_rod():
    """The pendulum's inertia about the pivot is m l^2 to 1e-7 (a fixed 1e-9 kg m^2 was 1.4e-3 of
    it on set 1's 2.4 cm rod and 1.3 g ball, and its theta drifted 1.08 mrad in two periods)."""
    for l, m in ((0.0236, 0.0013), (0.01, 0.001), (0.3, 0.05), (10.0, 10.0)):
        model = build_model(Params.from_nondimensional(lambda_=10.0, rho=1.8, nu=0.6, mu=0.01, m=m, l=l, g=9.81))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        qm = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, qm)
        assert qm[2, 2] == pytest.approx(m * l**2 * (1 + BALL_INERTIA_SHARE), rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("i", SETS)
def test_seeded_set_is_within_the_bounds_or_documented(i):
    p, ex = bench.draw_sets(max(SETS) + 1, SEED)[i]
    r = bench.check_set(p, ex, PERIODS, name=f"set{i}")
    _assert_documented(r)
    assert (r["outcome"] == "refused") == (i in REFUSED), r
    if i in REFUSED:
        assert REFUSED[i] in r["reason"], r


def _log(lo: float, hi: float):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@settings(
    derandomize=True,
    database=None,
    max_examples=6,
    deadline=None,
    phases=(Phase.explicit, Phase.generate),  # no shrinking: each example is a full run on both engines
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    l=_log(RANGES["l"].low, RANGES["l"].high),
    g=_log(RANGES["g"].low, RANGES["g"].high),
    m=_log(RANGES["m"].low, RANGES["m"].high),
    lam=_log(RANGES["lambda_"].low, RANGES["lambda_"].high),
    mu=st.floats(RANGES["mu"].low, RANGES["mu"].high),
    rho=_log(*bench.RHO),
    nu=_log(*bench.NU),
    h=_log(*bench.H),
    omega=_log(*bench.OMEGA),
)
def test_mujoco_follows_the_exact_engine_on_random_valid_parameters(l, g, m, lam, mu, rho, nu, h, omega):
    try:
        p = Params.from_nondimensional(lambda_=lam, rho=rho, nu=nu, mu=mu, m=m, l=l, g=g)
    except ValueError:  # M = lambda m outside its row: not a valid set
        assume(False)
    _assert_documented(bench.check_set(p, Excitation(h, omega), 1.0))
