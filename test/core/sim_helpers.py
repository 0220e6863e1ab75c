"""Shared builders for the simulator tests (test/core/test_sim_*.py)."""
from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from follower_core.sim import parse_scenario

FOCAL_PX = 160.0 / math.tan(math.radians(31.0))


def quiet_scenario(**overrides: Any):
    """A scenario without sensor noise, missed echoes or motor imperfections."""
    data: dict[str, Any] = {
        'name': 'test', 'duration': 60.0, 'seed': 0,
        'world': {'x_min': -2.0, 'x_max': 4.0, 'y_min': -2.0, 'y_max': 2.0},
        'camera': {'noise_std': 0.0},
        'sonar': {'noise_std': 0.0, 'missed_echo_probability': 0.0},
    }
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return parse_scenario(data, 'test')


def static_ball(x: float, y: float, z: float = 0.2, radius: float = 0.035) -> dict:
    """A ball that hangs still at (x, y, z)."""
    return {'radius': radius, 'path': {'waypoints': [[x, y]], 'height': z}}


def yellow_mask(frame: np.ndarray) -> np.ndarray:
    """Pixels that are saturated yellow (hue 20-35 on OpenCV's 0-180 scale)."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    return cv2.inRange(hsv, (20, 120, 60), (35, 255, 255)) > 0
