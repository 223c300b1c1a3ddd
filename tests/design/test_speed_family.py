"""The speed family (design/speed_family.py): its members span 30-100 % of the robust
optimum's speed under the bound, the evaluator agrees with the stored map and slope
between grid points, the inverse map finds the member of a speed, and every member starts
its cycle where the base gait does (a member change at a boundary is smooth)."""

import numpy as np
import pytest

from pd_mujoco.design.gait_eval import evaluate
from pd_mujoco.design.speed_family import SPEED_DESIGNS, speed_family
from pd_mujoco.params import Params
from pd_mujoco.targets.gait import EQ8_BOUNDS

P = Params.paper()


@pytest.mark.parametrize("design", SPEED_DESIGNS)
def test_family_spans_30_to_100_percent_of_the_robust_maximum_under_the_bound(design):
    fam = speed_family(design, 0.3)
    assert fam.sigma[0] == 1.0 and np.all(np.diff(fam.sigma) > 0)
    assert fam.max_speed_m_per_s == pytest.approx(evaluate(fam.base, P).speed_m_per_s, rel=1e-12)
    robust = min(
        evaluate(fam.base, P.replace(**{k: getattr(P, k) * f})).speed_m_per_s for k in ("mu", "M") for f in (0.8, 1.2)
    )
    assert fam.robust_speed_m_per_s == pytest.approx(min(robust, fam.max_speed_m_per_s), rel=1e-12)
    assert fam.span[0] <= 0.3 and fam.span[1] >= 1.0
    for s in np.linspace(*fam.sigma_range, 7):  # every member under the bound  # off the grid too
        r = evaluate(fam.member(float(s)), P)
        assert r.peak_torque_Nm <= fam.torque_limit_Nm


@pytest.mark.parametrize("design", SPEED_DESIGNS)
def test_speed_map_and_slope_match_the_evaluator(design):
    fam = speed_family(design, 0.3)
    for k in (3, len(fam.sigma) // 2, len(fam.sigma) - 2):
        s = float(fam.sigma[k])
        assert evaluate(fam.member(s), P).speed_m_per_s == pytest.approx(fam.speed_m_per_s[k], rel=1e-5)
        h = 1e-2
        secant = (evaluate(fam.member(s + h), P).speed_m_per_s - evaluate(fam.member(s - h), P).speed_m_per_s) / (2 * h)
        # a secant over +-0.01 in sigma: the faster library family bends within it (17 % seen)
        assert fam.slope_m_per_s[k] == pytest.approx(secant, rel=0.25, abs=2e-4)


@pytest.mark.parametrize("design", SPEED_DESIGNS)
def test_inverse_map_finds_the_member_of_a_speed(design):
    fam = speed_family(design, 0.3)
    for share in (0.5, 0.7, 0.9):
        v = share * fam.robust_speed_m_per_s
        got = evaluate(fam.member(fam.member_for(v)), P).speed_m_per_s
        assert got == pytest.approx(v, rel=0.03)


@pytest.mark.parametrize("design", SPEED_DESIGNS)
def test_members_share_the_cycle_boundary_state(design):
    fam = speed_family(design, 0.3)
    theta, rate = fam.base.start
    assert rate == 0.0
    for s in (1.0, 1.3, fam.sigma_range[1]):
        member = fam.member(s)
        assert member.start == pytest.approx((theta, 0.0), abs=1e-12)
        end = member.reference(member.period)
        assert end[0] == pytest.approx(theta, abs=1e-9) and end[1] == pytest.approx(0.0, abs=1e-9)
        assert member.parameters["theta_max"] == fam.base.parameters["theta_max"]


def test_a_duration_past_its_bound_stays_there_and_the_hold_closes_the_cycle():
    fam = speed_family("pdc", 0.3)
    base = fam.base.parameters
    cap = EQ8_BOUNDS["T5"][1] / base["T5"]  # the PDC optimum's phase V reaches 1.5 s here
    assert 1.0 < cap < fam.sigma_range[1]
    below, above = fam.member(0.99 * cap), fam.member(fam.sigma_range[1])
    assert below.period == pytest.approx(0.99 * cap * fam.base.period, rel=1e-12)
    assert below.parameters["T5"] == pytest.approx(0.99 * cap * base["T5"], rel=1e-12)
    s = fam.sigma_range[1]
    assert above.parameters["T5"] == EQ8_BOUNDS["T5"][1]
    assert above.parameters["P3"] == pytest.approx(base["P3"] / s, rel=1e-12)
    assert above.parameters["T7"] == pytest.approx(s * base["T7"], rel=1e-12)
    # phase V covers P3 T5 / 2 less than the stretch would: the hold VI (at -P3 / s) adds it back
    lost = 0.5 * base["P3"] / s * (s * base["T5"] - EQ8_BOUNDS["T5"][1])
    assert above.period == pytest.approx(
        s * fam.base.period - (s * base["T5"] - 1.5) + lost / (base["P3"] / s), rel=1e-9
    )


def test_bad_design_or_bound_is_refused():
    with pytest.raises(ValueError, match="series"):
        speed_family("series", 0.3)
    with pytest.raises(ValueError, match="0.25 N m"):
        speed_family("pdc", 0.25)
    with pytest.raises(ValueError, match="sigma"):
        speed_family("pdc", 0.3).member(0.9)


def test_the_cycle_map_has_the_family_fixed_points_and_multipliers():
    fam = speed_family("viscoelastic", 0.3)
    for k in (0, 2, 20):
        s, v = float(fam.sigma[k]), float(fam.start_velocity_m_per_s[k])
        v_end, speed = fam.cycle(v, s)
        assert v_end == pytest.approx(v, abs=1e-8) and speed == pytest.approx(fam.speed_m_per_s[k], rel=1e-9)
        h = 1e-5
        slope = (fam.cycle(v + h, s)[0] - fam.cycle(v - h, s)[0]) / (2 * h)
        # a central difference over +-1e-5 m/s against the exact derivative (1.0e-3 apart seen)
        assert slope == pytest.approx(fam.multiplier[k], abs=2e-3)


@pytest.mark.parametrize("design", SPEED_DESIGNS)
def test_the_map_on_another_floor_and_body_is_the_evaluators(design):
    fam = speed_family(design, 0.3)
    assert fam.speed_map_on(1.0, 1.0) == pytest.approx(fam.speed_m_per_s, rel=1e-12)
    assert fam.member_on(0.7 * fam.robust_speed_m_per_s, 1.0, 1.0) == pytest.approx(
        fam.member_for(0.7 * fam.robust_speed_m_per_s), rel=1e-12
    )
    slippery = fam.speed_map_on(0.5, 0.8)
    for k in (0, len(fam.sigma) // 3, len(fam.sigma) - 1):
        q = P.replace(mu=0.5 * P.mu, M=0.8 * P.M)
        assert slippery[k] == pytest.approx(evaluate(fam.member(float(fam.sigma[k])), q).speed_m_per_s, rel=1e-12)
    # SPAN_FLOOR reaches far enough: half the robust maximum is in reach there too
    assert slippery.min() <= 0.5 * fam.robust_speed_m_per_s
    with pytest.raises(ValueError, match="mu_factor"):
        fam.speed_map_on(0.0, 1.0)
