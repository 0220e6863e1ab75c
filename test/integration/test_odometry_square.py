"""Encoder odometry (eqs. 15-21) tracks a square driven in the simulator, through the ROS graph.

sim_world (mock motors and encoders), odometry and pi_controller run as processes on simulated
time; the probe commands a 0.5 m square on /cmd_vel and compares /odom with the simulator's
ground truth all along the way.
"""
from __future__ import annotations

import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from conftest import RosHarness, package_config

SIDE_TIME, TURN_TIME = 2.5, math.pi / 2          # 0.2 m/s for 0.5 m, 1 rad/s for 90 degrees
SEGMENTS = [(0.2, 0.0, SIDE_TIME), (0.0, 1.0, TURN_TIME)] * 4
DRIVER_FILES = tuple(package_config('follower_drivers', name) for name in (
    'sim_world.yaml', 'camera.yaml', 'ultrasonic.yaml', 'motor_driver.yaml'))


def _command_at(elapsed: float) -> tuple[float, float] | None:
    for v, omega, duration in SEGMENTS:
        if elapsed < duration:
            return v, omega
        elapsed -= duration
    return None


def _xy(message: Odometry) -> tuple[float, float]:
    return message.pose.pose.position.x, message.pose.pose.position.y


def test_odometry_follows_a_driven_square_within_5_percent_of_the_path(ros: RosHarness) -> None:
    clock = ros.subscribe('/clock', Clock)
    odom = ros.subscribe('/odom', Odometry)
    truth = ros.subscribe('/sim/ground_truth/odom', Odometry)
    ros.start('follower_drivers', 'sim_world', with_robot_yaml=True, param_files=DRIVER_FILES,
              node_name='sim_world', params={'scenario': 'square', 'exit_at_end': False})
    ros.start('follower_drivers', 'odometry', with_robot_yaml=True, params={'use_sim_time': True},
              param_files=(package_config('follower_drivers', 'odometry.yaml'),))
    ros.start('follower_control', 'pi_controller', with_robot_yaml=True,
              params={'use_sim_time': True},
              param_files=(package_config('follower_control', 'pi_controller.yaml'),))
    cmd = ros.publisher('/cmd_vel', Twist)
    ros.wait_for_subscribers(cmd)
    ros.wait_for_messages(odom, 2, timeout=30.0)
    ros.wait_for_messages(truth, 1, timeout=30.0)
    ros.wait_for_messages(clock, 1, timeout=30.0)    # /clock may match after /odom

    def sim_now() -> float:
        return clock[-1].clock.sec + clock[-1].clock.nanosec * 1e-9

    start = sim_now()
    truth_start, odom_start = len(truth), len(odom)
    pairs: list[tuple[tuple[float, float], tuple[float, float]]] = []

    def drive() -> None:
        command = _command_at(sim_now() - start)
        message = Twist()
        if command is not None:
            message.linear.x, message.angular.z = command
        cmd.publish(message)
        pairs.append((_xy(odom[-1]), _xy(truth[-1])))

    timer = ros.node.create_timer(0.05, drive)
    total = sum(duration for _, _, duration in SEGMENTS)
    assert ros.spin_until(lambda: sim_now() - start > total + 1.0, 120.0), ros.process_outputs()
    ros.node.destroy_timer(timer)

    path = truth[truth_start:]
    length = sum(math.dist(_xy(a), _xy(b)) for a, b in zip(path, path[1:]))
    assert 1.8 < length < 2.2, f'the robot drove {length:.2f} m instead of a 2 m square'
    corners = [_xy(m) for m in path[::len(path) // 8]]
    assert max(abs(x) for x, _ in corners) > 0.35 and max(abs(y) for _, y in corners) > 0.35, \
        f'not a square: {corners}'
    errors = [math.dist(o, t) for o, t in pairs]
    assert max(errors) < 0.05 * length, (
        f'odometry drifted {max(errors):.3f} m over a {length:.2f} m square')
    assert len(odom) - odom_start > 0.8 * 50 * total    # /odom kept its 50 Hz all along
