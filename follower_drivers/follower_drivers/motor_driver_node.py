"""``motor_driver`` node: wheel velocity set-points in, raw encoder counters out.

Subscribes /wheel/command (sensor_msgs/JointState, velocity in rad/s by joint name, the output
of eq. 14) and drives the motors through its backend; publishes /wheel/encoders with
position = the raw hardware tick counters (eqs. 15-17 work on ticks; the odometry handles the
wrap). Safety (ARCHITECTURE.md): the wheels stop on a stale command (``command_timeout``), on a
malformed or non-finite command, and when the node shuts down.
"""
from __future__ import annotations

from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_drivers.backends import MotorBackend, make_motor_backend
from follower_drivers.joint_state import wheel_values
from follower_drivers.node_main import exit_with, run_node
from follower_drivers.parameters import declare, declare_robot_parameters


def limit_wheel_speeds(left: float, right: float, max_wheel_speed: float) -> tuple[float, float]:
    """Scale both wheels by one factor so that neither exceeds the motor limit.

    A common factor keeps the ratio of the wheel speeds and so the turning radius of eqs. 12-14;
    clipping each wheel on its own would bend the path (the paper does not say which it does).
    """
    fastest = max(abs(left), abs(right))
    if fastest <= max_wheel_speed:
        return left, right
    scale = max_wheel_speed / fastest
    return left * scale, right * scale


class MotorDriverNode(Node):
    """Applies wheel commands with a watchdog and publishes the encoder counters."""

    def __init__(self, backend: MotorBackend | None = None, **node_kwargs) -> None:
        super().__init__('motor_driver', **node_kwargs)
        backend_name = declare(self, 'backend', 'gpio',
                               'motor hardware: sim (inside sim_world); real hardware backends '
                               '(e.g. gpio) are not implemented on this machine')
        self.max_wheel_speed = declare_robot_parameters(self, ['max_wheel_speed'])[
            'max_wheel_speed']
        self.command_timeout = declare(self, 'command_timeout', 0.5,
                                       'stop the wheels when no command arrived for this long, '
                                       's (0.01..10.0)', (0.01, 10.0))
        self.encoder_rate = declare(self, 'encoder_rate', 50.0,
                                    'publishing rate of /wheel/encoders in Hz (1.0..1000.0)',
                                    (1.0, 1000.0))
        self.left_joint = declare(self, 'left_joint_name', 'left_wheel_joint',
                                  'joint name of the left wheel')
        self.right_joint = declare(self, 'right_joint_name', 'right_wheel_joint',
                                   'joint name of the right wheel')
        if backend is None:
            backend = make_motor_backend(backend_name)
        self.backend = backend
        self.backend.stop()
        self.command = (0.0, 0.0)
        self.last_command_time: Time | None = None
        self._timed_out = False
        self.command_subscription = self.create_subscription(
            JointState, '/wheel/command', self._on_command, QoSProfile(depth=10))
        self.encoder_publisher = self.create_publisher(JointState, '/wheel/encoders',
                                                       qos_profile_sensor_data)
        self.encoder_timer = self.create_timer(1.0 / self.encoder_rate, self._publish_encoders)
        self.watchdog_timer = self.create_timer(min(0.05, self.command_timeout / 5.0),
                                                self._check_timeout)
        self.get_logger().info(
            f'motor_driver: {backend_name} backend, |wheel| <= {self.max_wheel_speed:g} rad/s, '
            f'timeout {self.command_timeout:g} s, encoders at {self.encoder_rate:g} Hz')

    def _apply(self, left: float, right: float) -> None:
        self.command = (left, right)
        self.backend.set_wheel_velocity(left, right)

    def stop(self) -> None:
        """Stop both wheels now."""
        self._apply(0.0, 0.0)

    def _on_command(self, message: JointState) -> None:
        try:
            left, right = wheel_values(message.name, message.velocity, self.left_joint,
                                       self.right_joint, 'velocity')
        except (TypeError, ValueError) as exc:
            self.stop()
            self.last_command_time = None
            self.get_logger().warning(f'bad wheel command, wheels stopped: {exc}',
                                      throttle_duration_sec=2.0)
            return
        limited = limit_wheel_speeds(left, right, self.max_wheel_speed)
        if limited != (left, right):
            self.get_logger().warning(
                f'wheel command ({left:.2f}, {right:.2f}) rad/s exceeds max_wheel_speed '
                f'{self.max_wheel_speed:g}: scaled down', throttle_duration_sec=5.0)
        self.last_command_time = self.get_clock().now()
        if self._timed_out:
            self.get_logger().info('wheel commands are back')
            self._timed_out = False
        self._apply(*limited)

    def _check_timeout(self) -> None:
        if self.last_command_time is None:
            return
        age = (self.get_clock().now() - self.last_command_time).nanoseconds * 1e-9
        if age > self.command_timeout:
            self.stop()
            self.last_command_time = None
            if not self._timed_out:
                self.get_logger().warning(
                    f'no wheel command for {age:.2f} s (> command_timeout '
                    f'{self.command_timeout:g} s): wheels stopped')
                self._timed_out = True

    def _publish_encoders(self) -> None:
        try:
            left, right = self.backend.read_ticks()
        except (OSError, RuntimeError, ValueError) as exc:
            self.get_logger().warning(f'encoder read failed: {exc}', throttle_duration_sec=5.0)
            return
        message = JointState()
        message.header.stamp = self.get_clock().now().to_msg()
        message.name = [self.left_joint, self.right_joint]
        message.position = [float(left), float(right)]
        self.encoder_publisher.publish(message)

    def destroy_node(self) -> None:
        """Stop the wheels before the node goes away."""
        try:
            self.backend.close()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the motor driver; exit status 1 when its backend is not available."""
    exit_with(run_node('motor_driver', MotorDriverNode, args))


if __name__ == '__main__':
    main()
