"""The built ``ball_detector`` executable on generated camera frames (paper section 3.2)."""
from __future__ import annotations

import cv2
import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool

from conftest import RosHarness, package_config
from follower_core.imaging import array_to_image_fields, image_to_array

WIDTH, HEIGHT = 320, 240


def frame_with_ball(x: int | None, y: int = 120, radius: int = 15, seed: int = 0) -> np.ndarray:
    """Noisy grey gradient with a shaded yellow ball (BGR ~(0, 220, 240)); no ball for x None."""
    rng = np.random.default_rng(seed)
    gradient = np.linspace(80, 170, WIDTH, dtype=np.float32)[None, :, None]
    frame = np.repeat(np.repeat(gradient, HEIGHT, axis=0), 3, axis=2)
    frame = np.clip(frame + rng.normal(0, 6, frame.shape), 0, 255).astype(np.uint8)
    # A blue and a red disc: not the ball.
    cv2.circle(frame, (40, 40), 18, (200, 60, 0), -1, cv2.LINE_AA)
    cv2.circle(frame, (280, 200), 20, (0, 0, 210), -1, cv2.LINE_AA)
    if x is not None:
        for step in range(radius, 0, -1):  # darker rim, brighter middle
            shade = 0.6 + 0.4 * (1 - step / radius)
            cv2.circle(frame, (x, y), step, (0, int(220 * shade), int(240 * shade)), -1,
                       cv2.LINE_AA)
    return frame


def image_message(frame: np.ndarray, stamp_sec: int) -> Image:
    message = Image(**array_to_image_fields(frame))
    message.header.stamp.sec = stamp_sec
    message.header.frame_id = 'camera_link'
    return message


class DetectorProbe:
    """Publishes frames to the started detector and collects its answers."""

    def __init__(self, ros: RosHarness) -> None:
        self.ros = ros
        self.closes = ros.subscribe('/ball/close', Bool)
        self.detections = ros.subscribe('/ball/detection', PointStamped)
        self.images = ros.publisher('/camera/image_raw', Image, qos_profile_sensor_data)
        ros.wait_for_subscribers(self.images)
        ros.wait_for_publishers('/ball/close')
        ros.wait_for_publishers('/ball/detection')
        self.stamp = 100

    def send(self, frame_or_message: np.ndarray | Image) -> tuple[bool, PointStamped | None]:
        """Publish one frame (again if best-effort lost it); return (close, detection)."""
        self.stamp += 1
        message = (frame_or_message if isinstance(frame_or_message, Image)
                   else image_message(frame_or_message, self.stamp))
        message.header.stamp.sec = self.stamp
        count = len(self.closes)
        for _ in range(5):
            self.images.publish(message)
            if self.ros.spin_until(lambda: len(self.closes) > count, 2.0):
                break
        assert len(self.closes) > count, \
            'no /ball/close for a frame\n' + self.ros.process_outputs()
        stamp = self.stamp

        def mine() -> list[PointStamped]:
            return [d for d in self.detections if d.header.stamp.sec == stamp]
        # /ball/detection is published just before /ball/close; allow it to arrive as well.
        self.ros.spin_until(lambda: bool(mine()), 0.5)
        found = mine()
        return self.closes[-1].data, (found[-1] if found else None)

    def send_steady(self, frame: np.ndarray) -> tuple[bool, PointStamped | None]:
        """Publish a frame twice, as a camera showing a still scene would, and return the
        answer to the second: a newly found ball is reported from its second frame on
        (confirm_frames: 2 in the shipped config)."""
        self.send(frame)
        return self.send(frame)


def start_detector(ros: RosHarness):
    return ros.start('follower_perception', 'ball_detector',
                     param_files=(package_config('follower_perception', 'ball_detector.yaml'),))


def test_detector_reports_x_angle_and_close_flag(ros: RosHarness) -> None:
    start_detector(ros)
    probe = DetectorProbe(ros)
    for x, radius, expect_close in [(50, 14, False), (160, 15, False), (270, 13, False),
                                    (165, 40, True)]:
        probe.send(frame_with_ball(x, radius=radius, seed=x))
        close, detection = probe.send(frame_with_ball(x, radius=radius, seed=x + 1))
        assert detection is not None, f'ball at x={x} r={radius} not reported'
        assert abs(detection.point.x - x) <= 3.0, f'x_angle {detection.point.x}, true {x}'
        assert abs(detection.point.y - 120) <= 3.0
        assert abs(detection.point.z - radius) <= 0.15 * radius
        assert detection.header.frame_id == 'camera_link'
        assert close is expect_close, f'close flag for r={radius}'

    close, detection = probe.send(frame_with_ball(None))
    assert close is False and detection is None, 'a ball was reported on a frame without one'


def test_close_threshold_changes_at_run_time(ros: RosHarness) -> None:
    start_detector(ros)
    probe = DetectorProbe(ros)
    frame = frame_with_ball(120, radius=18)
    close, detection = probe.send_steady(frame)
    assert detection is not None and close is False

    results = ros.set_parameters('/ball_detector', {'close_radius_px': 12.0})
    assert results[0].successful, results[0].reason
    close, detection = probe.send(frame)
    assert detection is not None and close is True

    # Within the declared range 1..1000 but above max_radius (130): DetectorParams says no.
    rejected = ros.set_parameters('/ball_detector', {'min_radius': 200})
    assert not rejected[0].successful and 'max_radius' in rejected[0].reason
    out_of_range = ros.set_parameters('/ball_detector', {'h_max': 200})
    assert not out_of_range[0].successful
    close, detection = probe.send(frame)
    assert detection is not None and close is True, 'a rejected change altered the detector'


def test_malformed_image_is_skipped_and_debug_image_is_annotated(ros: RosHarness) -> None:
    process = start_detector(ros)
    debug = ros.subscribe('/ball/debug_image', Image, qos_profile_sensor_data)
    probe = DetectorProbe(ros)
    broken = image_message(frame_with_ball(160), 0)
    broken.data = broken.data[:1000]  # far fewer bytes than 240 rows of 960
    count = len(probe.closes)
    for _ in range(5):  # best effort: the first message after discovery may be lost
        probe.images.publish(broken)
        if ros.spin_until(lambda: 'malformed image' in process.output(), 1.0):
            break
    assert 'malformed image' in process.output()
    assert len(probe.closes) == count, 'a malformed image must not be processed'

    close, detection = probe.send_steady(frame_with_ball(160, radius=40))
    assert process.returncode is None, process.output()
    assert close is True and detection is not None

    def red_pixels(message: Image) -> int:
        annotated = image_to_array(message.data, message.height, message.width,
                                   message.encoding, message.step)
        return int(np.all(annotated.astype(int) == (0, 0, 255), axis=2).sum())

    def circled() -> bool:
        return any(red_pixels(m) > 100 for m in debug)
    # The node may process a frame before it has matched our debug subscription: resend. (The
    # first frame of a new ball is not reported yet, confirm_frames 2, so it is not circled.)
    for _ in range(5):
        if ros.spin_until(circled, 1.0):
            break
        probe.send(frame_with_ball(160, radius=40))
    assert debug, 'no /ball/debug_image while subscribed\n' + ros.process_outputs()
    assert max(red_pixels(m) for m in debug) > 100, 'the close ball is not circled in red'
