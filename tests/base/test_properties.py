"""Invariants that hold for any valid input, checked by hypothesis (issue 34).

Bounded examples, derandomised (the examples are a function of each test alone, and no
example database carries failures from one run to the next), so a run is the same on every
machine and in CI: the validation of `Params` and `Excitation` against
`checks.RANGES`, the Eq. 8 profile's continuity and periodicity, record round trips, the
exact engine's energy balance and its theta -> -theta, x -> -x symmetry.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from pd_mujoco import Params, checks
from pd_mujoco.analysis.energy import energy_audit
from pd_mujoco.engines.exact import NegativeNormalForce, simulate_reference
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS
from pd_mujoco.targets.eq8 import Profile
from pd_mujoco.targets.excitation import Excitation

settings.register_profile(
    "pd_mujoco",
    database=None,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("pd_mujoco")

PAPER = Params.paper()


def _around(name: str) -> st.SearchStrategy:
    """Values of RANGES[name]: inside (log-uniform where the range spans decades), at and
    just beyond its ends, and far outside."""
    r = checks.RANGES[name]
    inside = st.floats(r.low, r.high)
    if r.low > 0:
        inside = st.floats(math.log10(r.low), math.log10(r.high)).map(lambda e: 10.0**e)
    edges = st.sampled_from([r.low, r.high, r.high * (1 + 1e-9), r.low - 1e-9 - abs(r.low) * 1e-9, -1.0, 1e12])
    return st.one_of(inside, edges)


def _inside(name: str, value: float) -> bool:
    r = checks.RANGES[name]
    return (value > r.low if r.open_low else value >= r.low) and value <= r.high


def _fields() -> st.SearchStrategy:
    """A dict of the seven fields, each the paper's or drawn around its range."""
    return st.fixed_dictionaries({n: st.one_of(st.just(getattr(PAPER, n)), _around(n)) for n in PARAM_FIELDS})


@settings(max_examples=200)
@given(_fields())
def test_params_accept_exactly_the_values_inside_the_ranges(fields):
    omega_n = math.sqrt(fields["g"] / fields["l"]) if fields["g"] > 0 and fields["l"] > 0 else math.nan
    groups = {
        "lambda_": fields["M"] / fields["m"] if fields["m"] > 0 else math.nan,
        "rho": fields["k"] / (fields["m"] * fields["g"] * fields["l"]) if fields["m"] > 0 else math.nan,
        "nu": fields["c"] / (fields["m"] * fields["l"] ** 2 * omega_n) if fields["m"] > 0 else math.nan,
    }
    bad_fields = [n for n in PARAM_FIELDS if not _inside(n, fields[n])]
    bad_groups = [n for n in NONDIMENSIONAL_FIELDS if not bad_fields and not _inside(n, groups[n])]
    if bad_fields or bad_groups:
        with pytest.raises(ValueError, match=r"^Params\.(\w+) ") as refused:
            Params(**fields)
        assert refused.value.args[0].split()[0].removeprefix("Params.") in bad_fields + bad_groups
    else:
        p = Params(**fields)
        assert p.as_dict() == pytest.approx(fields, rel=0, abs=0)


@settings(max_examples=200)
@given(_around("h"), _around("omega"))
def test_excitation_accepts_exactly_the_values_inside_the_ranges(h, omega):
    if _inside("h", h) and _inside("omega", omega):
        assert Excitation(h=h, omega=omega).h == h
    else:
        with pytest.raises(ValueError, match=r"^Excitation\.(h|omega) = "):
            Excitation(h=h, omega=omega)


def _scaled_profile(factors: list) -> Profile | None:
    """The repaired Eq. 8 profile of the paper's robot with each field scaled by a factor,
    or None where that profile is infeasible (its own refusal)."""
    base = Profile.designed_for(PAPER).to_dict()
    names = ["P1", "P2", "P3", "T1", "T2", "T3", "T5", "T7", "theta0", "theta_max"]
    try:
        return Profile.from_dict({"time_unit": "s", **{n: base[n] * f for n, f in zip(names, factors)}})
    except ValueError:
        return None


_profile = st.lists(st.floats(0.8, 1.25), min_size=10, max_size=10).map(_scaled_profile).filter(lambda p: p is not None)


@pytest.mark.slow
@settings(max_examples=100)
@given(_profile, st.floats(0.0, 1.0))
def test_eq8_profile_is_periodic_and_its_angle_continuous(profile, phase):
    T = profile.period
    t = phase * T
    angle, rate, _ = profile.reference(np.array([t, t + T, t + 3 * T]))
    assert angle[1] == pytest.approx(angle[0], abs=1e-9 * (1 + abs(angle[0])))
    assert rate[2] == pytest.approx(rate[0], abs=1e-9 * (1 + abs(rate[0])))
    # the angle is continuous (the rate its derivative) across every phase boundary
    for b in profile.boundaries:
        eps = 1e-7 * T
        before, after = profile.reference(np.array([b - eps, b + eps]))[0] if b > eps else (None, None)
        if before is not None:
            assert after - before == pytest.approx(0.0, abs=1e-5 * (1 + profile.P1) * T)


@pytest.mark.slow
@settings(max_examples=100)
@given(_profile)
def test_profile_records_round_trip(profile):
    again = Profile.from_dict(profile.to_dict())
    assert again == profile and again.to_dict() == profile.to_dict()


@settings(max_examples=100)
@given(_fields())
def test_params_round_trip_through_their_dict_and_the_eq6_groups(fields):
    try:
        p = Params(**fields)
    except ValueError:
        return
    assert Params(**p.as_dict()) == p
    nd = p.nondimensional()
    back = Params.from_nondimensional(lambda_=nd.lambda_, rho=nd.rho, nu=nd.nu, mu=nd.mu, m=p.m, l=p.l, g=p.g)
    assert back.as_dict() == pytest.approx(p.as_dict(), rel=1e-12, abs=1e-300)


#: Parameters of the paper's scale for the engine properties (runs of a fraction of a second).
_robot = st.builds(
    lambda rho, nu, mu, lam: Params.paper().replace(rho=rho, nu=nu, mu=mu, lambda_=lam),
    st.floats(0.0, 5.0),
    st.floats(0.0, 2.0),
    st.floats(0.0, 0.5),
    st.floats(5.0, 20.0),
)


def _run(params, excitation, sign=1.0, theta0=-math.pi / 3):
    """The exact engine over 0.4 s under `sign` times the excitation's inputs; a run whose base
    lifts off (the exact engine's documented stop) is no example."""

    def inputs(t):
        return tuple(sign * v for v in excitation.inputs(t, params))

    try:
        return simulate_reference(RunSetup(params, duration=0.4, start=(theta0, 0.0, 0.0, 0.0)), inputs=inputs)
    except NegativeNormalForce:
        assume(False)


_excitation = st.builds(Excitation, h=st.floats(0.1, 1.2), omega=st.floats(0.5, 2.5))


@settings(max_examples=8)
@given(_robot, _excitation)
def test_the_exact_engine_balances_energy(params, excitation):
    audit = energy_audit(_run(params, excitation))
    scale = audit.absolute_work_J + abs(audit.kinetic_change_J) + abs(audit.gravity_change_J) + 1e-9
    assert abs(audit.residual_J) <= 2e-3 * scale


@settings(max_examples=6)
@given(_robot, _excitation, st.floats(-1.0, 1.0))
def test_the_exact_engine_is_mirror_symmetric(params, excitation, theta0):
    """theta -> -theta, x -> -x: the mirrored inputs from the mirrored start give the mirrored run."""
    a = _run(params, excitation, 1.0, theta0)
    b = _run(params, excitation, -1.0, -theta0)
    assert np.allclose(b.theta, -a.theta, atol=1e-7) and np.allclose(b.x, -a.x, atol=1e-9)
