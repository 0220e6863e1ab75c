"""The planner's four inputs as subscriptions, for every node that reads them (planner, recorder).

Sonars with the sensor-data QoS; the detector's derived topics best effort too, which matches
both its reliable publisher and any best-effort one (a bag being played, a test).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from follower_ros.qos import SENSOR_QOS


def subscribe_planner_inputs(node: Node, on_range: Callable[[str, Range], Any],
                             on_detection: Callable[[PointStamped], Any],
                             on_close: Callable[[Bool], Any]) -> list[Any]:
    """Subscribe range/left, range/right, ball/detection and ball/close (relative names)."""
    return [
        node.create_subscription(Range, 'range/left', lambda m: on_range('left', m),
                                 SENSOR_QOS),
        node.create_subscription(Range, 'range/right', lambda m: on_range('right', m),
                                 SENSOR_QOS),
        node.create_subscription(PointStamped, 'ball/detection', on_detection, SENSOR_QOS),
        node.create_subscription(Bool, 'ball/close', on_close, SENSOR_QOS),
    ]
