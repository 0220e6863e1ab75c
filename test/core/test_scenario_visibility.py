"""Random scenarios start with the ball in view, so a follower has something to follow."""
from follower_core.closed_loop import demonstrator_policy, evaluate, run_episode
from follower_core.sim import parse_scenario, random_scenario
from follower_core.sim.scenario import ball_in_view_at_start


def scene(obstacles):
    return parse_scenario({'name': 'view', 'duration': 3.0, 'seed': 0,
                           'ball': {'path': {'waypoints': [[0.9, 0.0], [1.5, 0.0]]}},
                           'obstacles': obstacles}, 'test')


def test_an_opaque_box_on_the_line_of_sight_hides_the_ball_and_glass_does_not():
    box = {'centre': [0.5, 0.0], 'size': [0.1, 0.2]}
    assert not ball_in_view_at_start(scene([box]))
    assert ball_in_view_at_start(scene([{**box, 'material': 'glass'}]))
    assert ball_in_view_at_start(scene([{**box, 'appear_at': 2.0}]))      # not there yet
    assert ball_in_view_at_start(scene([{**box, 'centre': [0.5, 0.4]}]))  # off the line


def test_random_scenarios_start_with_the_ball_in_view():
    for seed in range(100, 130):
        assert ball_in_view_at_start(random_scenario(seed)), seed


def test_the_follower_sees_the_ball_in_a_random_scenario_that_used_to_hide_it():
    # random_scenario(119) used to put a box between the robot and the ball's start: the
    # robot never saw the ball (seen fraction 0) and ended 0.9 m from it.
    result = evaluate(run_episode(random_scenario(119), demonstrator_policy()))
    assert result['seen_fraction'] > 0.5, result
    assert result['success'], result
