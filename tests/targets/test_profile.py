"""The repaired Eq. 8 profile: closure, continuity, derivatives, feasibility refusals."""

import numpy as np
import pytest

from pd_mujoco import Params
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.eq8 import DEFAULT_MARGIN, Profile, critical_return_speed, stick_ratio


def test_closes_every_cycle_to_1e12():
    p = Profile()
    for n in range(1, 11):
        assert abs(p.angle(n * p.period) + p.theta0) <= 1e-12
        assert abs(p.angle(np.nextafter(n * p.period, 0)) + p.theta0) <= 1e-12
        assert abs(p.velocity(np.nextafter(n * p.period, 0))) <= 1e-12
    # the swing ends exactly at theta_max (end of phase IV)
    assert abs(p.angle(p.boundaries[4]) - p.theta_max) <= 1e-12


@pytest.mark.parametrize(
    "profile", [Profile.designed_for(Params.paper()), Profile(P1=4.0, P2=0.8, T2=0.2, P3=0.9, theta_max=1.0)]
)
def test_velocity_continuous_at_every_boundary(profile):
    b = profile.boundaries
    for k in range(1, 8):
        left = profile.velocity(np.nextafter(b[k], 0)) if k < 7 else profile.velocity(np.nextafter(profile.period, 0))
        right = profile.velocity(b[k] % profile.period)
        assert abs(left - right) <= 1e-9, (k, left, right)
        assert profile.phase(b[k] if k < 7 else 0.0) == (k % 7) + 1


def test_derivatives_match_finite_differences():
    p = Profile()
    t = np.linspace(0.001, 3 * p.period - 0.001, 20001)
    h = 1e-6
    fd_v = (p.angle(t + h) - p.angle(t - h)) / (2 * h)
    fd_a = (p.velocity(t + h) - p.velocity(t - h)) / (2 * h)
    near = np.min(np.abs((t % p.period)[:, None] - p.boundaries[None, :]), axis=1) < 2 * h
    assert np.max(np.abs(fd_v - p.velocity(t))) < 1e-6
    assert np.max(np.abs(fd_a - p.acceleration(t))[~near]) < 1e-5


def test_dict_round_trip():
    p = Profile(P1=5.5, P3=1.0)
    q = Profile.from_dict(p.to_dict())
    assert q == p
    d = Profile().to_dict()
    assert d["time_unit"] == "s" and d["period"] == pytest.approx(sum(Profile().durations))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(P1=-1.0), "P1"),
        (dict(P2=0.0), "P2"),
        (dict(P1=1.0, P2=2.0), "P1"),
        (dict(T3=float("nan")), "T3"),
        (dict(theta_max=1.7), "theta_max"),
        (dict(theta_max=-2.0), "theta_max"),
        (dict(theta0=2.0), "theta0"),
        (dict(theta_max=0.5), "theta_max"),  # reached before phase IV: T4 < 0
        (dict(P3=20.0), "P3"),  # returns faster than V and VII allow: T6 < 0
    ],
)
def test_infeasible_refused_naming_the_value(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Profile(**kwargs)


def test_too_fast_return_refused_by_the_model():
    params = Params.paper()
    crit = critical_return_speed(params)
    Profile(P3=0.99 * crit).check_restoring(params)
    with pytest.raises(ValueError, match="P3"):
        Profile(P3=1.05 * crit).check_restoring(params)
    with pytest.raises(ValueError, match="P2"):  # phase IV alone breaks the stick
        critical_return_speed(params, Profile(P2=2.0, P3=1.0))


def test_critical_boundary_is_the_stick_limit():
    """At the critical P3 the worst |D| / (mu N) of phases IV-VII is (1 - margin), from below."""
    params = Params.paper()
    for margin in (0.0, DEFAULT_MARGIN):
        crit = critical_return_speed(params, margin=margin)
        p = Profile(P3=crit)
        t = np.linspace(p.boundaries[3], np.nextafter(p.period, 0), 40001)
        worst = np.max(stick_ratio(params, *p.reference(t)))
        assert worst == pytest.approx(1 - margin, rel=1e-3)
    assert Profile.designed_for(params).P3 == (1 - DEFAULT_MARGIN) * critical_return_speed(params)
    # more friction allows a faster return
    assert critical_return_speed(params.replace(mu=0.02)) > critical_return_speed(params)


def test_designed_for_sets_only_p3_for_the_given_params():
    params = Params.paper()
    plain, designed = Profile(T2=0.12), Profile.designed_for(params, T2=0.12)
    assert designed == Profile(T2=0.12, P3=designed.P3) and designed.P3 != plain.P3
    assert designed.P3 == (1 - DEFAULT_MARGIN) * critical_return_speed(params, plain)
    designed.check_restoring(params, margin=0.0)
    grippy = params.replace(mu=0.02)
    assert Profile.designed_for(grippy).P3 == (1 - DEFAULT_MARGIN) * critical_return_speed(grippy)
    # a profile file without P3 gets the design at the paper's values
    d = {k: v for k, v in Profile.designed_for(params).to_dict().items() if k != "P3"}
    assert Profile.from_dict(d) == Profile.designed_for(params)
    with pytest.raises(ValueError, match="P3"):
        Profile.designed_for(params, P3=1.0)
    with pytest.raises(ValueError, match="critical return speed"):
        Profile.designed_for(params, P2=2.0)


def test_scalar_fast_path_matches_array_path():
    p = Profile()
    t = np.linspace(0.0, 3 * p.period, 3001)
    arr = np.array(p.reference(t))
    sca = np.array([p.reference(float(x)) for x in t]).T
    assert np.max(np.abs(arr - sca)) <= 1e-12


def test_stick_ratio_is_the_references_friction_over_mu_n():
    """Where the exact reference holds the base stuck, its friction is -D: stick_ratio of the
    recorded theta (theta'' by central differences) equals |F| / (mu N) there."""
    from pd_mujoco.control import run_cycles

    params = Params.paper()
    profile = Profile.designed_for(params)
    tr = run_cycles(RunSetup(params, cycles=1, engine="exact"), profile)
    theta_ddot = np.gradient(tr.theta_dot, tr.t)
    # stuck samples whose neighbours are stuck too and not across a jump of theta_d''
    smooth = np.min(np.abs(tr.t[:, None] - profile.boundaries[None, :]), axis=1) > 1.5 * np.diff(tr.t).max()
    inner = tr.stick[1:-1] & tr.stick[:-2] & tr.stick[2:] & smooth[1:-1]
    assert inner.sum() > 1000 and (~tr.stick).sum() > 1000  # it sticks and slips
    ratio = stick_ratio(params, tr.theta, tr.theta_dot, theta_ddot)[1:-1][inner]
    recorded = (np.abs(tr.friction) / (params.mu * tr.normal_force))[1:-1][inner]
    np.testing.assert_allclose(ratio, recorded, rtol=0, atol=1e-4)
    assert recorded.max() <= 1 + 1e-9


def test_making_a_profile_loads_no_compiled_code_until_it_is_evaluated():
    """Issue 32: the first Profile() costs no numba cache loading (~0.5 s); the first
    evaluation does. In a fresh interpreter (this one has compiled everything already)."""
    import subprocess
    import sys

    program = """
import numba
from pd_mujoco.targets import curves
from pd_mujoco.targets.eq8 import Profile

def loaded():
    compiled = numba.core.registry.CPUDispatcher
    return sorted(n for n, f in vars(curves).items() if isinstance(f, compiled) and f.signatures)

p = Profile(P1=5.0)
assert p.T4 > 0 and p.period > 0 and loaded() == [], loaded()
p.reference(0.3)
assert "curve_point" in loaded(), loaded()
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
