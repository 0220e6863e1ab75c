"""Coloured-ball detection: the algorithm of the paper's Fig. 2 (section 3.2, results in 5.3).

Pipeline per frame (Fig. 2): BGR -> HSV -> ``inRange`` on the ball's HSV band -> morphological
open/close ("shrink and grow") + median filter -> Gaussian blur -> ``cv2.HoughCircles`` ->
candidate circles -> the candidate that best matches the colour mask. The horizontal centre of
the chosen circle is the paper's ``x_angle`` (pixels, 0..320 in a 320x240 frame) and the circle is
"close" (drawn red) when its radius is above a threshold radius, else "far" (green).

Where this differs from, or fills in, the paper:

* The paper does not say how one circle is chosen among several Hough candidates. It criticises
  [5] for following the *largest* object, so here every candidate is scored by how well it
  matches the colour mask: the fraction of its disc that is ball-coloured (``fill``) times the
  fraction of the touching mask blob that lies inside the disc (``coverage``). A yellow square
  gets a lower coverage than a yellow ball, a red circle gets no fill at all.
  Candidates whose disc is less than ``min_fill`` ball-coloured, or whose score is below
  ``min_score`` (same-hue clutter such as sunlit foliage), are rejected.
* Hough voting needs enough edge pixels, and its accumulator only holds centres inside the
  frame, so a very small ball or one cut by the frame edge may give no circle, or a circle too
  small or too large. So every mask blob is also a candidate (the contour fallback): its
  minimum enclosing circle, or for a blob touching the frame edge a least-squares circle
  through its outline away from the edge. Its disc must be filled to at least ``min_fill`` too
  (a disc passes, a square does not: 2/pi = 0.64). A centre outside the frame is clipped onto
  it, as x_angle is defined on 0..width.
* The chosen circle's centre and radius are refined from its mask blob when the blob is that
  circle alone (centroid and area-equivalent radius, sub-pixel), because Hough radii are coarse.
* The paper's Fig. 4/5 text swaps red and far once; physically, red = close (radius above the
  threshold), as the rest of section 3.2 says.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Mapping

import cv2
import numpy as np

RED_BGR = (0, 0, 255)
GREEN_BGR = (0, 255, 0)


@dataclass(frozen=True)
class DetectorParams:
    """Every threshold of the detector (section 3.2), validated on construction.

    HSV limits use OpenCV's ranges: H 0..179, S and V 0..255. When ``h_min > h_max`` the hue
    band wraps around 180 (for a red ball, e.g. h_min=170, h_max=10). Sizes are pixels of the
    configured frame (``frame_width`` x ``frame_height``; other frames are resized to it).
    The defaults detect a yellow ball (the simulator's BGR ~(0, 220, 240), hue 28, and the real
    yellow ball footage, hue 20-25) and reject orange (hue <= 17) and green (hue >= 40).
    """

    h_min: int = 18
    h_max: int = 32
    s_min: int = 180
    s_max: int = 255
    v_min: int = 50
    v_max: int = 255
    morph_kernel: int = 5          # px, elliptical kernel of the open/close; 1 disables
    median_ksize: int = 5          # px, odd, median filter after the morphology; 1 disables
    blur_ksize: int = 9            # px, odd, Gaussian kernel before Hough
    blur_sigma: float = 2.0        # px, Gaussian sigma
    hough_dp: float = 1.0          # accumulator resolution divisor (>= 1)
    hough_min_dist: float = 20.0   # px, minimum distance between circle centres
    hough_param1: float = 100.0    # Canny high threshold on the blurred mask
    hough_param2: float = 14.0     # accumulator votes needed for a circle
    min_radius: int = 5            # px
    max_radius: int = 130          # px
    close_radius_px: float = 24.0  # px, radius above which the ball is "close" (red circle)
    min_fill: float = 0.7          # fraction of the circle's disc that must be ball-coloured
    min_score: float = 0.6         # fill x coverage a candidate needs to count as the ball
    frame_width: int = 320         # px
    frame_height: int = 240        # px

    def __post_init__(self) -> None:
        problems = []
        for name, upper in (('h_min', 179), ('h_max', 179), ('s_min', 255), ('s_max', 255),
                            ('v_min', 255), ('v_max', 255)):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
                    or not 0 <= value <= upper:
                problems.append(f'{name} must be an integer in 0..{upper}, got {value!r}')
        for low, high in (('s_min', 's_max'), ('v_min', 'v_max')):
            if not problems and getattr(self, low) > getattr(self, high):
                problems.append(f'{low} ({getattr(self, low)}) must not exceed {high} '
                                f'({getattr(self, high)})')
        for name in ('morph_kernel', 'median_ksize', 'blur_ksize'):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
                    or not 1 <= value <= 31:
                problems.append(f'{name} must be an integer in 1..31, got {value!r}')
            elif name != 'morph_kernel' and value % 2 == 0:
                problems.append(f'{name} must be odd, got {value}')
        for name, low, high in (('blur_sigma', 0.0, 20.0), ('hough_dp', 1.0, 4.0),
                                ('hough_min_dist', 1.0, 1000.0), ('hough_param1', 1.0, 255.0),
                                ('hough_param2', 1.0, 255.0), ('close_radius_px', 0.0, 1000.0),
                                ('min_fill', 0.0, 1.0), ('min_score', 0.0, 1.0)):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.number)) or isinstance(value, bool) \
                    or not np.isfinite(value) or not low <= value <= high:
                problems.append(f'{name} must be a number in [{low}, {high}], got {value!r}')
        for name, low, high in (('min_radius', 1, 1000), ('max_radius', 1, 1000),
                                ('frame_width', 16, 4096), ('frame_height', 16, 4096)):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) \
                    or not low <= value <= high:
                problems.append(f'{name} must be an integer in {low}..{high}, got {value!r}')
        if not problems and self.min_radius > self.max_radius:
            problems.append(f'min_radius ({self.min_radius}) must not exceed max_radius '
                            f'({self.max_radius})')
        if problems:
            raise ValueError('invalid DetectorParams: ' + '; '.join(problems))

    @property
    def hsv_lower(self) -> tuple[int, int, int]:
        """Lower HSV limit (H may be above the upper H: the band then wraps around 180)."""
        return (self.h_min, self.s_min, self.v_min)

    @property
    def hsv_upper(self) -> tuple[int, int, int]:
        """Upper HSV limit."""
        return (self.h_max, self.s_max, self.v_max)

    @property
    def frame_size(self) -> tuple[int, int]:
        """(width, height) every frame is resized to; x_angle lies in 0..width."""
        return (self.frame_width, self.frame_height)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> 'DetectorParams':
        """Build from a mapping (e.g. ROS parameters); unknown keys are an error, missing keys
        keep their defaults. Integer fields accept integral floats; floats accept ints."""
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(f'unknown detector parameter(s): {", ".join(unknown)}')
        converted = {}
        for name, value in values.items():
            default = getattr(cls, name)
            if isinstance(default, int) and isinstance(value, float) and value.is_integer():
                value = int(value)
            elif isinstance(default, float) and isinstance(value, int) \
                    and not isinstance(value, bool):
                value = float(value)
            converted[name] = value
        return cls(**converted)

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict (the node's parameter names and values)."""
        return asdict(self)


@dataclass(frozen=True)
class Ball:
    """A detected ball in the configured frame: x is the paper's x_angle (px, 0..width)."""

    x: float
    y: float
    radius: float
    close: bool
    score: float


def _check_frame(frame_bgr: Any) -> None:
    if not isinstance(frame_bgr, np.ndarray):
        raise ValueError(f'frame must be a numpy array, got {type(frame_bgr).__name__}')
    if frame_bgr.dtype != np.uint8:
        raise ValueError(f'frame must be uint8 BGR, got dtype {frame_bgr.dtype}')
    if frame_bgr.ndim != 3 or frame_bgr.shape[2] != 3:
        raise ValueError(f'frame must be HxWx3 BGR, got shape {frame_bgr.shape}')
    if frame_bgr.shape[0] < 2 or frame_bgr.shape[1] < 2:
        raise ValueError(f'frame is too small: shape {frame_bgr.shape}')


def _to_frame_size(frame_bgr: np.ndarray, params: DetectorParams) -> np.ndarray:
    """Validate and resize to the configured size (section 5.3: 320x240), so x_angle is always
    in 0..frame_width whatever camera resolution comes in."""
    _check_frame(frame_bgr)
    height, width = frame_bgr.shape[:2]
    if (width, height) == params.frame_size:
        return frame_bgr
    shrinking = width > params.frame_width or height > params.frame_height
    return cv2.resize(frame_bgr, params.frame_size,
                      interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR)


def _raw_mask(frame_bgr: np.ndarray, params: DetectorParams) -> np.ndarray:
    hsv = cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2HSV)
    if params.h_min <= params.h_max:
        return cv2.inRange(hsv, np.array(params.hsv_lower, np.uint8),
                           np.array(params.hsv_upper, np.uint8))
    # Hue band wraps around 180 (red): [h_min, 179] or [0, h_max].
    upper_part = cv2.inRange(hsv, np.array((params.h_min, params.s_min, params.v_min), np.uint8),
                             np.array((179, params.s_max, params.v_max), np.uint8))
    lower_part = cv2.inRange(hsv, np.array((0, params.s_min, params.v_min), np.uint8),
                             np.array((params.h_max, params.s_max, params.v_max), np.uint8))
    return cv2.bitwise_or(upper_part, lower_part)


def color_mask(frame_bgr: np.ndarray, params: DetectorParams) -> np.ndarray:
    """Ball-colour mask (uint8 0/255) of Fig. 2 after HSV inRange, morphological open/close and
    the median filter, at the configured frame size. Exposed for HSV calibration."""
    frame = _to_frame_size(frame_bgr, params)
    mask = _raw_mask(frame, params)
    if params.morph_kernel > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE,
                                           (params.morph_kernel, params.morph_kernel))
        # "Shrink and grow" (section 3.2): opening drops speckles, closing fills highlights.
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    if params.median_ksize > 1:
        mask = cv2.medianBlur(mask, params.median_ksize)
    return mask


@dataclass(frozen=True)
class _Candidate:
    x: float
    y: float
    radius: float
    fill: float
    coverage: float
    label: int

    @property
    def score(self) -> float:
        return self.fill * self.coverage


class BallDetector:
    """Fig. 2 detector: ``detect(frame_bgr)`` returns the best-matching :class:`Ball` or None."""

    def __init__(self, params: DetectorParams | None = None) -> None:
        self.params = params if params is not None else DetectorParams()

    def detect(self, frame_bgr: np.ndarray) -> Ball | None:
        """Detect the ball in a BGR uint8 frame (any size; resized to the configured size).

        Raises ValueError for a frame that is not an HxWx3 uint8 array.
        """
        params = self.params
        mask = color_mask(frame_bgr, params)
        if not mask.any():
            return None
        count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        blurred = cv2.GaussianBlur(mask, (params.blur_ksize, params.blur_ksize),
                                   params.blur_sigma)
        circles = cv2.HoughCircles(blurred, cv2.HOUGH_GRADIENT, params.hough_dp,
                                   params.hough_min_dist, param1=params.hough_param1,
                                   param2=params.hough_param2, minRadius=params.min_radius,
                                   maxRadius=params.max_radius)
        candidates = []
        if circles is not None:
            for x, y, radius in circles.reshape(-1, 3):
                candidate = self._score(mask, labels, stats, float(x), float(y), float(radius))
                if candidate is not None and candidate.fill >= params.min_fill:
                    candidates.append(candidate)
        # Every blob's own circle competes as well: Hough misses tiny balls and balls cut by
        # the frame edge, or lands a too-small or too-large circle on them.
        candidates += self._blob_fallback(mask, labels, stats, count)
        candidates = [c for c in candidates if c.score >= params.min_score]
        if not candidates:
            return None
        best = max(candidates, key=lambda c: c.score)
        x, y, radius = self._refine(best, labels, stats)
        if radius < params.min_radius:
            return None
        # A ball cut by the frame edge may have its centre outside the frame; x_angle is
        # defined on the frame (0..width, section 5.3), so the centre is clipped onto it.
        x = float(np.clip(x, 0.0, params.frame_width))
        y = float(np.clip(y, 0.0, params.frame_height))
        return Ball(x=x, y=y, radius=radius, close=bool(radius > params.close_radius_px),
                    score=float(best.score))

    @staticmethod
    def _score(mask: np.ndarray, labels: np.ndarray, stats: np.ndarray, x: float, y: float,
               radius: float) -> _Candidate | None:
        """Fill (ball-coloured fraction of the disc inside the frame) and coverage (fraction of
        the main touching blob inside the disc) of one circle."""
        height, width = mask.shape
        x0, x1 = max(int(x - radius) - 1, 0), min(int(x + radius) + 2, width)
        y0, y1 = max(int(y - radius) - 1, 0), min(int(y + radius) + 2, height)
        if x0 >= x1 or y0 >= y1:
            return None
        yy, xx = np.mgrid[y0:y1, x0:x1]
        disc = (xx - x) ** 2 + (yy - y) ** 2 <= radius ** 2
        disc_pixels = int(disc.sum())
        if disc_pixels == 0:
            return None
        inside = labels[y0:y1, x0:x1][disc]
        inside = inside[inside > 0]
        fill = inside.size / disc_pixels
        if inside.size == 0:
            return _Candidate(x, y, radius, 0.0, 0.0, 0)
        per_label = np.bincount(inside)
        label = int(per_label.argmax())
        coverage = per_label[label] / stats[label, cv2.CC_STAT_AREA]
        return _Candidate(x, y, radius, float(fill), float(coverage), label)

    def _blob_fallback(self, mask: np.ndarray, labels: np.ndarray, stats: np.ndarray,
                       count: int) -> list[_Candidate]:
        """Solid round blobs that Hough missed (tiny, or cut by the frame edge): the blob's
        minimum enclosing circle, accepted when the blob fills at least min_fill of it."""
        params = self.params
        candidates = []
        min_area = 0.5 * np.pi * params.min_radius ** 2
        for label in range(1, count):
            if stats[label, cv2.CC_STAT_AREA] < min_area:
                continue
            x0, y0 = stats[label, cv2.CC_STAT_LEFT], stats[label, cv2.CC_STAT_TOP]
            w, h = stats[label, cv2.CC_STAT_WIDTH], stats[label, cv2.CC_STAT_HEIGHT]
            blob = (labels[y0:y0 + h, x0:x0 + w] == label).astype(np.uint8)
            contours, _ = cv2.findContours(blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            points = np.vstack(contours).reshape(-1, 2).astype(np.float64) + (x0, y0)
            height, width = mask.shape
            on_border = ((points[:, 0] <= 0) | (points[:, 0] >= width - 1)
                         | (points[:, 1] <= 0) | (points[:, 1] >= height - 1))
            if on_border.any():
                # Cut by the frame edge: the centre may lie outside the frame, so fit a circle
                # to the blob's outline away from the edge instead of enclosing it.
                fitted = _fit_circle(points[~on_border])
                if fitted is None:
                    continue
                x, y, radius = fitted
            else:
                (x, y), radius = cv2.minEnclosingCircle(points.astype(np.float32))
            radius += 0.5  # contour runs through pixel centres; the disc edge is half a pixel out
            if not params.min_radius <= radius <= params.max_radius:
                continue
            candidate = self._score(mask, labels, stats, x, y, radius)
            if candidate is not None and candidate.fill >= params.min_fill:
                candidates.append(candidate)
        return candidates

    def _refine(self, best: _Candidate, labels: np.ndarray,
                stats: np.ndarray) -> tuple[float, float, float]:
        """Sub-pixel centre and radius from the candidate's blob when that blob is the ball
        alone (inside the grown circle) and not cut by the frame edge; otherwise the circle as
        found."""
        if best.label == 0:
            return best.x, best.y, best.radius
        height, width = labels.shape
        x0, y0 = stats[best.label, cv2.CC_STAT_LEFT], stats[best.label, cv2.CC_STAT_TOP]
        w, h = stats[best.label, cv2.CC_STAT_WIDTH], stats[best.label, cv2.CC_STAT_HEIGHT]
        if x0 == 0 or y0 == 0 or x0 + w >= width or y0 + h >= height:
            return best.x, best.y, best.radius
        # The blob must lie within the circle grown by 30 % (+1.5 px for small Hough radii):
        # otherwise it is the ball merged with something else and its centroid would be off.
        reach = 1.3 * best.radius + 1.5
        if (x0 < best.x - reach or x0 + w - 1 > best.x + reach
                or y0 < best.y - reach or y0 + h - 1 > best.y + reach):
            return best.x, best.y, best.radius
        blob = labels[y0:y0 + h, x0:x0 + w] == best.label
        ys, xs = np.nonzero(blob)
        # Pixel centres are at integer coordinates, as in the Hough output.
        radius = float(np.sqrt(xs.size / np.pi))
        if not 0.7 * best.radius <= radius <= 1.3 * best.radius:
            return best.x, best.y, best.radius
        return float(xs.mean() + x0), float(ys.mean() + y0), radius


def _fit_circle(points: np.ndarray) -> tuple[float, float, float] | None:
    """Least-squares (Kasa) circle through outline points; None when too few points or when
    they are not on a circle (RMS residual above 15 % of the radius; real balls with shadows and
    highlights reach ~11 %)."""
    if len(points) < 8:
        return None
    xs, ys = points[:, 0], points[:, 1]
    design = np.column_stack([xs, ys, np.ones_like(xs)])
    solution, *_ = np.linalg.lstsq(design, xs ** 2 + ys ** 2, rcond=None)
    cx, cy = solution[0] / 2, solution[1] / 2
    radius_sq = solution[2] + cx ** 2 + cy ** 2
    if radius_sq <= 0:
        return None
    radius = float(np.sqrt(radius_sq))
    residual = np.sqrt(np.mean((np.hypot(xs - cx, ys - cy) - radius) ** 2))
    if residual > 0.15 * radius:
        return None
    return float(cx), float(cy), radius


def annotate(frame_bgr: np.ndarray, ball: Ball | None, params: DetectorParams) -> np.ndarray:
    """Annotated copy of the frame at the configured size (Figs. 3-5): the circle red when
    close, green when far, x_angle written beside it with cv2.putText; "no ball" when None."""
    frame = _to_frame_size(frame_bgr, params).copy()
    if ball is None:
        cv2.putText(frame, 'no ball', (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255),
                    2, cv2.LINE_AA)
        return frame
    colour = RED_BGR if ball.close else GREEN_BGR
    centre = (int(round(ball.x)), int(round(ball.y)))
    cv2.circle(frame, centre, max(int(round(ball.radius)), 1), colour, 2)
    cv2.circle(frame, centre, 2, colour, -1)
    text = f'x={ball.x:.0f}'
    (text_w, text_h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
    text_x = centre[0] + int(ball.radius) + 4
    if text_x + text_w > frame.shape[1]:
        text_x = max(centre[0] - int(ball.radius) - 4 - text_w, 0)
    text_y = min(max(centre[1] + text_h // 2, text_h), frame.shape[0] - 2)
    cv2.putText(frame, text, (text_x, text_y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1,
                cv2.LINE_AA)
    return frame
