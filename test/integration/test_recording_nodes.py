"""Section 5.2 tooling: keyboard teleop publishes /cmd_vel, the recorder writes the rows."""
from __future__ import annotations

import fcntl
import os
import pty
import select
import signal
import subprocess
import termios
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, Twist
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from conftest import RosHarness, executable_path
from follower_core.recording import read_demonstrations, read_metadata


def _take_terminal() -> None:
    """In the child: make the pty on stdin the controlling terminal of the new session, so the
    line discipline turns a typed Ctrl-C into SIGINT, as in a real terminal."""
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


@pytest.mark.parametrize('stop', ['ctrl-c', 'sigterm', 'hang-up'])
def test_teleop_keys_drive_cmd_vel_params_are_live_and_a_stop_sends_zero(
        ros: RosHarness, stop: str) -> None:
    received = ros.subscribe('/cmd_vel', Twist)
    controller, terminal = pty.openpty()
    before = termios.tcgetattr(controller)
    process = subprocess.Popen([str(executable_path('follower_planner', 'teleop_keyboard'))],
                               stdin=terminal, stdout=terminal, stderr=terminal, env=ros.env,
                               start_new_session=True, preexec_fn=_take_terminal)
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
        # Live parameters (SetParameters, as ros2 param set): the next command uses them.
        (result,) = ros.set_parameters('/teleop_keyboard', {'speed': 0.5})
        assert result.successful, result.reason
        assert ros.spin_until(lambda: received[-1].linear.x == 0.5, 10.0)
        (result,) = ros.set_parameters('/teleop_keyboard', {'max_linear_speed': 0.1})
        assert result.successful, result.reason
        assert ros.spin_until(lambda: received[-1].linear.x == pytest.approx(0.1), 10.0)
        (bad,) = ros.set_parameters('/teleop_keyboard', {'publish_rate': 0.0})
        assert not bad.successful and 'out of range' in bad.reason
        count = len(received)
        if stop == 'ctrl-c':
            os.write(controller, b'\x03')               # typed Ctrl-C (cbreak keeps ISIG)
        elif stop == 'sigterm':
            process.send_signal(signal.SIGTERM)
        else:
            os.close(controller)                       # the terminal window is closed
            controller = None
        assert process.wait(timeout=15) == 0
        assert ros.spin_until(lambda: len(received) > count and received[-1].linear.x == 0.0,
                              5.0)
        assert received[-1].linear.x == 0.0 and received[-1].angular.z == 0.0
        if controller is None:
            return
        after = termios.tcgetattr(controller)
        assert after[3] & (termios.ICANON | termios.ECHO) == \
            before[3] & (termios.ICANON | termios.ECHO), 'terminal mode not restored'
        output = b''
        while select.select([controller], [], [], 0.0)[0]:
            try:
                chunk = os.read(controller, 65536)
            except OSError:
                break
            if not chunk:
                break
            output += chunk
        assert b'Traceback' not in output, output.decode(errors='replace')
    finally:
        if process.poll() is None:
            process.kill()
        if controller is not None:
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


def test_recorder_timeouts_are_live_and_the_sidecar_facts_read_only(ros: RosHarness,
                                                                    tmp_path: Path) -> None:
    output = tmp_path / 'live.csv'
    recorder = ros.start('follower_planner', 'recorder', with_robot_yaml=True,
                         params={'output_path': str(output), 'time_step': 0.1})
    left = ros.publisher('/range/left', Range, qos_profile_sensor_data)
    right = ros.publisher('/range/right', Range, qos_profile_sensor_data)
    close = ros.publisher('/ball/close', Bool)
    cmd = ros.publisher('/cmd_vel', Twist)
    for publisher in (left, right, close, cmd):
        ros.wait_for_subscribers(publisher)
    live = {'cmd': True, 'left': True}

    def publish_all() -> None:
        if live['left']:
            left.publish(_range(1.0))
        right.publish(_range(2.0))
        close.publish(Bool(data=False))
        if live['cmd']:
            cmd.publish(Twist())

    def rows() -> int:
        return len(read_demonstrations(output)) if output.exists() else 0

    def stalls(silent: str, timeout: float) -> int:
        """Silence one input; wait past its timeout; check no row is taken; return the count."""
        live[silent] = False
        ros.spin_for(timeout + 0.3)
        count = rows()
        ros.spin_for(0.5)
        assert rows() == count, f'rows still taken without {silent}\n{recorder.output()}'
        return count

    ros.node.create_timer(0.05, publish_all)
    assert ros.spin_until(lambda: rows() >= 3, 20.0), recorder.output()
    # No cmd_vel for longer than cmd_vel_timeout (1 s): rows stop; a longer timeout set at run
    # time makes the last command recent again and rows resume.
    count = stalls('cmd', 1.0)
    (result,) = ros.set_parameters('/recorder', {'cmd_vel_timeout': 60.0})
    assert result.successful, result.reason
    assert ros.spin_until(lambda: rows() > count + 2, 10.0), recorder.output()
    # The same for a silent sonar and sensor_timeout.
    count = stalls('left', 1.0)
    (result,) = ros.set_parameters('/recorder', {'sensor_timeout': 60.0})
    assert result.successful, result.reason
    assert ros.spin_until(lambda: rows() > count + 2, 10.0), recorder.output()
    # What the sidecar states cannot change under it.
    for name, value in (('output_path', str(tmp_path / 'other.csv')), ('time_step', 0.2),
                        ('wheel_radius', 0.05), ('max_linear_speed', 0.5)):
        (refused,) = ros.set_parameters('/recorder', {name: value})
        assert not refused.successful and 'read-only' in refused.reason.lower(), name
    assert read_metadata(output)['time_step'] == 0.1
    assert not (tmp_path / 'other.csv').exists()
