"""``camera`` node: publishes 320x240 bgr8 frames on /camera/image_raw (paper section 5.3).

Backends: ``video`` (a file, optionally looping), ``v4l2`` (a webcam) and, inside sim_world,
``sim`` (the simulated robot camera). The publishing rate is the ``frame_rate`` parameter on the
node's clock, so inside the simulation it is a rate in simulated time.
"""
from __future__ import annotations

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from follower_core.imaging import array_to_image_fields
from follower_drivers.backends import (CAMERA_BACKENDS, FRAME_HEIGHT, FRAME_WIDTH,
                                       PIXEL_FORMATS, RESIZE_MODES, CameraBackend,
                                       CameraControls, fit_frame, make_camera_backend)
from follower_drivers.node_main import exit_with, run_node
from follower_drivers.parameters import declare


class CameraNode(Node):
    """Grabs a frame from its backend every 1/frame_rate s and publishes it."""

    def __init__(self, backend: CameraBackend | None = None, **node_kwargs) -> None:
        super().__init__('camera', **node_kwargs)
        backend_name = declare(self, 'backend', 'v4l2',
                               'frame source: video (file), v4l2 (webcam) or sim (inside '
                               'sim_world only)', choices=CAMERA_BACKENDS)
        device = declare(self, 'device', '/dev/video0',
                         'v4l2 backend: device index (0) or path (/dev/video0)')
        video_path = declare(self, 'video_path', '', 'video backend: path of the video file')
        loop = declare(self, 'loop', True, 'video backend: restart the file at its end')
        self.frame_rate = declare(self, 'frame_rate', 15.0,
                                  'publishing rate in Hz (0.1..120.0)', (0.1, 120.0))
        self.width = declare(self, 'width', FRAME_WIDTH,
                             'published image width in px (16..4096); the paper uses 320',
                             (16, 4096))
        self.height = declare(self, 'height', FRAME_HEIGHT,
                              'published image height in px (16..4096); the paper uses 240',
                              (16, 4096))
        self.resize_mode = declare(self, 'resize_mode', 'crop',
                                   'crop: centre-crop to width:height before resizing (keeps '
                                   'the ball round); stretch: scale each axis',
                                   choices=RESIZE_MODES)
        self.frame_id = declare(self, 'frame_id', 'camera_link', 'frame id of the images')
        defaults = CameraControls()
        self.controls = CameraControls(
            pixel_format=declare(self, 'pixel_format', defaults.pixel_format,
                                 'v4l2: auto (MJPG, else YUYV, else the device\'s), MJPG, YUYV '
                                 'or device (ask nothing)', choices=PIXEL_FORMATS),
            auto_exposure=declare(self, 'auto_exposure', defaults.auto_exposure,
                                  'v4l2: automatic exposure (false: fixed, so the ball keeps '
                                  'its calibrated colour); applied at once'),
            exposure=declare(self, 'exposure', defaults.exposure,
                             'v4l2: fixed exposure in device units (uvcvideo: 100 us), '
                             '-1 = lock the value the device has; applied at once',
                             (-1.0, 1e6)),
            auto_white_balance=declare(self, 'auto_white_balance', defaults.auto_white_balance,
                                       'v4l2: automatic white balance (false: fixed); applied '
                                       'at once'),
            wb_temperature=declare(self, 'wb_temperature', defaults.wb_temperature,
                                   'v4l2: fixed white balance in K (1000..15000), -1 = lock '
                                   'the value the device has; applied at once', (-1, 15000)))
        if backend is None:
            backend = make_camera_backend(backend_name, video_path=video_path, loop=loop,
                                          device=device, width=self.width, height=self.height,
                                          resize_mode=self.resize_mode, controls=self.controls)
        self.backend = backend
        for line in getattr(backend, 'control_report', []):
            self.get_logger().info(f'camera control: {line}')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.publisher = self.create_publisher(Image, '/camera/image_raw',
                                               qos_profile_sensor_data)
        self.timer = self.create_timer(1.0 / self.frame_rate, self._publish_frame)
        self.frames_published = 0
        self.get_logger().info(
            f'camera: {backend_name} backend, {self.width}x{self.height} at '
            f'{self.frame_rate:g} Hz on /camera/image_raw')

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Exposure / white balance / pixel format changes are validated and applied at once."""
        names = ('pixel_format', 'auto_exposure', 'exposure', 'auto_white_balance',
                 'wb_temperature')
        updates = {p.name: p.value for p in parameters if p.name in names}
        if not updates:
            return SetParametersResult(successful=True)
        values = {name: getattr(self.controls, name) for name in names}
        values.update(updates)
        try:
            controls = CameraControls(**values)
        except (TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.controls = controls
        set_controls = getattr(self.backend, 'set_controls', None)
        if set_controls is None:
            self.get_logger().info(f'camera controls {updates} stored; they only act on a '
                                   f'v4l2 device')
        else:
            for line in set_controls(controls):
                self.get_logger().info(f'camera control: {line}')
        return SetParametersResult(successful=True)

    def _publish_frame(self) -> None:
        frame = self.backend.grab()
        if frame is None:
            if getattr(self.backend, 'ended', False):
                self.get_logger().info('end of the video file: no more frames (set loop: true '
                                       'to restart it)')
                self.timer.cancel()
            else:
                self.get_logger().warning('camera returned no frame', throttle_duration_sec=5.0)
            return
        if frame.shape[:2] != (self.height, self.width) or frame.ndim != 3:
            frame = fit_frame(np.asarray(frame), self.width, self.height, self.resize_mode)
        message = Image(**array_to_image_fields(frame))
        message.header.stamp = self.get_clock().now().to_msg()
        message.header.frame_id = self.frame_id
        self.publisher.publish(message)
        self.frames_published += 1

    def destroy_node(self) -> None:
        """Release the camera with the node."""
        self.backend.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the camera node; exit status 1 when the camera or file cannot be opened."""
    exit_with(run_node('camera', CameraNode, args))


if __name__ == '__main__':
    main()
