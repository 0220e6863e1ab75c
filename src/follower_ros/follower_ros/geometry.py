"""Planar orientation <-> geometry_msgs Quaternion (REP 103: yaw about +z)."""
from __future__ import annotations

import math

from geometry_msgs.msg import Quaternion


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """The rotation by ``yaw`` rad about z as a unit quaternion."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw (rad, -pi..pi) of a quaternion, ignoring roll and pitch."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
