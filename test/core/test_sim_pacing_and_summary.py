"""The simulator's real-time pacing, run summary and the one "ball reached" criterion."""
import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from follower_core.closed_loop import evaluate, run_episode
from follower_core.parameters import defaults
from follower_core.params_file import node_parameters
from follower_core.sim import World, parse_scenario
from follower_core.sim.evaluation import (REACH_DISTANCE, RunTracker, ball_reached,
                                          ended_at_rest, format_summary, run_summary)
from follower_core.sim.node_parameters import (SIM_WORLD_PARAMETERS, SIM_WORLD_TABLE,
                                               check_sim_world)
from follower_core.sim.pacing import MAX_LAG_STEPS, RealTimePacer

ROOT = Path(__file__).resolve().parents[2]


def _steps(pacer: RealTimePacer, wall_dt: float, calls: int) -> int:
    return sum(pacer.advance(wall_dt) for _ in range(calls))


def test_pacer_steps_at_the_real_time_factor():
    pacer = RealTimePacer(step=0.01, real_time_factor=2.0)
    # 1 s of wall time in 1 ms calls at factor 2: 2 s simulated = 200 steps of 10 ms.
    assert _steps(pacer, 0.001, 1000) == 200
    assert not pacer.lagging


def test_pacer_never_bursts_and_drops_a_backlog_instead_of_jumping():
    pacer = RealTimePacer(step=0.01, real_time_factor=1.0, startup_grace=0.5)
    assert pacer.advance(0.001) is False
    # The host stalled for 1 s (100 steps due): one step now, the rest of the backlog dropped.
    assert pacer.advance(1.0) is True
    assert pacer.lagging
    assert _steps(pacer, 0.0, 50) == 0          # no burst of the 99 missed steps
    assert _steps(pacer, 0.01, 10) == 10        # back on the real-time rate


def test_pacer_lag_during_start_up_is_not_reported():
    pacer = RealTimePacer(step=0.01, real_time_factor=1.0)
    pacer.advance((MAX_LAG_STEPS + 5) * 0.01)
    assert not pacer.lagging                    # first renders and discovery are slow


def test_pacer_real_time_factor_change_applies_to_the_following_wall_time():
    pacer = RealTimePacer(step=0.01, real_time_factor=1.0)
    assert _steps(pacer, 0.001, 100) == 10
    pacer.real_time_factor = 4.0
    assert pacer.wall_period == pytest.approx(0.0025)
    assert _steps(pacer, 0.001, 100) == 40
    with pytest.raises(ValueError):
        pacer.real_time_factor = 0.0
    with pytest.raises(ValueError):
        RealTimePacer(step=math.nan, real_time_factor=1.0)


def test_ball_reached_is_one_distance_and_no_ball_is_never_reached():
    assert ball_reached(REACH_DISTANCE - 1e-6)
    assert not ball_reached(REACH_DISTANCE)
    assert not ball_reached(math.nan) and not ball_reached(math.inf)


def _corridor(duration=3.0):
    return parse_scenario({'name': 'corridor', 'duration': duration, 'seed': 0,
                           'world': {'x_min': -0.5, 'x_max': 3.0, 'y_min': -1.0,
                                     'y_max': 1.0}}, 'test')


def test_run_summary_reports_the_true_path_and_the_criterion():
    world = World(_corridor())
    tracker = RunTracker(world.robot_pose)
    world.set_wheel_command(6.0, 6.0)
    for _ in range(100):
        world.step(0.01)
        tracker.step(0.01, world.robot_pose, world.collision)
    summary = run_summary('corridor', world.ground_truth(), tracker)
    # 6 rad/s * R = 0.195 m/s for 1 s, minus the motor lag; straight ahead
    assert summary['path_length'] == pytest.approx(world.robot_pose[0], rel=0.02)
    assert 0.1 < summary['path_length'] < 0.2 and summary['collisions'] == 0
    assert summary['collision_time'] == 0.0
    assert math.isnan(summary['final_ball_distance']) and summary['ball_reached'] is False
    assert 'ball_reached=False' in format_summary(summary)


def _ball_world(ball_x: float) -> World:
    return World(parse_scenario({
        'name': 'rest', 'duration': 10.0, 'seed': 0,
        'world': {'x_min': -0.5, 'x_max': 3.0, 'y_min': -1.0, 'y_max': 1.0},
        'ball': {'path': {'waypoints': [[ball_x + 0.3, 0.0], [ball_x, 0.0]], 'speed': 0.3}}},
        'test'))


def _run(world: World, tracker: RunTracker, seconds: float, wheels: float = 0.0) -> None:
    world.set_wheel_command(wheels, wheels)
    for _ in range(round(seconds / 0.01)):
        world.step(0.01)
        tracker.step(0.01, world.robot_pose, world.collision)


def test_a_run_ends_at_rest_only_at_the_stopped_ball_after_the_hold_time():
    world = _ball_world(0.45)                    # the ball stops 1 s in, within reach
    tracker = RunTracker(world.robot_pose)
    ball_end = world.scenario.ball.path.end_time
    _run(world, tracker, 0.8)
    assert tracker.rest_time == pytest.approx(0.8)
    assert not ended_at_rest(world.ground_truth(), tracker, ball_end, 0.5)   # ball still moving
    _run(world, tracker, 0.6)
    assert ended_at_rest(world.ground_truth(), tracker, ball_end, 0.5)
    assert not ended_at_rest(world.ground_truth(), tracker, ball_end, 0.0)   # 0: never early
    _run(world, tracker, 0.2, wheels=6.0)        # driving: the rest starts again
    assert tracker.rest_time == 0.0
    assert not ended_at_rest(world.ground_truth(), tracker, ball_end, 0.5)
    far = _ball_world(1.5)                       # at rest, but not within reach of the ball
    far_tracker = RunTracker(far.robot_pose)
    _run(far, far_tracker, 6.0)
    assert not ended_at_rest(far.ground_truth(), far_tracker, far.scenario.ball.path.end_time,
                             0.5)
    summary = run_summary('rest', world.ground_truth(), tracker, end='at_rest')
    assert summary['end'] == 'at_rest'


def test_evaluate_counts_a_rest_at_the_ball_by_the_same_reach_distance():
    episode = run_episode(_corridor(duration=2.0), lambda f: (0.0, 0.0))
    features = episode.features.copy()
    features[:, 3] = 1.0                        # the close flag on, the robot at rest

    def at_rest(distance: float) -> bool:
        return evaluate(dataclasses.replace(episode, features=features, final_speed=0.0,
                                            final_distance=distance))['at_rest']

    assert at_rest(REACH_DISTANCE - 0.01) and ball_reached(REACH_DISTANCE - 0.01)
    assert not at_rest(REACH_DISTANCE + 0.01) and not ball_reached(REACH_DISTANCE + 0.01)


def test_sim_world_yaml_holds_the_table_defaults():
    path = ROOT / 'follower_drivers' / 'config' / 'sim_world.yaml'
    values = node_parameters(yaml.safe_load(path.read_text()), 'sim_world')
    assert values == defaults(SIM_WORLD_TABLE)
    # The robot rows come from robot.yaml and cannot change under a running World.
    assert all(param.read_only for param in SIM_WORLD_PARAMETERS
               if param.name not in values)
    rows = {param.name: param for param in SIM_WORLD_TABLE}
    assert not rows['real_time_factor'].read_only and rows['scenario'].read_only


def test_ground_truth_cannot_be_faster_than_the_physics():
    values = defaults(SIM_WORLD_TABLE)
    assert check_sim_world(values) is None
    assert 'physics_rate' in check_sim_world(dict(values, ground_truth_rate=200.0))
