import math

import numpy as np
import pytest

from pd_mujoco import Params


def test_paper_values_match_spec():
    p = Params.paper()
    nd = p.nondimensional()
    assert (p.M, p.m, p.l, p.g, p.mu) == (0.5, 0.05, 0.3, 9.81, 0.01)
    # k = rho m g l, c = nu m l^2 omega_n (SPEC: 0.26487 N m/rad, 0.015440 N m s/rad)
    assert p.k == pytest.approx(1.8 * 0.05 * 9.81 * 0.3, rel=1e-15)
    assert p.c == pytest.approx(0.6 * 0.05 * 0.3**2 * math.sqrt(9.81 / 0.3), rel=1e-15)
    assert round(p.k, 5) == 0.26487 and round(p.c, 6) == 0.015440
    assert nd.omega_n == pytest.approx(5.7184, abs=1e-4)
    assert nd.lambda_ == pytest.approx(10.0, rel=1e-15)
    assert nd.time_s * nd.omega_n == pytest.approx(1.0, rel=1e-15)
    assert nd.torque_Nm == pytest.approx(p.m * p.g * p.l)


@pytest.mark.parametrize(
    "p",
    [Params.paper(), Params(M=1.3, m=0.21, l=0.77, g=3.7, mu=0.4, k=2.5, c=0.03), Params.paper().pdc()],
)
def test_nondimensional_round_trip_exact(p):
    nd = p.nondimensional()
    q = Params.from_nondimensional(lambda_=nd.lambda_, rho=nd.rho, nu=nd.nu, mu=nd.mu, m=p.m, l=p.l, g=p.g)
    for name, value in p.as_dict().items():
        assert getattr(q, name) == pytest.approx(value, rel=4 * 2.2e-16, abs=1e-300), name


def test_replace_with_nondimensional_fields():
    p = Params.paper().replace(rho=2.0, mu=0.2)
    assert p.nondimensional().rho == pytest.approx(2.0, rel=1e-14)
    assert p.mu == 0.2 and p.nondimensional().nu == pytest.approx(0.6, rel=1e-14)
    with pytest.raises(ValueError, match="'bogus'"):
        Params.paper().replace(bogus=1.0)


def test_immutable():
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        Params.paper().M = 2.0


@pytest.mark.parametrize(
    "field,value",
    [
        ("M", 0.0),
        ("m", -1.0),
        ("l", 0.0),
        ("g", -9.81),
        ("mu", -0.1),
        ("k", -1.0),
        ("c", -1e-3),
        ("M", math.nan),
        ("l", math.inf),
        ("k", -math.inf),
        ("m", "0.05"),
        ("mu", None),
        ("c", True),
    ],
)
def test_bad_values_name_field_and_value(field, value):
    kwargs = Params.paper().as_dict()
    kwargs[field] = value
    with pytest.raises(ValueError) as err:
        Params(**kwargs)
    assert f"Params.{field}" in str(err.value)
    assert repr(value) in str(err.value)


def test_from_nondimensional_rejects_bad_scale():
    with pytest.raises(ValueError, match="Params.l"):
        Params.from_nondimensional(lambda_=10, rho=1.8, nu=0.6, mu=0.01, m=0.05, l=-0.3, g=9.81)


def test_for_system_names_the_robot_and_refuses_others():
    p = Params.paper()
    assert p.for_system("viscoelastic") == p
    assert p.for_system("pdc") == p.pdc()
    assert (p.for_system("pdc").k, p.for_system("pdc").c) == (0.0, 0.0)
    with pytest.raises(ValueError, match="'series'"):
        p.for_system("series")


def test_si_tau_conversion_is_the_eq6_scaling_and_inverts():
    """tau = omega_n t, theta' = theta_dot / omega_n, X = x / l, X' = x_dot / (l omega_n)."""
    p = Params(M=1.3, m=0.21, l=0.77, g=3.7, mu=0.4, k=2.5, c=0.03)
    nd = p.nondimensional()
    wn = math.sqrt(3.7 / 0.77)
    si = (0.4, 2.0, 0.05, -0.3)  # theta [rad], theta_dot [rad/s], x [m], x_dot [m/s]
    tau = nd.state_to_tau(*si)
    assert tau == pytest.approx((0.4, 2.0 / wn, 0.05 / 0.77, -0.3 / (0.77 * wn)), rel=1e-15)
    assert nd.state_to_si(*tau) == pytest.approx(si, rel=1e-15)
    assert nd.time_to_tau(2.0) == pytest.approx(2.0 * wn, rel=1e-15)
    assert nd.time_to_si(nd.time_to_tau(2.0)) == pytest.approx(2.0, rel=1e-15)
    assert nd.speed_m_per_s == pytest.approx(0.77 * wn, rel=1e-15)
    t = np.linspace(0, 1, 5)  # arrays too
    np.testing.assert_allclose(nd.time_to_si(nd.time_to_tau(t)), t, rtol=1e-15)
