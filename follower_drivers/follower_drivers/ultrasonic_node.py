"""``ultrasonic`` node: the two HC-SR04 sonars of section 4 as sensor_msgs/Range (REP 117).

Sensor 1 (left) publishes on /range/left, sensor 2 (right) on /range/right, in metres. The only
backend on this machine is ``sim`` inside sim_world; any other backend name exits with status 1.
"""
from __future__ import annotations

import math

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Range

from follower_core.sim import sonar as sonar_model
from follower_drivers.backends import SonarBackend, make_sonar_backend
from follower_drivers.node_main import exit_with, run_node
from follower_drivers.parameters import declare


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

    def __init__(self, backend: SonarBackend | None = None, **node_kwargs) -> None:
        super().__init__('ultrasonic', **node_kwargs)
        backend_name = declare(self, 'backend', 'gpio',
                               'sonar hardware: sim (inside sim_world); real hardware backends '
                               '(e.g. gpio) are not implemented on this machine')
        self.rate = declare(self, 'rate', 10.0, 'publishing rate in Hz (0.1..50.0); an HC-SR04 '
                            'needs ~60 ms between pings', (0.1, 50.0))
        self.left_frame_id = declare(self, 'left_frame_id', 'sonar_left_link',
                                     'frame id of the left sensor (sensor 1)')
        self.right_frame_id = declare(self, 'right_frame_id', 'sonar_right_link',
                                      'frame id of the right sensor (sensor 2)')
        if backend is None:
            backend = make_sonar_backend(backend_name)
        self.backend = backend
        self.field_of_view, self.min_range, self.max_range = backend.limits or (
            float(sonar_model.FIELD_OF_VIEW), float(sonar_model.MIN_RANGE),
            float(sonar_model.MAX_RANGE))
        self.left_publisher = self.create_publisher(Range, '/range/left', qos_profile_sensor_data)
        self.right_publisher = self.create_publisher(Range, '/range/right',
                                                     qos_profile_sensor_data)
        self.timer = self.create_timer(1.0 / self.rate, self._publish_ranges)
        self.get_logger().info(f'ultrasonic: {backend_name} backend at {self.rate:g} Hz')

    def _message(self, frame_id: str, value: float, stamp) -> Range:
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
        try:
            left, right = self.backend.read()
        except (OSError, RuntimeError, ValueError) as exc:
            self.get_logger().warning(f'sonar read failed: {exc}', throttle_duration_sec=5.0)
            left = right = math.nan
        stamp = self.get_clock().now().to_msg()
        self.left_publisher.publish(self._message(self.left_frame_id, left, stamp))
        self.right_publisher.publish(self._message(self.right_frame_id, right, stamp))

    def destroy_node(self) -> None:
        """Release the sensors with the node."""
        self.backend.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the ultrasonic node; exit status 1 when its backend is not available."""
    exit_with(run_node('ultrasonic', UltrasonicNode, args))


if __name__ == '__main__':
    main()
