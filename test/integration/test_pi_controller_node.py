"""pi_controller node: /cmd_vel + /odom -> /wheel/command by eqs. 5-9 and 14, with safe stops."""
from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config

R, L = 0.0325, 0.099        # follower_bringup/config/robot.yaml


def _start(ros: RosHarness):
    process = ros.start('follower_control', 'pi_controller', with_robot_yaml=True,
                        param_files=(package_config('follower_control', 'pi_controller.yaml'),))
    commands = ros.subscribe('/wheel/command', JointState)
    controlled = ros.subscribe('/cmd_vel_controlled', Twist)
    cmd_pub = ros.publisher('/cmd_vel', Twist)
    odom_pub = ros.publisher('/odom', Odometry)
    ros.wait_for_subscribers(cmd_pub)
    ros.wait_for_subscribers(odom_pub)
    ros.wait_for_publishers('/wheel/command')
    return process, commands, controlled, cmd_pub, odom_pub


def _twist(v: float, omega: float) -> Twist:
    message = Twist()
    message.linear.x = v
    message.angular.z = omega
    return message


def _odom(v: float, omega: float) -> Odometry:
    message = Odometry()
    message.header.frame_id = 'odom'
    message.child_frame_id = 'base_link'
    message.twist.twist.linear.x = v
    message.twist.twist.angular.z = omega
    return message


def _wheels(message: JointState) -> dict[str, float]:
    return dict(zip(message.name, message.velocity))


def _feed(ros: RosHarness, publishers: list) -> None:
    """Publish (publisher, message-factory) pairs at 20 Hz from the probe's executor."""
    ros.node.create_timer(0.05, lambda: [pub.publish(make()) for pub, make in publishers])


def test_wheel_command_follows_eq_14_and_stops_on_shutdown(ros: RosHarness) -> None:
    v, omega = 0.4, 1.0
    process, commands, controlled, cmd_pub, odom_pub = _start(ros)
    # Odometry reports exactly the desired twist: zero error, so v_c = v_actual (eqs. 8-9).
    _feed(ros, [(cmd_pub, lambda: _twist(v, omega)), (odom_pub, lambda: _odom(v, omega))])
    assert ros.spin_until(lambda: commands and _wheels(commands[-1])['left_wheel_joint'] != 0.0,
                          15.0), ros.process_outputs()
    ros.spin_for(0.5)
    expected_left = (2 * v - omega * L) / (2 * R)      # eq. 12: 10.785 rad/s
    expected_right = (2 * v + omega * L) / (2 * R)     # eq. 13: 13.831 rad/s
    for message in commands[-10:]:
        wheels = _wheels(message)
        assert wheels['left_wheel_joint'] == pytest.approx(expected_left, rel=1e-6)
        assert wheels['right_wheel_joint'] == pytest.approx(expected_right, rel=1e-6)
        assert message.header.stamp.sec + message.header.stamp.nanosec > 0
    assert controlled[-1].linear.x == pytest.approx(v)
    assert controlled[-1].angular.z == pytest.approx(omega)

    count = len(commands)
    process.interrupt()
    assert ros.spin_until(lambda: len(commands) > count and
                          set(_wheels(commands[-1]).values()) == {0.0}, 5.0), \
        f'no final zero wheel command after Ctrl-C\n{ros.process_outputs()}'


def test_no_odometry_means_zero_wheels_and_nan_cmd_vel_means_stop(ros: RosHarness) -> None:
    process, commands, _, cmd_pub, odom_pub = _start(ros)
    state = {'odom': False, 'v': 0.5}
    _feed(ros, [(cmd_pub, lambda: _twist(state['v'], 0.0))])
    ros.node.create_timer(0.05, lambda: state['odom'] and odom_pub.publish(_odom(0.0, 0.0)))
    ros.wait_for_messages(commands, 20)
    ros.spin_for(0.5)             # /cmd_vel has been arriving for a while: still no odometry
    assert all(set(_wheels(m).values()) == {0.0} for m in commands)
    assert 'not driving blind' in process.output()

    state['odom'] = True           # now the loop has a measurement and drives forward
    assert ros.spin_until(lambda: _wheels(commands[-1])['left_wheel_joint'] > 1.0, 10.0), \
        ros.process_outputs()

    state['v'] = math.nan          # a broken planner output is a stop request
    count = len(commands)
    ros.spin_for(0.5)
    assert _wheels(commands[-1]) == {'left_wheel_joint': 0.0, 'right_wheel_joint': 0.0}
    assert len(commands) > count
    assert 'non-finite /cmd_vel' in process.output()
