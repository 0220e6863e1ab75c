"""Keyboard teleoperation, as a person drives the robot to record demonstrations (section 5.2).

The key layout follows teleop_twist_keyboard (the ROS convention users know)::

    u    i    o        i / ,  forward / backward        j / l  turn left / right
    j    k    l        u o m .  arcs                     k or space  stop
    m    ,    .        q / z  all speeds x1.1 / x0.9     w / x  linear only   e / c  angular only

The state is a pure function of the keys pressed; the node only reads the terminal.
``TELEOP_TABLE`` is the teleop_keyboard node's parameter table (max_linear_speed and
max_angular_speed are the robot description's rows, follower_core.robot.ROBOT_TABLE).
"""
from __future__ import annotations

import dataclasses

from follower_core.parameters import Param, Table, table

# key -> (linear direction, angular direction); angular +1 is a left (CCW) turn, REP 103.
MOVE_BINDINGS: dict[str, tuple[int, int]] = {
    'i': (1, 0), ',': (-1, 0), 'j': (0, 1), 'l': (0, -1),
    'u': (1, 1), 'o': (1, -1), 'm': (-1, -1), '.': (-1, 1),
    'k': (0, 0), ' ': (0, 0),
}
# key -> (linear factor, angular factor)
SPEED_BINDINGS: dict[str, tuple[float, float]] = {
    'q': (1.1, 1.1), 'z': (0.9, 0.9), 'w': (1.1, 1.0), 'x': (0.9, 1.0),
    'e': (1.0, 1.1), 'c': (1.0, 0.9),
}

HELP = __doc__.split('::', 1)[1].strip('\n').split('\n\n')[0]

# Live: a new speed or turn step applies to the next command, publish_rate recreates the timer.
TELEOP_TABLE: Table = table(
    Param('speed', 0.25, 'linear speed per key step (q/z/w/x scale it)', unit='m/s',
          low=0.0, high=10.0),
    Param('turn', 1.0, 'angular speed per key step (q/z/e/c scale it)', unit='rad/s',
          low=0.0, high=50.0),
    Param('publish_rate', 10.0, 'cmd_vel publish rate (a change recreates the timer)',
          unit='Hz', low=0.5, high=100.0),
)


@dataclasses.dataclass
class KeyTeleop:
    """Turns key presses into a desired (v, omega), bounded by the robot's limits."""

    speed: float = 0.25               # m/s per unit of linear direction
    turn: float = 1.0                 # rad/s per unit of angular direction
    max_linear_speed: float = 1.0     # m/s (section 5.4)
    max_angular_speed: float = 4.0    # rad/s
    linear_direction: int = 0
    angular_direction: int = 0

    def press(self, key: str) -> bool:
        """Apply one key; return False for a key that means nothing (the state is unchanged)."""
        if key in MOVE_BINDINGS:
            self.linear_direction, self.angular_direction = MOVE_BINDINGS[key]
            return True
        if key in SPEED_BINDINGS:
            linear_factor, angular_factor = SPEED_BINDINGS[key]
            self.speed = min(self.speed * linear_factor, self.max_linear_speed)
            self.turn = min(self.turn * angular_factor, self.max_angular_speed)
            return True
        return False

    def stop(self) -> None:
        self.linear_direction = self.angular_direction = 0

    @property
    def command(self) -> tuple[float, float]:
        """The desired (v m/s, omega rad/s)."""
        v = max(-self.max_linear_speed, min(self.max_linear_speed,
                                            self.linear_direction * self.speed))
        omega = max(-self.max_angular_speed, min(self.max_angular_speed,
                                                 self.angular_direction * self.turn))
        return v, omega
