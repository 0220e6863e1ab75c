"""The ROS-free closed loop (node graph rates) and the shipped planner model driving in it."""
import math
from pathlib import Path

import numpy as np
import pytest

from follower_core.closed_loop import (ExecutionNoise, demonstrator_policy, evaluate,
                                       model_policy, run_episode)
from follower_core.planner_config import UNGUARDED
from follower_core.planner_model import PlannerModel
from follower_core.sim import parse_scenario

ROOT = Path(__file__).resolve().parents[2]
SHIPPED_MODEL = ROOT / 'follower_planner' / 'models' / 'default_planner.json'
# Issue 5's "done when" scenarios. ball_behind_obstacle is not among them: the shipped model
# passes it on 2 of 4 seeds (bench/bench_closed_loop.py reports it).
MUST_PASS = ('env1', 'env2', 'env3', 'sudden_obstacle', 'transparent_obstacle')


def corridor(duration=4.0, wall_x=1.0):
    """A room whose far wall stands wall_x m ahead; no ball."""
    return parse_scenario({'name': 'wall', 'duration': duration, 'seed': 0,
                           'world': {'x_min': -0.5, 'x_max': wall_x, 'y_min': -1.0,
                                     'y_max': 1.0}}, 'test')


def test_planner_runs_every_time_step_and_the_robot_follows_its_command():
    episode = run_episode(corridor(duration=3.0, wall_x=3.0), lambda f: (0.2, 0.0),
                          guard=UNGUARDED)
    assert episode.rows == 5                                  # t = 0.5, 1.0, ..., 2.5 s
    np.testing.assert_allclose(episode.steps['time'], [0.5, 1.0, 1.5, 2.0, 2.5])
    assert np.all(np.isfinite(episode.features))
    # 0.2 m/s for 2.5 s after the first plan at 0.5 s, minus the motor and PI lag
    assert 0.4 < episode.path_length < 0.52
    assert episode.steps['y'][-1] == pytest.approx(0.0, abs=0.02)


def test_planner_phase_shifts_the_planning_steps_as_a_later_started_node_would():
    """A planner node's timer has its own phase against the camera and the world."""
    episode = run_episode(corridor(duration=3.0, wall_x=3.0), lambda f: (0.2, 0.0),
                          guard=UNGUARDED, planner_phase=0.2)
    np.testing.assert_allclose(episode.steps['time'], [0.7, 1.2, 1.7, 2.2, 2.7])
    with pytest.raises(ValueError, match='planner_phase'):
        run_episode(corridor(), lambda f: (0.0, 0.0), planner_phase=0.5)


def test_turning_command_turns_counter_clockwise():
    episode = run_episode(corridor(duration=3.0, wall_x=3.0), lambda f: (0.0, 1.0),
                          guard=UNGUARDED)
    assert episode.steps['theta'][-1] > 1.2                   # REP 103: omega > 0 is CCW


def test_driving_into_a_wall_is_a_collision_and_not_a_success():
    # Without the safety layer (the recipe's loop): nothing stops a policy driving into it.
    episode = run_episode(corridor(duration=6.0, wall_x=0.6), lambda f: (0.3, 0.0),
                          guard=UNGUARDED)
    result = evaluate(episode)
    assert result['collisions'] >= 1
    assert result['min_clearance'] < 1e-3
    assert not result['success']


def test_non_finite_policy_output_stops_the_robot():
    episode = run_episode(corridor(duration=2.0, wall_x=3.0), lambda f: (math.nan, 0.0))
    assert episode.path_length < 1e-3
    assert np.all(episode.steps['stale'] == 1.0)


def test_labels_are_clean_while_the_executed_command_is_noisy():
    labeler = demonstrator_policy()
    noise = ExecutionNoise(v_std=0.05, omega_std=0.3, perturbation_probability=0.3)
    episode = run_episode('env1', labeler, labeler=labeler, execution_noise=noise, seed=3,
                          duration=6.0)
    expected = np.array([labeler(f) for f in episode.features])
    np.testing.assert_allclose(episode.labels, expected)
    assert np.mean(np.abs(episode.command - episode.policy_output)) > 0.05
    assert episode.steps['perturbed'].sum() >= 1


def test_same_seed_same_episode():
    a = run_episode('env2', demonstrator_policy(), seed=5, duration=4.0)
    b = run_episode('env2', demonstrator_policy(), seed=5, duration=4.0)
    np.testing.assert_array_equal(a.features, b.features)
    assert a.path_length == b.path_length


SEEDS = (None, 1, 2, 3)   # world seeds (None: the scenario's): noise, slip, missed echoes


# The retraining recipe is checked at reduced scale in test_training_command.py; the full
# reproduction of the shipped model is bench/bench_retraining.py (docs/learning.md).


def check_follows_and_rests(model, name, seed=None):
    result = evaluate(run_episode(name, model_policy(model), seed=seed))
    assert result['collisions'] == 0, result
    assert result['at_rest'], result                    # rests at the red circle, speed ~0
    assert result['final_distance'] < 0.6, result
    assert result['seen_fraction'] > 0.2, result        # it followed the ball, not luck
    return result


@pytest.fixture(scope='module')
def shipped_model():
    return PlannerModel.load(SHIPPED_MODEL)


@pytest.mark.parametrize('seed', SEEDS)
@pytest.mark.parametrize('name', MUST_PASS)
def test_shipped_model_follows_the_ball_and_rests_without_touching_anything(
        shipped_model, name, seed):
    """Not only on the scenario's own seed: other noise draws must not flip the outcome."""
    check_follows_and_rests(shipped_model, name, seed)
