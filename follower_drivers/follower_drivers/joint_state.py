"""Reading the two wheels out of a sensor_msgs/JointState's name and value arrays."""
from __future__ import annotations

import math
from collections.abc import Sequence


def wheel_values(names: Sequence[str], values: Sequence[float], left_joint: str,
                 right_joint: str, field: str) -> tuple[float, float]:
    """(left, right) of one JointState field (``field``: 'velocity', 'position', ...).

    Joints may come in any order; a missing or repeated wheel, a length mismatch or a
    non-finite value raises ValueError naming the fault (the caller stops the robot).
    """
    names = list(names)
    values = list(values)
    if len(values) != len(names):
        raise ValueError(f'JointState has {len(names)} names but {len(values)} {field} values')
    wheels = []
    for joint in (left_joint, right_joint):
        if names.count(joint) != 1:
            raise ValueError(f'JointState must name {joint!r} exactly once, got {names}')
        value = float(values[names.index(joint)])
        if not math.isfinite(value):
            raise ValueError(f'{field} of {joint!r} is not finite ({value})')
        wheels.append(value)
    return wheels[0], wheels[1]
