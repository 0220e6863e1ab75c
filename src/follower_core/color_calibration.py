"""HSV calibration of the ball detector from examples of the ball (the ``calibrate_color`` tool).

One rule, used by the tool and by ``bench/bench_detector_real.py`` alike:

* the ball's pixels are those of the inner disc (``INNER`` = 0.6 of the radius) around each
  given ball, at most ``PER_BALL`` of them per ball (so every example weighs about the same);
* the hue centre is the circular mean (OpenCV hue 0..179 is an angle: red lies at both ends);
  the band is the 5th..95th percentile of the hue offsets from that centre, and wraps around
  180 (``h_min > h_max``) when it crosses it;
* ``s_min`` is the 10th percentile of S, ``v_min`` the 5th percentile of V, and
  ``s_max`` = ``v_max`` = 255 (highlights must not fall out of the band);
* ``min_chroma`` (the detector's colourfulness gate) is ``CHROMA_SHARE`` (0.6) of the median,
  over the examples, of the CIELAB chroma of each ball's mean inner-disc colour: clutter that
  is much greyer than the ball (dark noise, faintly tinted walls) passes the HSV band but not
  this (chosen on the calibration and dev photo splits: RoboCup false balls 21 -> 12 on the
  calibration photos, 9/15 -> 5/15 on the dev photos without a ball, no ball lost);
* for few examples, a ``tolerance`` lowers ``s_min``, ``v_min`` and ``min_chroma`` by that
  fraction and a
  ``hue_margin`` widens the hue band (the tool: 30 % and 3 hue units, so that the limits hold
  under the +-30 % brightness it reports; the photo benchmark, calibrating from dozens of
  images: 0 and 0).

Also here: reading frames from an image, a folder, a video or a camera; the detection rate of
limits over frames, under brightness changes; and the detector's parameter YAML.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import cv2
import numpy as np

from follower_core.detection import BallDetector, DetectorParams, lab_chroma
from follower_core.params_file import PARAMETERS, key_line
from follower_core.tracking import TrackerParams

INNER = 0.6
CHROMA_SHARE = 0.6
PER_BALL = 400
IMAGE_SUFFIXES = ('.jpg', '.jpeg', '.png', '.bmp', '.tif', '.tiff', '.webp')
YAML_HEADER = ('# ball_detector parameters written by calibrate_color (follower_perception).\n'
               '# Layout of follower_perception/config/ball_detector.yaml; load with\n'
               '#   ros2 run follower_perception ball_detector --ros-args --params-file FILE\n')


@dataclass(frozen=True)
class Circle:
    """A ball in an image's own pixel coordinates."""

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        if not all(np.isfinite(v) for v in (self.x, self.y, self.radius)) or self.radius <= 0:
            raise ValueError(f'a ball circle needs finite x, y and a radius > 0, got {self}')


def ball_pixels(frame_bgr: np.ndarray, circle: Circle, limit: int = PER_BALL,
                rng: np.random.Generator | None = None) -> np.ndarray:
    """HSV pixels (N x 3, int) of the inner disc (INNER x radius) of one ball.

    Raises ValueError when the disc has no pixel inside the frame.
    """
    hsv = cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2HSV)
    radius = max(INNER * circle.radius, 0.75)
    height, width = hsv.shape[:2]
    x0, x1 = max(int(circle.x - radius) - 1, 0), min(int(circle.x + radius) + 2, width)
    y0, y1 = max(int(circle.y - radius) - 1, 0), min(int(circle.y + radius) + 2, height)
    if x0 >= x1 or y0 >= y1:
        raise ValueError(f'the ball {circle} lies outside the {width}x{height} frame')
    yy, xx = np.mgrid[y0:y1, x0:x1]
    inside = (xx + 0.5 - circle.x) ** 2 + (yy + 0.5 - circle.y) ** 2 <= radius ** 2
    pixels = hsv[y0:y1, x0:x1][inside].astype(np.int32)
    if len(pixels) == 0:
        raise ValueError(f'the ball {circle} covers no pixel of the {width}x{height} frame')
    if len(pixels) > limit:
        rng = rng or np.random.default_rng(0)
        pixels = pixels[rng.choice(len(pixels), limit, replace=False)]
    return pixels


def hsv_limits(pixels: np.ndarray, tolerance: float = 0.0, hue_margin: int = 0) -> dict[str, int]:
    """The calibration rule (module docstring) on pooled HSV pixels (N x 3).

    ``tolerance`` (0..0.9) lowers ``s_min`` and ``v_min`` by that fraction and ``hue_margin``
    widens the hue band on both sides: for few examples (one frame), so that the limits hold
    under lighting changes the examples do not show (the tool's default: 30 % and 3)."""
    if not 0.0 <= tolerance <= 0.9 or hue_margin < 0:
        raise ValueError(f'tolerance must be in 0..0.9 and hue_margin >= 0, got {tolerance}, '
                         f'{hue_margin}')
    pixels = np.asarray(pixels)
    if pixels.ndim != 2 or pixels.shape[1] != 3 or len(pixels) == 0:
        raise ValueError(f'need N x 3 HSV pixels, got shape {pixels.shape}')
    hue = pixels[:, 0].astype(np.float64)
    angle = hue * (2 * np.pi / 180)
    centre = (np.degrees(np.arctan2(np.sin(angle).mean(), np.cos(angle).mean())) / 2) % 180
    offset = (hue - centre + 90) % 180 - 90
    low_offset = np.percentile(offset, 5) - hue_margin
    high_offset = np.percentile(offset, 95) + hue_margin
    if high_offset - low_offset >= 179:
        low, high = 0, 179
    else:
        low = int(np.floor(centre + low_offset)) % 180
        high = int(np.ceil(centre + high_offset)) % 180
    keep = 1.0 - tolerance
    return {'h_min': low, 'h_max': high,
            's_min': int(keep * np.percentile(pixels[:, 1], 10)), 's_max': 255,
            'v_min': int(keep * np.percentile(pixels[:, 2], 5)), 'v_max': 255}


def ball_chroma(frame_bgr: np.ndarray, circle: Circle) -> float:
    """CIELAB chroma of the mean colour of one ball's inner disc (INNER x radius)."""
    height, width = frame_bgr.shape[:2]
    disc = np.zeros((height, width), np.uint8)
    cv2.circle(disc, (int(round(circle.x - 0.5)), int(round(circle.y - 0.5))),
               max(int(round(INNER * circle.radius)), 0), 255, -1)
    if not cv2.countNonZero(disc):
        raise ValueError(f'the ball {circle} covers no pixel of the {width}x{height} frame')
    return lab_chroma(cv2.mean(frame_bgr, mask=disc)[:3])


def calibrate(examples: Sequence[tuple[np.ndarray, Circle]], tolerance: float = 0.0,
              hue_margin: int = 0) -> dict[str, int | float]:
    """HSV limits and ``min_chroma`` from (frame, ball circle) examples by the one rule."""
    if not examples:
        raise ValueError('no example of the ball given')
    rng = np.random.default_rng(0)
    limits: dict[str, int | float] = dict(hsv_limits(
        np.vstack([ball_pixels(frame, circle, rng=rng) for frame, circle in examples]),
        tolerance, hue_margin))
    chroma = float(np.median([ball_chroma(frame, circle) for frame, circle in examples]))
    limits['min_chroma'] = round((1.0 - tolerance) * CHROMA_SHARE * chroma, 1)
    return limits


# -- frames ----------------------------------------------------------------------------------
def read_frames(source: str, step: int = 1) -> Iterator[tuple[str, np.ndarray]]:
    """(name, BGR frame) from an image file, a folder of images, a video file, or a camera
    index ("0"). Raises ValueError when nothing can be read."""
    if step < 1:
        raise ValueError(f'step must be >= 1, got {step}')
    path = Path(source)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise ValueError(f'no image ({", ".join(IMAGE_SUFFIXES)}) in folder {path}')
        for file in files[::step]:
            frame = cv2.imread(str(file), cv2.IMREAD_COLOR)
            if frame is None:
                raise ValueError(f'cannot read image {file}')
            yield file.name, frame
        return
    if path.is_file() and path.suffix.lower() in IMAGE_SUFFIXES:
        frame = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if frame is None:
            raise ValueError(f'cannot read image {path}')
        yield path.name, frame
        return
    if path.is_file() or source.isdigit():
        capture = cv2.VideoCapture(int(source) if source.isdigit() else str(path))
        if not capture.isOpened():
            raise ValueError(f'cannot open video or camera {source!r}')
        index = 0
        try:
            while True:
                ok, frame = capture.read()
                if not ok:
                    break
                if index % step == 0:
                    yield f'frame {index}', frame
                index += 1
        finally:
            capture.release()
        if index == 0:
            raise ValueError(f'no frame could be read from {source!r}')
        return
    raise ValueError(f'{source!r} is neither an image, a folder, a video nor a camera index')


def read_label_circles(labels_csv: Path) -> dict[str, list[Circle]]:
    """Ball circles per file name from a labels CSV (``file,x_min,y_min,x_max,y_max`` columns,
    the layout of real_stills/labels.csv; rows with empty boxes are images without a ball)."""
    circles: dict[str, list[Circle]] = {}
    with open(labels_csv, newline='') as handle:
        reader = csv.DictReader(handle)
        missing = {'file', 'x_min', 'y_min', 'x_max', 'y_max'} - set(reader.fieldnames or ())
        if missing:
            raise ValueError(f'{labels_csv} lacks column(s) {", ".join(sorted(missing))}')
        for row in reader:
            circles.setdefault(row['file'], [])
            if not row['x_min']:
                continue
            x0, y0, x1, y1 = (float(row[k]) for k in ('x_min', 'y_min', 'x_max', 'y_max'))
            # Inclusive pixel boxes; the inscribed circle of the box.
            circles[row['file']].append(Circle((x0 + x1 + 1) / 2, (y0 + y1 + 1) / 2,
                                               min(x1 - x0 + 1, y1 - y0 + 1) / 2))
    return circles


def fit_frame_size(width: int, height: int, max_width: int = 320,
                   max_height: int = 240) -> tuple[int, int]:
    """(w, h) fitting inside max_width x max_height with the aspect ratio kept."""
    scale = min(max_width / width, max_height / height)
    return max(round(width * scale), 16), max(round(height * scale), 16)


def brightness(frame_bgr: np.ndarray, factor: float) -> np.ndarray:
    """The frame with every channel scaled by ``factor`` (0.7 = 30 % darker), saturated."""
    return cv2.convertScaleAbs(frame_bgr, alpha=float(factor), beta=0.0)


def detection_rate(frames: Sequence[np.ndarray], params: DetectorParams,
                   factor: float = 1.0) -> float:
    """Fraction of the frames in which the detector finds a ball (after a brightness change)."""
    if not frames:
        raise ValueError('no frame to measure the detection rate on')
    detector = BallDetector(params)
    return sum(detector.detect(brightness(f, factor) if factor != 1.0 else f) is not None
               for f in frames) / len(frames)


def params_yaml(params: DetectorParams, node_name: str = 'ball_detector', note: str = '',
                tracker: TrackerParams | None = None) -> str:
    """The detector's parameter file (the layout of config/ball_detector.yaml): every
    DetectorParams and TrackerParams field; the node's own rows keep their defaults."""
    lines = [YAML_HEADER.rstrip('\n')]
    if note:
        lines += [f'# {line}' for line in note.splitlines()]
    lines += [key_line(node_name), f'  {PARAMETERS}:']
    values = {**params.to_dict(), **(tracker or TrackerParams()).to_dict()}
    for name, value in values.items():
        text = repr(float(value)) if isinstance(value, float) else str(int(value))
        lines.append(f'    {name}: {text}')
    return '\n'.join(lines) + '\n'


def mask_preview(frame_bgr: np.ndarray, params: DetectorParams) -> np.ndarray:
    """Frame (resized to the detector's size), its colour mask, and the annotated detection,
    side by side: what the limits select."""
    from follower_core.detection import annotate, color_mask
    mask = cv2.cvtColor(color_mask(frame_bgr, params), cv2.COLOR_GRAY2BGR)
    ball = BallDetector(params).detect(frame_bgr)
    return np.hstack([annotate(frame_bgr, ball, params), mask])


def with_limits(params: DetectorParams, limits: Mapping[str, int]) -> DetectorParams:
    """A copy of params with the calibrated HSV limits."""
    values = params.to_dict()
    values.update(limits)
    return DetectorParams.from_dict(values)
