"""engines.mujoco.time_scales (issue 34, item 11): the contact time constant and step chosen
from the robot's fastest rate, so that a robot far from the paper's scale (a 1 cm rod) is
held to the crossval's theta bound instead of missing it silently."""

import math

import pytest

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import SCENARIOS, THETA_BOUND_RAD, Scenario, check_settings, run_scenario
from pd_mujoco.engines.mujoco.model import ContactSettings
from pd_mujoco.engines.mujoco.time_scales import MAX_RATE_TIMECONST, fastest_rate, resolving_contact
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
