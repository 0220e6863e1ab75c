"""``ball_detector`` node: the paper's Fig. 2 detector on the camera stream (section 3.2).

Subscribes ``camera/image_raw`` (sensor-data QoS, depth 1) and always works on the newest frame:
the subscription callback only keeps the latest message, a steady-clock timer processes it, so
a slow detection never builds a backlog (overwritten frames are counted and logged at debug
level). Per processed frame it publishes ``/ball/close`` (std_msgs/Bool, false with no ball),
``/ball/detection`` (geometry_msgs/PointStamped x = x_angle px, y = vertical centre px,
z = radius px, with the frame's header; only when a ball is seen) and, only while somebody
subscribes, the annotated ``/ball/debug_image`` (Figs. 3-5).

Parameters: the rows of ``follower_core.detection.DETECTOR_TABLE`` (every DetectorParams
field), ``follower_core.tracking.TRACKER_TABLE`` and the node's own rows, merged in
``follower_core.ball_detector_params.BALL_DETECTOR_TABLE`` and declared with
``follower_ros.params.declare_table``; every one but process_period is live, and a change is
validated through DetectorParams / TrackerParams and refused with its reason when invalid.
With ``track`` (default) the frames go through ``BallTracker`` (region of interest around the
last ball first, the whole frame when it is not there).
"""
from __future__ import annotations

from typing import Any, Mapping

from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Bool

from follower_core.ball_detector_params import BALL_DETECTOR_TABLE, DETECTOR_NAMES, TRACKER_NAMES
from follower_core.detection import BallDetector, DetectorParams, annotate
from follower_core.tracking import BallTracker, TrackerParams
from follower_core.imaging import array_to_image_fields, image_to_array
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS, LATEST_FRAME_QOS
from follower_ros.runner import main_for

NODE_NAME = 'ball_detector'
# Sensor-data QoS (best effort, volatile) holding one frame: only the newest one matters.
CAMERA_QOS = LATEST_FRAME_QOS


class BallDetectorNode(Node):
    """Thin adapter: Image -> numpy -> BallDetector -> PointStamped / Bool / debug Image."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        self.tracker: BallTracker | None = None
        # Start-up values and live changes are validated by the tables and by DetectorParams /
        # TrackerParams (cross-field checks); _apply rebuilds the detector and tracker.
        self.values = declare_table(self, BALL_DETECTOR_TABLE, apply=self._apply,
                                    check=self._check)
        self._apply(self.values.as_dict(), set(self.values))
        process_period = self.values['process_period']
        self._latest: Image | None = None
        self.frames_received = 0
        self.frames_processed = 0
        self.frames_dropped = 0
        self.create_subscription(Image, 'camera/image_raw', self._on_image, CAMERA_QOS)
        # Reliable publishers match both reliable and best-effort subscribers.
        self.detection_pub = self.create_publisher(PointStamped, 'ball/detection', COMMAND_QOS)
        self.close_pub = self.create_publisher(Bool, 'ball/close', COMMAND_QOS)
        self.debug_pub = self.create_publisher(Image, 'ball/debug_image', 1)
        # Steady clock: with use_sim_time a paused /clock must not stall the processing.
        self.create_timer(process_period, self._process_latest,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        params = self.detector.params
        self.get_logger().info(
            f'ball_detector: HSV {params.hsv_lower}..{params.hsv_upper}, close above '
            f'{params.close_radius_px:g} px, frames resized to '
            f'{params.frame_width}x{params.frame_height}')

    # -- parameters ------------------------------------------------------------------------
    @staticmethod
    def _check(values: Mapping[str, Any]) -> str | None:
        try:
            DetectorParams.from_dict({k: v for k, v in values.items() if k in DETECTOR_NAMES})
            TrackerParams(**{k: v for k, v in values.items() if k in TRACKER_NAMES})
        except ValueError as exc:
            return str(exc)
        return None

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Rebuild the detector from the values and retune the tracker (BallTracker.retune:
        it keeps its track unless the frame size changed)."""
        params = DetectorParams.from_dict({k: v for k, v in values.items()
                                           if k in DETECTOR_NAMES})
        tracker_params = TrackerParams(**{k: v for k, v in values.items()
                                          if k in TRACKER_NAMES})
        old = getattr(self, 'tracker', None)
        self.detector = BallDetector(params)
        if not values['track']:
            self.tracker = None
        elif old is not None:
            old.retune(self.detector, tracker_params)
        else:
            self.tracker = BallTracker(self.detector, tracker_params)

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
            ball = (self.tracker.update(frame) if self.tracker is not None
                    else self.detector.detect(frame))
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


main = main_for(BallDetectorNode, NODE_NAME)


if __name__ == '__main__':
    main()
