"""Scenarios: the shipped files, validation errors, random generation, determinism."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
import yaml

from follower_core.sim import (ScenarioError, World, list_scenarios, load_scenario,
                               parse_scenario, random_scenario)
from follower_core.sim.scenario import free_corridor

SHIPPED = ['ball_behind_obstacle', 'env1', 'env2', 'env3', 'square', 'sudden_obstacle',
           'transparent_obstacle']


def rect_distance(point, obstacle, t=1e9) -> float:
    """Distance from a point to a (rotated) rectangle, written out independently."""
    cx, cy, length, width, yaw = obstacle.rect_at(t)
    dx, dy = point[0] - cx, point[1] - cy
    lx = math.cos(yaw) * dx + math.sin(yaw) * dy
    ly = -math.sin(yaw) * dx + math.cos(yaw) * dy
    return math.hypot(max(abs(lx) - length / 2, 0.0), max(abs(ly) - width / 2, 0.0))


def ball_path_margin(scenario) -> float:
    path = scenario.ball.path
    times = np.arange(0.0, path.end_time + 0.05, 0.05)
    return min(rect_distance(path.position(t), o) for t in times for o in scenario.obstacles)


def test_every_shipped_scenario_loads_and_runs():
    assert set(SHIPPED) <= set(list_scenarios())
    for name in SHIPPED:
        world = World(load_scenario(name))
        world.set_wheel_command(1.0, 1.0)
        world.step(0.1)
        assert world.render_camera().shape == (240, 320, 3)
        assert len(world.sonar_ranges()) == 2


@pytest.mark.parametrize('name', ['env1', 'env2', 'env3'])
def test_paper_environments_have_the_section_5_6_shape(name):
    scenario = load_scenario(name)
    path = scenario.ball.path
    assert 0.8 <= math.dist(scenario.robot_start[:2], path.waypoints[0]) <= 1.0
    assert 2.2 <= math.dist(scenario.robot_start[:2], path.waypoints[-1]) <= 2.6
    assert all(0.12 <= s <= 0.2 for s in path.speeds)
    assert 10.0 <= path.end_time <= scenario.duration <= 30.0
    assert len(scenario.obstacles) >= (3 if name == 'env1' else 2)
    assert ball_path_margin(scenario) >= 0.35 - 1e-3
    assert free_corridor(scenario)
    # some obstacle stands in the robot's way along the straight line to the ball's start
    start = np.array(scenario.robot_start[:2])
    line = [start + s * (np.array(path.waypoints[0]) - start) for s in np.linspace(0, 1, 50)]
    assert min(rect_distance(p, o) for p in line for o in scenario.obstacles) < 0.06


def test_ball_behind_obstacle_hides_and_reappears_for_a_robot_that_stays_behind():
    world = World(load_scenario('ball_behind_obstacle'))
    seen = []
    while not world.finished:
        world.step(0.25)
        seen.append(world.ground_truth().ball_visible)
    changes = [b for a, b in zip(seen, seen[1:]) if a != b]
    assert changes[:2] == [False, True]


@pytest.mark.parametrize('field, value, message', [
    ('duration', -1.0, 'duration'),
    ('obstacles', [{'centre': [1.0, 0.0], 'sise': [0.1, 0.1]}], 'obstacles[0].sise'),
    ('obstacles', [{'centre': [1.0], 'size': [0.1, 0.1]}], 'obstacles[0].centre'),
    ('obstacles', [{'centre': [1, 0], 'size': [0.1, 0.1], 'material': 'wood'}],
     'obstacles[0].material'),
    ('ball', {'path': {'waypoints': [[1, 0], [2, 0]], 'speed': 0.0}}, 'ball.path.speed'),
    ('lighting', {'brightness': 'dark'}, 'lighting.brightness'),
    ('camera', {'noise': 2.0}, 'camera.noise'),
    ('colour_of_sky', 'blue', 'colour_of_sky'),
    ('sonar', {'min_range': 5.0}, 'sonar'),
    ('robot', {'start': {'x': 0.0, 'theta': 1.0, 'theta_deg': 30.0}}, 'robot.start.theta'),
])
def test_a_bad_field_raises_an_error_naming_it(field, value, message):
    with pytest.raises(ScenarioError, match=message.replace('[', r'\[').replace(']', r'\]')):
        parse_scenario({'duration': 10.0, field: value}, 'bad.yaml')


def test_a_scenario_file_path_loads_and_an_unknown_name_lists_the_shipped_ones(tmp_path):
    path = tmp_path / 'mine.yaml'
    path.write_text(yaml.safe_dump({'name': 'mine', 'duration': 5.0,
                                    'obstacles': [{'centre': [1.0, 0.5], 'size': [0.2, 0.2]}]}))
    assert load_scenario(path).obstacles[0].centre == (1.0, 0.5)
    with pytest.raises(ScenarioError, match='env1'):
        load_scenario('no_such_scenario')


def test_random_scenarios_are_solvable_for_20_seeds():
    for seed in range(20):
        scenario = random_scenario(seed, n_obstacles=3)
        assert len(scenario.obstacles) == 3
        assert ball_path_margin(scenario) >= 0.35 - 1e-3
        start = scenario.robot_start[:2]
        assert min(rect_distance(start, o) for o in scenario.obstacles) >= 0.3
        assert 0.8 <= math.dist(start, scenario.ball.path.waypoints[0]) <= 1.0
        assert free_corridor(scenario)
        World(scenario)     # the start pose is free


def test_random_scenario_difficulty_and_reproducibility():
    easy, hard = random_scenario(3, n_obstacles=1), random_scenario(3, n_obstacles=5,
                                                                    ball_speed=0.3)
    assert len(easy.obstacles) == 1 and len(hard.obstacles) == 5
    assert hard.ball.path.speeds[0] == 0.3
    assert random_scenario(3) == random_scenario(3)
    assert random_scenario(3) != random_scenario(4)


def run(seed):
    world = World(load_scenario('env1'), seed=seed)
    frames, ranges, ticks = [], [], []
    world.set_wheel_command(8.0, 9.0)
    for i in range(30):
        world.step(0.01)
        ranges.append(world.sonar_ranges())
        ticks.append(world.encoder_ticks())
        if i % 10 == 0:
            frames.append(world.render_camera())
    return frames, ranges, ticks


def test_same_seed_gives_an_identical_run_and_another_seed_other_noise():
    frames_a, ranges_a, ticks_a = run(11)
    frames_b, ranges_b, ticks_b = run(11)
    frames_c, ranges_c, _ = run(12)
    assert all(np.array_equal(a, b) for a, b in zip(frames_a, frames_b))
    assert np.array_equal(np.array(ranges_a), np.array(ranges_b), equal_nan=True)
    assert ticks_a == ticks_b
    assert not np.array_equal(frames_a[0], frames_c[0])
    assert not np.array_equal(np.array(ranges_a), np.array(ranges_c), equal_nan=True)


# Default world: x -0.5..3.5 m, y -1.5..1.5 m.
@pytest.mark.parametrize('overrides, field', [
    ({'robot': {'start': {'x': 4.0, 'y': 0.0}}}, 'robot.start'),
    ({'robot': {'start': {'x': 0.0, 'y': -1.6}}}, 'robot.start'),
    ({'obstacles': [{'centre': [1.0, 0.0], 'size': [0.2, 0.2]},
                    {'centre': [5.0, 0.0], 'size': [0.2, 0.2]}]}, 'obstacles[1]'),
    ({'obstacles': [{'centre': [3.45, 0.0], 'size': [0.2, 0.2]}]}, 'obstacles[0]'),   # in the wall
    ({'obstacles': [{'centre': [1.0, 0.0], 'size': [0.2, 0.2], 'speed': 0.1,
                     'waypoints': [[1.0, 2.0]]}]}, 'obstacles[0]'),
    ({'ball': {'path': {'waypoints': [[1.0, 0.0], [9.0, 0.0]]}}}, 'ball.path.waypoints[1]'),
    ({'distractors': [{'kind': 'ball', 'position': [1.0, 3.0, 0.1]}]}, 'distractors'),
])
def test_anything_outside_the_world_is_refused_in_one_line(overrides, field):
    with pytest.raises(ScenarioError, match=re.escape(f'field {field}')) as caught:
        parse_scenario({'duration': 10.0, **overrides}, 'outside.yaml')
    message = str(caught.value)
    assert 'outside the world x -0.5..3.5 m, y -1.5..1.5 m' in message
    assert message.startswith('outside.yaml: ') and '\n' not in message


def test_everything_inside_the_world_is_accepted():
    scenario = parse_scenario({
        'duration': 10.0, 'robot': {'start': {'x': 3.0, 'y': 1.0}},
        'obstacles': [{'centre': [3.3, 1.3], 'size': [0.2, 0.2]}],
        'ball': {'path': {'waypoints': [[0.0, 0.0], [3.5, -1.5]]}}}, 'inside.yaml')
    assert scenario.robot_start[:2] == (3.0, 1.0) and len(scenario.obstacles) == 1


@pytest.mark.parametrize('text', ['', '\n\n', '# only a comment\n', '{}\n'])
def test_an_empty_scenario_file_is_refused(tmp_path, text):
    path = tmp_path / 'empty.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match='empty') as caught:
        load_scenario(path)
    assert '\n' not in str(caught.value)


def test_broken_yaml_and_unreadable_files_are_one_line_errors(tmp_path):
    broken = tmp_path / 'broken.yaml'
    broken.write_text('duration: [1, 2\nname: x\n')
    with pytest.raises(ScenarioError, match='not valid YAML') as caught:
        load_scenario(broken)
    assert '\n' not in str(caught.value)
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'\xff\xfe\x00bad')
    with pytest.raises(ScenarioError, match='binary.yaml') as caught:
        load_scenario(binary)
    assert '\n' not in str(caught.value)
    with pytest.raises(ScenarioError, match='does not exist'):
        load_scenario(tmp_path / 'missing.yaml')


def test_the_public_api_is_the_same_from_the_package_and_the_scenario_module():
    import follower_core.sim as package
    import follower_core.sim.scenario as module
    for name in ('load_scenario', 'list_scenarios', 'random_scenario', 'parse_scenario',
                 'ScenarioError', 'Scenario', 'Obstacle', 'BallSpec', 'BallPath', 'Distractor'):
        assert getattr(package, name) is getattr(module, name)
    for name in ('free_corridor', 'ball_in_view_at_start', 'ball_path_clearance',
                 'robot_start_clearance', 'outside_world', 'COLOURS', 'SCENARIO_DIR'):
        assert hasattr(module, name)
