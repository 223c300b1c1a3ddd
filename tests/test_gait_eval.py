"""The fast gait evaluator against the exact reference ODE, and against closed forms."""

import math

import numpy as np
import pytest

from pd_mujoco.control import TrackingLaw
from pd_mujoco.gait import EQ8_FIELDS, Gait, design_params
from pd_mujoco.gait_eval import evaluate
from pd_mujoco.metrics import motor_torque_and_speed
from pd_mujoco.model import State
from pd_mujoco.params import Params
from pd_mujoco.reference import simulate_reference

P = Params.paper()
#: A sub-box of the eq8 bounds where most random gaits are feasible and stay on the floor.
_EQ8_BOX = {"theta0": (0.5, 1.2), "theta_max": (0.5, 1.3), "P1": (3.0, 8.0), "P2": (0.3, 2.5), "P3": (0.5, 3.0),
            "T1": (0.1, 0.3), "T2": (0.01, 0.15), "T3": (0.05, 0.2), "T5": (0.1, 0.6), "T7": (0.1, 0.6)}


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
            g = Gait("spline", design, {"period": float(rng.uniform(1.0, 3.0)),
                                        "knots": (scale * rng.uniform(-1, 1, k)).tolist()})
        r = evaluate(g, P)
        if r.converged and r.min_normal_force_N > 1.0 and r.max_abs_theta_rad < 1.45 and r.distance_per_cycle_m != 0:
            found.append((g, r))
    return found


def _reference_peak(tr, torque, gait):
    """The reference's peak |motor torque|: over its samples and, where the tracking law's
    torque jumps (at a stick-slip switch, x'' jumps), at both sides of every located event."""
    peak = float(np.max(np.abs(torque)))
    if gait.design == "series":  # the joint's torque is continuous
        return peak
    law = TrackingLaw(design_params(P, gait.design), gait)
    for t, kind, mode, s, th, w, x, xd, *_ in tr.info["events"]:
        after = tr.stick[min(np.searchsorted(tr.t, t, side="right"), len(tr) - 1)]
        for stick, v in ((mode == "stick", xd), (bool(after), 0.0)):
            peak = max(peak, abs(law(State(t, th, w, x, v, stick))))
    return peak


@pytest.mark.parametrize("design", ["pdc", "viscoelastic", "series"])
@pytest.mark.parametrize("family", ["eq8", "spline"])
def test_evaluator_matches_the_reference(design, family):
    """One steady cycle: distance and peak motor torque within 0.1 % of simulate_reference
    (the tracking law in closed loop for pdc/viscoelastic, the motor-angle schedule for
    series), run from the evaluator's steady start state."""
    for gait, r in _random_gaits(design, family, 2, seed=len(design) * 10 + len(family)):
        th0, w0, v0 = r.start_state
        run = dict(theta0=th0, theta_dot0=w0, x_dot0=v0, sample_dt=gait.period / 8000)
        if design == "series":
            def inputs(t):
                a, w, _ = gait.reference(float(t))
                return 0.0, a, w
            tr = simulate_reference(P, gait.period, inputs=inputs, **run)
        else:
            tr = simulate_reference(P, gait.period, system="pdc" if design == "pdc" else "viscoelastic",
                                    torque_law=TrackingLaw(design_params(P, design), gait), **run)
        torque, speed = motor_torque_and_speed(tr, gait)
        distance = tr.x[-1] - tr.x[0]
        assert tr.t[-1] == pytest.approx(gait.period, rel=1e-12)
        assert distance == pytest.approx(r.distance_per_cycle_m, rel=1e-3, abs=1e-6)
        assert _reference_peak(tr, torque, gait) == pytest.approx(r.peak_torque_Nm, rel=1e-3)
        assert np.trapezoid(np.abs(torque * speed), tr.t) == pytest.approx(r.energy_per_cycle_J, rel=5e-3)
        assert np.min(tr.normal_force) >= r.min_normal_force_N - 1e-3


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
