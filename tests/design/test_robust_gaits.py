"""Gaits that hold on a real floor: the settled cycle as the cycle map's fixed point, the
observed contraction, the motor's figures against the exact reference, continuous verdicts,
the robustness set, start-ups."""

import json
import math

import numpy as np
import pytest

from pd_mujoco.analysis.metrics import motor_torque_and_speed
from pd_mujoco.control import TrackingLaw
from pd_mujoco.design import cycles
from pd_mujoco.design.gait_eval import DEFAULT_GRID, OBSERVED_FLOOR, evaluate, mechanics, observed_contraction
from pd_mujoco.design.problem import GaitProblem, member_params
from pd_mujoco.design.startup import StartUp, run_sequence
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.motor import Motor
from pd_mujoco.params import Params
from pd_mujoco.targets.gait import Gait, design_params
from pd_mujoco.targets.started_gait import StartedGait
from pd_mujoco.trajectory import State

P = Params.paper()

#: A fast-family gait (the old study's viscoelastic optimum at 0.45 N m, rounded): its base
#: still slides at the cycle's end, so the cycle map's fixed point is a moving start.
FAST = {
    "theta0": 0.521,
    "theta_max": 0.971,
    "P1": 10.42,
    "P2": 7.99,
    "P3": 4.07,
    "T1": 0.142,
    "T2": 0.008,
    "T3": 0.024,
    "T5": 0.035,
    "T7": 0.033,
}


def _gait(design="viscoelastic", **changes):
    return Gait("eq8", design, {**FAST, **changes})


@pytest.mark.parametrize("design", ["pdc", "viscoelastic"])
def test_settled_start_is_the_cycle_maps_fixed_point_and_the_run_from_rest_reaches_it(design):
    """P(v*) = v* to round-off, v* > 0 (a moving fixed point); and the plain iteration from
    rest, run by hand on the one-cycle map, approaches the same v*."""
    g = _gait(design)
    r = evaluate(g, P)
    v_star = r.start_state[2]
    assert r.converged and v_star > 0.01
    mech = mechanics(P, design)
    out = np.empty(cycles._NR)
    cycles.prescribed_cycle(g.table, mech, DEFAULT_GRID, v_star, out)
    assert abs(out[cycles._R_VEND] - v_star) <= 1e-8 * v_star
    v = 0.0
    for _ in range(300):
        cycles.prescribed_cycle(g.table, mech, DEFAULT_GRID, v, out)
        v = out[cycles._R_VEND]
    assert v == pytest.approx(v_star, rel=1e-8)  # the map is computed to ~1e-9 of v*


def test_observed_contraction_bounds_the_approach_from_rest_and_is_attained():
    """e_j <= c^j e_0 (above the floor) for the approach run by hand, with equality at one j."""
    g = _gait()
    r = evaluate(g, P)
    mech = mechanics(P, "viscoelastic")
    out = np.empty(cycles._NR)
    v, starts = 0.0, [0.0]
    for _ in range(r.cycles):
        cycles.prescribed_cycle(g.table, mech, DEFAULT_GRID, v, out)
        v = out[cycles._R_VEND]
        starts.append(v)
    e = np.abs(np.array(starts) - r.start_state[2])
    c = r.observed_contraction
    assert 0.5 < c < 1.0  # the fast family's slow approach
    j = np.arange(e.size)
    assert np.all(e[1:] - OBSERVED_FLOOR * e[0] <= c ** j[1:] * e[0] * (1 + 1e-9))
    assert np.max((np.maximum(e[1:] - OBSERVED_FLOOR * e[0], 0) / e[0]) ** (1 / j[1:])) == pytest.approx(c, rel=1e-9)
    assert r.stability == max(c, r.dominant_multiplier)


def test_observed_contraction_of_a_geometric_approach_is_its_ratio_and_continuous():
    e = 0.7 ** np.arange(40)
    assert observed_contraction(e) == pytest.approx(0.7, rel=2 * OBSERVED_FLOOR)  # the floor shaves it
    assert observed_contraction(np.zeros(5)) == 0.0
    # a term near the floor fades out continuously
    a = observed_contraction(np.array([1.0, 0.5, OBSERVED_FLOOR * (1 + 1e-9)]))
    b = observed_contraction(np.array([1.0, 0.5, OBSERVED_FLOOR * (1 - 1e-9)]))
    assert a == pytest.approx(b, abs=1e-6)


def _reference_run_from_rest(gait, cycles_, samples=6000):
    p = design_params(P, gait.design)
    law = TrackingLaw(RunSetup(p), gait)
    return simulate_reference(
        RunSetup(
            p,
            duration=cycles_ * gait.period,
            system="pdc" if gait.design == "pdc" else "viscoelastic",
            start=(gait.start[0], gait.start[1], 0.0, 0.0),
        ),
        torque_law=law,
        sample_dt=gait.period / samples,
    )


def test_motor_figures_against_the_exact_reference():
    """The stall torque the torque-speed line needs, max |u| / (1 - |theta'| / w0), and the
    peak |du/dt| on the smooth stretches, from the exact reference run from rest: the
    evaluator's from-rest figures."""
    g = Gait.default("pdc")
    motor = Motor(15.0, 0.002, 0.0)  # no rotor: the reference's u is the motor's torque
    r = evaluate(g, P, motor=motor)
    tr = _reference_run_from_rest(g, r.cycles + 1)
    u, w = motor_torque_and_speed(tr, g)
    assert np.max(np.abs(u) / (1 - np.abs(w) / 15.0)) == pytest.approx(r.from_rest_stall_torque_Nm, rel=2e-3)
    assert r.from_rest_stall_torque_Nm > 1.05 * r.from_rest_peak_torque_Nm  # the line costs torque here
    rate = np.abs(np.diff(u) / np.diff(tr.t))
    # a jump of u (an acceleration step, a stick-slip switch) is one isolated spike of the
    # difference quotient: the 3-sample minimum drops it and keeps the smooth stretches' rate
    smooth = np.minimum(np.minimum(rate[:-2], rate[1:-1]), rate[2:])
    assert np.max(smooth) == pytest.approx(r.from_rest_peak_torque_rate_Nm_per_s, rel=0.05)
    assert evaluate(g, P).from_rest_stall_torque_Nm == pytest.approx(r.from_rest_peak_torque_Nm, rel=1e-12)
    # a rotor of J_r adds J_r theta'' to the motor's torque (theta'' the tracked curve's)
    J = 2e-3
    rotor = evaluate(g, P, motor=Motor(float("inf"), 0.0, J))
    accel = np.asarray(g.acceleration(np.mod(tr.t, g.period)))
    assert np.max(np.abs(u + J * accel)) == pytest.approx(rotor.from_rest_peak_torque_Nm, rel=2e-3)


def test_the_law_holds_the_motors_line_and_slew_limit():
    motor = Motor(15.0, 0.004, 0.0)
    law = TrackingLaw(RunSetup(P, torque_limit_Nm=0.3, motor=motor), _gait())
    u0 = law(State(0.0, -0.5, 12.0, 0.0, 0.0, True))
    assert abs(u0) <= 0.3 * (1 - 12.0 / 15.0) + 1e-15
    u1 = law(State(1e-4, -0.5, 0.0, 0.0, 0.0, True))
    assert abs(u1 - u0) <= 0.3 / 0.004 * 1e-4 + 1e-12
    assert motor.available_torque(0.3, 30.0) == 0.0 and Motor.unlimited().slew_limit(0.3) == math.inf
    with pytest.raises(ValueError, match="no_load_speed"):
        Motor(0.0)


def test_robustness_set_decides_feasibility():
    """A gait feasible at the nominal body but not with a 20 % heavier base is infeasible."""
    g = Gait.default("pdc")
    heavy = member_params(P, ("M", 1.2))
    assert heavy.M == pytest.approx(1.2 * P.M) and heavy.mu == P.mu
    peak_nominal = evaluate(g, P).from_rest_peak_torque_Nm
    peak_heavy = evaluate(g, heavy).from_rest_peak_torque_Nm
    assert peak_heavy > peak_nominal
    bound = 0.5 * (peak_nominal + peak_heavy)
    free = Motor.unlimited()
    alone = GaitProblem(P, design="pdc", torque_limit_Nm=bound, motor=free, robust_set=())
    robust = GaitProblem(P, design="pdc", torque_limit_Nm=bound, motor=free, robust_set=(("M", 1.2),))
    z = alone.encode(g.vector())
    assert alone.assess(z).feasible and not robust.assess(z).feasible
    assert robust.assess(z).constraints.torque == pytest.approx(peak_heavy / bound - 1)


def test_verdicts_and_speeds_are_continuous_under_a_1e9_nudge():
    rng = np.random.default_rng(3)
    for design in ("pdc", "viscoelastic", "series"):
        g = _gait(design) if design != "series" else Gait.default("series")
        p = GaitProblem(P, design=design, torque_limit_Nm=0.6, motor=Motor())
        x = g.vector()
        a0 = p.assess(p.encode(x))
        for _ in range(5 if design == "series" else 15):
            a = p.assess(p.encode(x * (1 + 1e-9 * rng.uniform(-1, 1, x.size))))
            assert a.verdict == a0.verdict and a.speed == pytest.approx(a0.speed, rel=1e-6)
            assert np.allclose(a.constraints, a0.constraints, rtol=0, atol=1e-5)


def test_a_started_gait_joins_its_cycles_continuously_and_runs_in_mujoco():
    from pd_mujoco.control import run_cycles

    g = _gait()
    kick = Gait("eq8", "viscoelastic", {**FAST, "P3": 3.5, "T5": 0.05})
    target = StartedGait(g, (kick,))
    edges = target.cycle_edges(3)
    assert edges == pytest.approx([0.0, kick.period, kick.period + g.period, kick.period + 2 * g.period])
    for t in edges[1:3]:
        before, after = target.reference(float(t) - 1e-9), target.reference(float(t))
        assert before[0] == pytest.approx(after[0], abs=1e-6) and before[1] == pytest.approx(after[1], abs=1e-5)
    assert target.to_dict()["startup"] == [kick.parameters]
    with pytest.raises(ValueError, match="starts at"):
        StartedGait(g, (Gait("eq8", "viscoelastic", {**FAST, "theta0": 0.6}),))
    tr = run_cycles(RunSetup(P, cycles=2, system="viscoelastic"), target)
    assert tr.t[-1] == pytest.approx(target.duration(2), abs=1e-3)
    fig = run_sequence(StartUp((kick,)).tables(g, 2), "viscoelastic", P)
    x = np.interp(target.cycle_edges(2), tr.t, tr.x)
    assert np.diff(x) == pytest.approx(fig.distance_m, rel=0.02, abs=2e-4)


@pytest.mark.parametrize("design", ["viscoelastic", "series"])
def test_run_sequence_ends_each_cycle_at_the_velocity_the_next_one_starts_from(design):
    """A gait repeated from rest: each cycle's end velocity (SI, the series kernel's scaled
    back) converges on the settled start velocity the fixed-point search found."""
    g = _gait() if design == "viscoelastic" else Gait.default("series")
    r = evaluate(g, P)
    fig = run_sequence([g.table] * (r.cycles_to_99 + 40), design, P)
    assert fig.end_velocity_m_per_s[-1] == pytest.approx(r.start_state[2], rel=1e-4, abs=1e-7)


@pytest.mark.slow
def test_a_designed_start_up_brings_a_fast_gait_within_1_percent_by_cycle_5():
    """The library's PDC gait at 0.45 N m needs 17 cycles from rest alone; the designed
    start-up (cycle by cycle, aimed at the settled start velocity) keeps the motor's rules
    and brings it within 1 % of its settled distance per cycle by cycle 5."""
    from pd_mujoco.design.library import library
    from pd_mujoco.design.startup import TARGET_CYCLES, design_startup, startup_figures

    key = ("pdc", "settled", 0.45)
    (e,) = [x for x in library() if (x.gait.design, x.objective, x.torque_limit_Nm) == key]
    motor = Motor.from_dict(json.loads(e.path.read_text())["claimed"]["motor"])
    r = evaluate(e.gait, P, motor=motor)
    assert r.cycles_to_99 > TARGET_CYCLES
    su = design_startup(e.gait, r, P, 0.45, motor)
    fig = startup_figures(e.gait, r, P, 0.45, motor, su)
    assert fig["feasible"] and 1 <= len(su.cycles) < TARGET_CYCLES
    assert fig["with"]["cycles_to_99"] <= TARGET_CYCLES < fig["without"]["cycles_to_99"]
