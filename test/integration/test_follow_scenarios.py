"""The whole follower through the full ROS graph in simulation (issue 5's "done when").

The `sim` launcher starts sim_world (world + mock drivers), odometry, ball_detector, planner
and pi_controller as separate processes with the shipped model. In each of the paper's
environments, the sudden- and transparent-obstacle scenarios and the ball passing behind an
obstacle (found again by the planner's bounded search, issue 8) the robot must follow the
ball, come to rest at the close distance with the red circle on, and touch no obstacle.
"""
from __future__ import annotations

import json
import math

import pytest
from follower_core.sim import load_scenario
from follower_core.sim.evaluation import END_AT_REST
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool

from conftest import RosHarness

SLACK = 10.0     # s of simulated time after the scenario's duration (see the test)
SCENARIOS = ['env1', 'env2', 'env3', 'sudden_obstacle', 'transparent_obstacle',
             'ball_behind_obstacle']


@pytest.mark.parametrize('scenario', SCENARIOS)
def test_robot_follows_the_ball_and_rests_at_it_without_touching_anything(
        ros: RosHarness, scenario: str) -> None:
    output = ros.tmp_path / 'run'
    close_flags = ros.subscribe('/ball/close', Bool)
    truth = ros.subscribe('/sim/ground_truth/odom', Odometry)
    # The run ends once the robot has rested END_AT_REST s at the stopped ball. It may take
    # until SLACK s after the scenario's own duration to get there: the planner's phase
    # against the world varies from start to start, and at some phases the robot loses the
    # ball for a while and arrives late (docs/evaluation.md: transparent_obstacle at 0.23 s;
    # CI once saw it reach the ball with too little of the 22 s left to rest 3 s).
    duration = load_scenario(scenario).duration + SLACK
    run = ros.start('follower_bringup', 'sim',
                    args=('--scenario', scenario, '--real-time-factor', '1.0',
                          '--duration', str(duration), '--end-at-rest', str(END_AT_REST),
                          '--output', str(output), '--no-video'))
    ros.spin_until(lambda: run.returncode is not None, 240.0)
    assert run.returncode == 0, run.output()[-6000:]
    summary = json.loads((output / 'summary.json').read_text())
    # On a failure, show what the planner decided (search phases, safety limits, stops).
    decisions = [line for line in run.output().splitlines()
                 if 'lost-ball search' in line or 'safety layer' in line
                 or 'zero twist' in line][-40:]
    context = (summary, '\n'.join(decisions))

    assert summary['collisions'] == 0, context
    assert summary['path_length'] > 1.0, context            # it really followed the ball
    assert summary['ball_reached'], context                 # ends within reach of the ball
    assert summary['end'] == 'at_rest', context             # and stayed there, at rest
    assert close_flags and all(flag.data for flag in close_flags[-5:]), \
        'the detector does not show the red (close) circle at the end'
    final = truth[-1].twist.twist
    assert math.hypot(final.linear.x, final.linear.y) < 0.05, 'the robot is still driving'
    assert abs(final.angular.z) < 0.2
