"""The robot description shared by the library, the simulator and every node (paper section 4).

The values live in one YAML file, ``follower_bringup/config/robot.yaml``, written in the ROS 2
parameter layout (``/**: ros__parameters:``) so the same file configures the nodes and, through
:func:`load_robot_params`, the ROS-free code.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import yaml

from follower_core.parameters import Table, from_dataclass


@dataclasses.dataclass(frozen=True)
class RobotParams:
    """Geometry and limits of a two-wheeled differential-drive robot (SI units, REP 103)."""

    wheel_radius: float = 0.0325        # R, m
    wheel_separation: float = 0.099     # L, m
    ticks_per_revolution: int = 192     # N
    encoder_counter_bits: int = 16      # counter wraps at 2**bits
    max_wheel_speed: float = 32.0       # rad/s
    max_linear_speed: float = 1.0       # m/s (section 5.4)
    max_angular_speed: float = 4.0      # rad/s

    def __post_init__(self) -> None:
        for name in ('wheel_radius', 'wheel_separation', 'max_wheel_speed',
                     'max_linear_speed', 'max_angular_speed'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'robot parameter {name} must be a positive finite number, '
                                 f'got {value!r}')
        if int(self.ticks_per_revolution) != self.ticks_per_revolution or \
                self.ticks_per_revolution <= 0:
            raise ValueError('robot parameter ticks_per_revolution must be a positive integer, '
                             f'got {self.ticks_per_revolution!r}')
        if not 2 <= int(self.encoder_counter_bits) <= 63:
            raise ValueError('robot parameter encoder_counter_bits must be in 2..63, '
                             f'got {self.encoder_counter_bits!r}')


# The robot description as parameters: every node that needs one of these declares it from here
# (read-only: the geometry of a running robot does not change; restart the node with another
# robot.yaml). Defaults are RobotParams' (one source).
ROBOT_TABLE: Table = from_dataclass(RobotParams, {
    'wheel_radius': dict(description='R, wheel radius (eqs. 12-17)', unit='m',
                         low=0.001, high=1.0, read_only=True),
    'wheel_separation': dict(description='L, distance between the wheel contact points '
                             '(eqs. 11-14, 21)', unit='m', low=0.01, high=5.0, read_only=True),
    'ticks_per_revolution': dict(description='N, encoder ticks per wheel revolution '
                                 '(eqs. 15-17)', unit='ticks', low=1, high=1_000_000,
                                 read_only=True),
    'encoder_counter_bits': dict(description='width of the hardware tick counter; it wraps '
                                 'at 2**bits', unit='bits', low=2, high=63, read_only=True),
    'max_wheel_speed': dict(description='motor limit (about 1.04 m/s at the rim, section 5.4)',
                            unit='rad/s', low=0.01, high=1000.0),
    'max_linear_speed': dict(description="the paper's maximum linear speed (section 5.4)",
                             unit='m/s', low=0.01, high=100.0),
    'max_angular_speed': dict(description='maximum angular speed', unit='rad/s',
                              low=0.01, high=100.0),
})


def load_robot_params(path: str | Path) -> RobotParams:
    """Read a robot description YAML (ROS 2 parameter layout or a flat mapping)."""
    path = Path(path)
    with path.open(encoding='utf-8') as stream:
        data = yaml.safe_load(stream) or {}
    if isinstance(data, dict) and len(data) == 1:
        (only,) = data.values()
        if isinstance(only, dict) and 'ros__parameters' in only:
            data = only['ros__parameters']
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a mapping of robot parameters')
    known = {field.name for field in dataclasses.fields(RobotParams)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f'{path}: unknown robot parameters {unknown}; known: {sorted(known)}')
    return RobotParams(**data)


def default_robot_yaml() -> Path | None:
    """The workspace's robot.yaml when running from a source checkout, else None."""
    candidate = Path(__file__).resolve().parents[2] / 'follower_bringup' / 'config' / 'robot.yaml'
    return candidate if candidate.is_file() else None
