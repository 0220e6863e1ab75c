"""The camera driver's facts: frame size, backends, V4L2 controls and its parameter table.

ROS-free, so the table is checked against config/camera.yaml and the README without ROS;
follower_drivers' camera backends and node import everything from here (one source).
"""
from __future__ import annotations

import dataclasses

from follower_core.parameters import Param, Table, table

FRAME_WIDTH = 320           # px, the paper's frame (section 5.3); x_angle is 0..320
FRAME_HEIGHT = 240
RESIZE_MODES = ('crop', 'stretch')
CAMERA_BACKENDS = ('video', 'v4l2', 'sim')
PIXEL_FORMATS = ('auto', 'MJPG', 'YUYV', 'device')


@dataclasses.dataclass(frozen=True)
class CameraControls:
    """Exposure, white balance and pixel format a V4L2 camera is asked for.

    Automatic exposure and white balance shift the ball's colour out of the calibrated HSV band
    as the scene changes, so both are fixed by default. ``exposure`` and ``wb_temperature`` of
    -1 mean "keep the value the device has when the automatic mode is switched off" (it is read
    back and written again, so the setting is locked). ``pixel_format`` 'auto' asks for MJPG,
    then YUYV, and keeps the device's format when neither is accepted; 'device' asks nothing.
    """

    pixel_format: str = 'auto'
    auto_exposure: bool = False
    exposure: float = -1.0          # device units (uvcvideo: 100 us), -1 = lock the current
    auto_white_balance: bool = False
    wb_temperature: int = -1        # K, -1 = lock the current

    def __post_init__(self) -> None:
        if self.pixel_format not in PIXEL_FORMATS:
            raise ValueError(f'pixel_format {self.pixel_format!r} is not one of {PIXEL_FORMATS}')
        if not (self.exposure == -1.0 or 0.0 < self.exposure <= 1e6):
            raise ValueError(f'exposure must be -1 (lock current) or in (0, 1e6], got '
                             f'{self.exposure}')
        if not (self.wb_temperature == -1 or 1000 <= self.wb_temperature <= 15000):
            raise ValueError(f'wb_temperature must be -1 (lock current) or 1000..15000 K, got '
                             f'{self.wb_temperature}')


CONTROL_NAMES = tuple(field.name for field in dataclasses.fields(CameraControls))
_CONTROLS = CameraControls()

# What opens the device is read-only (restart the node to change it); the rate, the frame id
# and the V4L2 controls take effect at once.
CAMERA_TABLE: Table = table(
    Param('backend', 'v4l2', 'frame source: video (file), v4l2 (webcam) or sim (inside '
          'sim_world only)', choices=CAMERA_BACKENDS, read_only=True),
    Param('device', '/dev/video0', 'v4l2 backend: device index (0) or path (/dev/video0)',
          read_only=True),
    Param('video_path', '', 'video backend: path of the video file', read_only=True),
    Param('loop', True, 'video backend: restart the file at its end', read_only=True),
    Param('frame_rate', 15.0, 'publishing rate (the timer is recreated when set)', unit='Hz',
          low=0.1, high=120.0),
    Param('width', FRAME_WIDTH, 'published image width; the paper uses 320', unit='px',
          low=16, high=4096, read_only=True),
    Param('height', FRAME_HEIGHT, 'published image height; the paper uses 240', unit='px',
          low=16, high=4096, read_only=True),
    Param('resize_mode', 'crop', 'crop: centre-crop to width:height before resizing (keeps '
          'the ball round); stretch: scale each axis', choices=RESIZE_MODES, read_only=True),
    Param('frame_id', 'camera_link', 'header.frame_id of the images'),
    Param('pixel_format', _CONTROLS.pixel_format, "v4l2: auto (MJPG, else YUYV, else the "
          "device's), MJPG, YUYV or device (ask nothing)", choices=PIXEL_FORMATS),
    Param('auto_exposure', _CONTROLS.auto_exposure, 'v4l2: automatic exposure (false: fixed, '
          'so the ball keeps its calibrated colour)'),
    Param('exposure', _CONTROLS.exposure, 'v4l2: fixed exposure in device units (uvcvideo: '
          '100 us), -1 = lock the value the device has', low=-1.0, high=1e6),
    Param('auto_white_balance', _CONTROLS.auto_white_balance, 'v4l2: automatic white balance '
          '(false: fixed)'),
    Param('wb_temperature', _CONTROLS.wb_temperature, 'v4l2: fixed white balance, -1 = lock '
          'the value the device has', unit='K', low=-1, high=15000),
)
