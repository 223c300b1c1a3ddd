"""The fast gait evaluator against the exact reference ODE, and against closed forms."""

import json
import math

import numpy as np
import pytest

from pd_mujoco.analysis.metrics import motor_torque_and_speed
from pd_mujoco.control import TrackingLaw
from pd_mujoco.design import cycles, gait_eval, series_cycles
from pd_mujoco.design.gait_eval import evaluate, mechanics
from pd_mujoco.engines import kernel as K
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.params import Params
from pd_mujoco.targets.curves import time_scaled
from pd_mujoco.targets.gait import EQ8_FIELDS, Gait, design_params
from pd_mujoco.trajectory import State

P = Params.paper()
#: A sub-box of the eq8 bounds where most random gaits are feasible and stay on the floor.
_EQ8_BOX = {
    "theta0": (0.5, 1.2),
    "theta_max": (0.5, 1.3),
    "P1": (3.0, 8.0),
    "P2": (0.3, 2.5),
    "P3": (0.5, 3.0),
    "T1": (0.1, 0.3),
    "T2": (0.01, 0.15),
    "T3": (0.05, 0.2),
    "T5": (0.1, 0.6),
    "T7": (0.1, 0.6),
}


def _random_gaits(design, family, count, seed):
    """`count` random gaits of one design and family that stay on the floor with |theta| < 1.45."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        if family == "eq8":
            x = {n: rng.uniform(*_EQ8_BOX[n]) for n in EQ8_FIELDS}
            try:
                g = Gait("eq8", design, x)
            except ValueError:
                continue
        else:
            k = int(rng.integers(5, 10))
            scale = 2.0 if design == "series" else 1.2
            g = Gait(
                "spline",
                design,
                {"period": float(rng.uniform(1.0, 3.0)), "knots": (scale * rng.uniform(-1, 1, k)).tolist()},
            )
        r = evaluate(g, P)
        if r.converged and r.min_normal_force_N > 1.0 and r.max_abs_theta_rad < 1.45 and r.distance_per_cycle_m != 0:
            found.append((g, r))
    return found


def _reference_peaks(tr, torque, gait, params=P, cycles=1):
    """The reference's peak |motor torque| in each of `cycles` cycles: over its samples and,
    where the tracking law's torque jumps (at a stick-slip switch, x'' jumps), at both sides
    of every located event."""
    T = gait.period
    peaks = [
        float(np.max(np.abs(torque[(tr.t >= c * T - 1e-9) & (tr.t <= (c + 1) * T + 1e-9)]))) for c in range(cycles)
    ]
    if gait.design == "series":  # the joint's torque is continuous
        return peaks
    law = TrackingLaw(RunSetup(design_params(params, gait.design)), gait)
    for t, kind, mode, s, th, w, x, xd, *_ in tr.info["events"]:
        after = tr.stick[min(np.searchsorted(tr.t, t, side="right"), len(tr) - 1)]
        c = min(int(t / T), cycles - 1)
        for stick, v in ((mode == "stick", xd), (bool(after), 0.0)):
            peaks[c] = max(peaks[c], abs(law(State(t, th, w, x, v, stick))))
    return peaks


def _reference_run(gait, duration, start, params=P, samples_per_cycle=8000):
    """simulate_reference of `gait` (the tracking law, or the motor-angle schedule for series)
    from start = (theta, theta', x') for `duration` [s]."""
    th0, w0, v0 = start
    sample_dt = gait.period / samples_per_cycle
    setup = RunSetup(
        params, duration=duration, system="pdc" if gait.design == "pdc" else "viscoelastic", start=(th0, w0, 0.0, v0)
    )
    if gait.design == "series":

        def inputs(t):
            a, w, _ = gait.reference(float(t))
            return 0.0, a, w

        return simulate_reference(setup, inputs=inputs, sample_dt=sample_dt)
    return simulate_reference(
        setup, torque_law=TrackingLaw(RunSetup(design_params(params, gait.design)), gait), sample_dt=sample_dt
    )


@pytest.mark.slow
@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
@pytest.mark.parametrize("family", ["eq8", "spline"])
def test_evaluator_matches_the_reference(design, family):
    """One steady cycle: distance and peak motor torque within 0.1 % of simulate_reference
    (the tracking law in closed loop for pdc/viscoelastic, the motor-angle schedule for
    series), run from the evaluator's steady start state."""
    for gait, r in _random_gaits(design, family, 2, seed=len(design) * 10 + len(family)):
        tr = _reference_run(gait, gait.period, r.start_state)
        torque, speed = motor_torque_and_speed(tr, gait)
        distance = tr.x[-1] - tr.x[0]
        assert tr.t[-1] == pytest.approx(gait.period, rel=1e-12)
        assert distance == pytest.approx(r.distance_per_cycle_m, rel=1e-3, abs=1e-6)
        assert _reference_peaks(tr, torque, gait)[0] == pytest.approx(r.peak_torque_Nm, rel=1e-3)
        assert np.trapezoid(np.abs(torque * speed), tr.t) == pytest.approx(r.energy_per_cycle_J, rel=5e-3)
        assert np.min(tr.normal_force) >= r.min_normal_force_N - 1e-3
        # the settled start state is the settled cycle's: the reference comes back to it
        assert (tr.theta[-1], tr.theta_dot[-1], tr.x_dot[-1]) == pytest.approx(r.start_state, rel=1e-3, abs=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("design, family, seed, cycles", [("viscoelastic", "eq8", 2, 3), ("series", "eq8", 0, 3)])
def test_from_rest_figures_match_the_reference_run_from_rest(design, family, seed, cycles):
    """A gait that needs several cycles to settle, run from rest by the exact reference for
    `cycles` cycles: per-cycle distance and peak torque, and the extremes over those cycles,
    as the evaluator's from-rest figures (the first `cycles` cycles of them)."""
    gait, r = max(_random_gaits(design, family, 6, seed), key=lambda gr: gr[1].cycles_to_99)
    assert r.cycles_to_99 > 1  # a real start-up transient
    r = evaluate(gait, P, from_rest_cycles=cycles)
    th0, w0 = gait.start
    tr = _reference_run(
        gait, cycles * gait.period, (th0, 0.0 if design == "series" else w0, 0.0), samples_per_cycle=4000
    )
    T = gait.period
    x_at = np.interp(np.arange(cycles + 1) * T, tr.t, tr.x)
    assert np.diff(x_at) == pytest.approx(r.cycle_distances_m, rel=1e-3, abs=1e-6)
    assert np.diff(x_at)[0] != pytest.approx(r.distance_per_cycle_m, rel=1e-2)  # it has not settled yet
    torque, _ = motor_torque_and_speed(tr, gait)
    assert _reference_peaks(tr, torque, gait, cycles=cycles) == pytest.approx(r.cycle_peak_torques_Nm, rel=1e-3)
    assert r.from_rest_speed_m_per_s == pytest.approx((x_at[-1] - x_at[0]) / (cycles * T), rel=1e-3)
    assert r.startup_loss_m == pytest.approx(cycles * r.distance_per_cycle_m - (x_at[-1] - x_at[0]), abs=1e-5)
    # the whole-run extremes cover these cycles and the settled one
    assert r.from_rest_peak_torque_Nm >= max(max(r.cycle_peak_torques_Nm), r.peak_torque_Nm)
    assert r.from_rest_min_normal_force_N <= min(np.min(tr.normal_force) + 1e-3, r.min_normal_force_N)
    assert r.from_rest_max_abs_theta_rad >= max(np.max(np.abs(tr.theta)) - 1e-4, r.max_abs_theta_rad)
    json.dumps(r.as_dict(), allow_nan=False)


def test_velocity_multiplier_is_the_cycle_maps_derivative():
    """pdc / viscoelastic: the multiplier against a central difference of the one-cycle map
    v0 -> v_end (`prescribed_cycle`), on a gait that slides through part of the cycle, and
    the rate at which its run from rest settles: (d_{k+1} - d*) / (d_k - d*) -> it for the
    cycle distances d_k."""
    checked = 0
    for gait, r in _random_gaits("viscoelastic", "spline", 6, seed=1):
        if not 0.3 < abs(r.velocity_multiplier) < 0.6:
            continue
        mech = mechanics(P, "viscoelastic")
        v_star, h = r.start_state[2], 1e-5
        out = np.empty(cycles._NR)
        ends = []
        for v0 in (v_star - h, v_star + h):
            cycles.prescribed_cycle(gait.table, mech, gait_eval.DEFAULT_GRID, v0, out)
            ends.append(out[1])
        assert (ends[1] - ends[0]) / (2 * h) == pytest.approx(r.velocity_multiplier, rel=1e-3)
        assert r.dominant_multiplier == abs(r.velocity_multiplier)
        d = np.array(r.cycle_distances_m[: r.cycles]) - r.distance_per_cycle_m  # the cycles actually run
        assert d[-1] / d[-2] == pytest.approx(r.velocity_multiplier, rel=0.02)
        checked += 1
    assert checked >= 1


@pytest.mark.slow
def test_series_multipliers_against_a_finer_difference_and_the_settling_rate():
    """series: the cycle map's Jacobian (forward differences at half the steps) against
    central differences on a 4x finer grid, and the dominant multiplier against the rate at
    which the from-rest cycle distances approach the settled one."""
    gait, r = max(_random_gaits("series", "spline", 3, seed=0), key=lambda gr: gr[1].dominant_multiplier)
    assert 0.2 < r.dominant_multiplier < 0.9
    nd = P.nondimensional()
    tt = time_scaled(gait.table, nd.omega_n)
    p = K.schedule_params(nd, tt)
    n = 4 * r.steps_per_cycle
    times, F = np.empty(n + 200), np.empty((n + 200, 6))
    m = series_cycles.schedule_grid(tt, n, series_cycles.SERIES_MIN_PER_PIECE, times, F)
    y_star = np.array([r.start_state[0], r.start_state[1] / nd.omega_n, 0.0, r.start_state[2] / (P.l * nd.omega_n)])
    J = np.empty((3, 3))
    res = np.empty(cycles._NR)
    for j, k in enumerate((0, 1, 3)):
        ends = []
        for sign in (-1, 1):
            y = y_star.copy()
            y[k] += sign * 1e-5
            mode = np.empty(3)
            K.init_mode(y, 0.0, p, mode)
            series_cycles.series_cycle(y, mode, p, times[: m + 1], F[: m + 1], res, np.zeros(2))
            ends.append(y[[0, 1, 3]])
        J[:, j] = (ends[1] - ends[0]) / 2e-5
    assert r.velocity_multiplier == pytest.approx(J[2, 2], abs=2e-3)
    assert r.dominant_multiplier == pytest.approx(np.max(np.abs(np.linalg.eigvals(J))), abs=2e-3)
    d = np.array(r.cycle_distances_m) - r.distance_per_cycle_m
    assert abs(d[-1] / d[-2]) == pytest.approx(r.dominant_multiplier, rel=0.05)


def test_friction_scale_flows_into_both_evaluators():
    """params.replace(mu=...) is the floor the evaluator sees: mu x 0.8 checked against the
    exact reference at that mu, for an eq8 viscoelastic and a series gait."""
    p = P.replace(mu=0.8 * P.mu)
    for design in ("viscoelastic", "series"):
        gait = Gait.default(design)
        r, nominal = evaluate(gait, p), evaluate(gait, P)
        assert r.distance_per_cycle_m != pytest.approx(nominal.distance_per_cycle_m, rel=1e-3)
        tr = _reference_run(gait, gait.period, r.start_state, params=p, samples_per_cycle=2000)
        assert tr.x[-1] - tr.x[0] == pytest.approx(r.distance_per_cycle_m, rel=1e-3)


def test_frictionless_base_conserves_momentum():
    """mu = 0: (M + m) x' - m l cos(theta) theta' is conserved, so from rest one cycle moves the
    base by -m l cos(theta0) theta'(0) T / (M + m) (zero for an eq8 gait, which starts at rest)."""
    p = P.replace(mu=0.0)
    eq8 = evaluate(Gait.default("pdc"), p)
    assert eq8.converged and abs(eq8.distance_per_cycle_m) < 1e-12
    spline = Gait("spline", "pdc", {"period": 2.0, "knots": [-0.8, 0.2, 1.0, 0.4, -0.3, -1.1]})
    r = evaluate(spline, p, max_cycles=1)
    th0, w0 = spline.start
    expected = -p.m * p.l * math.cos(th0) * w0 * spline.period / (p.M + p.m)
    assert r.distance_per_cycle_m == pytest.approx(expected, rel=1e-9)
    assert r.switches == 0


def test_eq8_gait_that_ends_at_rest_is_one_cycle():
    r = evaluate(Gait.default("viscoelastic"), P)
    assert r.converged and r.cycles == 1 and r.start_state[2] == 0.0
    assert r.cost_of_transport == pytest.approx(r.energy_per_cycle_J / ((P.M + P.m) * P.g * r.distance_per_cycle_m))


def test_same_theta_same_distance_pdc_and_viscoelastic():
    """SPEC: with the newtonian normal force the base's motion depends on theta(t) alone."""
    g = Gait.default("pdc")
    a = evaluate(g, P)
    b = evaluate(Gait("eq8", "viscoelastic", g.parameters), P)
    assert a.distance_per_cycle_m == b.distance_per_cycle_m
    assert a.peak_torque_Nm != b.peak_torque_Nm
