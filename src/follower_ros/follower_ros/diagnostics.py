"""A node's state on ``diagnostics`` (diagnostic_msgs/DiagnosticArray), as operators read it.

A status is published when its level or message changes, and otherwise at most every
``period`` seconds of the node's clock, so ``ros2 topic echo diagnostics`` shows the current
state without a flood. sim_world's ``start_when_ready`` waits for these statuses at OK.
"""
from __future__ import annotations

from collections.abc import Iterable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from follower_core import device_health
from follower_core.device_health import Health
from follower_ros.qos import COMMAND_QOS

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
LEVELS = {device_health.OK: OK, device_health.WARN: WARN, device_health.ERROR: ERROR}


class StatusReporter:
    """Publishes one status of ``node`` on ``diagnostics`` (a relative name), named after the
    node unless ``name`` is given (sim_world's start_when_ready lists node names)."""

    def __init__(self, node: Node, name: str = '', *, hardware_id: str = '',
                 period: float = 1.0) -> None:
        self.node = node
        self.name = name or node.get_name()
        self.hardware_id = hardware_id
        self.period = float(period)
        self.publisher = node.create_publisher(DiagnosticArray, 'diagnostics', COMMAND_QOS)
        self._last: tuple[bytes, str] | None = None
        self._last_time: float | None = None

    def report(self, level: bytes, message: str, now: float,
               values: Iterable[tuple[str, str]] = ()) -> bool:
        """Publish the status if it changed or ``period`` s passed since the last one (``now``
        in seconds of the node's clock); True when it was published."""
        state = (level, message)
        due = self._last_time is None or now - self._last_time >= self.period \
            or now < self._last_time
        if state == self._last and not due:
            return False
        status = DiagnosticStatus(level=level, name=self.name, message=message,
                                  hardware_id=self.hardware_id)
        status.values = [KeyValue(key=key, value=value) for key, value in values]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(array)
        self._last, self._last_time = state, now
        return True

    def report_health(self, health: Health, now: float,
                      values: Iterable[tuple[str, str]] = ()) -> bool:
        """:meth:`report` of a follower_core.device_health.Health (its level 0/1/2, message
        and values, then ``values``)."""
        return self.report(LEVELS[health.level], health.message, now,
                           [*health.values, *values])
