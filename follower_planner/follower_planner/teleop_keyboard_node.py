"""teleop_keyboard: drive the robot from the terminal, publishing /cmd_vel in place of the planner.

Section 5.2: demonstrations are recorded while a person drives the robot by hand. Run this
instead of the planner (with pi_controller, drivers and the recorder), in a real terminal:

    ros2 run follower_planner teleop_keyboard

The key layout is teleop_twist_keyboard's (follower_core.teleop). Ctrl-C stops the robot.
"""
from __future__ import annotations

import os
import select
import sys
import termios
import tty

import rclpy
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from follower_core.teleop import HELP, KeyTeleop


def _float_param(node: Node, name: str, default: float, description: str,
                 low: float, high: float) -> float:
    node.declare_parameter(name, default, ParameterDescriptor(
        description=description,
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high)]))
    return float(node.get_parameter(name).value)


class TeleopKeyboard(Node):
    """Reads single key presses from a terminal and publishes the resulting Twist."""

    def __init__(self, terminal_fd: int) -> None:
        super().__init__('teleop_keyboard')
        self.teleop = KeyTeleop(
            speed=_float_param(self, 'speed', 0.25, 'initial linear speed step, m/s', 0.0, 1.0),
            turn=_float_param(self, 'turn', 1.0, 'initial angular speed step, rad/s', 0.0, 10.0),
            max_linear_speed=_float_param(self, 'max_linear_speed', 1.0,
                                          'upper bound of |v|, m/s (section 5.4)', 0.0, 5.0),
            max_angular_speed=_float_param(self, 'max_angular_speed', 4.0,
                                           'upper bound of |omega|, rad/s', 0.0, 20.0))
        rate = _float_param(self, 'publish_rate', 10.0, '/cmd_vel publish rate, Hz', 0.5, 100.0)
        self.terminal_fd = terminal_fd
        self.publisher = self.create_publisher(Twist, '/cmd_vel', 10)
        self.create_timer(1.0 / rate, self.tick)
        self.get_logger().info('\n' + HELP)

    def tick(self) -> None:
        while select.select([self.terminal_fd], [], [], 0.0)[0]:
            key = os.read(self.terminal_fd, 1).decode('utf-8', errors='ignore')
            if key == '\x03':                       # Ctrl-C arrives as a byte in raw mode
                raise KeyboardInterrupt
            if self.teleop.press(key):
                v, omega = self.teleop.command
                self.get_logger().info(f'v {v:+.2f} m/s  omega {omega:+.2f} rad/s  '
                                       f'(steps {self.teleop.speed:.2f}, {self.teleop.turn:.2f})')
        self.publish(*self.teleop.command)

    def publish(self, v: float, omega: float) -> None:
        message = Twist()
        message.linear.x = v
        message.angular.z = omega
        self.publisher.publish(message)


def main(args: list[str] | None = None) -> int:
    if not sys.stdin.isatty():
        print('teleop_keyboard: needs an interactive terminal on standard input', file=sys.stderr)
        return 1
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    # Our own Ctrl-C handling: rclpy's handler would invalidate the context before the final
    # zero command could be published.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = TeleopKeyboard(fd)
    try:
        tty.setcbreak(fd)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        node.publish(0.0, 0.0)                       # never leave the robot driving
        # Destroying a reliable writer right after publish can drop the sample (seen in CI):
        # wait until every subscriber has acknowledged the stop.
        node.publisher.wait_for_all_acked(Duration(seconds=1.0))
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
