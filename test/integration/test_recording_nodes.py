"""Section 5.2 tooling: keyboard teleop publishes /cmd_vel, the recorder writes the rows."""
from __future__ import annotations

import os
import pty
import signal
import subprocess
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PointStamped, Twist
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from conftest import RosHarness, executable_path
from follower_core.recording import read_demonstrations, read_metadata


def test_teleop_keys_drive_cmd_vel_and_ctrl_c_stops(ros: RosHarness) -> None:
    received = ros.subscribe('/cmd_vel', Twist)
    controller, terminal = pty.openpty()
    process = subprocess.Popen([str(executable_path('follower_planner', 'teleop_keyboard'))],
                               stdin=terminal, stdout=terminal, stderr=terminal, env=ros.env,
                               start_new_session=True)
    os.close(terminal)
    try:
        ros.wait_for_publishers('/cmd_vel')
        ros.wait_for_messages(received, 1)
        assert received[-1].linear.x == 0.0            # starts standing still
        os.write(controller, b'i')
        assert ros.spin_until(lambda: received[-1].linear.x > 0.2, 10.0)
        os.write(controller, b'j')
        assert ros.spin_until(lambda: received[-1].angular.z > 0.9
                              and received[-1].linear.x == 0.0, 10.0)
        os.write(controller, b'u')
        assert ros.spin_until(lambda: received[-1].linear.x > 0.2, 10.0)
        count = len(received)
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=15) == 0
        ros.spin_until(lambda: len(received) > count and received[-1].linear.x == 0.0, 5.0)
        assert received[-1].linear.x == 0.0 and received[-1].angular.z == 0.0
    finally:
        if process.poll() is None:
            process.kill()
        os.close(controller)


def test_teleop_without_a_terminal_says_so(ros: RosHarness) -> None:
    process = ros.start('follower_planner', 'teleop_keyboard')
    assert process.wait(timeout=20) == 1
    assert 'needs an interactive terminal' in process.output()


def _range(value: float) -> Range:
    message = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.26, min_range=0.02,
                    max_range=4.0, range=value)
    return message


def test_recorder_writes_a_row_per_step_and_keeps_rows_when_killed(ros: RosHarness,
                                                                   tmp_path: Path) -> None:
    output = tmp_path / 'demo.csv'
    recorder = ros.start('follower_planner', 'recorder', with_robot_yaml=True,
                         params={'output_path': str(output), 'time_step': 0.1,
                                 'source': 'test_bench'})
    left = ros.publisher('/range/left', Range, qos_profile_sensor_data)
    right = ros.publisher('/range/right', Range, qos_profile_sensor_data)
    detection = ros.publisher('/ball/detection', PointStamped)
    close = ros.publisher('/ball/close', Bool)
    cmd = ros.publisher('/cmd_vel', Twist)
    for publisher in (left, right, detection, close, cmd):
        ros.wait_for_subscribers(publisher)

    twist = Twist()
    twist.linear.x, twist.angular.z = 0.3, -0.5
    point = PointStamped()
    point.point.x = 230.0

    def publish_all() -> None:
        left.publish(_range(1.25))
        right.publish(_range(float('inf')))
        detection.publish(point)
        close.publish(Bool(data=False))
        cmd.publish(twist)

    def rows() -> int:
        return len(read_demonstrations(output)) if output.exists() else 0

    timer = ros.node.create_timer(0.05, publish_all)
    assert ros.spin_until(lambda: rows() >= 5, 20.0), recorder.output()
    ros.node.destroy_timer(timer)
    taken = rows()
    recorder.popen.send_signal(signal.SIGKILL)
    recorder.wait(timeout=10)

    data = read_demonstrations(output)
    assert len(data) >= taken
    np.testing.assert_allclose(data[-1], [125.0, 400.0, 230.0, 0.0, 0.3, -0.5])
    meta = read_metadata(output)
    assert meta['source'] == 'test_bench' and meta['time_step'] == 0.1
    assert meta['robot']['wheel_radius'] == 0.0325


def test_recorder_skips_rows_without_a_command(ros: RosHarness, tmp_path: Path) -> None:
    output = tmp_path / 'none.csv'
    recorder = ros.start('follower_planner', 'recorder',
                         params={'output_path': str(output), 'time_step': 0.1})
    left = ros.publisher('/range/left', Range, qos_profile_sensor_data)
    ros.wait_for_subscribers(left)
    assert ros.spin_until(lambda: 'row skipped' in recorder.output(), 15.0), recorder.output()
    assert len(read_demonstrations(output)) == 0
