"""``odometry`` node: raw wheel encoder counters -> /odom (paper eqs. 15-21).

Subscribes /wheel/encoders (sensor_msgs/JointState, position = raw tick counters that wrap at
2**encoder_counter_bits, joints in any order), integrates the pose with
follower_core.odometry.EncoderOdometry using dt from consecutive header stamps, and publishes
/odom (frame ``odom``, child ``base_link``, REP 105) with the measured twist. Malformed messages
(missing joints, non-finite or fractional counters) are logged (throttled) and skipped.
"""
from __future__ import annotations

import math
from typing import Sequence

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_core.odometry import EncoderOdometry, OdometryState
from follower_drivers.joint_state import wheel_values
from follower_drivers.node_main import exit_with, run_node
from follower_drivers.parameters import declare, declare_robot_parameters

# Variance for the components a planar odometry does not observe (z, roll, pitch, and their
# rates): large, so that a fusing filter ignores them.
UNOBSERVED_VARIANCE = 1e6


def yaw_to_quaternion(theta: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by theta about z (REP 103: counter-clockwise positive)."""
    return 0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0)


class OdometryNode(Node):
    """EncoderOdometry between /wheel/encoders and /odom."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('odometry', **node_kwargs)
        robot = declare_robot_parameters(self, ['wheel_radius', 'wheel_separation',
                                                'ticks_per_revolution', 'encoder_counter_bits'])
        self.left_joint = declare(self, 'left_joint_name', 'left_wheel_joint',
                                  'joint name of the left wheel in /wheel/encoders')
        self.right_joint = declare(self, 'right_joint_name', 'right_wheel_joint',
                                   'joint name of the right wheel in /wheel/encoders')
        self.odom_frame = declare(self, 'odom_frame_id', 'odom', 'frame of the pose (REP 105)')
        self.base_frame = declare(self, 'base_frame_id', 'base_link',
                                  'child frame of /odom, the robot body (REP 105)')
        self.pose_variance = declare(
            self, 'pose_covariance_diagonal', [1e-3, 1e-3, UNOBSERVED_VARIANCE,
                                               UNOBSERVED_VARIANCE, UNOBSERVED_VARIANCE, 1e-2],
            'variances of x, y, z (m^2), roll, pitch, yaw (rad^2) of the pose; the twist '
            'variances are computed from the tick quantisation')
        if len(self.pose_variance) != 6 or not all(
                math.isfinite(v) and v >= 0.0 for v in self.pose_variance):
            raise ValueError('pose_covariance_diagonal must be 6 finite numbers >= 0, got '
                             f'{list(self.pose_variance)}')
        velocity_window = declare(
            self, 'velocity_rolling_window_size', 1,
            'number of encoder intervals the twist is averaged over (1 = per message, the '
            "paper's estimate; larger is smoother but lags, see docs/control.md)", (1, 100))
        self.odometry = EncoderOdometry(robot['wheel_radius'], robot['wheel_separation'],
                                        robot['ticks_per_revolution'],
                                        robot['encoder_counter_bits'], velocity_window)
        self.last_stamp: Time | None = None
        self.encoder_subscription = self.create_subscription(
            JointState, '/wheel/encoders', self._on_encoders, qos_profile_sensor_data)
        self.odom_publisher = self.create_publisher(Odometry, '/odom', QoSProfile(depth=10))
        self.get_logger().info(
            f"odometry: R {robot['wheel_radius']:g} m, L {robot['wheel_separation']:g} m, "
            f"N {robot['ticks_per_revolution']} ticks/rev, "
            f"{robot['encoder_counter_bits']}-bit counters")

    def _on_encoders(self, message: JointState) -> None:
        try:
            left, right = wheel_values(message.name, message.position,
                                       self.left_joint, self.right_joint, 'position')
            stamp = Time.from_msg(message.header.stamp)
            dt = math.nan if self.last_stamp is None else \
                (stamp - self.last_stamp).nanoseconds * 1e-9
            state = self.odometry.update(left, right, dt)
        except (TypeError, ValueError) as exc:
            self.get_logger().warning(f'bad /wheel/encoders message skipped: {exc}',
                                      throttle_duration_sec=2.0)
            return
        first = self.last_stamp is None
        self.last_stamp = stamp
        if not first:
            self.odom_publisher.publish(self._to_message(state, message))

    def _to_message(self, state: OdometryState, encoders: JointState) -> Odometry:
        message = Odometry()
        message.header.stamp = encoders.header.stamp
        message.header.frame_id = self.odom_frame
        message.child_frame_id = self.base_frame
        message.pose.pose.position.x = state.x
        message.pose.pose.position.y = state.y
        q = message.pose.pose.orientation
        q.x, q.y, q.z, q.w = yaw_to_quaternion(state.theta)
        message.pose.covariance = _diagonal(self.pose_variance)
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


def main(args: list[str] | None = None) -> None:
    """Run the odometry node; exit status 1 on invalid parameters."""
    exit_with(run_node('odometry', OdometryNode, args))


if __name__ == '__main__':
    main()
