"""``ultrasonic`` node: the two HC-SR04 sonars of section 4 as sensor_msgs/Range (REP 117).

Sensor 1 (left) publishes on ``range/left``, sensor 2 (right) on ``range/right``, in metres.
Backends: ``gpio`` (HC-SR04s on gpiod lines, follower_drivers.hw.sonar), ``fake`` (the same code
on fake devices), ``sim`` (inside sim_world). A backend that cannot start (missing chip, no
permission) is one log line and exit status 1.

The sensors' health goes to ``diagnostics`` (status ``ultrasonic``, hardware_id the HC-SR04
pins): OK while both answer, ERROR naming the sensor, its fault and what to check when one
gives no valid reading for a while, WARN when most of its readings fail
(follower_core.device_health.SonarPairHealth decides; published on change, else once a second).
"""
from __future__ import annotations

import math
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import Range

from follower_core.device_health import SonarPairHealth
from follower_core.hardware import sonar_slot
from follower_core.hardware_params import (HARDWARE_BACKENDS, ULTRASONIC_HARDWARE_TABLE,
                                           ULTRASONIC_TABLE)
from follower_core.sim import sonar as sonar_model
from follower_drivers.backends import BackendUnavailable, SonarBackend, make_sonar_backend
from follower_ros.diagnostics import StatusReporter
from follower_ros.params import declare_table
from follower_ros.qos import SENSOR_QOS
from follower_ros.runner import StartupError, main_for


def rep117_range(value: float, min_range: float, max_range: float) -> float:
    """Map one reading to REP 117: in-range metres, +inf beyond max, -inf below min, nan unknown.

    A negative or non-numeric reading is a sensor fault, not a distance: it becomes nan.
    """
    try:
        value = float(value)
    except (TypeError, ValueError):
        return math.nan
    if math.isnan(value) or math.isinf(value):
        return value
    if value < 0.0:
        return math.nan
    if value < min_range:
        return -math.inf
    if value > max_range:
        return math.inf
    return value


class UltrasonicNode(Node):
    """Reads both sonars every 1/rate s and publishes one Range per sensor."""

    def __init__(self, backend: SonarBackend | None = None, **node_kwargs: Any) -> None:
        super().__init__('ultrasonic', **node_kwargs)
        self.values = declare_table(self, ULTRASONIC_TABLE, apply=self._apply)
        backend_name = self.values['backend']
        self.hardware = None
        try:
            if backend is None and backend_name in HARDWARE_BACKENDS:
                self.hardware = declare_table(self, ULTRASONIC_HARDWARE_TABLE,
                                              apply=self._apply_hardware)
                from follower_drivers.hw.factory import make_sonar
                backend = make_sonar(backend_name, {**self.values, **self.hardware},
                                     report=self._report)
            elif backend is None:
                backend = make_sonar_backend(backend_name)
        except BackendUnavailable as exc:
            raise StartupError(str(exc)) from exc
        self.backend = backend
        self.field_of_view, self.min_range, self.max_range = backend.limits or (
            float(sonar_model.FIELD_OF_VIEW), float(sonar_model.MIN_RANGE),
            float(sonar_model.MAX_RANGE))
        self.left_publisher = self.create_publisher(Range, 'range/left', SENSOR_QOS)
        self.right_publisher = self.create_publisher(Range, 'range/right', SENSOR_QOS)
        self.health = SonarPairHealth()
        self.status = StatusReporter(self, hardware_id=backend.device)
        self.timer = self.create_timer(1.0 / self.values['rate'], self._publish_ranges)
        detail = ''
        if self.hardware is not None:
            detail = (f', pings {backend.slot * 1000:.0f} ms apart (each sensor at '
                      f'{1.0 / (2 * backend.slot):.1f} Hz), {self.hardware["temperature"]:g} C')
        self.get_logger().info(f'ultrasonic: {backend_name} backend at '
                               f'{self.values["rate"]:g} Hz{detail}')

    def _report(self, text: str) -> None:
        self.get_logger().warning(text)

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        if 'rate' in changed:
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / values['rate'], self._publish_ranges)
            if self.hardware is not None:
                self.backend.schedule.slot = sonar_slot(
                    values['rate'], 2, self.hardware['min_ping_interval'])

    def _apply_hardware(self, values: dict[str, Any], changed: set[str]) -> None:
        self.backend.temperature = values['temperature']
        self.backend.echo_timeout = values['echo_timeout']

    def _message(self, frame_id: str, value: float, stamp: Any) -> Range:
        message = Range()
        message.header.stamp = stamp
        message.header.frame_id = frame_id
        message.radiation_type = Range.ULTRASOUND
        message.field_of_view = self.field_of_view
        message.min_range = self.min_range
        message.max_range = self.max_range
        message.range = rep117_range(value, self.min_range, self.max_range)
        return message

    def _publish_ranges(self) -> None:
        now = self.get_clock().now()
        seconds = now.nanoseconds * 1e-9
        error = ''
        try:
            left, right = self.backend.read()
        except (OSError, RuntimeError, ValueError) as exc:
            self.get_logger().warning(f'sonar read failed: {exc}', throttle_duration_sec=5.0)
            left = right = math.nan
            error = str(exc)
        stamp = now.to_msg()
        left_message = self._message(self.values['left_frame_id'], left, stamp)
        right_message = self._message(self.values['right_frame_id'], right, stamp)
        self.left_publisher.publish(left_message)
        self.right_publisher.publish(right_message)
        if error:
            self.health.read_failed(seconds, error)
        else:
            self.health.reading(seconds, (left_message.range, right_message.range),
                                self.backend.faults())
        values = [('left range (m)', f'{left_message.range:.3f}'),
                  ('right range (m)', f'{right_message.range:.3f}'),
                  ('rate (Hz)', f'{self.values["rate"]:g}')]
        if self.hardware is not None:
            values += [('ping interval (s)', f'{self.backend.slot:.3f}'),
                       ('echo_timeout (s)', f'{self.hardware["echo_timeout"]:g}')]
        self.status.report_health(self.health.status(seconds), seconds, values)

    def destroy_node(self) -> None:
        """Release the sensors with the node."""
        try:
            self.backend.close()
        finally:
            super().destroy_node()


def ultrasonic() -> UltrasonicNode:
    """The node with its hardware backend (the runner's log lines name it)."""
    return UltrasonicNode()


main = main_for(ultrasonic, 'ultrasonic')


if __name__ == '__main__':
    main()
