"""teleop_keyboard: drive the robot from the terminal, publishing cmd_vel in place of the planner.

Section 5.2: demonstrations are recorded while a person drives the robot by hand. Run this
instead of the planner (with pi_controller, drivers and the recorder), in a real terminal:

    ros2 run follower_planner teleop_keyboard

The key layout is teleop_twist_keyboard's (follower_core.teleop). The terminal is put in cbreak
mode (keys arrive one by one, unechoed; ISIG stays on), so Ctrl-C is the terminal's SIGINT and
follower_ros.runner turns it into a clean stop: the zero twist is delivered
(follower_ros.shutdown.publish_final), the terminal restored, exit status 0. SIGTERM and a
closed terminal (SIGHUP, or end of input) do the same. Parameters
(follower_core.teleop.TELEOP_TABLE and the robot's speed limits) are live.
"""
from __future__ import annotations

import os
import select
import signal
import sys
import termios
import tty
from typing import Any

from geometry_msgs.msg import Twist
from rclpy.node import Node

from follower_core.parameters import merge, select as select_rows
from follower_core.robot import ROBOT_TABLE
from follower_core.teleop import HELP, TELEOP_TABLE, KeyTeleop
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS
from follower_ros.runner import request_stop, run
from follower_ros.shutdown import publish_final

TABLE = merge(TELEOP_TABLE, select_rows(ROBOT_TABLE, ('max_linear_speed', 'max_angular_speed')))


class TeleopKeyboard(Node):
    """Reads single key presses from a terminal and publishes the resulting Twist."""

    def __init__(self, terminal_fd: int) -> None:
        super().__init__('teleop_keyboard')
        self.params = declare_table(self, TABLE, apply=self._apply)
        p = self.params
        self.teleop = KeyTeleop(speed=p['speed'], turn=p['turn'],
                                max_linear_speed=p['max_linear_speed'],
                                max_angular_speed=p['max_angular_speed'])
        self.terminal_fd = terminal_fd
        self.publisher = self.create_publisher(Twist, 'cmd_vel', COMMAND_QOS)
        self.timer = self.create_timer(1.0 / p['publish_rate'], self.tick)
        self.get_logger().info('\n' + HELP)

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Live changes: new steps and limits apply to the next command, a new rate at once."""
        for name in ('speed', 'turn', 'max_linear_speed', 'max_angular_speed'):
            if name in changed:
                setattr(self.teleop, name, values[name])
        if 'publish_rate' in changed:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / values['publish_rate'], self.tick)

    def tick(self) -> None:
        while select.select([self.terminal_fd], [], [], 0.0)[0]:
            try:
                data = os.read(self.terminal_fd, 1)
            except OSError:                           # EIO: the terminal hung up
                data = b''
            if not data:                              # the terminal went away: stop driving
                raise KeyboardInterrupt
            if self.teleop.press(data.decode('utf-8', errors='ignore')):
                v, omega = self.teleop.command
                self.get_logger().info(f'v {v:+.2f} m/s  omega {omega:+.2f} rad/s  '
                                       f'(steps {self.teleop.speed:.2f}, {self.teleop.turn:.2f})')
        self.publish(*self.teleop.command)

    def publish(self, v: float, omega: float) -> None:
        self.publisher.publish(_twist(v, omega))

    def destroy_node(self) -> None:
        """Deliver a zero twist before going away: never leave the robot driving."""
        try:
            self.timer.cancel()
            publish_final(self.publisher, _twist(0.0, 0.0))
        except Exception as exc:  # noqa: BLE001 - shutting down: report, never mask destroy
            self.get_logger().error(f'could not publish the final zero twist: {exc}')
        super().destroy_node()


def _twist(v: float, omega: float) -> Twist:
    message = Twist()
    message.linear.x = float(v)
    message.angular.z = float(omega)
    return message


def main(args: list[str] | None = None) -> None:
    """Run teleop on the terminal of standard input (exit 1 without one, 0 on Ctrl-C)."""
    if not sys.stdin.isatty():
        print('teleop_keyboard: needs an interactive terminal on standard input', file=sys.stderr)
        sys.exit(1)
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    # A closed terminal (SIGHUP) is a stop request too, with the final zero twist.
    previous = signal.signal(signal.SIGHUP, request_stop)
    try:
        tty.setcbreak(fd)
        status = run(lambda: TeleopKeyboard(fd), args=args, name='teleop_keyboard')
    finally:
        signal.signal(signal.SIGHUP, previous)
        try:
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        except termios.error:                         # the terminal is gone
            pass
    if status:
        sys.exit(status)


if __name__ == '__main__':
    main()
