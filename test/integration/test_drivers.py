"""The driver executables and nodes: camera on real footage, failing backends, motor safety."""
from __future__ import annotations

import math
import statistics

import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState

from conftest import REAL_VIDEO, RosHarness, package_config
from follower_drivers.backends import MotorBackend
from follower_drivers.motor_driver_node import MotorDriverNode

VIDEO = str(REAL_VIDEO)


def test_camera_publishes_320x240_bgr8_frames_at_the_frame_rate(ros: RosHarness) -> None:
    frames = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    ros.start('follower_drivers', 'camera',
              param_files=(package_config('follower_drivers', 'camera.yaml'),),
              params={'backend': 'video', 'video_path': VIDEO, 'frame_rate': 15.0})
    ros.wait_for_publishers('/camera/image_raw')
    ros.wait_for_messages(frames, 16, timeout=20.0)
    first = frames[-1]
    assert (first.width, first.height, first.encoding) == (320, 240, 'bgr8')
    assert first.step == 320 * 3 and len(first.data) == 320 * 240 * 3
    assert first.header.frame_id == 'camera_link'
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in frames]
    spacing = statistics.median(b - a for a, b in zip(stamps, stamps[1:]))
    assert spacing == pytest.approx(1.0 / 15.0, rel=0.15)
    # The 16:9 footage is centre-cropped, not letterboxed: the top and bottom rows hold image
    # content (not uniform black bars).
    rows = bytes(first.data)
    assert len(set(rows[:320 * 3])) > 10 and len(set(rows[-320 * 3:])) > 10


def test_camera_with_a_missing_video_file_exits_1_with_a_clear_message(ros: RosHarness) -> None:
    process = ros.start('follower_drivers', 'camera',
                        params={'backend': 'video', 'video_path': '/nonexistent/ball.avi'})
    assert process.wait(timeout=20.0) == 1, process.output()
    assert "video file '/nonexistent/ball.avi' does not exist" in process.output()


def test_camera_with_a_missing_webcam_exits_1(ros: RosHarness) -> None:
    process = ros.start('follower_drivers', 'camera',
                        params={'backend': 'v4l2', 'device': '/dev/video99'})
    assert process.wait(timeout=20.0) == 1, process.output()
    assert 'camera device /dev/video99 not found' in process.output()


@pytest.mark.parametrize('executable', ['ultrasonic', 'motor_driver'])
def test_gpio_backend_without_a_gpio_chip_exits_1_in_one_line(ros: RosHarness,
                                                              executable: str) -> None:
    # This machine has no /dev/gpiochip9: the real gpiod backend must say so and stop.
    pin = 'left_trigger_pin' if executable == 'ultrasonic' else 'left_encoder_a'
    process = ros.start('follower_drivers', executable, with_robot_yaml=True,
                        param_files=(package_config('follower_drivers', f'{executable}.yaml'),),
                        params={'backend': 'gpio', pin: 'gpiochip9:4'})
    assert process.wait(timeout=20.0) == 1, process.output()
    fatal = [line for line in process.output().splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and f'{executable} cannot start' in fatal[0], process.output()
    assert 'GPIO chip /dev/gpiochip9 not found' in fatal[0]
    assert 'Traceback' not in process.output()


class RecordingMotors(MotorBackend):
    """A motor backend that remembers the set-points and counts ticks like an encoder."""

    def __init__(self) -> None:
        self.commands: list[tuple[float, float]] = []
        self.ticks = (65530, 7)

    def set_wheel_velocity(self, left: float, right: float) -> None:
        self.commands.append((left, right))

    def read_ticks(self) -> tuple[int, int]:
        return self.ticks

    @property
    def last(self) -> tuple[float, float]:
        return self.commands[-1]


def _command(left: float, right: float, names=('left_wheel_joint', 'right_wheel_joint')):
    return JointState(name=list(names), velocity=[left, right])


@pytest.fixture
def motor_driver(ros: RosHarness):
    """An in-process motor_driver on the test's domain with a recording backend."""
    from rclpy.parameter import Parameter
    motors = RecordingMotors()
    node = MotorDriverNode(backend=motors, context=ros.context, parameter_overrides=[
        Parameter('max_wheel_speed', value=20.0), Parameter('command_timeout', value=0.3)])
    ros.executor.add_node(node)
    command = ros.publisher('/wheel/command', JointState)
    ros.wait_for_subscribers(command)
    yield node, motors, command
    if node in ros.executor.get_nodes():
        ros.executor.remove_node(node)
        node.destroy_node()


def test_motor_driver_applies_limits_and_stops_on_bad_or_stale_commands(
        ros: RosHarness, motor_driver) -> None:
    node, motors, command = motor_driver
    assert motors.last == (0.0, 0.0)             # stopped from the start

    command.publish(_command(5.0, -3.0))
    assert ros.spin_until(lambda: motors.last == (5.0, -3.0), 5.0), motors.commands

    # Too fast: both wheels scaled by one factor (the turning radius is kept).
    command.publish(_command(40.0, 20.0))
    assert ros.spin_until(lambda: motors.last == pytest.approx((20.0, 10.0)), 5.0)

    command.publish(_command(5.0, 5.0))
    assert ros.spin_until(lambda: motors.last == (5.0, 5.0), 5.0)
    command.publish(_command(math.nan, 5.0))
    assert ros.spin_until(lambda: motors.last == (0.0, 0.0), 5.0), 'NaN did not stop'

    command.publish(_command(5.0, 5.0))
    assert ros.spin_until(lambda: motors.last == (5.0, 5.0), 5.0)
    command.publish(_command(5.0, 5.0, names=('left_wheel_joint', 'caster')))
    assert ros.spin_until(lambda: motors.last == (0.0, 0.0), 5.0), 'missing joint did not stop'

    # Commands stop arriving: after command_timeout (0.3 s) the wheels stop by themselves.
    command.publish(_command(4.0, 4.0))
    assert ros.spin_until(lambda: motors.last == (4.0, 4.0), 5.0)
    assert ros.spin_until(lambda: motors.last == (0.0, 0.0), 5.0), 'stale command kept running'


def test_motor_driver_publishes_raw_ticks_and_stops_on_shutdown(ros: RosHarness,
                                                                motor_driver) -> None:
    node, motors, command = motor_driver
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    ros.wait_for_messages(encoders, 3)
    assert list(encoders[-1].name) == ['left_wheel_joint', 'right_wheel_joint']
    assert list(encoders[-1].position) == [65530.0, 7.0]     # raw counters, not radians

    command.publish(_command(6.0, 6.0))
    assert ros.spin_until(lambda: motors.last == (6.0, 6.0), 5.0)
    ros.executor.remove_node(node)
    node.destroy_node()
    assert motors.last == (0.0, 0.0)
