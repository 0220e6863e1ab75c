"""Parameter declaration helpers shared by the driver nodes.

Every parameter gets a ParameterDescriptor with a description (units, valid range) and, where
there is one, a FloatingPointRange / IntegerRange so that ROS itself rejects out-of-range values
given on the command line or in a params file.
"""
from __future__ import annotations

from typing import Any, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

# Robot description names, exactly as in follower_bringup/config/robot.yaml.
ROBOT_PARAMETERS: dict[str, tuple[Any, str, tuple[float, float] | None]] = {
    'wheel_radius': (0.0325, 'R, wheel radius in m (0.001..1.0)', (0.001, 1.0)),
    'wheel_separation': (0.099, 'L, distance between the wheel contact points in m (0.01..5.0)',
                         (0.01, 5.0)),
    'ticks_per_revolution': (192, 'N, encoder ticks per wheel revolution (1..1000000)',
                             (1, 1_000_000)),
    'encoder_counter_bits': (16, 'width of the hardware tick counter in bits; it wraps at 2**bits '
                                 '(2..63)', (2, 63)),
    'max_wheel_speed': (32.0, 'motor limit in rad/s (0.01..1000.0)', (0.01, 1000.0)),
    'max_linear_speed': (1.0, 'maximum linear speed in m/s (0.01..100.0)', (0.01, 100.0)),
    'max_angular_speed': (4.0, 'maximum angular speed in rad/s (0.01..100.0)', (0.01, 100.0)),
}


def declare(node: Node, name: str, default: Any, description: str,
            value_range: tuple[float, float] | None = None,
            choices: Sequence[str] | None = None) -> Any:
    """Declare one parameter with a descriptor and return its (validated) value.

    ``value_range`` becomes a FloatingPointRange or IntegerRange (by the default's type);
    ``choices`` restricts a string parameter and is checked here because ROS has no enum range.
    """
    descriptor = ParameterDescriptor(name=name, description=description)
    if choices:
        descriptor.additional_constraints = 'one of: ' + ', '.join(choices)
    if value_range is not None:
        low, high = value_range
        if isinstance(default, bool):
            raise TypeError(f'parameter {name}: a range makes no sense for a bool')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high),
                                                     step=1)]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    value = node.declare_parameter(name, default, descriptor).value
    if choices and value not in choices:
        raise ValueError(f'parameter {name}={value!r} is not one of {list(choices)}')
    return value


def declare_robot_parameters(node: Node, names: Sequence[str]) -> dict[str, Any]:
    """Declare the named robot.yaml parameters (same names, units and ranges everywhere)."""
    values = {}
    for name in names:
        default, description, value_range = ROBOT_PARAMETERS[name]
        values[name] = declare(node, name, default, description, value_range)
    return values
