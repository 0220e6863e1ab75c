"""Fixed exposure / white balance / pixel format of the V4L2 camera backend, on a fake capture."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from follower_drivers.backends import CameraControls, V4l2Camera, apply_camera_controls


class FakeCapture:
    """A cv2.VideoCapture stand-in: stores what set() is given, refuses some properties."""

    def __init__(self, refuse: set[int] = frozenset(), formats: set[str] = frozenset({'YUYV'})
                 ) -> None:
        self.props = {cv2.CAP_PROP_AUTO_EXPOSURE: 3.0, cv2.CAP_PROP_EXPOSURE: 157.0,
                      cv2.CAP_PROP_AUTO_WB: 1.0, cv2.CAP_PROP_WB_TEMPERATURE: 4600.0,
                      cv2.CAP_PROP_FOURCC: float(cv2.VideoWriter_fourcc(*'YUYV'))}
        self.refuse = set(refuse)
        self.formats = set(formats)
        self.calls: list[tuple[int, float]] = []

    def isOpened(self) -> bool:  # noqa: N802 (cv2's name)
        return True

    def set(self, prop: int, value: float) -> bool:
        self.calls.append((prop, value))
        if prop in self.refuse:
            return False
        if prop == cv2.CAP_PROP_FOURCC:
            name = ''.join(chr((int(value) >> (8 * i)) & 0xFF) for i in range(4))
            if name not in self.formats:
                return False
        self.props[prop] = float(value)
        return True

    def get(self, prop: int) -> float:
        return self.props.get(prop, 0.0)

    def read(self) -> tuple[bool, np.ndarray]:
        return True, np.zeros((480, 640, 3), np.uint8)

    def release(self) -> None:
        pass


def test_defaults_switch_auto_modes_off_and_lock_the_current_values() -> None:
    capture = FakeCapture()
    report = apply_camera_controls(capture, CameraControls())
    assert capture.props[cv2.CAP_PROP_AUTO_EXPOSURE] == 1.0    # V4L2 manual exposure
    assert capture.props[cv2.CAP_PROP_EXPOSURE] == 157.0       # locked where it was
    assert capture.props[cv2.CAP_PROP_AUTO_WB] == 0.0
    assert capture.props[cv2.CAP_PROP_WB_TEMPERATURE] == 4600.0
    assert 'pixel format YUYV' in report  # MJPG refused by this device, YUYV taken


def test_explicit_values_are_written_and_mjpg_preferred() -> None:
    capture = FakeCapture(formats={'MJPG', 'YUYV'})
    apply_camera_controls(capture, CameraControls(exposure=80.0, wb_temperature=5200))
    assert capture.props[cv2.CAP_PROP_EXPOSURE] == 80.0
    assert capture.props[cv2.CAP_PROP_WB_TEMPERATURE] == 5200.0
    fourcc = int(capture.props[cv2.CAP_PROP_FOURCC])
    assert fourcc == cv2.VideoWriter_fourcc(*'MJPG')


def test_auto_modes_can_be_asked_for() -> None:
    capture = FakeCapture()
    apply_camera_controls(capture, CameraControls(auto_exposure=True, auto_white_balance=True,
                                                  pixel_format='device'))
    assert capture.props[cv2.CAP_PROP_AUTO_EXPOSURE] == 3.0
    assert capture.props[cv2.CAP_PROP_AUTO_WB] == 1.0
    assert all(prop != cv2.CAP_PROP_FOURCC for prop, _ in capture.calls)
    assert all(prop != cv2.CAP_PROP_EXPOSURE for prop, _ in capture.calls)


def test_a_refused_control_is_reported_not_raised() -> None:
    capture = FakeCapture(refuse={cv2.CAP_PROP_WB_TEMPERATURE, cv2.CAP_PROP_AUTO_WB})
    report = apply_camera_controls(capture, CameraControls(wb_temperature=5000))
    assert any('white balance temperature: device did not take 5000' in line for line in report)
    assert capture.props[cv2.CAP_PROP_EXPOSURE] == 157.0


def test_v4l2_backend_applies_controls_on_open_and_again_when_changed() -> None:
    capture = FakeCapture()
    camera = V4l2Camera('fake', capture=capture)
    assert capture.props[cv2.CAP_PROP_AUTO_EXPOSURE] == 1.0 and camera.control_report
    camera.set_controls(CameraControls(auto_exposure=True))
    assert capture.props[cv2.CAP_PROP_AUTO_EXPOSURE] == 3.0
    assert camera.grab().shape == (240, 320, 3)


@pytest.mark.parametrize('kwargs', [{'pixel_format': 'H264'}, {'exposure': 0.0},
                                    {'wb_temperature': 200}])
def test_invalid_controls_are_rejected(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        CameraControls(**kwargs)
