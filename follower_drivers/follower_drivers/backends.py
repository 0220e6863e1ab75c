"""Hardware backends of the driver nodes, in the spirit of a ros2_control hardware interface.

A node talks to its device only through one small interface, so the same node runs on a real
robot, on a video file or inside ``sim_world`` on the simulated world. This module has no ROS
dependency: it can be used and tested without rclpy.

* :class:`CameraBackend` ``grab() -> BGR frame or None``
* :class:`SonarBackend` ``read() -> (left_m, right_m)`` per REP 117
  (+inf: no echo in range, -inf: closer than the minimum range, nan: missed echo)
* :class:`MotorBackend` ``set_wheel_velocity(left, right)`` in rad/s and
  ``read_ticks() -> (left, right)`` raw encoder counters (wrapping at 2**bits)

A backend that cannot reach its device raises :class:`BackendUnavailable` from its constructor;
the nodes turn that into a clear log message and exit status 1.
"""
from __future__ import annotations

import abc
import os
import re
import threading
from typing import Any

import cv2
import numpy as np

# Sonar and motor backends: gpio and fake live in follower_drivers.hw (device I/O), sim here.
from follower_core.hardware_params import MOTOR_BACKENDS, SONAR_BACKENDS  # noqa: F401

# The camera's facts (frame size, backends, modes, V4L2 controls) live in the core's table
# module; re-exported here for the backends' callers.
from follower_core.camera_params import (CAMERA_BACKENDS, FRAME_HEIGHT,  # noqa: E402,F401
                                         FRAME_WIDTH, PIXEL_FORMATS, RESIZE_MODES,
                                         CameraControls)


class BackendUnavailable(RuntimeError):
    """The device behind a backend cannot be used on this machine (missing, not implemented)."""


def fit_frame(frame: np.ndarray, width: int = FRAME_WIDTH, height: int = FRAME_HEIGHT,
              mode: str = 'crop') -> np.ndarray:
    """Resize a BGR frame to ``width`` x ``height`` (section 5.3 uses 320x240).

    ``crop`` first cuts the centre of the frame to the target aspect ratio (16:9 footage -> 4:3)
    so that the ball stays round, which the Hough circle step of the detector relies on;
    ``stretch`` scales each axis independently (round balls become ellipses).
    """
    if mode not in RESIZE_MODES:
        raise ValueError(f'resize mode {mode!r} is not one of {RESIZE_MODES}')
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    elif frame.shape[2] == 4:
        frame = cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR)
    rows, cols = frame.shape[:2]
    if mode == 'crop':
        target = width / height
        if cols / rows > target:            # too wide: cut left and right
            keep = max(1, round(rows * target))
            start = (cols - keep) // 2
            frame = frame[:, start:start + keep]
        elif cols / rows < target:          # too tall: cut top and bottom
            keep = max(1, round(cols / target))
            start = (rows - keep) // 2
            frame = frame[start:start + keep, :]
    if frame.shape[1] == width and frame.shape[0] == height:
        return np.ascontiguousarray(frame)
    shrinking = frame.shape[1] > width
    return cv2.resize(frame, (width, height),
                      interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR)


class CameraBackend(abc.ABC):
    """A source of BGR frames of the configured size."""

    @abc.abstractmethod
    def grab(self) -> np.ndarray | None:
        """Return the next HxWx3 uint8 BGR frame, or None when no frame is available."""

    @property
    def device(self) -> str:
        """The camera as the diagnostics' hardware_id and messages name it."""
        return getattr(self, 'what', 'camera')

    def close(self) -> None:
        """Release the device."""


class _CaptureCamera(CameraBackend):
    """Shared code of the OpenCV VideoCapture based cameras."""

    def __init__(self, capture: cv2.VideoCapture, what: str, width: int, height: int,
                 resize_mode: str) -> None:
        if resize_mode not in RESIZE_MODES:
            raise ValueError(f'resize_mode {resize_mode!r} is not one of {RESIZE_MODES}')
        if not capture.isOpened():
            capture.release()
            raise BackendUnavailable(f'cannot open {what}')
        self._capture = capture
        self.what = what
        self.width = width
        self.height = height
        self.resize_mode = resize_mode

    def _read(self) -> np.ndarray | None:
        ok, frame = self._capture.read()
        if not ok or frame is None or frame.size == 0:
            return None
        return fit_frame(frame, self.width, self.height, self.resize_mode)

    def grab(self) -> np.ndarray | None:
        return self._read()

    def close(self) -> None:
        self._capture.release()


class VideoFileCamera(_CaptureCamera):
    """Frames of a video file, optionally looping; grab() is None at the end without looping."""

    def __init__(self, path: str, loop: bool = True, width: int = FRAME_WIDTH,
                 height: int = FRAME_HEIGHT, resize_mode: str = 'crop') -> None:
        if not path:
            raise BackendUnavailable('no video file given (parameter video_path is empty)')
        if not os.path.isfile(path):
            raise BackendUnavailable(f'video file {path!r} does not exist')
        super().__init__(cv2.VideoCapture(path), f'video file {path!r}', width, height,
                         resize_mode)
        self.loop = loop
        self.ended = False

    def grab(self) -> np.ndarray | None:
        frame = self._read()
        if frame is None and self.loop:
            self._capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            frame = self._read()
        self.ended = frame is None
        return frame


def parse_video_device(device: str | int) -> int | str:
    """'0', 0 or '/dev/video0' -> 0 (V4L2 index); any other path is returned unchanged."""
    if isinstance(device, int):
        return device
    text = str(device).strip()
    if text.isdigit():
        return int(text)
    match = re.fullmatch(r'/dev/video(\d+)', text)
    return int(match.group(1)) if match else text


class V4l2Camera(_CaptureCamera):
    """A V4L2 webcam by index or /dev/videoN path."""

    def __init__(self, device: str | int = 0, width: int = FRAME_WIDTH,
                 height: int = FRAME_HEIGHT, resize_mode: str = 'crop',
                 controls: CameraControls | None = None, capture: Any = None) -> None:
        self.control_report: list[str] = []
        if capture is not None:  # an already opened capture (tests, other V4L2 wrappers)
            super().__init__(capture, f'camera {device}', width, height, resize_mode)
            self.set_controls(controls or CameraControls())
            return
        target = parse_video_device(device)
        path = f'/dev/video{target}' if isinstance(target, int) else target
        if not os.path.exists(path):
            raise BackendUnavailable(f'camera device {path} not found')
        capture = cv2.VideoCapture(target, cv2.CAP_V4L2)
        super().__init__(capture, f'camera device {path}', width, height, resize_mode)
        # Ask the device for the working size; fit_frame() still crops/resizes whatever it gives.
        capture.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        capture.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        self.set_controls(controls or CameraControls())

    def set_controls(self, controls: CameraControls) -> list[str]:
        """Apply exposure / white balance / pixel format now; returns what the device took."""
        self.controls = controls
        self.control_report = apply_camera_controls(self._capture, controls)
        return self.control_report


# OpenCV's V4L2 backend passes CAP_PROP_AUTO_EXPOSURE through as V4L2_CID_EXPOSURE_AUTO:
# 1 = manual exposure, 3 = aperture priority (automatic).
V4L2_EXPOSURE_MANUAL, V4L2_EXPOSURE_AUTO = 1.0, 3.0


def _fourcc_text(value: float) -> str:
    code = int(value)
    return ''.join(chr((code >> (8 * i)) & 0xFF) for i in range(4)).strip('\x00')


def apply_camera_controls(capture: Any, controls: CameraControls) -> list[str]:
    """Ask an opened cv2.VideoCapture (or an object with the same get/set) for the controls.

    Returns one line per control saying what the device accepted (read back with get), for the
    log; a control the device refuses is reported, never an error: many webcams lack some.
    """
    report = []
    if controls.pixel_format != 'device':
        wanted = ['MJPG', 'YUYV'] if controls.pixel_format == 'auto' else [controls.pixel_format]
        got = None
        for name in wanted:
            capture.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*name))
            if _fourcc_text(capture.get(cv2.CAP_PROP_FOURCC)) == name:
                got = name
                break
        report.append(f'pixel format {got}' if got else
                      f'pixel format: device refused {"/".join(wanted)}, keeps '
                      f'{_fourcc_text(capture.get(cv2.CAP_PROP_FOURCC)) or "its own"}')

    def setting(name: str, prop: int, value: float) -> None:
        accepted = bool(capture.set(prop, value))
        now = capture.get(prop)
        if accepted and now == value:
            report.append(f'{name} {value:g}')
        else:
            report.append(f'{name}: device did not take {value:g} (reads {now:g})')

    mode = V4L2_EXPOSURE_AUTO if controls.auto_exposure else V4L2_EXPOSURE_MANUAL
    setting('auto exposure mode', cv2.CAP_PROP_AUTO_EXPOSURE, mode)
    if not controls.auto_exposure:
        exposure = controls.exposure if controls.exposure != -1.0 else capture.get(
            cv2.CAP_PROP_EXPOSURE)
        setting('exposure', cv2.CAP_PROP_EXPOSURE, float(exposure))
    setting('auto white balance', cv2.CAP_PROP_AUTO_WB, 1.0 if controls.auto_white_balance
            else 0.0)
    if not controls.auto_white_balance:
        temperature = controls.wb_temperature if controls.wb_temperature != -1 else \
            capture.get(cv2.CAP_PROP_WB_TEMPERATURE)
        setting('white balance temperature', cv2.CAP_PROP_WB_TEMPERATURE, float(temperature))
    return report


class SonarBackend(abc.ABC):
    """The two ultrasonic sensors (paper section 4: sensor 1 left, sensor 2 right).

    ``limits`` is (field_of_view rad, min_range m, max_range m), or None for the HC-SR04
    defaults of follower_core.sim.sonar.
    """

    limits: tuple[float, float, float] | None = None

    @abc.abstractmethod
    def read(self) -> tuple[float, float]:
        """Return (left_m, right_m) per REP 117."""

    def faults(self) -> tuple[str, str]:
        """What is wrong with each sensor's newest reading ('' = nothing the backend knows
        of; a NaN reading without a fault is a missed echo), for the node's diagnostics."""
        return '', ''

    @property
    def device(self) -> str:
        """The sensors as the diagnostics' hardware_id names them."""
        return 'sonars'

    def close(self) -> None:
        """Release the device."""


class MotorBackend(abc.ABC):
    """The two wheel motors and their encoders."""

    @abc.abstractmethod
    def set_wheel_velocity(self, left: float, right: float) -> None:
        """Set the wheel angular velocity set-points in rad/s (REP 103: positive = forward)."""

    @abc.abstractmethod
    def read_ticks(self) -> tuple[int, int]:
        """Return the raw (left, right) encoder counters."""

    @property
    def device(self) -> str:
        """The motors as the diagnostics' hardware_id names them."""
        return 'motors'

    def guard_status(self) -> str:
        """'' while the guard that turns the outputs off after a crash runs (or there is
        none); else how it ended."""
        return ''

    def stop(self) -> None:
        """Stop both wheels."""
        self.set_wheel_velocity(0.0, 0.0)

    def close(self) -> None:
        """Stop the wheels and release the device."""
        self.stop()


class SimCamera(CameraBackend):
    """The simulated robot camera of a shared follower_core.sim.World."""

    what = 'simulated camera'

    def __init__(self, world: Any, lock: threading.Lock) -> None:
        self._world = world
        self._lock = lock

    def grab(self) -> np.ndarray | None:
        with self._lock:
            return self._world.render_camera()


class SimSonar(SonarBackend):
    """The simulated ultrasonic pair of a shared World.

    ``config`` (the scenario's follower_core.sim.sonar.SonarConfig) gives the cone and range
    limits that the simulated sensors really have, so the Range messages report those.
    """

    device = 'simulated HC-SR04 pair'

    def __init__(self, world: Any, lock: threading.Lock, config: Any = None) -> None:
        self._world = world
        self._lock = lock
        if config is not None:
            self.limits = (float(config.field_of_view), float(config.min_range),
                           float(config.max_range))

    def read(self) -> tuple[float, float]:
        with self._lock:
            left, right = self._world.sonar_ranges()
        return float(left), float(right)


class SimMotor(MotorBackend):
    """The simulated motors and encoders of a shared World."""

    device = 'simulated motors and encoders'

    def __init__(self, world: Any, lock: threading.Lock) -> None:
        self._world = world
        self._lock = lock

    def set_wheel_velocity(self, left: float, right: float) -> None:
        with self._lock:
            self._world.set_wheel_command(float(left), float(right))

    def read_ticks(self) -> tuple[int, int]:
        with self._lock:
            left, right = self._world.encoder_ticks()
        return int(left), int(right)


def _not_here(device: str, backend: str, available: tuple[str, ...]) -> BackendUnavailable:
    if backend == 'sim':
        return BackendUnavailable(
            f'the {device} sim backend needs the simulated world: it runs only inside '
            'sim_world, which starts the mock drivers itself')
    return BackendUnavailable(
        f'{device} backend {backend!r} is unknown; available: {list(available)} (gpio and fake '
        'are built by follower_drivers.hw.factory; sim runs only inside sim_world)')


def make_sonar_backend(backend: str, world: Any = None,
                       lock: threading.Lock | None = None) -> SonarBackend:
    """Build the named sonar backend; 'sim' needs the World that sim_world owns."""
    if backend == 'sim' and world is not None:
        return SimSonar(world, lock or threading.Lock())
    raise _not_here('ultrasonic', backend, SONAR_BACKENDS)


def make_motor_backend(backend: str, world: Any = None,
                       lock: threading.Lock | None = None) -> MotorBackend:
    """Build the named motor backend; 'sim' needs the World that sim_world owns."""
    if backend == 'sim' and world is not None:
        return SimMotor(world, lock or threading.Lock())
    raise _not_here('motor', backend, MOTOR_BACKENDS)


def make_camera_backend(backend: str, *, video_path: str = '', loop: bool = True,
                        device: str | int = 0, width: int = FRAME_WIDTH,
                        height: int = FRAME_HEIGHT, resize_mode: str = 'crop', world: Any = None,
                        lock: threading.Lock | None = None,
                        controls: CameraControls | None = None) -> CameraBackend:
    """Build the named camera backend ('video', 'v4l2' or, inside sim_world, 'sim').

    ``controls`` (exposure, white balance, pixel format) only apply to a V4L2 device."""
    if backend == 'video':
        return VideoFileCamera(video_path, loop, width, height, resize_mode)
    if backend == 'v4l2':
        return V4l2Camera(device, width, height, resize_mode, controls)
    if backend == 'sim' and world is not None:
        return SimCamera(world, lock or threading.Lock())
    raise _not_here('camera', backend, CAMERA_BACKENDS)
