"""sensor_msgs/Image <-> numpy by hand: cv_bridge is not available from the PyPI wheels.

The functions take the message's fields, not the message, so this module needs no ROS.
"""
from __future__ import annotations

import numpy as np

_CHANNELS = {'bgr8': 3, 'rgb8': 3, 'mono8': 1, 'bgra8': 4, 'rgba8': 4}


def image_to_array(data: bytes | bytearray | memoryview | np.ndarray, height: int, width: int,
                   encoding: str, step: int) -> np.ndarray:
    """Return the image as a BGR (or mono) uint8 array; raise ValueError on a malformed image."""
    if encoding not in _CHANNELS:
        raise ValueError(f'unsupported image encoding {encoding!r}; '
                         f'supported: {sorted(_CHANNELS)}')
    channels = _CHANNELS[encoding]
    if height <= 0 or width <= 0:
        raise ValueError(f'image has no pixels ({width}x{height})')
    if step < width * channels:
        raise ValueError(f'image step {step} is shorter than a row ({width * channels} bytes)')
    buffer = np.frombuffer(data, dtype=np.uint8)
    if buffer.size < step * height:
        raise ValueError(f'image data has {buffer.size} bytes, expected {step * height} '
                         f'({height} rows of {step})')
    rows = buffer[:step * height].reshape(height, step)[:, :width * channels]
    frame = rows.reshape(height, width, channels) if channels > 1 else rows.reshape(height, width)
    if encoding == 'rgb8':
        frame = frame[:, :, ::-1]
    elif encoding == 'rgba8':
        frame = frame[:, :, 2::-1]
    elif encoding == 'bgra8':
        frame = frame[:, :, :3]
    return np.ascontiguousarray(frame)


def array_to_image_fields(frame: np.ndarray) -> dict:
    """Fields of a bgr8 (3 channels) or mono8 (2-D) sensor_msgs/Image for a uint8 array."""
    if frame.dtype != np.uint8:
        raise ValueError(f'frame must be uint8, got {frame.dtype}')
    if frame.ndim == 3 and frame.shape[2] == 3:
        encoding = 'bgr8'
    elif frame.ndim == 2:
        encoding = 'mono8'
    else:
        raise ValueError(f'frame must be HxWx3 (BGR) or HxW (mono), got shape {frame.shape}')
    frame = np.ascontiguousarray(frame)
    height, width = frame.shape[:2]
    return {'height': height, 'width': width, 'encoding': encoding, 'is_bigendian': 0,
            'step': frame.strides[0], 'data': frame.tobytes()}
