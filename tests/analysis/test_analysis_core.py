"""Sections, period detection, Benettin exponents, and the numba kernel against closed forms
and the exact (event-located scipy) reference."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from pd_mujoco.analysis import classify_orbit, detect_period
from pd_mujoco.analysis.bifurcation import make_case
from pd_mujoco.analysis.lyapunov import benettin
from pd_mujoco.engines import kernel as K
from pd_mujoco.engines import kernel_runs as KR
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.engines.sweeps import kernel_params


@pytest.mark.slow
def test_kernel_sections_are_the_run_at_whole_periods():
    """The kernel's stroboscopic section (run_batch) is its recorded run (simulate_history)
    sampled at tau = (n_transient + j) T, the same steps, to the last bit."""
    par = _row(h=0.8, omega=1.3)
    y0 = np.array([-math.pi / 3, 0.0, 0.0, 0.0])
    sections, _, _ = KR.run_batch(y0[None], par[None], 64, 3, 5)
    _, y, _, _ = KR.simulate_history(y0, par, 64, 8)
    np.testing.assert_array_equal(sections[0], y[3 * 64 :: 64])


def test_benettin_step_pulls_the_twin_back_to_d0_along_the_separation():
    from pd_mujoco.engines import benettin as B

    ref = np.array([0.3, -0.2, 5.0, 0.1])
    twin = ref + np.array([3e-6, -4e-6, 7.0, 12e-6])  # 13e-6 away over (theta, theta', X')
    log_ratio = B.renormalise(ref, twin, 1e-8, B.SECTION_AXES)
    assert log_ratio == pytest.approx(math.log(13e-6 / 1e-8), rel=1e-12)
    np.testing.assert_allclose(
        twin - ref, np.array([3, -4, 0, 12]) / 13 * 1e-8, rtol=1e-6, atol=1e-22
    )  # (cancellation)
    assert twin[2] == ref[2]  # X, which drifts, is the reference's
    fresh = np.empty(4)
    B.start_twin(ref, fresh, 1e-8, B.START_AXES)
    assert B.separation(ref, fresh, B.SECTION_AXES) == pytest.approx(1e-8, rel=1e-12)
    assert fresh[3] == ref[3] and fresh[2] == ref[2]


def test_illinois_finds_a_closed_form_root():
    from numba import njit

    from pd_mujoco.engines.regula_falsi import illinois

    @njit
    def g(ctx, a):  # cos(k a): > 0 below the root pi / (2 k), < 0 above it
        return math.cos(ctx[0] * a)

    @njit
    def root(k, gtol, bisect):
        return illinois(g, (k,), 1.0 / k, math.cos(1.0), 2.0 / k, math.cos(2.0), 100, 1e-13, gtol, bisect)

    for bisect in (False, True):
        lo, hi, a, hit = root(1.5, 0.0, bisect)  # gtol 0: it narrows the bracket to xtol
        assert not hit and lo <= math.pi / 3 <= hi and hi - lo < 1e-13
        lo, hi, a, hit = root(1.5, 1e-6, bisect)  # it stops on |g| < gtol, at a
        assert hit and abs(math.cos(1.5 * a)) < 1e-6 and lo <= a <= hi


def test_period_two_signal_is_period_two_and_noise_is_not_periodic():
    pts = np.array([[1.0, 0.2], [-0.5, 0.1]] * 20) + 1e-7 * np.random.default_rng(0).standard_normal((40, 2))
    assert detect_period(pts, tol=1e-5) == 2
    c = classify_orbit(pts, 0.0, tol=1e-5)
    assert c == {"class": "periodic", "period": 2, "drifting": False}
    noise = np.random.default_rng(1).standard_normal((40, 2))
    assert detect_period(noise, tol=1e-5) is None
    assert classify_orbit(noise, 0.01, lyapunov=0.3)["class"] == "chaotic"
    assert classify_orbit(noise, 0.01, lyapunov=0.3)["drifting"]


def test_logistic_map_has_exponent_ln2():
    lam = benettin(lambda x: 4.0 * x * (1.0 - x), [0.3141], n_transient=100, n_steps=20000, d0=1e-10)
    assert lam == pytest.approx(math.log(2.0), abs=0.03)


def test_damped_oscillator_exponent_is_its_decay_rate():
    wn, zeta, dt = 2.0, 0.1, 0.5
    flow = expm(np.array([[0.0, 1.0], [-(wn**2), -2 * zeta * wn]]) * dt)
    lam = benettin(lambda x: x @ flow.T, [1.0, 0.0], dt=dt, n_steps=4000)
    assert lam == pytest.approx(-zeta * wn, rel=0.01)


def _row(**kw):
    return kernel_params(make_case(kw))


def test_kernel_frictionless_conserves_horizontal_momentum():
    par = _row(mu=0.0, h=1.0, omega=1.7)
    _, y, _, _ = KR.simulate_history([-math.pi / 3, 0, 0, 0], par, 256, 5)
    lam1 = par[K.PAR_LAMBDA] + 1
    momentum = lam1 * y[:, 3] - np.cos(y[:, 0]) * y[:, 1]  # (M+m) x' - m l cos(theta) theta' / (m l omega_n)
    assert np.ptp(momentum) < 1e-6
    assert np.ptp(y[:, 3]) > 0.05  # the base does move


def _assert_kernel_follows_reference(fixed: dict, n_per: int, samples_per_period: int = 16):
    """Kernel (256 steps per period) against the exact event-located reference, from rest at
    -pi/3, compared at kernel grid points. Returns the kernel's stick flags."""
    case = make_case(fixed)
    params, exc = case.params, case.excitation
    tau, y, stick, _ = KR.simulate_history([-math.pi / 3, 0, 0, 0], kernel_params(case), 256, n_per)
    duration = n_per * exc.period(params)
    ref = simulate_reference(
        RunSetup(params, duration=duration),
        inputs=lambda t: exc.inputs(t, params),
        sample_dt=duration / (n_per * samples_per_period),
    )
    wn, l = params.omega_n, params.l
    ours = np.column_stack([np.interp(ref.t * wn, tau, y[:, i]) for i in range(4)])
    np.testing.assert_allclose(ours[:, 0], ref.theta, atol=1e-5)
    np.testing.assert_allclose(ours[:, 2], ref.x / l, atol=1e-5)
    np.testing.assert_allclose(ours[:, 3], ref.x_dot / (l * wn), atol=1e-3)
    return stick


def test_kernel_matches_exact_reference_across_stick_slip():
    stick = _assert_kernel_follows_reference({"mu": 0.1, "h": 0.5}, 4)  # at mu = 0.01 it hardly sticks
    assert stick.any() and (~stick).any()


def test_kernel_catches_a_slip_that_reverses_within_the_step_it_starts():
    """At omega = 0.5224 (paper's parameters, h = 1) a breakaway from rest reverses inside the
    same RK4 step; a kernel that misses it leaves friction pushing the base along (X' grew by
    0.12 per period). The kernel must follow the exact reference through it."""
    _assert_kernel_follows_reference({"omega": 0.5223618090452261}, 6)


@pytest.mark.parametrize(
    "case, sticks",
    [
        (dict(h=0.5, omega=1.7, mu=0.1), True),  # sticks ~70 % of each period
        (dict(h=1.0, omega=0.9), False),  # never sticks; the slip reverses twice a period
    ],
)
def test_kernel_exponent_across_stick_slip_equals_floquet_multiplier(case, sticks):
    """At a stable period-one orbit with stick-slip switches or slip reversals, the Benettin
    exponent of the kernel equals log|largest eigenvalue| / T of the period map's Jacobian
    (finite differences). An event located to less than its precision shows up here as
    noise that Benettin reads as a positive exponent."""
    par = _row(**case)
    T = 2 * math.pi / case["omega"]
    sec, _, lyap = KR.run_batch(np.array([[-math.pi / 3, 0, 0, 0]]), par[None], 256, 60, 300, lyap_d0=1e-8)
    fixed = sec[0, -1].copy()
    _, y, stick, _ = KR.simulate_history(fixed, par, 256, 1)
    assert stick.any() == sticks and (~stick).any()
    assert (y[:, 3] > 0).any() and (y[:, 3] < 0).any()
    eps = 1e-6
    jac = np.empty((3, 3))
    idx = [0, 1, 3]
    for j, a in enumerate(idx):
        pts = []
        for sgn in (1, -1):
            y0 = fixed.copy()
            y0[a] += sgn * eps
            s, _, _ = KR.run_batch(y0[None], par[None], 256, 0, 1)
            pts.append(s[0, -1, idx])
        jac[:, j] = (pts[0] - pts[1]) / (2 * eps)
    floquet = math.log(max(abs(np.linalg.eigvals(jac)))) / T
    assert floquet < 0
    assert lyap[0] == pytest.approx(floquet, rel=0.05)


@pytest.mark.parametrize("normal_force", ["newtonian", "paper"])
def test_period_one_orbit_has_the_excitations_mirror_symmetry(normal_force):
    """SPEC: theta_T(tau + T/2) = -theta_T(tau), and the equations are symmetric under
    theta -> -theta, x -> -x, so a symmetric period-one orbit satisfies theta(tau + T/2) =
    -theta(tau), X'(tau + T/2) = -X'(tau), and its mean progression per period is zero."""
    case = make_case({"h": 1.0, "omega": 1.7}, normal_force=normal_force)
    par = kernel_params(case)
    spp = 256
    _, settle, _, _ = KR.simulate_history([-math.pi / 3, 0, 0, 0], par, spp, 100)
    tau, y, _, _ = KR.simulate_history(settle[-1], par, spp, 2)
    half = spp // 2
    np.testing.assert_allclose(y[half : half + spp, 0], -y[:spp, 0], atol=1e-6)
    np.testing.assert_allclose(y[half : half + spp, 3], -y[:spp, 3], atol=1e-6)
    progression = (y[2 * spp, 2] - y[0, 2]) / 2
    assert abs(progression) < 1e-6 and np.ptp(y[:, 2]) > 0.01  # it oscillates, in place
