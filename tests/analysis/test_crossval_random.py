"""MuJoCo against the exact engine on random valid parameter sets (issue 34): each within the
crossval's bounds, stopped at a documented lift-off (and within the bounds before it), or
refused with the reason; `benchmarks/bench_crossval_random.py` draws and checks the sets.

The sets that MuJoCo does not follow within the bounds are marked xfail (strict: a fix shows
up as XPASS) with the measured disagreement, as docs/contact.md ("Random parameter sets")
records it: they are real disagreements of the soft contact, not hidden ones.
"""

import math
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import THETA_BOUND_RAD, x_bound_m
from pd_mujoco.checks import RANGES
from pd_mujoco.targets.excitation import Excitation

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_crossval_random as bench  # noqa: E402

SEED = 0
PERIODS = 2.0
#: The seeded sets run here: 1 to 6 of seed 0 (set 0 is two periods of 155 s, about a minute
#: of wall time alone; the benchmark runs it).
SETS = range(1, 7)
#: Those of them that MuJoCo does not follow within the bounds.
KNOWN = {
    1: "2.4 cm rod, rho = 18: theta misses the 1 mrad bound by about 8 %",
    2: "rho = 9600, just before the exact engine's lift-off at 8 ms: x misses its bound 2.7 x",
    5: "light base (lambda = 0.02), just before the lift-off: theta 2.2 x and x 3.3 x their bounds",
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


@pytest.mark.slow
@pytest.mark.parametrize(
    "i",
    [pytest.param(i, marks=pytest.mark.xfail(strict=True, reason=KNOWN[i])) if i in KNOWN else i for i in SETS],
)
def test_seeded_set_is_within_the_bounds_or_documented(i):
    p, ex = bench.draw_sets(max(SETS) + 1, SEED)[i]
    _assert_documented(bench.check_set(p, ex, PERIODS, name=f"set{i}"))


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
