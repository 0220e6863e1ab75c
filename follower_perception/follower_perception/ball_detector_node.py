"""``ball_detector`` node: the paper's Fig. 2 detector on the camera stream (section 3.2).

Subscribes ``/camera/image_raw`` (sensor-data QoS, depth 1) and always works on the newest frame:
the subscription callback only keeps the latest message, a steady-clock timer processes it, so
a slow detection never builds a backlog (overwritten frames are counted and logged at debug
level). Per processed frame it publishes ``/ball/close`` (std_msgs/Bool, false with no ball),
``/ball/detection`` (geometry_msgs/PointStamped x = x_angle px, y = vertical centre px,
z = radius px, with the frame's header; only when a ball is seen) and, only while somebody
subscribes, the annotated ``/ball/debug_image`` (Figs. 3-5).

Every field of ``follower_core.detection.DetectorParams`` is a parameter, changeable at run time;
a change is validated through DetectorParams and rejected with its reason when invalid.
"""
from __future__ import annotations

import sys
from typing import Any

import rclpy
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool

from follower_core.detection import BallDetector, DetectorParams, annotate
from follower_core.imaging import array_to_image_fields, image_to_array

NODE_NAME = 'ball_detector'
# Sensor-data QoS (best effort, volatile) holding one frame: only the newest one matters.
CAMERA_QOS = QoSProfile(history=qos_profile_sensor_data.history, depth=1,
                        reliability=qos_profile_sensor_data.reliability,
                        durability=qos_profile_sensor_data.durability)

# name -> (description with unit and range, (low, high), integer step or None for floats).
# The ranges mirror DetectorParams' validation so ROS itself rejects most bad values.
PARAMETER_SPECS: dict[str, tuple[str, tuple[float, float], int | None]] = {
    'h_min': ('lower hue limit, OpenCV units 0..179 (deg/2); above h_max the band wraps '
              'around 180 (red)', (0, 179), 1),
    'h_max': ('upper hue limit, OpenCV units 0..179 (deg/2)', (0, 179), 1),
    's_min': ('lower saturation limit, 0..255', (0, 255), 1),
    's_max': ('upper saturation limit, 0..255', (0, 255), 1),
    'v_min': ('lower value (brightness) limit, 0..255', (0, 255), 1),
    'v_max': ('upper value (brightness) limit, 0..255', (0, 255), 1),
    'morph_kernel': ('side of the elliptical opening kernel in px, 1..31 (1 = off)',
                     (1, 31), 1),
    'close_kernel': ('side of the elliptical closing kernel in px, 1..31 (1 = off)',
                     (1, 31), 1),
    'median_ksize': ('median filter aperture in px, odd 1..31 (1 = off)', (1, 31), 2),
    'blur_ksize': ('Gaussian blur kernel before Hough in px, odd 1..31', (1, 31), 2),
    'blur_sigma': ('Gaussian blur sigma in px, 0.0..20.0 (0 = from the kernel size)',
                   (0.0, 20.0), None),
    'hough_dp': ('HoughCircles accumulator resolution divisor, 1.0..4.0', (1.0, 4.0), None),
    'hough_min_dist': ('HoughCircles minimum distance between centres in px, 1.0..1000.0',
                       (1.0, 1000.0), None),
    'hough_param1': ('HoughCircles Canny high threshold, 1.0..255.0', (1.0, 255.0), None),
    'hough_param2': ('HoughCircles accumulator votes for a circle, 1.0..255.0 (lower finds '
                     'more, and more false, circles)', (1.0, 255.0), None),
    'min_radius': ('smallest ball radius in px, 1..1000', (1, 1000), 1),
    'max_radius': ('largest ball radius in px, 1..1000', (1, 1000), 1),
    'close_radius_px': ('radius in px above which the ball is close (red circle, the robot '
                        'rests), 0.0..1000.0', (0.0, 1000.0), None),
    'min_fill': ('fraction 0.0..1.0 of a circle that must be ball-coloured', (0.0, 1.0), None),
    'min_score': ('fill x outline 0.0..1.0 a candidate needs to be the ball', (0.0, 1.0),
                  None),
    'min_outline': ('fraction 0.0..1.0 of a circle that must lie on the mask edge (inside '
                    'ball-coloured, just outside not)', (0.0, 1.0), None),
    'grow_hue_margin': ('hue units 0..90 the band is widened by when a blob grows into the '
                        "ball's highlight and shadow", (0, 90), 1),
    'grow_s_factor': ('s_min x this (0.0..1.0) is the lower saturation of the grown band',
                      (0.0, 1.0), None),
    'grow_v_factor': ('v_min x this (0.0..1.0) is the lower value of the grown band',
                      (0.0, 1.0), None),
    'max_candidates': ('largest mask blobs examined per frame, 1..64 (bounds the work)',
                       (1, 64), 1),
    'max_hough': ('blobs per frame that may get a HoughCircles pass, 0..64', (0, 64), 1),
    'frame_width': ('width in px frames are resized to, 16..4096 (x_angle range)', (16, 4096),
                    1),
    'frame_height': ('height in px frames are resized to, 16..4096', (16, 4096), 1),
}


def _descriptor(name: str) -> ParameterDescriptor:
    description, (low, high), step = PARAMETER_SPECS[name]
    descriptor = ParameterDescriptor(name=name, description=description)
    if step is None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    else:
        descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high),
                                                 step=step)]
    return descriptor


class BallDetectorNode(Node):
    """Thin adapter: Image -> numpy -> BallDetector -> PointStamped / Bool / debug Image."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        defaults = DetectorParams().to_dict()
        if set(defaults) != set(PARAMETER_SPECS):
            raise RuntimeError('PARAMETER_SPECS and DetectorParams disagree: '
                               f'{sorted(set(defaults) ^ set(PARAMETER_SPECS))}')
        values = {name: self.declare_parameter(name, defaults[name], _descriptor(name)).value
                  for name in PARAMETER_SPECS}
        process_period = self.declare_parameter(
            'process_period', 0.005, ParameterDescriptor(
                name='process_period',
                description='s between checks for a new frame (steady clock), 0.001..1.0; '
                            'bounds the added latency',
                floating_point_range=[FloatingPointRange(from_value=0.001, to_value=1.0,
                                                         step=0.0)],
                read_only=True)).value
        self.detector = BallDetector(DetectorParams.from_dict(values))  # ValueError -> exit 1
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._latest: Image | None = None
        self.frames_received = 0
        self.frames_processed = 0
        self.frames_dropped = 0
        self.create_subscription(Image, '/camera/image_raw', self._on_image, CAMERA_QOS)
        # Reliable publishers match both reliable and best-effort subscribers.
        self.detection_pub = self.create_publisher(PointStamped, '/ball/detection', 10)
        self.close_pub = self.create_publisher(Bool, '/ball/close', 10)
        self.debug_pub = self.create_publisher(Image, '/ball/debug_image', 1)
        # Steady clock: with use_sim_time a paused /clock must not stall the processing.
        self.create_timer(process_period, self._process_latest,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        params = self.detector.params
        self.get_logger().info(
            f'ball_detector: HSV {params.hsv_lower}..{params.hsv_upper}, close above '
            f'{params.close_radius_px:g} px, frames resized to '
            f'{params.frame_width}x{params.frame_height}')

    # -- parameters ------------------------------------------------------------------------
    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate a change through DetectorParams; apply it atomically or reject it."""
        updates = {p.name: p.value for p in parameters if p.name in PARAMETER_SPECS}
        if not updates:
            return SetParametersResult(successful=True)
        values = self.detector.params.to_dict()
        values.update(updates)
        try:
            params = DetectorParams.from_dict(values)
        except ValueError as exc:
            self.get_logger().warning(f'rejected parameter change {updates}: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        self.detector = BallDetector(params)
        self.get_logger().info(f'detector parameters changed: {updates}')
        return SetParametersResult(successful=True)

    # -- frames ----------------------------------------------------------------------------
    def _on_image(self, message: Image) -> None:
        """Keep only the newest frame; an unprocessed older one is dropped."""
        if self._latest is not None:
            self.frames_dropped += 1
            self.get_logger().debug(f'dropped a frame the detector had no time for '
                                    f'({self.frames_dropped} so far)')
        self._latest = message
        self.frames_received += 1

    def _process_latest(self) -> None:
        message, self._latest = self._latest, None
        if message is None:
            return
        try:
            frame = image_to_array(message.data, message.height, message.width,
                                   message.encoding, message.step)
            if frame.ndim != 3:
                raise ValueError(f'encoding {message.encoding!r} has no colour; the detector '
                                 f'needs bgr8/rgb8/bgra8/rgba8')
            ball = self.detector.detect(frame)
        except ValueError as exc:
            self.get_logger().warning(f'skipping a malformed image: {exc}',
                                      throttle_duration_sec=5.0)
            return
        self.frames_processed += 1
        if ball is not None:
            detection = PointStamped()
            detection.header = message.header
            detection.point.x = float(ball.x)
            detection.point.y = float(ball.y)
            detection.point.z = float(ball.radius)
            self.detection_pub.publish(detection)
        self.close_pub.publish(Bool(data=bool(ball is not None and ball.close)))
        if self.debug_pub.get_subscription_count() > 0:
            debug = Image(**array_to_image_fields(annotate(frame, ball, self.detector.params)))
            debug.header = message.header
            self.debug_pub.publish(debug)


def main(args: list[str] | None = None) -> None:
    """Jazzy main(): init, spin, and on any exit destroy the node and shut down."""
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = BallDetectorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ParameterException, ValueError) as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f'{NODE_NAME} cannot start: {exc}')
        status = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if status:
        sys.exit(status)


if __name__ == '__main__':
    main()
