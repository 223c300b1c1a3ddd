"""analysis.settle: settle, then decide, on systems whose answer is known in closed form
(a forced linear oscillator: a torus when undamped at an incommensurate frequency, a
settling spiral when weakly damped, a blow-up when anti-damped) and on the robot points
of issue 19, labelled there by an independent integrator."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from pd_mujoco.analysis import classify as C
from pd_mujoco.analysis.bifurcation import PAPER_RANGES, make_case
from pd_mujoco.analysis.settle import SettleRules, decide, exponent_interval, settle, spread_ratio
from pd_mujoco.engines.sweeps import Block, block_advance

W = 1.0  # forcing frequency: period 2 pi
T = 2 * math.pi / W
D0 = 1e-8


def oscillator(w0: float, zeta: float):
    """The exact stroboscopic map of x'' + 2 zeta w0 x' + w0^2 x = cos(W t) as a `settle`
    advance over states (x, x'), with a Benettin twin."""
    m = expm(np.array([[0.0, 1.0], [-(w0**2), -2 * zeta * w0]]) * T)
    c = 1 / complex(w0**2 - W**2, 2 * zeta * w0 * W)  # the forced response at phase 0
    yp = np.array([c.real, (1j * W * c).real])

    def advance(index, states, twins, n, lyapunov):
        a = len(index)
        sections = np.empty((a, n + 1, 2))
        y = np.array(states, dtype=float)
        tw = y + D0 / math.sqrt(2) if twins is None else np.array(twins, dtype=float)
        log_sum = np.zeros(a)
        sections[:, 0] = y
        for j in range(n):
            y = yp + (y - yp) @ m.T
            sections[:, j + 1] = y
            if lyapunov:
                tw = yp + (tw - yp) @ m.T
                d = np.maximum(np.linalg.norm(tw - y, axis=1), 1e-300)
                log_sum += np.log(d / D0)
                tw = y + (tw - y) * (D0 / d)[:, None]
        return Block(sections, tw, log_sum, np.full(a, np.inf), np.full(a, np.nan))

    return advance, yp


def test_forced_undamped_oscillator_at_an_incommensurate_frequency_is_a_torus():
    advance, yp = oscillator((1 + math.sqrt(5)) / 2, 0.0)  # rotation number irrational
    r = settle(advance, (yp + [0.5, 0.0])[None], 50, T, SettleRules())[0]
    assert r.cls == "quasi-periodic", r
    assert r.lyapunov_lo <= 0 <= r.lyapunov_hi and abs(r.lyapunov) < 1e-3
    assert r.periods_used < 1000  # decided as soon as min_blocks blocks of exponents are in
    s = advance([0], (yp + [0.5, 0.0])[None], None, 400, False)
    assert spread_ratio(s.sections[0]) > 0.97


def test_weakly_damped_oscillator_is_a_settling_spiral_period_1_never_quasi_periodic():
    zeta, w0 = 0.001, (1 + math.sqrt(5)) / 2
    advance, yp = oscillator(w0, zeta)
    y0 = (yp + [0.5, 0.0])[None]
    # the old fixed-count rule (100 + 100 periods, exponent <= 0.01) calls the spiral quasi-periodic
    s = advance([0], y0, None, 200, True)
    old = C.classify_orbit(s.sections[0, 100:], 0.0, float(s.log_sum[0]) / (200 * T))
    assert old["class"] == "quasi-periodic"
    r = settle(advance, y0, 100, T, SettleRules())[0]
    assert (r.cls, r.period) == ("periodic", 1)
    # its exponent: the contraction -zeta w0, and its interval excludes 0
    assert r.lyapunov == pytest.approx(-zeta * w0, rel=0.05) and r.lyapunov_hi < 0
    # the section closes in (the torus's, below, does not)
    assert spread_ratio(s.sections[0, 100:]) < SettleRules().spread
    # stopped short of settling, it is unsettled: never quasi-periodic or period-k
    short = settle(advance, y0, 100, T, SettleRules(max_periods=400))[0]
    assert short.cls == "unsettled" and short.periods_used == 500


def test_anti_damped_oscillator_diverges_with_nan_numbers():
    advance, yp = oscillator(1.3, -0.05)
    r = settle(advance, (yp + [0.5, 0.0])[None], 0, T, SettleRules())[0]
    assert r.cls == "diverged" and r.period is None
    assert math.isnan(r.lyapunov) and math.isnan(r.lyapunov_lo) and math.isnan(r.lyapunov_hi)
    assert decide(np.array([[0.0, np.nan]] * 9), np.zeros((9, 2)), [], SettleRules(), lyapunov=True, final=False) == (
        "diverged",
        None,
    )


def test_period_k_of_a_spiral_still_settling_waits():
    # a period-1 spiral turning by nearly 2 pi / 2 each period: its 2-step residual is tiny
    # while its 1-step residual is large but shrinking -- not period-2
    n = 101
    j = np.arange(n)
    r = 1e-2 * 0.995**j
    pts = np.stack([r * np.cos(j * math.pi * 1.0001), r * np.sin(j * math.pi * 1.0001)], axis=1)
    assert C.detect_period(pts, 1e-4) == 2
    assert decide(pts, pts, [], SettleRules(), lyapunov=False, final=False) is None
    assert decide(pts, pts, [], SettleRules(), lyapunov=False, final=True) == ("aperiodic", None)
    # a settled period-2 orbit is decided at once
    two = np.stack([np.where(j % 2, 0.1, -0.1), np.zeros(n)], axis=1)
    assert decide(two, two, [], SettleRules(), lyapunov=False, final=False) == ("periodic", 2)


def test_exponent_interval():
    mean, lo, hi = exponent_interval([0.1, 0.12, 0.08, 0.1])
    assert mean == pytest.approx(0.1) and lo < mean < hi
    assert hi - lo == pytest.approx(2 * 3.1824 * 0.016330 / 2, rel=1e-3)  # t(0.975, 3) s / sqrt(4), both sides
    assert all(math.isnan(v) for v in exponent_interval([0.1]))


def _grid(v, axis):
    g = np.linspace(*PAPER_RANGES[axis], 24)
    return float(g[np.argmin(np.abs(g - v))])


#: Issue 19's points (rho, nu, h, omega on the 24 x 24 grid) and their independent labels.
ISSUE_POINTS = [
    (0.5, 0.6, 1.337, 0.920, "chaotic"),
    (0.5, 0.6, 1.761, 1.048, "chaotic"),
    (0.5, 0.6, 0.998, 0.535, "chaotic"),
    (0.5, 0.6, 2.015, 1.304, "chaotic"),
    (0.5, 0.6, 1.252, 1.176, "period-1"),  # quasi-periodic under the old rule
    (1.0, 0.1, 1.252, 2.459, "period-1"),  # quasi-periodic under the old rule
    (1.0, 0.1, 1.252, 1.689, "period-3"),
    (0.5, 0.6, 1.083, 0.535, "period-3"),
    (0.5, 0.6, 1.337, 1.176, "period-2"),
    (1.8, 0.02, 0.574, 1.817, "period-1"),  # period-2 under the old rule
    (0.5, 0.6, 1.507, 1.176, "period-8"),  # period-16 under the old rule
]


def test_issue_points_get_their_independent_labels_at_the_atlas_defaults():
    from pd_mujoco.atlas.compute import _settle_runs
    from pd_mujoco.atlas.spec import AtlasSpec

    cases = [
        make_case({"rho": r, "nu": n, "h": _grid(h, "h"), "omega": _grid(w, "omega")}) for r, n, h, w, _ in ISSUE_POINTS
    ]
    spec = AtlasSpec(axes=[("h", (1.0,))])
    res = _settle_runs(spec, cases, np.repeat(spec.start_states()[:1], len(cases), 0))
    got = [f"period-{r.period}" if r.cls == "periodic" else r.cls for r in res]
    assert got == [p[-1] for p in ISSUE_POINTS]
    for r, p in zip(res[:2], ISSUE_POINTS):  # the strongly chaotic ones: exponents as the independent run's
        assert r.lyapunov_lo > 0
    assert res[0].lyapunov == pytest.approx(0.103, abs=0.015) and res[1].lyapunov == pytest.approx(0.131, abs=0.015)


def test_kernel_blocks_continue_one_run_exactly():
    from pd_mujoco.engines import kernel_runs as KR
    from pd_mujoco.engines.benettin import LYAPUNOV_D0
    from pd_mujoco.engines.sweeps import kernel_params

    case = make_case({"h": 1.2, "omega": 1.1, "rho": 0.5, "nu": 0.6})
    par = kernel_params(case)[None]
    y0 = np.array([[-math.pi / 3, 0, 0, 0]])
    whole, _, lyap = KR.run_batch(y0, par, 256, 0, 40, LYAPUNOV_D0)
    a = KR.run_blocks(y0, par, 256, 20, LYAPUNOV_D0)
    b = KR.run_blocks(a[0][:, -1], par, 256, 20, LYAPUNOV_D0, a[1])
    np.testing.assert_allclose(np.concatenate([a[0][0], b[0][0, 1:]]), whole[0], atol=1e-9)
    span = 40 * 2 * math.pi / 1.1
    assert (a[2][0] + b[2][0]) / span == pytest.approx(lyap[0], abs=1e-6)
    # the advance of the atlas: the same blocks
    s = block_advance([case])(np.array([0]), y0, None, 20, True)
    np.testing.assert_array_equal(s.sections, a[0])
