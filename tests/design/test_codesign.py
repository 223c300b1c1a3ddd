"""Co-design (pd_mujoco.design.codesign) and the joint map's plan (pd_mujoco.design.joint_map):
the joint variables' closed-form map, the k = c = 0 corner is the PDC, the resonance rule's
closed forms, the map's grid, dependencies and seeds, bad input named."""

import math

import numpy as np
import pytest

from pd_mujoco.design.codesign import (
    CELL_FIT_SCALINGS,
    JOINT_SPAN,
    JointProblem,
    fit_start,
    joint_problem,
    resonance_rule,
)
from pd_mujoco.design.joint_map import JointMapSpec
from pd_mujoco.design.library import fit_scaled, library
from pd_mujoco.design.problem import ProblemSpec
from pd_mujoco.params import Params

P = Params.paper()
SPEC = ProblemSpec(P, robust=True)


def _library_gait(design, bound=0.45):
    return next(
        e.gait
        for e in library()
        if e.gait.design == design and e.objective == "robust" and math.isclose(e.torque_limit_Nm, bound)
    )


def test_joint_variables_span_zero_to_the_top_and_round_trip():
    jp = joint_problem(SPEC, "viscoelastic", 0.45)
    assert isinstance(jp, JointProblem) and jp.names[-2:] == ("k", "c")
    assert jp.k_max == pytest.approx(JOINT_SPAN * P.k) and jp.c_max == pytest.approx(JOINT_SPAN * P.c)
    z = np.zeros(jp.dimension)
    assert jp.joint(z) == (0.0, 0.0)
    z[-2:] = 1.0
    assert jp.joint(z) == pytest.approx((jp.k_max, jp.c_max))
    for k, c in ((P.k, P.c), (1e-4, 3.0 * P.c), (5.0, 0.0)):
        z[-2:] = jp.joint_z(k, c)
        assert jp.joint(z) == pytest.approx((k, c), rel=1e-12, abs=1e-15)
    with pytest.raises(ValueError, match="k"):
        jp.joint_z(-1.0, 0.0)


def test_joint_problem_assesses_as_the_plain_problem_at_its_joint():
    gait = _library_gait("viscoelastic")
    jp = joint_problem(SPEC, "viscoelastic", 0.45)
    stiff = P.replace(k=3 * P.k, c=0.5 * P.c)
    z = jp.encode_joint(gait.vector(), stiff.k, stiff.c)
    plain = ProblemSpec(stiff, robust=True).build("viscoelastic", 0.45)
    a, b = jp.assess(z), plain.assess(plain.encode(gait.vector()))
    assert a.speed == pytest.approx(b.speed, rel=1e-12)  # the joint round-trips to a few ulp
    assert np.allclose(tuple(a.constraints), tuple(b.constraints), rtol=1e-9, atol=1e-12)
    assert np.allclose(jp.gait(z).vector(), gait.vector())


def test_parallel_design_at_zero_joint_is_the_pdc():
    """The PDC is the parallel design's k = c = 0 corner: the same gait, the same assessment."""
    gait = _library_gait("pdc")
    visco = ProblemSpec(P.pdc(), robust=True).build("viscoelastic", 0.45)
    pdc = SPEC.build("pdc", 0.45)
    a, b = visco.assess(visco.encode(gait.vector())), pdc.assess(pdc.encode(gait.vector()))
    assert a.feasible and b.feasible
    assert a.speed == pytest.approx(b.speed, rel=1e-12)
    assert np.allclose(tuple(a.constraints), tuple(b.constraints), rtol=1e-9, atol=1e-12)


def test_resonance_rule_closed_forms():
    T = 0.6
    omega = 2 * math.pi / T
    mgl, inertia = P.m * P.g * P.l, P.m * P.l**2
    k_res = mgl + inertia * omega**2
    zeta = 0.3
    c = 2 * zeta * math.sqrt((k_res - mgl) * inertia)
    r = resonance_rule(P, k_res, c, T)
    assert r["omega_spring"] == pytest.approx(omega) and r["k_error"] == pytest.approx(0.0, abs=1e-12)
    assert r["damping_ratio"] == pytest.approx(zeta)
    assert r["omega_spring"] == pytest.approx(P.omega_n * math.sqrt(r["rho"] - 1))  # SPEC's form
    soft = resonance_rule(P, 0.5 * mgl, c, T)
    assert math.isnan(soft["omega_spring"]) and math.isnan(soft["damping_ratio"])
    assert soft["k_error"] == pytest.approx(0.5 * mgl / k_res - 1)


def test_map_grid_is_logarithmic_around_the_paper_joint():
    spec = JointMapSpec(cells=25, span=20.0)
    k, c = spec.k_values, spec.c_values
    assert k[0] == pytest.approx(P.k / 20) and k[-1] == pytest.approx(P.k * 20)
    assert np.allclose(np.diff(np.log(k)), np.log(400) / 24) and np.allclose(np.diff(np.log(c)), np.log(400) / 24)
    assert k[spec.centre] == pytest.approx(P.k) and c[spec.centre] == pytest.approx(P.c)
    assert spec.cell_params(spec.centre, spec.centre).k == pytest.approx(P.k)
    assert JointMapSpec.from_dict(spec.to_dict()) == spec


def test_map_dependencies_lead_to_the_centre_and_seeds_differ():
    spec = JointMapSpec(cells=6)
    c0 = spec.centre
    seeds = set()
    for i in range(spec.cells):
        for j in range(spec.cells):
            deps = spec.dependencies(i, j)
            dist = abs(i - c0) + abs(j - c0)
            assert len(deps) == (i != c0) + (j != c0)
            assert all(abs(a - c0) + abs(b - c0) == dist - 1 for a, b in deps)
            for d in spec.designs:
                seeds.update(spec.seeds(d, i, j))
    assert len(seeds) == 2 * spec.cells**2 * len(spec.designs)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"cells": 1}, "cells"),
        ({"designs": ("pdc",)}, "design"),
        ({"designs": ()}, "designs"),
        ({"span": 1.0}, "span"),
        ({"budget": 3}, "budget"),
        ({"torque_limit_Nm": -0.1}, "torque_limit_Nm"),
        ({"params": P.pdc()}, "params.k"),
    ],
)
def test_map_spec_refuses_bad_input_by_name(kw, match):
    with pytest.raises(ValueError, match=match):
        JointMapSpec(**kw)


def test_a_fitted_start_is_sped_up_until_the_rules_bind_where_its_joint_leaves_slack():
    """At the paper's joint the library's robust 0.45 N m optimum has no slack: fitting leaves
    it as it is. At a stiffer, lighter-damped joint the same gait fits as it is with torque
    to spare, and `fit_start` runs it faster (time x < 1), still feasible on every member."""
    jp = joint_problem(SPEC, "viscoelastic", 0.45)
    x = _library_gait("viscoelastic").vector()
    at_paper = jp.at_joint(P.k, P.c)
    np.testing.assert_array_equal(fit_start(at_paper, x), fit_scaled(at_paper, x, CELL_FIT_SCALINGS)[0])
    stiff = jp.at_joint(0.56, 0.0021)
    z_fit, (time, _), plain = fit_scaled(stiff, x, CELL_FIT_SCALINGS)
    assert plain.feasible and time == 1.0
    z = fit_start(stiff, x)
    sped = stiff.assess(z)
    assert sped.feasible and sped.speed > 1.03 * plain.speed
    assert stiff.gait(z).period < 0.99 * stiff.gait(z_fit).period  # faster in time, same swing
