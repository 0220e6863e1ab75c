"""``odometry`` node: raw wheel encoder counters -> odom (paper eqs. 15-21).

Subscribes wheel/encoders (sensor_msgs/JointState, position = raw tick counters that wrap at
2**encoder_counter_bits, joints in any order), integrates the pose with
follower_core.odometry.EncoderOdometry using dt from consecutive header stamps, and publishes
odom (frame ``odom``, child ``base_link``, REP 105) with the measured twist. Topic names are
relative (the node runs under a namespace).

The twist is ``speed_estimate``: by default the motor-model observer
(follower_core.speed_estimate), which also needs the wheel speed commands: the node subscribes
wheel/command (the pi_controller's JointState velocities, rad/s) and holds the latest one; a
command older than ``wheel_command_timeout`` counts as zero, as the motor_driver stops the
motors then; a malformed one is skipped (logged). Before the first command the twist is the
tick difference. ``speed_estimate: ticks`` is the per-interval tick difference (averaged over
``velocity_rolling_window_size``).

Bad feedback never reaches odom:
- malformed messages (missing joints, non-finite or fractional counters) are logged
  (throttled) and skipped;
- a stamp that is not after the last one is dropped (odom stamps only go forward), and so is
  one more than ``MAX_STAMP_LEAD`` ahead of the node's clock; a last stamp that far ahead
  (the clock went back: sim_world restarted) is forgotten, so odometry goes on;
- a tick step beyond what the motors can do in the elapsed time (tick_plausibility_margin x
  max_wheel_speed x dt) is not integrated and not published; the fault is logged once per
  episode and published as a diagnostic_msgs/DiagnosticArray (level ERROR) on ``diagnostics``,
  with an OK status when plausible readings return (``follower_ros.diagnostics.StatusReporter``:
  on every change, otherwise once a second, so the current state is always on the topic);
- so is a wheel commanded at ``stall_speed`` or faster whose counter has not moved for
  ``stall_timeout`` (a dead encoder or a blocked wheel), until that wheel ticks or is no longer
  commanded: the pi_controller, without odom, stops the wheels after its odom_timeout, and its
  ResponseWatch holds them until the robot is asked to rest.

Parameters: follower_core.odometry.ODOMETRY_TABLE plus the robot rows of ROBOT_TABLE, all live
except the geometry (read-only).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_core.freshness import is_stale
from follower_core.odometry import (MAX_STAMP_LEAD, ODOMETRY_TABLE, UNOBSERVED_VARIANCE,
                                    EncoderOdometry, OdometryState)
from follower_core.parameters import merge, select
from follower_core.robot import ROBOT_TABLE
from follower_drivers.joint_state import wheel_values
from follower_ros.diagnostics import ERROR, OK, StatusReporter
from follower_ros.geometry import yaw_to_quaternion
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS, SENSOR_QOS
from follower_ros.runner import main_for

ROBOT_ROWS = ('wheel_radius', 'wheel_separation', 'ticks_per_revolution',
              'encoder_counter_bits', 'max_wheel_speed')
TABLE = merge(ODOMETRY_TABLE, select(ROBOT_TABLE, ROBOT_ROWS))
DIAGNOSTIC_NAME = 'odometry: wheel encoders'


class OdometryNode(Node):
    """EncoderOdometry between wheel/encoders and odom, with plausibility checks."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('odometry', **node_kwargs)
        self.params = declare_table(self, TABLE, apply=self._apply)
        p = self.params
        self.odometry = EncoderOdometry(
            p['wheel_radius'], p['wheel_separation'], p['ticks_per_revolution'],
            p['encoder_counter_bits'], p['velocity_rolling_window_size'],
            max_wheel_speed=p['max_wheel_speed'],
            plausibility_margin=p['tick_plausibility_margin'],
            speed_estimate=p['speed_estimate'], motor_time_constant=p['motor_time_constant'],
            stall_speed=p['stall_speed'], stall_timeout=p['stall_timeout'])
        self.last_command_time: Time | None = None
        self.command_stale = False
        self.last_stamp: Time | None = None
        self.fault: str | None = None            # set during an episode of implausible ticks
        self.rejected = 0                        # rejected readings since the start
        self.encoder_subscription = self.create_subscription(
            JointState, 'wheel/encoders', self._on_encoders, SENSOR_QOS)
        self.command_subscription = self.create_subscription(
            JointState, 'wheel/command', self._on_command, COMMAND_QOS)
        self.odom_publisher = self.create_publisher(Odometry, 'odom', COMMAND_QOS)
        self.status = StatusReporter(self, DIAGNOSTIC_NAME, hardware_id='wheel_encoders')
        self.get_logger().info(
            f"odometry: R {p['wheel_radius']:g} m, L {p['wheel_separation']:g} m, "
            f"N {p['ticks_per_revolution']} ticks/rev, "
            f"{p['encoder_counter_bits']}-bit counters, twist: {p['speed_estimate']}")

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Live changes: the window is resized, the plausibility limits are replaced."""
        if 'velocity_rolling_window_size' in changed:
            self.odometry.set_velocity_window(values['velocity_rolling_window_size'])
        self.odometry.max_wheel_speed = values['max_wheel_speed']
        self.odometry.plausibility_margin = values['tick_plausibility_margin']
        self.odometry.set_stall_check(values['stall_speed'], values['stall_timeout'])
        if changed & {'speed_estimate', 'motor_time_constant'}:
            self.odometry.set_speed_estimate(values['speed_estimate'],
                                             values['motor_time_constant'])
            self.last_command_time = None        # the observer waits for the next command

    def _on_command(self, message: JointState) -> None:
        p = self.params
        try:
            left, right = wheel_values(message.name, message.velocity, p['left_joint_name'],
                                       p['right_joint_name'], 'velocity')
            self.odometry.set_wheel_command(left, right)
        except (TypeError, ValueError) as exc:
            self.get_logger().warning(f'bad wheel/command message skipped: {exc}',
                                      throttle_duration_sec=2.0)
            return
        self.last_command_time = self.get_clock().now()
        self.command_stale = False

    def _check_command_age(self) -> None:
        """A wheel/command older than wheel_command_timeout is zero (the motors stopped)."""
        if self.last_command_time is None or self.command_stale:
            return
        age = (self.get_clock().now() - self.last_command_time).nanoseconds * 1e-9
        if is_stale(age, self.params['wheel_command_timeout']):
            self.odometry.set_wheel_command(0.0, 0.0)
            self.command_stale = True

    def _on_encoders(self, message: JointState) -> None:
        p = self.params
        try:
            left, right = wheel_values(message.name, message.position,
                                       p['left_joint_name'], p['right_joint_name'], 'position')
            stamp = Time.from_msg(message.header.stamp)
        except (TypeError, ValueError) as exc:
            self.get_logger().warning(f'bad wheel/encoders message skipped: {exc}',
                                      throttle_duration_sec=2.0)
            return
        now = self.get_clock().now()
        # Simulated time reads 0 until the first /clock message: nothing to compare with.
        lead = (stamp - now).nanoseconds * 1e-9 if now.nanoseconds > 0 else 0.0
        if lead > MAX_STAMP_LEAD:
            self.get_logger().warning(
                f'wheel/encoders stamp {stamp.nanoseconds * 1e-9:.3f} s is {lead:.3f} s ahead '
                'of the clock: not a sample time, dropped', throttle_duration_sec=2.0)
            return
        if self.last_stamp is not None and now.nanoseconds > 0 and \
                (self.last_stamp - now).nanoseconds * 1e-9 > MAX_STAMP_LEAD:
            self.get_logger().warning(
                'the clock went back since the last wheel/encoders reading: the time base '
                'restarts from this one')
            self.last_stamp = None
        if self.last_stamp is not None and stamp <= self.last_stamp:
            self.get_logger().warning(
                f'wheel/encoders stamp {stamp.nanoseconds * 1e-9:.3f} s is not after the last '
                f'one ({self.last_stamp.nanoseconds * 1e-9:.3f} s): dropped',
                throttle_duration_sec=2.0)
            return
        dt = float('nan') if self.last_stamp is None else \
            (stamp - self.last_stamp).nanoseconds * 1e-9
        self._check_command_age()
        try:
            state = self.odometry.update(left, right, dt)
        except (TypeError, ValueError) as exc:
            self.get_logger().warning(f'bad wheel/encoders message skipped: {exc}',
                                      throttle_duration_sec=2.0)
            return
        first = self.last_stamp is None
        self.last_stamp = stamp
        if self.odometry.last_fault is not None:
            self._report_fault(self.odometry.last_fault, stamp)
            return
        if self.fault is not None:
            self.get_logger().info('plausible wheel/encoders readings again: odometry resumes')
            self.fault = None
        self._report(OK, 'plausible encoder readings', stamp)
        if not first:
            self.odom_publisher.publish(self._to_message(state, message))

    def _report_fault(self, reason: str, stamp: Time) -> None:
        self.rejected += 1
        if self.fault is None:
            self.get_logger().error(f'{reason}; odom is not published for it')
        self.fault = reason
        self._report(ERROR, reason, stamp)

    def _report(self, level: bytes, text: str, stamp: Time) -> None:
        self.status.report(level, text, stamp.nanoseconds * 1e-9,
                           [('rejected_readings', str(self.rejected))])

    def _to_message(self, state: OdometryState, encoders: JointState) -> Odometry:
        p = self.params
        message = Odometry()
        message.header.stamp = encoders.header.stamp
        message.header.frame_id = p['odom_frame_id']
        message.child_frame_id = p['base_frame_id']
        message.pose.pose.position.x = state.x
        message.pose.pose.position.y = state.y
        message.pose.pose.orientation = yaw_to_quaternion(state.theta)
        message.pose.covariance = _diagonal(p['pose_covariance_diagonal'])
        message.twist.twist.linear.x = state.v
        message.twist.twist.angular.z = state.omega
        # From the tick quantisation; an unmeasured zero before any usable interval.
        v_variance, omega_variance = (self.odometry.twist_variance()
                                      or (UNOBSERVED_VARIANCE, UNOBSERVED_VARIANCE))
        # Nonholonomic base: no sideways speed (a tiny variance, not zero, keeps it invertible).
        message.twist.covariance = _diagonal([v_variance, 1e-6, UNOBSERVED_VARIANCE,
                                              UNOBSERVED_VARIANCE, UNOBSERVED_VARIANCE,
                                              omega_variance])
        return message


def _diagonal(variances: Sequence[float]) -> list[float]:
    matrix = [0.0] * 36
    for index, value in enumerate(variances):
        matrix[7 * index] = float(value)
    return matrix


main = main_for(OdometryNode, 'odometry')


if __name__ == '__main__':
    main()
