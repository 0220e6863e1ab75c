"""The last word of a node that commands motion: publish a stop and wait until it is delivered."""
from __future__ import annotations

from typing import Any

from rclpy.duration import Duration
from rclpy.publisher import Publisher


def publish_final(publisher: Publisher, message: Any, timeout: float = 1.0) -> bool:
    """Publish ``message`` and wait (at most ``timeout`` s) until every reader acknowledged it.

    A reliable writer destroyed right after publish can drop the sample, and a stop command lost
    at shutdown leaves the motors to the driver's command timeout. Returns True when all
    subscribers acknowledged it in time.
    """
    publisher.publish(message)
    return bool(publisher.wait_for_all_acked(Duration(seconds=timeout)))
