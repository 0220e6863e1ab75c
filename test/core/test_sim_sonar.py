"""The simulated HC-SR04 sonars: cone geometry, REP 117 limits, noise and missed echoes."""
from __future__ import annotations

import math

import pytest

from follower_core.sim import World
from follower_core.sim.sonar import FIELD_OF_VIEW, MAX_RANGE, MIN_RANGE
from sim_helpers import quiet_scenario

HALF = FIELD_OF_VIEW / 2


def straight_sonar_world(wall_x: float, theta: float = 0.0, **sonar) -> World:
    """Robot at the origin, left sonar at (0.06, 0) looking along the robot's x axis, a wall
    whose face is the line x = wall_x."""
    scenario = quiet_scenario(
        world={'x_min': -1.0, 'x_max': wall_x, 'y_min': -6.0, 'y_max': 6.0},
        robot={'start': {'x': 0.0, 'y': 0.0, 'theta': theta}},
        sonar={'left_mount': [0.06, 0.0, 0.0], 'right_mount': [0.06, 0.0, math.pi], **sonar})
    return World(scenario)


def sonar_apex_x(theta: float) -> float:
    return 0.06 * math.cos(theta)


def test_constants_are_the_hc_sr04_datasheet_values():
    assert (FIELD_OF_VIEW, MIN_RANGE, MAX_RANGE) == (0.26, 0.02, 4.0)


@pytest.mark.parametrize('distance', [0.5, 1.5])
@pytest.mark.parametrize('angle_deg', [0.0, 3.0, 6.0])
def test_perpendicular_wall_inside_the_cone_reads_its_distance(distance, angle_deg):
    theta = math.radians(angle_deg)
    world = straight_sonar_world(sonar_apex_x(theta) + distance, theta)
    assert world.sonar_ranges()[0] == pytest.approx(distance, abs=1e-6)


def test_wall_normal_outside_the_cone_reads_the_nearest_point_on_the_cone_edge():
    theta = math.radians(20.0)
    world = straight_sonar_world(sonar_apex_x(theta) + 1.0, theta)
    # first echo from the cone's edge nearest the wall normal, not from the axis
    assert world.sonar_ranges()[0] == pytest.approx(1.0 / math.cos(theta - HALF), abs=1e-6)


def test_wall_rotated_by_5_degrees():
    wall = {'centre': [1.61, 0.0], 'size': [0.1, 4.0], 'yaw_deg': 5.0}
    scenario = quiet_scenario(world={'walls': False}, obstacles=[wall],
                              sonar={'left_mount': [0.06, 0.0, 0.0],
                                     'right_mount': [0.06, 0.0, math.pi]})
    world = World(scenario)
    # the near face lies 0.05 m before the centre along the wall's normal (5 deg off the axis)
    expected = (1.61 - 0.06) * math.cos(math.radians(5.0)) - 0.05
    assert world.sonar_ranges()[0] == pytest.approx(expected, abs=1e-6)


def test_obstacle_outside_the_cone_gives_no_echo():
    post = {'centre': [1.0, 0.35], 'size': [0.1, 0.1]}   # 19 deg to the left of the axis
    scenario = quiet_scenario(world={'walls': False}, obstacles=[post],
                              sonar={'left_mount': [0.0, 0.0, 0.0],
                                     'right_mount': [0.0, 0.0, math.pi]})
    world = World(scenario)
    assert world.sonar_ranges()[0] == math.inf


def test_beyond_max_range_reads_plus_inf_and_closer_than_min_reads_minus_inf():
    far = straight_sonar_world(0.06 + MAX_RANGE + 0.1)
    assert far.sonar_ranges()[0] == math.inf
    # a robot stopped at contact has its sonar 1.5 cm behind its front
    near = straight_sonar_world(0.075)
    assert near.sonar_ranges()[0] == -math.inf


def test_noise_is_about_one_centimetre_and_missed_echoes_are_nan():
    world = straight_sonar_world(1.06, noise_std=0.01, missed_echo_probability=0.1)
    readings = [world.sonar_ranges()[0] for _ in range(400)]
    missed = [r for r in readings if math.isnan(r)]
    valid = [r for r in readings if not math.isnan(r)]
    assert 15 <= len(missed) <= 70
    mean = sum(valid) / len(valid)
    std = math.sqrt(sum((r - mean) ** 2 for r in valid) / len(valid))
    assert mean == pytest.approx(1.0, abs=0.003)
    assert 0.007 < std < 0.013


def test_default_mounting_points_the_sonars_outwards():
    world = World(quiet_scenario())
    left, right = world.sonar_poses()
    assert left[:2] == pytest.approx((0.06, 0.04)) and left[2] == pytest.approx(0.10)
    assert right[:2] == pytest.approx((0.06, -0.04)) and right[2] == pytest.approx(-0.10)
