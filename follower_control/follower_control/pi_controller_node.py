"""``pi_controller`` node: desired twist + measured twist -> wheel speed commands.

Subscribes /cmd_vel (desired v, omega) and /odom (measured v, omega); a timer at
``control_rate`` runs the PI law of eqs. 5-9 (follower_core.pi_controller) with dt from the node
clock (simulated time works), converts (v_c, omega_c) to wheel speeds by eq. 14
(follower_core.kinematics) and publishes /wheel/command and /cmd_vel_controlled.

Safety (ARCHITECTURE.md): no /cmd_vel for ``cmd_vel_timeout`` -> desired zero and integrators
reset; no (or non-finite) /odom for ``odom_timeout`` -> zero wheel command (never drive blind);
non-finite /cmd_vel -> treated as a stop; a zero wheel command is published on shutdown.
"""
from __future__ import annotations

import math
import signal
from typing import Any

import rclpy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_core import pi_controller as pi
from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds

# name: (default, description with units and range, (low, high))
PARAMETERS: dict[str, tuple[float, str, tuple[float, float]]] = {
    'kp_v': (pi.DEFAULT_KP_V, 'proportional gain of the v loop, eq. 5 (0..100)', (0.0, 100.0)),
    'ki_v': (pi.DEFAULT_KI_V, 'integral gain of the v loop, eq. 5, 1/s (0..1000)',
             (0.0, 1000.0)),
    'kp_omega': (pi.DEFAULT_KP_OMEGA, 'proportional gain of the omega loop, eq. 7 (0..100)',
                 (0.0, 100.0)),
    'ki_omega': (pi.DEFAULT_KI_OMEGA, 'integral gain of the omega loop, eq. 7, 1/s (0..1000)',
                 (0.0, 1000.0)),
    'max_correction_v': (pi.DEFAULT_MAX_CORRECTION_V,
                         'limit of |u_v| in m/s (0.001..100)', (0.001, 100.0)),
    'max_correction_omega': (pi.DEFAULT_MAX_CORRECTION_OMEGA,
                             'limit of |u_omega| in rad/s (0.001..100)', (0.001, 100.0)),
    'max_integral_v': (pi.DEFAULT_MAX_INTEGRAL_V,
                       'limit of |ki_v * integral(e_v)| in m/s, anti-windup clamp (0.001..100)',
                       (0.001, 100.0)),
    'max_integral_omega': (pi.DEFAULT_MAX_INTEGRAL_OMEGA,
                           'limit of |ki_omega * integral(e_omega)| in rad/s (0.001..100)',
                           (0.001, 100.0)),
    'control_rate': (50.0, 'rate of the control loop (eqs. 5-9) in Hz (1..1000)', (1.0, 1000.0)),
    'cmd_vel_timeout': (1.25, 'no /cmd_vel for this long (s) -> desired zero, integrators '
                              'reset (0.01..10); above the planner time step', (0.01, 10.0)),
    'odom_timeout': (0.5, 'no /odom for this long (s) -> zero wheel command (0.01..10)',
                     (0.01, 10.0)),
    # Robot description: same names and defaults as follower_bringup/config/robot.yaml.
    'wheel_radius': (0.0325, 'R, wheel radius in m (0.001..1.0)', (0.001, 1.0)),
    'wheel_separation': (0.099, 'L, distance between the wheel contact points in m (0.01..5.0)',
                         (0.01, 5.0)),
    'max_wheel_speed': (32.0, 'motor limit in rad/s (0.01..1000.0)', (0.01, 1000.0)),
    'max_linear_speed': (1.0, 'maximum linear speed in m/s (0.01..100.0)', (0.01, 100.0)),
    'max_angular_speed': (4.0, 'maximum angular speed in rad/s (0.01..100.0)', (0.01, 100.0)),
}
LEFT_JOINT, RIGHT_JOINT = 'left_wheel_joint', 'right_wheel_joint'


def _declare(node: Node, name: str, default: Any, description: str,
             value_range: tuple[float, float] | None) -> Any:
    descriptor = ParameterDescriptor(name=name, description=description)
    if value_range is not None:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(value_range[0]), to_value=float(value_range[1]), step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


def _finite(*values: float) -> bool:
    return all(math.isfinite(value) for value in values)


class PiControllerNode(Node):
    """Eqs. 5-9 and 14 between /cmd_vel, /odom and /wheel/command, with stale-input stops."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('pi_controller', **node_kwargs)
        p = {name: float(_declare(self, name, default, text, value_range))
             for name, (default, text, value_range) in PARAMETERS.items()}
        self.params = p
        self.controller = pi.VelocityPIController(
            p['kp_v'], p['ki_v'], p['kp_omega'], p['ki_omega'], p['max_linear_speed'],
            p['max_angular_speed'], p['max_correction_v'], p['max_correction_omega'],
            p['max_integral_v'], p['max_integral_omega'])
        self.kinematics = DiffDriveKinematics(p['wheel_radius'], p['wheel_separation'])
        self.desired = (0.0, 0.0)
        self.measured = (0.0, 0.0)
        self.last_cmd_time: Time | None = None
        self.last_odom_time: Time | None = None
        self.last_tick_time: Time | None = None
        self._stop_cause: str | None = None      # log each cause of a stop once
        self._cmd_stale = True
        self.cmd_subscription = self.create_subscription(
            Twist, '/cmd_vel', self._on_cmd_vel, QoSProfile(depth=10))
        # Best effort accepts both reliable and best-effort /odom publishers.
        self.odom_subscription = self.create_subscription(
            Odometry, '/odom', self._on_odom, qos_profile_sensor_data)
        self.wheel_publisher = self.create_publisher(JointState, '/wheel/command',
                                                     QoSProfile(depth=10))
        self.twist_publisher = self.create_publisher(Twist, '/cmd_vel_controlled',
                                                     QoSProfile(depth=10))
        self.timer = self.create_timer(1.0 / p['control_rate'], self._on_timer)
        self.get_logger().info(
            f"pi_controller: kp_v {p['kp_v']:g}, ki_v {p['ki_v']:g}, kp_omega "
            f"{p['kp_omega']:g}, ki_omega {p['ki_omega']:g} at {p['control_rate']:g} Hz")

    # -- inputs ---------------------------------------------------------------------------
    def _on_cmd_vel(self, message: Twist) -> None:
        v, omega = message.linear.x, message.angular.z
        if not _finite(v, omega):
            self.get_logger().warning(f'non-finite /cmd_vel (v={v}, omega={omega}): '
                                      'treated as stop', throttle_duration_sec=2.0)
            v, omega = 0.0, 0.0
            self.controller.reset()
        self.desired = (v, omega)
        self.last_cmd_time = self.get_clock().now()

    def _on_odom(self, message: Odometry) -> None:
        v, omega = message.twist.twist.linear.x, message.twist.twist.angular.z
        if not _finite(v, omega):
            self.get_logger().warning(f'non-finite /odom twist (v={v}, omega={omega}): '
                                      'ignored', throttle_duration_sec=2.0)
            return
        self.measured = (v, omega)
        self.last_odom_time = self.get_clock().now()

    # -- control loop ---------------------------------------------------------------------
    def _age(self, stamp: Time | None, now: Time) -> float:
        return math.inf if stamp is None else (now - stamp).nanoseconds * 1e-9

    def _on_timer(self) -> None:
        now = self.get_clock().now()
        if self.last_tick_time is None:
            dt = 1.0 / self.params['control_rate']
        else:
            dt = (now - self.last_tick_time).nanoseconds * 1e-9
        if dt <= 0.0:
            # Simulated time has not advanced (or jumped back): nothing to integrate over.
            if dt < 0.0:
                self.last_tick_time = now
            return
        self.last_tick_time = now
        if self._age(self.last_odom_time, now) > self.params['odom_timeout']:
            self._stop('no /odom for more than odom_timeout '
                       f"({self.params['odom_timeout']:g} s): wheels stopped, "
                       'not driving blind')
            return
        desired = self.desired
        if self._age(self.last_cmd_time, now) > self.params['cmd_vel_timeout']:
            if not self._cmd_stale:
                self.get_logger().info('no /cmd_vel for more than cmd_vel_timeout: desired '
                                       'twist zero, integrators reset')
                self._cmd_stale = True
            desired = (0.0, 0.0)
        else:
            self._cmd_stale = False
        if self._stop_cause is not None:
            self.get_logger().info(f'inputs are back, control resumes ({self._stop_cause})')
            self._stop_cause = None
        v_c, omega_c = self.controller.update(desired[0], desired[1], self.measured[0],
                                              self.measured[1], dt)          # eqs. 5-9
        if self._cmd_stale:
            # Held in reset while there is no command: braking towards zero must not wind up
            # the integrators and bias the first command that arrives.
            self.controller.reset()
        left, right = self.kinematics.wheel_speeds(v_c, omega_c)             # eq. 14
        left, right = limit_wheel_speeds(left, right, self.params['max_wheel_speed'])
        self._publish(left, right, v_c, omega_c, now)

    def _stop(self, cause: str) -> None:
        if self._stop_cause != cause:
            self.get_logger().warning(cause)
            self._stop_cause = cause
        self.controller.reset()
        self._publish(0.0, 0.0, 0.0, 0.0, self.get_clock().now())

    def _publish(self, left: float, right: float, v_c: float, omega_c: float,
                 now: Time) -> None:
        command = JointState()
        command.header.stamp = now.to_msg()
        command.name = [LEFT_JOINT, RIGHT_JOINT]
        command.velocity = [float(left), float(right)]
        self.wheel_publisher.publish(command)
        twist = Twist()
        twist.linear.x = float(v_c)
        twist.angular.z = float(omega_c)
        self.twist_publisher.publish(twist)

    def destroy_node(self) -> None:
        """Publish a zero wheel command, then go away (the motors must not keep running)."""
        try:
            self.timer.cancel()
            self._publish(0.0, 0.0, 0.0, 0.0, self.get_clock().now())
            # A reliable writer destroyed right after publish can drop the sample: wait until
            # the driver has it before the process goes away.
            self.wheel_publisher.wait_for_all_acked(Duration(seconds=1.0))
        except Exception as exc:  # noqa: BLE001 - shutting down: report, never mask destroy
            self.get_logger().error(f'could not publish the final zero wheel command: {exc}')
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the PI controller (Jazzy shape; SIGINT/SIGTERM leave the context up for the stop)."""
    # rclpy's own signal handler would shut the context down before destroy_node() could
    # publish the final zero command, so Ctrl-C is handled as a plain KeyboardInterrupt.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    node = None
    try:
        node = PiControllerNode()
        # Spin with a wall-clock timeout: on sim time with /clock gone, rclpy.spin() would
        # block in the wait set for ever and the Python Ctrl-C handler would never run.
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
