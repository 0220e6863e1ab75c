"""Sudden obstacles appear only where the robot can stop; the simulator's perturbation options."""
import dataclasses
import math

import numpy as np
import pytest

from follower_core import evaluation_suite as suite
from follower_core.sim import Obstacle, World
from follower_core.sim.geometry import ConvexSet, convex_distance, convex_overlap, rect_corners
from follower_core.sim.perturbations import PERTURBATIONS, perturb
from follower_core.sim.scenario_checks import ball_path_clearance, outside_world
from follower_core.sim.scenario_model import Arena, Scenario, stopping_distance


def box_ahead(rule: str, x: float = 0.45, **fields) -> Scenario:
    box = Obstacle(centre=(x, 0.0), size=(0.1, 0.4), appear_at=1.0, appear_rule=rule, **fields)
    return Scenario(name='box', duration=10.0, arena=Arena(x_min=-1.0, x_max=2.0),
                    obstacles=(box,))


def drive(world: World, wheel: float, seconds: float) -> list:
    appearances = []
    world.set_wheel_command(wheel, wheel)
    for _ in range(int(round(seconds / 0.01))):
        world.step(0.01)
        appearances.append(world.ground_truth().obstacle_appearances[0])
    return appearances


def test_stopping_distance_grows_with_speed():
    assert stopping_distance(0.0) == pytest.approx(0.05)
    assert stopping_distance(-0.2) == stopping_distance(0.0)
    assert stopping_distance(0.3) == pytest.approx(0.05 + 0.18 + 0.045)


def test_a_stoppable_obstacle_waits_while_the_robot_could_not_stop_short_of_it():
    # the robot drives at 0.29 m/s (9 rad/s): at t = 1 s its front is about 0.1 m from the box
    timed, stoppable = World(box_ahead('time')), World(box_ahead('stoppable'))
    assert drive(timed, 9.0, 1.2)[-1] == pytest.approx(1.0, abs=0.006)   # as written
    waiting = drive(stoppable, 9.0, 1.0)
    assert all(a is None for a in waiting)           # it would have dropped onto the robot
    assert not stoppable.collision
    stoppable.set_wheel_command(0.0, 0.0)
    after = drive(stoppable, -9.0, 1.5)               # backs away: then it may appear
    appeared = after[-1]
    assert appeared is not None and appeared > 1.0
    footprint = stoppable.model.footprint(*stoppable.robot_pose)
    assert not np.any(convex_overlap(footprint, rect_corners(0.45, 0.0, 0.1, 0.4, 0.0)[None]))
    assert stoppable.ground_truth().collision_count == 0


def test_a_stoppable_obstacle_far_enough_ahead_appears_on_time():
    world = World(box_ahead('stoppable', x=1.5))
    assert drive(world, 9.0, 1.2)[-1] == pytest.approx(1.0, abs=0.006)


def test_random_scenarios_sudden_obstacles_are_stoppable_inside_the_world_off_the_ball_path():
    sudden = 0
    for seed in suite.reserved_random_seeds(100):
        scenario = suite.benchmark_random_scenario(seed)
        assert outside_world(scenario) is None
        assert ball_path_clearance(scenario) >= 0.35
        for i, obstacle in enumerate(scenario.obstacles):
            if obstacle.appear_at <= 0:
                continue
            sudden += 1
            assert obstacle.appear_rule == 'stoppable'
            others = np.array([rect_corners(*o.rect_at(1e9))
                               for j, o in enumerate(scenario.obstacles) if j != i])
            mine = rect_corners(*obstacle.rect_at(1e9))
            assert not np.any(convex_overlap(mine, others.reshape(-1, 4, 2)))
    assert sudden >= 50


def test_the_stop_rule_survives_a_scenario_file(tmp_path):
    scenario = suite.spec_scenario(suite.RunSpec('mlp', 'random:90002', 1))
    assert any(o.appear_rule == 'stoppable' for o in scenario.obstacles)
    for name in ('wheel_radius_plus5', 'motor_lag_dead_band', 'sonar_angled_surfaces',
                 'sonar_crosstalk', 'low_obstacles'):
        perturbed = perturb(scenario, name)
        loaded = suite.load_scenario(suite.write_scenario(perturbed, tmp_path / f'{name}.yaml'))
        assert dataclasses.replace(loaded, camera=perturbed.camera) == perturbed
    with pytest.raises(ValueError, match='follows the ball'):
        suite.write_scenario(perturb(scenario, 'person'), tmp_path / 'person.yaml')


# ---------------------------------------------------------------------------- perturbations
def test_every_perturbation_changes_the_world_and_none_leaves_it_alone():
    scenario = suite.base_scenario('env1')
    assert perturb(scenario, '') is scenario and perturb(scenario, 'none') is scenario
    for name in PERTURBATIONS:
        assert perturb(scenario, name) != scenario, name
    with pytest.raises(ValueError, match='unknown perturbation'):
        perturb(scenario, 'gremlins')


def open_floor(**changes) -> Scenario:
    return Scenario(name='floor', duration=10.0, arena=Arena(x_min=-3, x_max=3, y_min=-3,
                                                             y_max=3), **changes)


def test_a_larger_true_wheel_radius_drives_further_for_the_same_encoder_ticks():
    nominal = World(open_floor())
    bigger = World(perturb(open_floor(), 'wheel_radius_plus5'))
    for world in (nominal, bigger):
        drive_plain(world, 10.0, 1.0)
    assert bigger.encoder_ticks() == nominal.encoder_ticks()
    assert bigger.robot_pose[0] == pytest.approx(1.05 * nominal.robot_pose[0], rel=1e-6)
    wide = World(perturb(open_floor(), 'wheel_separation_plus5'))
    narrow = World(open_floor())
    for world in (wide, narrow):
        world.set_wheel_command(-5.0, 5.0)
        for _ in range(50):
            world.step(0.01)
    assert wide.robot_pose[2] == pytest.approx(narrow.robot_pose[2] / 1.05, rel=1e-6)


def drive_plain(world: World, wheel: float, seconds: float) -> None:
    world.set_wheel_command(wheel, wheel)
    for _ in range(int(round(seconds / 0.01))):
        world.step(0.01)


def test_a_motor_dead_band_swallows_small_set_points():
    world = World(perturb(open_floor(), 'motor_lag_dead_band'))
    drive_plain(world, 1.0, 1.0)                   # below the 1.5 rad/s dead band
    assert world.robot_pose[0] == 0.0
    drive_plain(world, 3.0, 1.0)
    assert world.robot_pose[0] > 0.05


def wall(yaw: float, height: float = 0.3, x: float = 0.6, thickness: float = 0.05
         ) -> Scenario:
    return open_floor(obstacles=(Obstacle(centre=(x, 0.0), size=(thickness, 1.0), yaw=yaw,
                                          height=height),))


def test_a_surface_turned_away_from_the_sonar_gives_no_echo():
    square = perturb(wall(0.0), 'sonar_angled_surfaces')
    turned = perturb(wall(1.0), 'sonar_angled_surfaces')       # 57 deg from square-on
    assert all(math.isfinite(r) for r in World(square).true_sonar_ranges())
    assert World(wall(1.0)).true_sonar_ranges()[0] < 1.0       # the ideal sonar sees it
    assert World(turned).true_sonar_ranges()[0] > 2.0          # (the room's wall behind it)


def test_an_obstacle_lower_than_the_beam_is_not_seen_near_but_far():
    # a 6 cm board 10-12 cm ahead of sonars at 8 cm: the 15-degree cone passes over it
    near = perturb(wall(0.0, x=0.17, thickness=0.02), 'low_obstacles')
    far = perturb(wall(0.0, x=1.2), 'low_obstacles')
    assert World(wall(0.0, x=0.17, thickness=0.02)).true_sonar_ranges()[0] < 0.11
    assert World(near).true_sonar_ranges()[0] > 1.0
    assert World(far).true_sonar_ranges()[0] == pytest.approx(1.2 - 0.025 - 0.06, abs=0.02)


def test_crosstalk_makes_a_sonar_read_the_other_ones_echo():
    box = Obstacle(centre=(0.5, 0.12), size=(0.1, 0.1))        # in the left beam only
    scenario = open_floor(obstacles=(box,))
    scenario = dataclasses.replace(scenario, sonar=dataclasses.replace(
        scenario.sonar, noise_std=0.0, missed_echo_probability=0.0))
    clean = World(scenario).sonar_ranges()
    talk = World(dataclasses.replace(scenario, sonar=dataclasses.replace(
        scenario.sonar, crosstalk_probability=1.0))).sonar_ranges()
    assert clean[1] > clean[0] + 1.0
    assert talk[1] == pytest.approx(clean[0]) and talk[0] == pytest.approx(clean[0])


def test_the_person_walks_with_the_ball_and_is_an_obstacle():
    scenario = suite.base_scenario('env1')
    person = perturb(scenario, 'person').obstacles[-1]
    assert person.name == 'person'
    for t in (0.0, 10.0, 30.0):
        ball = scenario.ball.path.position(t)
        assert math.dist(person.centre_at(t), ball[:2]) == pytest.approx(0.2)
    world = World(perturb(scenario, 'person'))
    assert any(o.name == 'person' for o, _ in world.active_obstacles())


def test_convex_set_answers_as_the_one_off_overlap_and_distance_queries():
    rng = np.random.default_rng(3)
    for _ in range(300):
        others = np.array([rect_corners(*rng.uniform(-1, 1, 2), *rng.uniform(0.02, 1.5, 2),
                                        rng.uniform(-3, 3)) for _ in range(rng.integers(1, 7))])
        robot = rect_corners(*rng.uniform(-1, 1, 2), *rng.uniform(0.05, 0.4, 2),
                             rng.uniform(-3, 3))
        distance, overlap = ConvexSet(others).distance(robot)
        assert np.array_equal(overlap, convex_overlap(robot, others))
        assert np.allclose(distance, convex_distance(robot, others), atol=1e-12)
    touching = ConvexSet(rect_corners(0.5, 0.0, 0.2, 0.2, 0.0)[None])
    assert not touching.overlap(rect_corners(0.0, 0.0, 0.8, 0.2, 0.0))[0]    # contact only
    assert touching.overlap(rect_corners(0.01, 0.0, 0.8, 0.2, 0.0))[0]
