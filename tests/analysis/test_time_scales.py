"""engines.mujoco.time_scales (issue 34, item 11): the contact time constant and step chosen
from the robot's fastest rate, so that a robot far from the paper's scale (a 1 cm rod) is
held to the crossval's theta bound instead of missing it silently."""

import math

import mujoco
import pytest

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import SCENARIOS, THETA_BOUND_RAD, Scenario, check_settings, run_scenario
from pd_mujoco.engines.mujoco.model import ContactSettings, Robot, build_model
from pd_mujoco.engines.mujoco.time_scales import (
    LAMBDA_REF,
    MAX_FLOOR_GIVE_L,
    MAX_RATE_TIMECONST,
    effective_timeconst,
    fastest_rate,
    floor_give,
    resolving_contact,
)
from pd_mujoco.targets.excitation import Excitation

PAPER = Params.paper()
#: A 1 cm rod at the paper's Eq. 6 groups (rho, nu): omega_n = 31 rad/s, 5.5 x the paper's.
ROD = PAPER.replace(l=0.01).replace(rho=PAPER.nondimensional().rho, nu=PAPER.nondimensional().nu)


def test_the_fastest_rate_is_the_pendulum_the_damper_or_the_excitation():
    nd = PAPER.nondimensional()
    assert fastest_rate(PAPER, "pdc") == pytest.approx(math.sqrt(PAPER.g / PAPER.l))
    assert fastest_rate(PAPER) == pytest.approx(PAPER.omega_n * math.sqrt(1 + nd.rho))
    assert fastest_rate(PAPER.replace(nu=50.0)) == pytest.approx(50.0 * PAPER.omega_n)
    assert fastest_rate(PAPER, excitation_rate=1e3) == 1e3


def test_the_paper_scenarios_keep_the_default_settings():
    for sc in SCENARIOS:
        rate = 0.0 if sc.excitation is None else sc.excitation.omega * sc.params.omega_n
        assert resolving_contact(sc.params, sc.system, rate) == ContactSettings(), sc.name


def test_a_fast_robot_gets_a_shorter_contact_and_step_and_one_beyond_reach_is_refused():
    rate = 1.7 * ROD.omega_n
    c = resolving_contact(ROD, "viscoelastic", rate)
    assert c.solref_timeconst == pytest.approx(MAX_RATE_TIMECONST / rate) and c.timestep == c.solref_timeconst / 2
    assert c.solref_timeconst < ContactSettings().solref_timeconst
    default = ContactSettings()  # the friction's time 1 / b scaled with tc: b tc stays the default's
    assert c.friction_damping * c.solref_timeconst == pytest.approx(default.friction_damping * default.solref_timeconst)
    assert c.impratio == default.impratio  # lambda = 10: the paper's base
    with pytest.raises(ValueError, match=r"^x: the robot's fastest rate is 1e\+05 1/s.*use the exact engine$"):
        resolving_contact(PAPER, excitation_rate=1e5, where="x")
    with pytest.raises(ValueError, match="direct form"):
        resolving_contact(ROD, contact=ContactSettings(solref_timeconst=-1e5, solref_dampratio=-100.0))


@pytest.mark.slow
def test_a_1_cm_rod_now_holds_the_theta_bound():
    """Under the default 1 ms contact it missed it by 2.2 x (issue 34); chosen, it holds."""
    sc = Scenario("rod_1cm", ROD, Excitation(1.0, 1.7))
    model = check_settings(10, (sc,))[sc.name]
    assert model.opt.timestep < ContactSettings().timestep
    result = run_scenario(sc, 10, model=model)
    assert result.summary["max_abs_theta_err_rad"] <= THETA_BOUND_RAD and result.summary["passed"]
    default = run_scenario(sc, 10, contact=ContactSettings()).summary
    assert default["max_abs_theta_err_rad"] > THETA_BOUND_RAD  # what the choice prevents


def test_a_light_base_gets_a_larger_impratio():
    """The frictional rows' R_f / A_f <= (1 / d - 1) (1 + 1 / lambda) / impratio is held at the
    paper robot's (lambda = 10)."""
    for lam in (10.0, 40.0):
        assert resolving_contact(PAPER.replace(lambda_=lam)).impratio == ContactSettings().impratio
    light = resolving_contact(PAPER.replace(lambda_=0.1))
    assert light.impratio == pytest.approx(ContactSettings().impratio * (1 + 10.0) / (1 + 1 / LAMBDA_REF))


def test_mujoco_caps_the_floor_stiffness_and_the_effective_time_constant_says_so():
    """MuJoCo caps the normal row's stiffness 1 / (dmax tc)^2 at 1e15: below 31.6 us, tc acts as 31.6 us."""
    for tc, acts in ((1e-3, 1e-3), (1e-4, 1e-4), (1e-5, 1 / (1e-3 * math.sqrt(1e15)))):
        contact = ContactSettings(timestep=tc / 2, solref_timeconst=tc, friction_damping=0.0)
        assert effective_timeconst(contact) == pytest.approx(acts)
        robot = Robot(build_model(PAPER, contact=contact))
        robot.reset()
        stiffness = robot.data.efc_KBIP[0, 0]  # the normal row's K, as MuJoCo uses it
        assert stiffness == pytest.approx(1 / (contact.solimp[1] * acts) ** 2, rel=1e-9)


def _settled_depth(robot: Robot) -> float:
    """The base height [m] at which MuJoCo's floor holds the base still (z'' = 0) under the
    state's controls (bisection)."""
    model, data = robot.model, robot.data
    lo, hi = -1.0, 0.0
    for _ in range(100):
        data.qpos[Robot.QPOS_Z] = mid = 0.5 * (lo + hi)
        mujoco.mj_forward(model, data)
        lo, hi = (mid, hi) if data.qacc[Robot.QVEL_Z] > 0 else (lo, mid)
    return mid


def test_the_floor_give_is_mujocos_depth_change_under_the_starts_load():
    """A 2.4 cm rod with a 6 kg ball on a 0.18 kg base (random set 13 of issue 34), snapped by its
    spring: its start loads the floor 72 x its weight, and MuJoCo's floor gives 5e-3 l (the estimate
    within 5 %: it takes the base free, where its friction holds it)."""
    p = Params.from_nondimensional(lambda_=0.0296, rho=82.4, nu=0.125, mu=1.41, m=5.96, l=0.024, g=39.3)
    ex = Excitation(0.0151, 0.577)
    contact = resolving_contact(p, "viscoelastic", ex.omega * p.omega_n)
    robot = Robot(build_model(p, contact=contact))
    robot.reset()
    rest = robot.data.qpos[Robot.QPOS_Z]  # the keyframe: the depth that carries the weight
    robot.set_controls(*ex.inputs(0.0, p))
    loaded = _settled_depth(robot)
    give = floor_give(p, contact, -math.pi / 3, ex.inputs(0.0, p))
    assert give == pytest.approx(rest - loaded, rel=0.05) and give > 10 * MAX_FLOOR_GIVE_L * p.l
    with pytest.raises(ValueError, match=r"^scenario snap: under the start's load MuJoCo's floor gives 0\.00"):
        check_settings(1.0, (Scenario("snap", p, ex),))
    assert (
        floor_give(PAPER, ContactSettings(), -math.pi / 3, Excitation(1.0, 1.7).inputs(0.0, PAPER))
        < 0.01 * MAX_FLOOR_GIVE_L * PAPER.l
    )
