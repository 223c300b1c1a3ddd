"""The speed controller (design/speed_control.py) and the tiled floor (engines/mujoco/floor.py):
commands as closed forms, the law's error contraction (1 - K) per cycle on a memoryless
plant and its anti-windup, the floor's tiles and the friction it gives MuJoCo's contact,
MuJoCo's settled speed on a uniform floor against the family's map (the evaluator), and on
seeded floors with a payload and encoder noise: closed loop beats open loop, within the
bound, the base on the floor."""

import mujoco
import numpy as np
import pytest

from pd_mujoco.design.speed_control import (
    Course,
    CourseStepper,
    FloorOracle,
    OpenLoop,
    SpeedCommand,
    SpeedController,
    drive,
    run_course,
)
from pd_mujoco.design.speed_family import speed_family
from pd_mujoco.engines.mujoco.floor import TiledFloor, build_tiled_model, check_mu_range
from pd_mujoco.engines.mujoco.model import CONTACT_PAIR, Robot
from pd_mujoco.params import Params

FAMILY = speed_family("viscoelastic", 0.3)
V = FAMILY.robust_speed_m_per_s


def test_command_steps_and_ramps():
    c = SpeedCommand(((0, 0.02, 0), (4, 0.04, 0), (8, 0.03, 3)))
    assert [c.at(k) for k in range(4)] == [0.02] * 4
    assert c.at(4) == 0.04 and c.at(7) == 0.04
    assert [c.at(k) for k in (8, 9, 10, 11, 20)] == pytest.approx([0.0375, 0.035, 0.0325, 0.03, 0.03])
    assert c.segment_of(9) == 2
    with pytest.raises(ValueError, match="cycle 0"):
        SpeedCommand(((1, 0.02, 0),))
    with pytest.raises(ValueError, match="increasing"):
        SpeedCommand(((0, 0.02, 0), (3, 0.03, 0), (3, 0.01, 0)))


@pytest.mark.parametrize("gain", [0.5, 0.8, 1.0])
def test_the_law_contracts_the_error_by_one_minus_k_on_a_memoryless_plant(gain):
    law = SpeedController(FAMILY, gain)
    c, w = 0.7 * V, 0.002  # the floor's offset, small enough that no clip binds
    sigma = law.first(c)
    errors = []
    for _ in range(6):
        y = FAMILY.speed_at(sigma) + w  # the plant: the family's map plus the offset
        errors.append(c - y)
        sigma = law(c, y, c)
    expected = abs(errors[0]) * np.abs(1 - gain) ** np.arange(6)
    assert np.abs(errors) == pytest.approx(expected, rel=0.05, abs=1e-9)


def test_anti_windup_holds_the_integral_at_the_range():
    law = SpeedController(FAMILY, 1.0)
    law.first(0.9 * V)
    for _ in range(20):  # a floor on which even sigma = 1 falls 3 cm/s short
        sigma = law(0.9 * V, FAMILY.max_speed_m_per_s - 0.03, 0.9 * V)
    assert sigma == 1.0
    assert law.integral == pytest.approx(FAMILY.max_speed_m_per_s - 0.9 * V)
    assert law(0.9 * V, 0.9 * V, 0.5 * V) > 1.0  # it comes off the limit at once


def test_floor_tiles_and_the_friction_they_give_the_contact():
    lo, hi = 0.1, 0.25
    a, b = TiledFloor.generate(4, (lo, hi), (0.5, 1.5), 3.0), TiledFloor.generate(4, (lo, hi), (0.5, 1.5), 3.0)
    assert np.array_equal(a.edges, b.edges) and np.array_equal(a.scales, b.scales)
    assert np.all((np.diff(a.edges) >= lo) & (np.diff(a.edges) <= hi)) and a.edges[-1] >= 3.0
    assert np.all((a.scales >= 0.5) & (a.scales <= 1.5))
    assert a.tile_at(a.edges[0] - 1e-9) == 0 and a.tile_at(a.edges[0]) == 1 and a.tile_at(1e3) == a.scales.size - 1
    p = Params.paper()
    model = build_tiled_model(p, "viscoelastic", a, until_m=1.0)
    assert sum(model.geom(i).name.startswith("tile_") for i in range(model.ngeom)) >= 4
    robot = Robot(model)
    robot.reset(x=0.5 * (a.edges[2] + a.edges[3]))
    scale = a.apply(model, robot.data, p.mu)
    assert scale == a.scales[3]
    assert model.pair(CONTACT_PAIR).friction[:2] == pytest.approx([p.mu * scale] * 2)
    with pytest.raises(ValueError, match="mu range"):
        check_mu_range(1.5, 0.5)


def test_mujoco_settles_on_the_family_speed_on_a_uniform_floor():
    sigma = FAMILY.member_for(0.6 * V)
    course = Course(FAMILY, SpeedCommand(((0, FAMILY.speed_at(sigma), 0),)), 4)
    run = run_course(course, OpenLoop(FAMILY))
    assert run.sigma == pytest.approx(sigma)
    assert run.speed[1:] == pytest.approx(FAMILY.speed_at(sigma), rel=0.01)  # MuJoCo against the evaluator


@pytest.mark.slow
@pytest.mark.parametrize("seed, payload", [(3, 0.8), (8, 1.2)])
def test_closed_loop_beats_open_loop_on_seeded_floors(seed, payload):
    command = SpeedCommand(((0, 0.5 * V, 0), (12, 0.9 * V, 0)))
    floor = TiledFloor.generate(seed, TiledFloor.lengths_for(FAMILY.max_speed_m_per_s * FAMILY.base.period))
    course = Course(FAMILY, command, 24, floor, payload, noise_m=2e-4, seed=seed)
    opened, closed = run_course(course, OpenLoop(FAMILY)), run_course(course, SpeedController(FAMILY))
    assert closed.rms_error() < opened.rms_error()  # the direction; its size: the 20-floor batch (docs/runs)
    assert abs(closed.distance_m - closed.commanded_distance_m) < abs(opened.distance_m - opened.commanded_distance_m)
    for run in (opened, closed):
        assert np.all(run.peak_torque <= 1.005 * FAMILY.torque_limit_Nm)
        assert np.all(run.min_normal_force > 0)
    assert not np.allclose(closed.measured, closed.speed)  # the encoder's noise is on


def test_mujoco_pair_friction_is_what_the_contact_uses():
    """A tile of friction x 1.5 against x 0.5 under the same gait: the base goes less far on
    the grippier floor at the slow member (the evaluator says so too)."""
    sigma = 1.5
    speeds = []
    for scale in (0.5, 1.5):
        floor = TiledFloor(np.array([-50.0]), np.array([1.0, scale]))
        course = Course(FAMILY, SpeedCommand(((0, FAMILY.speed_at(sigma), 0),)), 3, floor)
        speeds.append(run_course(course, OpenLoop(FAMILY)).speed[-1])
    from pd_mujoco.design.gait_eval import evaluate

    p = Params.paper()
    exact = [evaluate(FAMILY.member(sigma), p.replace(mu=p.mu * s)).speed_m_per_s for s in (0.5, 1.5)]
    assert speeds == pytest.approx(exact, rel=0.05)
    assert mujoco is not None


def test_the_floor_oracle_settles_on_the_command_where_the_open_loop_misses():
    """On a floor of mu x 1.4 under a payload of x 1.2 the oracle plays the member whose
    settled speed there (the evaluator) is the command: MuJoCo settles on it; the open loop
    (the nominal member) is far off."""
    floor = TiledFloor(np.array([-50.0]), np.array([1.0, 1.4]))
    course = Course(FAMILY, SpeedCommand(((0, 0.6 * V, 0),)), 4, floor, payload=1.2)
    stepper = CourseStepper(course)
    oracle = drive(stepper, FloorOracle(stepper))
    assert oracle.sigma == pytest.approx(FAMILY.member_on(0.6 * V, 1.4, 1.2))
    assert oracle.sigma[0] < FAMILY.member_for(0.6 * V)  # a grippier floor and a heavier body: a faster member
    assert oracle.speed[1:] == pytest.approx(0.6 * V, rel=0.03)
    opened = run_course(course, OpenLoop(FAMILY))
    assert np.all(np.abs(opened.speed[1:] / (0.6 * V) - 1) > 0.1)
