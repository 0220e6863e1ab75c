"""The ultrasonic and motor_driver executables on their hardware code paths with fake devices
(backend fake): topics, REP 117 values, exact PWM writes seen from outside, read-only wiring,
live limits, and the fault paths that must stop the node before it drives."""
from __future__ import annotations

import math
import os
import signal

import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, Range

from conftest import RosHarness, package_config
from follower_drivers.hw import fake


def _ultrasonic(ros: RosHarness, sonar: str, **params):
    ros.env['FOLLOWER_FAKE_SONAR'] = sonar
    return ros.start('follower_drivers', 'ultrasonic',
                     param_files=(package_config('follower_drivers', 'ultrasonic.yaml'),),
                     params={'backend': 'fake', **params})


def test_fake_sonars_publish_rep117_ranges_with_the_datasheet_limits(ros: RosHarness):
    left = ros.subscribe('/range/left', Range, qos_profile_sensor_data)
    right = ros.subscribe('/range/right', Range, qos_profile_sensor_data)
    _ultrasonic(ros, '1.0,4.5')
    ros.wait_for_messages(left, 5, timeout=20.0)
    ros.wait_for_messages(right, 5, timeout=20.0)
    last_left, last_right = left[-1], right[-1]
    assert last_left.range == pytest.approx(1.0, abs=0.005)
    assert math.isinf(last_right.range) and last_right.range > 0   # 4.5 m: beyond max_range
    assert (last_left.min_range, last_left.max_range) == pytest.approx((0.02, 4.0))
    assert last_left.radiation_type == Range.ULTRASOUND
    assert last_left.header.frame_id == 'sonar_left_link'


def test_no_echo_and_a_stuck_echo_are_nan_and_the_temperature_is_live(ros: RosHarness):
    left = ros.subscribe('/range/left', Range, qos_profile_sensor_data)
    right = ros.subscribe('/range/right', Range, qos_profile_sensor_data)
    process = _ultrasonic(ros, 'none,stuck', echo_timeout=0.02)
    ros.wait_for_messages(left, 5, timeout=20.0)
    ros.wait_for_messages(right, 5, timeout=20.0)
    assert math.isnan(left[-1].range) and math.isnan(right[-1].range)
    assert ros.spin_until(lambda: 'left sonar: no echo' in process.output()
                          and 'right sonar: echo stuck high' in process.output(), 10.0), \
        process.output()
    (ok,) = ros.set_parameters('/ultrasonic', {'temperature': 30.0})
    assert ok.successful
    (refused,) = ros.set_parameters('/ultrasonic', {'left_echo_pin': 'gpiochip0:2'})
    assert not refused.successful                                 # wiring is read-only
    assert process.interrupt() == 0, process.output()


def _motor_driver(ros: RosHarness, **params):
    return ros.start('follower_drivers', 'motor_driver', with_robot_yaml=True,
                     param_files=(package_config('follower_drivers', 'motor_driver.yaml'),),
                     params={'backend': 'fake', **params})


def _pwm_tree(tmp_path, broken: str = ''):
    tree = fake.FakePwmTree(tmp_path / 'pwm', {'pwmchip0': 2},
                            exported=[('pwmchip0', 0), ('pwmchip0', 1)])
    if broken:
        path = tree.root / 'pwmchip0' / 'pwm1' / broken
        path.unlink()
        path.mkdir()
    return tree


def test_fake_motors_turn_the_wheels_and_every_output_is_zero_after_sigint(ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path)
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    command = ros.publisher('/wheel/command', JointState)
    process = _motor_driver(ros, pwm_sysfs_root=str(tree.root), dead_band=1.0, min_duty=0.2,
                            max_duty=0.8, command_timeout=2.0)
    ros.wait_for_subscribers(command, timeout=20.0)
    ros.wait_for_messages(encoders, 2)
    assert tree.read('pwmchip0', 0) == {'period': 50000, 'duty_cycle': 50000, 'enable': 1}
    message = JointState(name=['left_wheel_joint', 'right_wheel_joint'], velocity=[16.5, -32.0])
    command.publish(message)
    assert ros.spin_until(lambda: tree.read('pwmchip0', 1)['duty_cycle'] == 40000, 10.0)
    assert tree.read('pwmchip0', 0)['duty_cycle'] == 25000
    start = list(encoders[-1].position)
    assert ros.spin_until(lambda: encoders[-1].position[0] > start[0] + 50, 10.0), \
        process.output()                       # the fake plant turns the left wheel forward
    # The right wheel turns backwards: its 16-bit counter wraps below zero.
    assert ros.spin_until(lambda: encoders[-1].position[1] > 60000, 10.0)
    (ok,) = ros.set_parameters('/motor_driver', {'max_duty': 0.6})
    assert ok.successful
    command.publish(message)
    assert ros.spin_until(lambda: tree.read('pwmchip0', 1)['duty_cycle'] == 30000, 10.0)
    (bad,) = ros.set_parameters('/motor_driver', {'min_duty': 0.7})
    assert not bad.successful and 'min_duty' in bad.reason
    assert process.interrupt() == 0, process.output()
    for channel in (0, 1):
        assert tree.read('pwmchip0', channel) == {'period': 50000, 'duty_cycle': 0,
                                                  'enable': 0}


def test_a_pwm_that_cannot_be_written_stops_the_node_before_it_drives(ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path, broken='enable')
    process = _motor_driver(ros, pwm_sysfs_root=str(tree.root))
    assert process.wait(timeout=20.0) == 1, process.output()
    fatal = [line for line in process.output().splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and 'motor_driver cannot start' in fatal[0], process.output()
    assert tree.read('pwmchip0', 0)['enable'] == 0               # the left output is off


def test_a_board_file_that_uses_a_line_twice_stops_the_node_in_one_line(ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path)
    process = _motor_driver(ros, pwm_sysfs_root=str(tree.root), right_in1='gpiochip0:6')
    assert process.wait(timeout=20.0) == 1, process.output()
    assert 'left_in2 and right_in1 are the same GPIO line' in process.output()
    assert 'Traceback' not in process.output(), process.output()
    assert tree.read('pwmchip0', 0)['enable'] == 0 and tree.read('pwmchip0', 1)['enable'] == 0


def test_a_pwm_write_error_while_driving_zeroes_the_outputs_and_exits_1(ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path)
    command = ros.publisher('/wheel/command', JointState)
    process = _motor_driver(ros, pwm_sysfs_root=str(tree.root), command_timeout=5.0)
    ros.wait_for_subscribers(command, timeout=20.0)
    duty = tree.root / 'pwmchip0' / 'pwm1' / 'duty_cycle'
    duty.unlink()
    duty.mkdir()
    command.publish(JointState(name=['left_wheel_joint', 'right_wheel_joint'],
                               velocity=[10.0, 10.0]))
    assert process.wait(timeout=20.0) == 1, process.output()
    assert 'motor_driver stopped' in process.output()
    assert tree.read('pwmchip0', 0) == {'period': 50000, 'duty_cycle': 0, 'enable': 0}


def test_a_motor_driver_killed_while_driving_leaves_no_wheel_turning(ros: RosHarness):
    """SIGKILL (a launcher's last escalation, the OOM killer) runs no shutdown code, and the
    kernel keeps a sysfs PWM running: the guard process disables every channel."""
    tree = _pwm_tree(ros.tmp_path)
    command = ros.publisher('/wheel/command', JointState)
    process = _motor_driver(ros, pwm_sysfs_root=str(tree.root), dead_band=1.0, min_duty=0.2,
                            max_duty=0.8, command_timeout=5.0)
    ros.wait_for_subscribers(command, timeout=20.0)
    command.publish(JointState(name=['left_wheel_joint', 'right_wheel_joint'],
                               velocity=[16.5, -32.0]))
    assert ros.spin_until(lambda: tree.read('pwmchip0', 1)['duty_cycle'] == 40000, 10.0), \
        process.output()
    os.killpg(process.popen.pid, signal.SIGKILL)
    assert process.wait(timeout=10.0) == -signal.SIGKILL
    off = {'period': 50000, 'duty_cycle': 0, 'enable': 0}
    assert ros.spin_until(lambda: all(tree.read('pwmchip0', c) == off for c in (0, 1)), 5.0), \
        [tree.read('pwmchip0', c) for c in (0, 1)]
