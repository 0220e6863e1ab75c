"""odometry node: a published tick sequence (straight line, then a turn) -> the right /odom."""
from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time as TimeMsg
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config

R, L, N = 0.0325, 0.099, 192      # follower_bringup/config/robot.yaml
TICK = 2 * math.pi * R / N        # m per tick (eqs. 16-17)
WRAP = 1 << 16


def _encoders(t: float, left: float, right: float, order: int = 1) -> JointState:
    message = JointState()
    message.header.stamp = TimeMsg(sec=int(t), nanosec=int(round((t % 1.0) * 1e9)))
    names = ['left_wheel_joint', 'right_wheel_joint']
    positions = [float(left), float(right)]
    message.name = names[::order]          # joints in either order (ARCHITECTURE.md)
    message.position = positions[::order]
    return message


def _plan() -> list[tuple[float, int, int]]:
    """(t, left, right) counters: 0.5 m straight at 0.25 m/s, then +90 deg on the spot."""
    samples = []
    straight = round(0.5 / TICK)                 # 470 ticks
    turn = round(math.pi / 2 * L / 2 / TICK)     # 73 ticks per wheel, opposite ways
    start = WRAP - 200                           # the counters cross 2**16 on the way
    steps = 100
    for k in range(steps + 1):
        ticks = start + straight * k // steps
        samples.append((0.02 * k, ticks % WRAP, ticks % WRAP))
    for k in range(1, 51):
        d = turn * k // 50
        samples.append((0.02 * (steps + k), (start + straight - d) % WRAP,
                        (start + straight + d) % WRAP))
    return samples


@pytest.mark.parametrize('window', [None, 5])
def test_tick_sequence_of_a_line_and_a_turn_gives_the_pose(ros: RosHarness,
                                                           window: int | None) -> None:
    """window None: the shipped odometry.yaml (per-message twist); 5: a rolling window."""
    process = ros.start('follower_drivers', 'odometry', with_robot_yaml=True,
                        param_files=(package_config('follower_drivers', 'odometry.yaml'),),
                        params={} if window is None else
                        {'velocity_rolling_window_size': window})
    window_time = 0.02 * (window or 1)
    odom = ros.subscribe('/odom', Odometry)
    encoders = ros.publisher('/wheel/encoders', JointState, qos_profile_sensor_data)
    ros.wait_for_subscribers(encoders)
    ros.wait_for_publishers('/odom')

    samples = _plan()
    # The first message the node receives only latches the counters (and best-effort messages
    # sent before both ends matched are lost): hold the start until /odom shows it is latched.
    t0, left0, right0 = samples[0]

    def latched() -> bool:
        encoders.publish(_encoders(t0, left0, right0))
        return bool(odom)

    assert ros.spin_until(latched, 10.0), ros.process_outputs()
    for index, (t, left, right) in enumerate(samples):
        encoders.publish(_encoders(t, left, right, order=1 if index % 2 else -1))
        if index == 60:                                  # a malformed message is skipped
            bad = _encoders(t + 0.01, math.nan, right)
            encoders.publish(bad)
            missing = _encoders(t + 0.01, left, right)
            missing.name = ['left_wheel_joint', 'caster']
            encoders.publish(missing)
        ros.spin_for(0.005)
    # Sensor-data QoS is best effort: repeat the last sample (robot at rest) until it is seen.
    t_end, left, right = samples[-1]

    def final_seen() -> bool:
        encoders.publish(_encoders(t_end + 0.02, left, right))
        return bool(odom) and odom[-1].header.stamp.sec * 1.0 + \
            odom[-1].header.stamp.nanosec * 1e-9 >= t_end + 0.019

    assert ros.spin_until(final_seen, 10.0), ros.process_outputs()
    last = odom[-1]
    assert last.header.frame_id == 'odom'
    assert last.child_frame_id == 'base_link'
    pose = last.pose.pose
    assert pose.position.x == pytest.approx(0.5, abs=2 * TICK)
    assert pose.position.y == pytest.approx(0.0, abs=2 * TICK)
    theta = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
    assert theta == pytest.approx(math.pi / 2, abs=2 * TICK / L)
    assert last.twist.twist.linear.x == 0.0              # at rest after the turn
    assert last.pose.covariance[0] > 0.0 and last.twist.covariance[35] > 0.0
    # While driving straight, the measured speed is the commanded 0.25 m/s, to within one tick
    # per velocity window; the twist variance says so.
    moving = [m for m in odom if m.header.stamp.sec == 1 and m.header.stamp.nanosec < 9e8]
    assert moving, 'no /odom during the straight segment'
    assert all(abs(m.twist.twist.linear.x - 0.25) <= TICK / window_time + 1e-9 for m in moving)
    assert moving[-1].twist.covariance[0] == pytest.approx(TICK ** 2 / (24 * window_time ** 2))
    assert 'bad /wheel/encoders message skipped' in process.output()
