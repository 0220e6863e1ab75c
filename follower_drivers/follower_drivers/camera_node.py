"""``camera`` node: publishes 320x240 bgr8 frames on camera/image_raw (paper section 5.3).

Backends: ``video`` (a file, optionally looping), ``v4l2`` (a webcam) and, inside sim_world,
``sim`` (the simulated robot camera). The publishing rate is the ``frame_rate`` parameter on the
node's clock, so inside the simulation it is a rate in simulated time. Parameters come from
``follower_core.camera_params.CAMERA_TABLE``: what opens the device is read-only; the rate
(timer recreated), the frame id and the V4L2 controls (exposure, white balance, pixel format)
take effect at once; on the video and sim backends, which have no such controls, setting a
control is refused with the reason.

The device's health goes to ``diagnostics`` (status ``camera``, hardware_id the device or
file): OK while frames arrive (values: the measured frame rate), ERROR when none came for a
while or a video file without loop ended, WARN when most grabs fail
(follower_core.device_health.CameraHealth decides; published on change, else once a second,
also after the end of a file).
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image

from follower_core.camera_params import CAMERA_TABLE, CONTROL_NAMES, CameraControls
from follower_core.device_health import CameraHealth
from follower_core.imaging import array_to_image_fields
from follower_drivers.backends import (BackendUnavailable, CameraBackend, fit_frame,
                                       make_camera_backend)
from follower_ros.diagnostics import StatusReporter
from follower_ros.params import declare_table
from follower_ros.qos import SENSOR_QOS
from follower_ros.runner import StartupError, main_for


def _controls(values: Mapping[str, Any]) -> CameraControls:
    return CameraControls(**{name: values[name] for name in CONTROL_NAMES})


def _check(values: Mapping[str, Any]) -> str | None:
    try:
        _controls(values)
    except ValueError as exc:
        return str(exc)
    return None


class CameraNode(Node):
    """Grabs a frame from its backend every 1/frame_rate s and publishes it."""

    def __init__(self, backend: CameraBackend | None = None, **node_kwargs) -> None:
        super().__init__('camera', **node_kwargs)
        self.values = declare_table(self, CAMERA_TABLE, apply=self._apply, check=_check)
        p = self.values
        self.width, self.height = p['width'], p['height']
        self.resize_mode = p['resize_mode']
        self.controls = _controls(p)
        if backend is None:
            try:
                backend = make_camera_backend(
                    p['backend'], video_path=p['video_path'], loop=p['loop'],
                    device=p['device'], width=self.width, height=self.height,
                    resize_mode=self.resize_mode, controls=self.controls)
            except BackendUnavailable as exc:
                raise StartupError(str(exc)) from exc
        self.backend = backend
        for line in getattr(backend, 'control_report', []):
            self.get_logger().info(f'camera control: {line}')
        self.publisher = self.create_publisher(Image, 'camera/image_raw', SENSOR_QOS)
        self.health = CameraHealth(backend.device)
        self.status = StatusReporter(self, hardware_id=backend.device)
        self.timer = self.create_timer(1.0 / p['frame_rate'], self._publish_frame)
        # The status also when no grab runs (after the end of a file, or a grab timer slower
        # than the status period).
        self.status_timer = self.create_timer(self.status.period, self._report)
        self.frames_published = 0
        self.get_logger().info(
            f"camera: {p['backend']} backend, {self.width}x{self.height} at "
            f"{p['frame_rate']:g} Hz on {self.publisher.topic_name}")

    @property
    def frame_rate(self) -> float:
        """The current publishing rate, Hz."""
        return self.values['frame_rate']

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """A new rate recreates the timer; new controls go to the device at once."""
        if 'frame_rate' in changed:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / values['frame_rate'], self._publish_frame)
        if changed & set(CONTROL_NAMES):
            set_controls = getattr(self.backend, 'set_controls', None)
            if set_controls is None:
                # Refused, not stored: a set that answers "successful" must change something.
                raise ValueError(f"{', '.join(sorted(changed & set(CONTROL_NAMES)))}: camera "
                                 f"controls act only on a v4l2 device, not on the "
                                 f"{values['backend']} backend")
            self.controls = _controls(values)
            for line in set_controls(self.controls):
                self.get_logger().info(f'camera control: {line}')

    def _seconds(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _report(self) -> None:
        seconds = self._seconds()
        self.status.report_health(self.health.status(seconds), seconds,
                                  [('frame_rate (Hz)', f'{self.frame_rate:g}')])

    def _publish_frame(self) -> None:
        try:
            frame = self.backend.grab()
        except (OSError, RuntimeError, ValueError, cv2.error) as exc:
            # A device that fails: no frame this time, reported; the node goes on trying.
            self.get_logger().warning(f'camera read failed: {exc}', throttle_duration_sec=5.0)
            self.health.grabbed(self._seconds(), False, f'read failed ({exc})')
            self._report()
            return
        if frame is None:
            if getattr(self.backend, 'ended', False):
                self.get_logger().info('end of the video file: no more frames (set loop: true '
                                       'to restart it)')
                self.timer.cancel()
                self.health.end_of_file()
            else:
                self.get_logger().warning('camera returned no frame', throttle_duration_sec=5.0)
                self.health.grabbed(self._seconds(), False)
            self._report()
            return
        self.health.grabbed(self._seconds(), True)
        self._report()
        if frame.shape[:2] != (self.height, self.width) or frame.ndim != 3:
            frame = fit_frame(np.asarray(frame), self.width, self.height, self.resize_mode)
        message = Image(**array_to_image_fields(frame))
        message.header.stamp = self.get_clock().now().to_msg()
        message.header.frame_id = self.values['frame_id']
        self.publisher.publish(message)
        self.frames_published += 1

    def destroy_node(self) -> None:
        """Release the camera with the node."""
        self.backend.close()
        super().destroy_node()


# Exit status 1 (one line) when the camera or file cannot be opened.
main = main_for(CameraNode, 'camera')


if __name__ == '__main__':
    main()
