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
* Only ``max_candidates`` blobs are examined, in order of area times compactness squared
  (a small far ball must not lose its place to larger ragged clutter), and a blob that cannot
  outrank the best candidate found so far is skipped (bounded, smaller work per frame).
* The surround test (``surround_power``): a ball stands apart from other ball-coloured
  pixels, a ball-sized piece of a banner, poster, shirt or foliage does not. A blob's place in
  the examination order and a candidate's rank are multiplied by ``(1 - f) ** surround_power``
  (at least ``SURROUND_FLOOR``, one half), f = the share of its surroundings in the HSV band
  before the opening (for a blob, a frame around its bounding box; for a circle, points at 1.5
  and 2 radii).
* In the tracker's searches (``detect(..., outline_fit=True)``) a blob whose own and Hough
  circles fail also gets a circle fitted through the round part of its outline (a ball merged
  with same-coloured clutter by the closing), when its largest inscribed circle has a radius of
  at least ``outline_fit_radius`` and at most ``FIT_MAX_SURROUND`` of the circle's surroundings
  is in the band. A single ``detect()`` (a still photo) never does: the tracker confirms every
  new ball over frames, a photo has no second look.
* The chosen circle's centre and radius are refined from its mask blob when the blob is that
  circle alone (centroid and area-equivalent radius, sub-pixel), because Hough radii are coarse.
* The paper's Fig. 4/5 text swaps red and far once; physically, red = close (radius above the
  threshold), as the rest of section 3.2 says.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Mapping, Sequence

import cv2
import numpy as np

from follower_core.parameters import Table, from_dataclass

RED_BGR = (0, 0, 255)
GREEN_BGR = (0, 255, 0)
SURROUND_FLOOR = 0.5  # the surround test at most halves a rank (_surround_factor)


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
    morph_kernel: int = 3          # px, elliptical kernel of the opening; 1 disables
    close_kernel: int = 5          # px, elliptical kernel of the closing; 1 disables
    median_ksize: int = 3          # px, odd, median filter after the morphology; 1 disables
    blur_ksize: int = 9            # px, odd, Gaussian kernel before Hough
    blur_sigma: float = 2.0        # px, Gaussian sigma
    hough_dp: float = 1.0          # accumulator resolution divisor (>= 1)
    hough_min_dist: float = 20.0   # px, minimum distance between circle centres
    hough_param1: float = 100.0    # Canny high threshold on the blurred mask
    hough_param2: float = 14.0     # accumulator votes needed for a circle
    min_radius: int = 2            # px
    max_radius: int = 130          # px
    close_radius_px: float = 24.0  # px, radius above which the ball is "close" (red circle)
    min_fill: float = 0.7          # fill a clean blob needs for the sub-pixel refinement
    min_score: float = 0.3         # fill x outline a candidate needs to count as the ball
    min_outline: float = 0.5       # fraction of the circle that must be a mask edge
    min_chroma: float = 0.0        # CIELAB chroma the ball's colour needs (0 = off; calibrated)
    grow_hue_margin: int = 6       # hue units the band is widened by when growing a blob
    grow_s_factor: float = 0.5     # s_min x this is the grown band's lower saturation
    grow_v_factor: float = 0.5     # v_min x this is the grown band's lower value
    surround_power: float = 12.0   # rank x (1 - ball-coloured share around it)^this, >= 0.5x
    outline_fit_radius: float = 6.0  # px, inscribed radius for a tracked search's outline fit
    max_candidates: int = 4        # blobs examined per frame, compact first (bounds work)
    max_hough: int = 2             # blobs per frame that may be grown and get a Hough pass
    frame_width: int = 320         # px
    frame_height: int = 240        # px

    def __post_init__(self) -> None:
        problems = []
        for param in DETECTOR_TABLE:  # ranges, types and odd apertures: the table's rows
            value = getattr(self, param.name)
            if isinstance(value, np.integer):
                object.__setattr__(self, param.name, int(value))
            elif isinstance(value, np.floating):
                object.__setattr__(self, param.name, float(value))
            error = param.check(getattr(self, param.name))
            if error is not None:
                problems.append(error)
        if not problems:
            for low, high in (('s_min', 's_max'), ('v_min', 'v_max'),
                              ('min_radius', 'max_radius')):
                if getattr(self, low) > getattr(self, high):
                    problems.append(f'{low} ({getattr(self, low)}) must not exceed {high} '
                                    f'({getattr(self, high)})')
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


# The detector's parameters (the ball_detector node declares them from here): one row per
# DetectorParams field, whose default is the field's. Every row is live.
DETECTOR_TABLE: Table = from_dataclass(DetectorParams, {
    'h_min': dict(description='lower hue limit (OpenCV hue = deg/2); above h_max the band '
                  'wraps around 180 (red)', low=0, high=179),
    'h_max': dict(description='upper hue limit (OpenCV hue = deg/2)', low=0, high=179),
    's_min': dict(description='lower saturation limit', low=0, high=255),
    's_max': dict(description='upper saturation limit', low=0, high=255),
    'v_min': dict(description='lower value (brightness) limit', low=0, high=255),
    'v_max': dict(description='upper value (brightness) limit', low=0, high=255),
    'morph_kernel': dict(description='side of the elliptical opening kernel (1 = off)',
                         unit='px', low=1, high=31),
    'close_kernel': dict(description='side of the elliptical closing kernel (1 = off)',
                         unit='px', low=1, high=31),
    'median_ksize': dict(description='median filter aperture (1 = off)', unit='px', low=1,
                         high=31, odd=True),
    'blur_ksize': dict(description='Gaussian blur kernel before Hough', unit='px', low=1,
                       high=31, odd=True),
    'blur_sigma': dict(description='Gaussian blur sigma (0 = from the kernel size)',
                       unit='px', low=0.0, high=20.0),
    'hough_dp': dict(description='HoughCircles accumulator resolution divisor', low=1.0,
                     high=4.0),
    'hough_min_dist': dict(description='HoughCircles minimum distance between centres',
                           unit='px', low=1.0, high=1000.0),
    'hough_param1': dict(description='HoughCircles Canny high threshold', low=1.0,
                         high=255.0),
    'hough_param2': dict(description='HoughCircles accumulator votes for a circle (lower '
                         'finds more, and more false, circles)', low=1.0, high=255.0),
    'min_radius': dict(description='smallest ball radius', unit='px', low=1, high=1000),
    'max_radius': dict(description='largest ball radius', unit='px', low=1, high=1000),
    'close_radius_px': dict(description='radius above which the ball is close (red circle, '
                            'the robot rests)', unit='px', low=0.0, high=1000.0),
    'min_fill': dict(description='ball-coloured fraction of its disc a clean blob circle '
                     'needs for its centre and radius to be refined from the blob (sub-pixel)',
                     low=0.0, high=1.0),
    'min_score': dict(description='fill x outline a candidate needs to be the ball',
                      low=0.0, high=1.0),
    'min_outline': dict(description='fraction of a circle that must be a mask edge (inside '
                        'ball-coloured, just outside not)', low=0.0, high=1.0),
    'min_chroma': dict(description="CIELAB chroma (a*b* distance from grey) a candidate's "
                       'mean colour needs: dark or faintly tinted clutter that the HSV band '
                       'admits is hardly coloured (0 = off; calibrate_color sets it from the '
                       "ball's own chroma)", low=0.0, high=180.0),
    'grow_hue_margin': dict(description="hue units the band widens by when a blob grows into "
                            "the ball's highlight and shadow", low=0, high=90),
    'grow_s_factor': dict(description='s_min x this is the grown band\'s lower saturation',
                          low=0.0, high=1.0),
    'grow_v_factor': dict(description='v_min x this is the grown band\'s lower value',
                          low=0.0, high=1.0),
    'surround_power': dict(description='surround test: a candidate\'s rank (and a blob\'s place '
                           'in the examination order) is multiplied by (1 - f)^this, at least '
                           f'{SURROUND_FLOOR:g}, f = the in-band share of its surroundings '
                           '(points at 1.5 and 2 radii; for a blob, a frame around its box): a '
                           'ball stands apart, a piece of a same-coloured banner or shirt does '
                           'not (0 = off)',
                           low=0.0, high=64.0),
    'outline_fit_radius': dict(description='in the tracker\'s searches only (confirmed over '
                               'frames; a single detect() never does it): a blob whose own and '
                               'Hough circles fail and whose largest inscribed circle has at '
                               'least this radius also gets a circle fitted through its outline '
                               '(a ball merged with same-coloured clutter, partly hidden; '
                               '0 = off)',
                               unit='px', low=0.0, high=1000.0),
    'max_candidates': dict(description='mask blobs examined per frame, compact ones first '
                           '(area x compactness^2 x the surround factor; bounds the work)',
                           low=1, high=64),
    'max_hough': dict(description='blobs per frame that are not clean discs and may be grown '
                      'and get a HoughCircles pass (bounds the work)', low=0, high=64),
    # Read-only: x_angle's range and the close radius are in these pixels, and the planner
    # (its frame_width) and the trained networks (x_angle standardised for 0..320) assume them;
    # set live, 640 made the planner drop every detection right of 320 and steer on the rest.
    'frame_width': dict(description='width frames are resized to: the range of x_angle (the '
                        "planner's frame_width and the model's inputs must agree; the paper's "
                        '320)', unit='px', low=16, high=4096, read_only=True),
    'frame_height': dict(description='height frames are resized to', unit='px', low=16,
                         high=4096, read_only=True),
})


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


def color_mask(frame_bgr: np.ndarray, params: DetectorParams) -> np.ndarray:
    """Ball-colour mask (uint8 0/255) of Fig. 2 after HSV inRange, morphological open/close and
    the median filter, at the configured frame size. Exposed for HSV calibration."""
    frame = _to_frame_size(frame_bgr, params)
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    return BallDetector(params)._clean(_hsv_band(hsv, *params.hsv_lower, *params.hsv_upper))


@dataclass(frozen=True)
class _Candidate:
    x: float
    y: float
    radius: float
    score: float
    visible: float  # fraction of the disc inside the frame
    fill: float = 1.0  # ball-coloured fraction of the disc
    outline: float = 1.0  # fraction of the circle that is a mask edge
    hough: bool = False  # a HoughCircles circle (not the blob's own)
    fitted: bool = False  # fitted through part of the outline (_outline_circle)


# Unit-circle samples for the outline evidence (48 directions) and a disc grid for the fill.
_ANGLES = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
_RING = np.column_stack([np.cos(_ANGLES), np.sin(_ANGLES)])
_GRID = np.array([(gx, gy) for gx in np.linspace(-0.9, 0.9, 10)
                  for gy in np.linspace(-0.9, 0.9, 10) if gx * gx + gy * gy <= 0.81])


# All samples of _evaluate in one array (disc grid, inner ring, outer ring) and which of the
# three radii (the circle's, the inner and the outer ring's) scales each.
_SAMPLES = np.concatenate([_GRID, _RING, _RING])
_SAMPLE_BLOCK = np.repeat([0, 1, 2], [len(_GRID), len(_RING), len(_RING)])[:, None]

_RIM_KERNEL = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))
# The wide growth (_grow) of a blob that only part of a ball may be: its limit, in enclosing
# radii of the blob (the part can be a crescent on one side of a ball twice its size: 2.0 lost
# a teal dev ball, 2.2 and 2.6 found the same balls on the calibration and dev photos), and the
# largest share of the wide band on that limit (the ball stands apart there; the gains lie at
# 0-0.05, RoboCup clutter mostly at 0.1-0.25), judged only when at least WIDE_MIN_INSIDE of
# the limit lies in the frame (else too little of the surroundings is seen: not grown; a
# frame-sized region had the wide growth redone over the whole frame, ~2 ms).
WIDE_REACH = 2.6
WIDE_RING_MAX = 0.1
WIDE_MIN_INSIDE = 0.5
CLEAN_OUTLINE = 0.9  # outline of a clean disc (the refinement; the wide growth in _examine)
MIN_GROW_SIDE = 6  # px, smaller blobs are judged as they are
HOUGH_MAX_SIDE = 80  # px, larger blob crops are downsampled to this before HoughCircles
# An outline-fitted circle with more of its surroundings (_surround) in the band is not a
# candidate: foliage fits one anywhere. Chosen on the yellow clip (the only footage with
# same-coloured clutter; fitted balls 0.0-0.15, fitted foliage 0.18-0.31; at 0.2 a fitted leaf
# patch behind the occluder is reported in the committed copy; 0.1 loses a ball frame).
FIT_MAX_SURROUND = 0.15
OUTLINE_FIT_STEPS = 4  # least-squares fits of _outline_circle, each dropping off-fit points


def _hsv_band(hsv: np.ndarray, h_min: int, s_min: int, v_min: int, h_max: int, s_max: int,
              v_max: int) -> np.ndarray:
    """inRange with a hue band that wraps around 180 when h_min > h_max (red)."""
    if h_min <= h_max:
        return cv2.inRange(hsv, (h_min, s_min, v_min), (h_max, s_max, v_max))
    return cv2.bitwise_or(cv2.inRange(hsv, (h_min, s_min, v_min), (179, s_max, v_max)),
                          cv2.inRange(hsv, (0, s_min, v_min), (h_max, s_max, v_max)))


_LAB_READY = False


def _warm_lab() -> None:
    """OpenCV builds its 8-bit Lab tables on the first conversion (~0.2 s): done once, when a
    detector with the chroma gate on is built, so that no frame pays for it (``_chroma``)."""
    global _LAB_READY
    if not _LAB_READY:
        cv2.cvtColor(np.zeros((1, 1, 3), np.uint8), cv2.COLOR_BGR2LAB)
        _LAB_READY = True


class BallDetector:
    """Fig. 2 detector: ``detect(frame_bgr)`` returns the best-matching :class:`Ball` or None.

    ``detect(frame, roi=(x0, y0, x1, y1))`` searches only that region of the configured frame
    (used by :class:`follower_core.tracking.BallTracker`); coordinates stay frame coordinates.
    """

    def __init__(self, params: DetectorParams | None = None) -> None:
        self.params = params if params is not None else DetectorParams()
        if self.params.min_chroma > 0.0:
            _warm_lab()
        p = self.params
        self._open = (cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.morph_kernel,) * 2)
                      if p.morph_kernel > 1 else None)
        self._close = (cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.close_kernel,) * 2)
                       if p.close_kernel > 1 else None)
        margin = p.grow_hue_margin
        # (h_min, s_min, v_min, h_max, s_max, v_max) of the wider band blobs may grow into.
        low_s, low_v = int(p.s_min * p.grow_s_factor), int(p.v_min * p.grow_v_factor)
        if p.h_min <= p.h_max and p.h_max - p.h_min + 2 * margin >= 179:
            self._grow_band = (0, low_s, low_v, 179, p.s_max, p.v_max)
        else:
            self._grow_band = ((p.h_min - margin) % 180, low_s, low_v, (p.h_max + margin) % 180,
                               p.s_max, p.v_max)

    def detect(self, frame_bgr: np.ndarray,
               roi: tuple[int, int, int, int] | None = None, *,
               outline_fit: bool = False) -> Ball | None:
        """Detect the ball in a BGR uint8 frame (any size; resized to the configured size).

        ``outline_fit`` (the tracker's searches, whose new balls are confirmed over frames):
        also try a circle fitted through the outline of a blob whose own and Hough circles
        fail (``outline_fit_radius``). Raises ValueError for a frame that is not an HxWx3
        uint8 array.
        """
        params = self.params
        self._outline_fit = outline_fit and params.outline_fit_radius > 0.0
        frame = _to_frame_size(frame_bgr, params)
        x_off = y_off = 0
        if roi is not None:
            x0, y0, x1, y1 = (int(v) for v in roi)
            x0, y0 = max(x0, 0), max(y0, 0)
            x1, y1 = min(x1, params.frame_width), min(y1, params.frame_height)
            if x1 - x0 < 4 or y1 - y0 < 4:
                return None
            frame, x_off, y_off = frame[y0:y1, x0:x1], x0, y0
        blobs = self._blobs(frame)
        if blobs is None:
            return None
        hsv, raw, mask, contours, boxes, order = blobs
        # The frame border is an edge cut only where the frame (not the ROI) ends.
        borders = (x_off == 0, y_off == 0, x_off + frame.shape[1] >= params.frame_width,
                   y_off + frame.shape[0] >= params.frame_height)
        best: _Candidate | None = None
        self._hough_budget = params.max_hough
        self._extent = (frame.shape[1], frame.shape[0])  # searched region, for the border
        best_rank = -1.0
        for index in order:
            # Exact pruning: no circle of this blob can be larger than its grown crop, and a
            # rank never exceeds its size discount, so a blob that cannot beat the best found
            # so far is not examined (blobs come largest first: most small ones are skipped).
            if best is not None and _rank_bound(boxes[index]) <= best_rank:
                continue
            for candidate in self._examine(hsv, mask, contours[index], boxes[index], borders):
                if candidate.score < params.min_score:
                    continue
                rank = _rank(candidate)
                if candidate.fitted and _surround(raw, candidate) > FIT_MAX_SURROUND:
                    continue  # a fitted circle must stand apart (FIT_MAX_SURROUND)
                if rank > best_rank and params.surround_power > 0.0:
                    rank *= _surround_factor(_surround(raw, candidate), params.surround_power)
                if rank > best_rank and (params.min_chroma <= 0.0
                                         or _chroma(frame, mask, candidate) >= params.min_chroma):
                    best, best_rank = candidate, rank
        if best is None or best.score < params.min_score:
            return None
        # A ball cut by the frame edge may have its centre outside the frame: it is clipped
        # onto the frame's outermost pixel (x_angle is defined on the frame, section 5.3).
        x = float(np.clip(best.x + x_off, 0.0, params.frame_width - 1))
        y = float(np.clip(best.y + y_off, 0.0, params.frame_height - 1))
        return Ball(x=x, y=y, radius=best.radius, close=bool(best.radius > params.close_radius_px),
                    score=float(best.score))

    def _blobs(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, Sequence,
                                                 list, list[int]] | None:
        """A frame's HSV image, raw band, cleaned mask, blob contours and boxes, and the indices
        of the blobs to examine, best first; None when the mask has no blob."""
        params = self.params
        hsv = self._to_hsv(frame)
        raw = _hsv_band(hsv, *params.hsv_lower, *params.hsv_upper)
        mask = self._clean(raw)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            return None
        # Bounded work: only the largest max_candidates blobs are examined, whatever the mask.
        min_area = max(2.0, 0.5 * np.pi * params.min_radius ** 2)
        boxes = [cv2.boundingRect(c) for c in contours]
        height, width = frame.shape[:2]

        def plausible(box: tuple[int, int, int, int]) -> bool:
            # Cheap shape gate: big enough, and not a thin streak unless cut by the frame edge.
            x, y, w, h = box
            cut = x == 0 or y == 0 or x + w >= width or y + h >= height
            return w * h >= min_area and (cut or max(w, h) <= 3 * min(w, h))

        priority = {i: _priority(contours[i], boxes[i])
                    for i, b in enumerate(boxes) if plausible(b)}
        order = sorted(priority, key=priority.__getitem__, reverse=True)
        if params.surround_power > 0.0 and len(order) > 1:
            # Blobs set apart from other ball-coloured pixels first (_box_surround). The factor
            # is at least SURROUND_FLOOR, so a blob whose priority is below that share of the
            # max_candidates-th one's cannot be examined whatever its surround: not measured.
            limit = (SURROUND_FLOOR * priority[order[params.max_candidates - 1]]
                     if len(order) > params.max_candidates else 0.0)
            order = [i for i in order if priority[i] >= limit]
            adjusted = {i: priority[i] * _surround_factor(_box_surround(raw, boxes[i]),
                                                          params.surround_power)
                        for i in order}
            order.sort(key=adjusted.__getitem__, reverse=True)
        order = order[:params.max_candidates]
        return hsv, raw, mask, contours, boxes, order

    def _to_hsv(self, frame: np.ndarray) -> np.ndarray:
        """The frame in HSV (a method: a second search of the same frame may reuse it)."""
        return cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)

    def _clean(self, mask: np.ndarray) -> np.ndarray:
        """Fig. 2's "shrink and grow" (open, close) and median filter."""
        if self._open is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        if self._close is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)
        if self.params.median_ksize > 1:
            mask = cv2.medianBlur(mask, self.params.median_ksize)
        return mask

    def _grow(self, hsv: np.ndarray, mask: np.ndarray, contour: np.ndarray,
              box: tuple[int, int, int, int]) -> tuple[np.ndarray, int, int, tuple | None]:
        """The blob grown into the wider band (highlight and shadow of the ball) around it:
        hysteresis thresholding in a crop around the blob, limited to the blob's enclosing
        circle enlarged by 10 %. Returns (blob crop, x0, y0, spread): ``spread`` is None, or,
        when the growth reached that limit on much of its rim (the blob is then returned as
        it was), what ``_grow_wide`` needs to try a wider limit."""
        height, width = mask.shape
        x, y, w, h = box
        x0, y0, x1, y1 = _grow_crop(x, y, w, h, width, height)
        seed = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.drawContours(seed, [contour], -1, 255, -1, offset=(-x0, -y0))
        if self.params.grow_s_factor >= 1.0 and self.params.grow_v_factor >= 1.0 \
                and self.params.grow_hue_margin == 0:
            return seed, x0, y0, None
        seed_x, seed_y = (int(v) for v in contour[0, 0] - np.array([x0, y0]))
        # The enclosing circle of a filled blob is that of its outline (cheaper).
        (cx, cy), radius = cv2.minEnclosingCircle(contour)
        grown = self._grow_within(hsv, seed, x0, y0, (seed_x, seed_y), (cx, cy),
                                  int(np.ceil(1.1 * radius + 1.0)))
        if grown is not None:
            return self._close_scaled(grown, w, h), x0, y0, None
        spread = (seed, x0, y0, (seed_x, seed_y), (cx, cy), radius)
        return self._close_scaled(seed, w, h), x0, y0, spread

    def _grow_wide(self, hsv: np.ndarray, spread: tuple) -> tuple[np.ndarray, int, int] | None:
        """The wide growth: a blob whose growth reached its limit (``_grow``) is either part of
        a background of similar colour or a ball of which only a part (its shaded side, a
        crescent) was in the strict band. It is grown once more inside a circle of WIDE_REACH
        times its enclosing radius; a growth that ends inside that circle is returned as
        (crop, x0, y0), closed like a blob of its size (_examine takes it only when it is a
        clean disc), else None."""
        seed, x0, y0, (seed_x, seed_y), (cx, cy), radius = spread
        height, width = hsv.shape[:2]
        reach = _wide_reach(radius)
        if _band_share_on_circle(hsv, self._grow_band, cx, cy, reach) > WIDE_RING_MAX:
            return None  # the wide band surrounds it there: a background, not a ball
        # The wide growth, in a crop that holds its limit and the blob.
        x1, y1 = x0 + seed.shape[1], y0 + seed.shape[0]
        wx0, wy0 = max(min(int(cx) - reach - 2, x0), 0), max(min(int(cy) - reach - 2, y0), 0)
        wx1 = min(max(int(cx) + reach + 3, x1), width)
        wy1 = min(max(int(cy) + reach + 3, y1), height)
        canvas = np.zeros((wy1 - wy0, wx1 - wx0), np.uint8)
        canvas[y0 - wy0:y1 - wy0, x0 - wx0:x1 - wx0] = seed
        grown = self._grow_within(hsv, canvas, wx0, wy0, (seed_x + x0 - wx0, seed_y + y0 - wy0),
                                  (cx, cy), reach)
        if grown is None:
            return None
        # A clean disc fills most of its enclosing circle: a growth that does not cannot
        # become one (a cheap test before the closing and the circle; not where it meets the
        # frame edge, whose cut disc fills less of its circle).
        gx, gy, gw, gh = cv2.boundingRect(grown)
        if gx + wx0 > 0 and gy + wy0 > 0 and gx + wx0 + gw < width and gy + wy0 + gh < height:
            outline, _ = cv2.findContours(grown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            _, enclosing = cv2.minEnclosingCircle(max(outline, key=cv2.contourArea))
            if cv2.countNonZero(grown) < 0.9 * self.params.min_fill * np.pi * enclosing ** 2:
                return None
        # Re-framed like a strict blob of its size (the padding Hough and the rings need).
        gx, gy = gx + wx0, gy + wy0
        x0, y0, x1, y1 = _grow_crop(gx, gy, gw, gh, width, height)
        out = np.zeros((y1 - y0, x1 - x0), np.uint8)
        sx0, sy0 = max(wx0, x0), max(wy0, y0)
        sx1, sy1 = min(wx1, x1), min(wy1, y1)
        out[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = grown[sy0 - wy0:sy1 - wy0,
                                                          sx0 - wx0:sx1 - wx0]
        return self._close_scaled(out, gw, gh), x0, y0

    def _grow_within(self, hsv: np.ndarray, blob: np.ndarray, x0: int, y0: int,
                     seed: tuple[int, int], centre: tuple[float, float],
                     reach: int) -> np.ndarray | None:
        """The blob (a crop at x0, y0) grown into the wide band inside the circle of radius
        ``reach`` around ``centre`` (frame coordinates); None when the growth reaches that
        circle on more than a quarter of its rim (the wide band goes on beyond it, and the
        clipped growth would be a disc made by the limit itself)."""
        loose = _hsv_band(hsv[y0:y0 + blob.shape[0], x0:x0 + blob.shape[1]], *self._grow_band)
        if self._open is not None:
            loose = cv2.morphologyEx(loose, cv2.MORPH_OPEN, self._open)
        limit = np.zeros_like(blob)
        cv2.circle(limit, (int(round(centre[0] - x0)), int(round(centre[1] - y0))), reach, 255,
                   -1)
        _, labels = cv2.connectedComponents((loose & limit) | blob, connectivity=8)
        # The blob is one connected part: the grown blob is the component it lies in.
        grown = cv2.compare(labels, int(labels[seed[1], seed[0]]), cv2.CMP_EQ)
        rim = cv2.subtract(limit, cv2.erode(limit, _RIM_KERNEL))
        rim = cv2.bitwise_and(rim, cv2.bitwise_not(blob))
        rim_pixels = cv2.countNonZero(rim)
        if rim_pixels and cv2.countNonZero(cv2.bitwise_and(grown, rim)) > 0.25 * rim_pixels:
            return None
        return grown

    def _close_scaled(self, blob: np.ndarray, w: int, h: int) -> np.ndarray:
        """Closing with a kernel that grows with the blob (6 % of its side, at least
        close_kernel): a large textured or dimpled ball gives a ragged mask that a fixed 5 px
        closing leaves ragged, and a small ball must not be merged with its neighbours."""
        side = max(self.params.close_kernel, 2 * int(round(0.06 * max(w, h))) + 1)
        if side <= 1:
            return blob
        kernel = self._close if side == self.params.close_kernel else \
            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (side, side))
        return cv2.morphologyEx(blob, cv2.MORPH_CLOSE, kernel)

    def _examine(self, hsv: np.ndarray, mask: np.ndarray, contour: np.ndarray,
                 box: tuple[int, int, int, int],
                 borders: tuple[bool, bool, bool, bool]) -> list[_Candidate]:
        """Circle candidates of one blob: its own circle, and Hough circles when it is not
        round (ball merged with clutter, half occluded)."""
        height, width = mask.shape
        x, y, w, h = box
        # The strict blob as found: its contour is at hand, the mask crop is a view.
        strict = self._circles(mask[y:y + h, x:x + w], x, y, borders, width, height,
                               outline=contour)
        if strict and max(c.score for c in strict) >= 0.9:
            return strict  # already a clean disc: no need to grow or vote
        if max(w, h) < MIN_GROW_SIDE or self._hough_budget <= 0:
            return strict  # a speck, or the frame's budget is spent: judged as it is
        self._hough_budget -= 1
        blob, x0, y0, spread = self._grow(hsv, mask, contour, box)
        found = strict + self._circles(blob, x0, y0, borders, width, height, hough=True)
        if spread is not None and all(c.score < self.params.min_score for c in found):
            # Nothing here, and the growth went on beyond its limit: a ball only partly in the
            # strict band? Evidence only when the wide growth closes into a clean disc, as a
            # whole ball's mask does.
            wide = self._grow_wide(hsv, spread)
            if wide is not None:
                found += [c for c in self._circles(*wide, borders, width, height)
                          if c.fill >= self.params.min_fill and c.outline >= CLEAN_OUTLINE]
        return found

    def _circles(self, blob: np.ndarray, x0: int, y0: int, borders: tuple[bool, bool, bool, bool],
                 width: int, height: int, hough: bool = False,
                 outline: np.ndarray | None = None) -> list[_Candidate]:
        """The blob's own circle (enclosing, or fitted when cut by the frame edge), and Hough
        circles when that one fails and the per-frame Hough budget allows. ``outline`` is the
        blob's contour in frame coordinates when known."""
        params = self.params
        if outline is None:
            found, _ = cv2.findContours(blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            if not found:
                return []
            outline = max(found, key=len) + np.array([x0, y0], np.int32)
        circles = []
        # Outline points lie inside the crop: one that does not reach a cut frame border has
        # none on it (the common case; no per-point test).
        if (borders[0] and x0 <= 0) or (borders[1] and y0 <= 0) \
                or (borders[2] and x0 + blob.shape[1] >= width) \
                or (borders[3] and y0 + blob.shape[0] >= height):
            points = outline.reshape(-1, 2).astype(np.float64)
            on_border = np.zeros(len(points), bool)
            for cut, column, value in ((borders[0], 0, 0), (borders[1], 1, 0),
                                       (borders[2], 0, width - 1), (borders[3], 1, height - 1)):
                if cut:
                    on_border |= points[:, column] == value
        else:
            points, on_border = None, None
        if on_border is not None and on_border.any():
            fitted = _fit_circle(points[~on_border])
            if fitted is not None:
                circles.append(fitted)
        else:
            (cx, cy), radius = cv2.minEnclosingCircle(outline.reshape(-1, 2).astype(np.float32))
            circles.append((cx, cy, radius + 0.5))
        area = cv2.countNonZero(blob)
        candidates = [self._evaluate(blob, x0, y0, c, borders, area) for c in circles]
        candidates = [c for c in candidates if c is not None]
        if hough and (not candidates or max(c.score for c in candidates) < params.min_score):
            candidates += self._hough(blob, x0, y0, borders)
            if self._outline_fit and (not candidates
                                      or max(c.score for c in candidates) < params.min_score):
                fitted = self._outline_circle(blob, outline - np.array([x0, y0], np.int32))
                if fitted is not None:
                    found = self._evaluate(blob, x0, y0, (fitted[0] + x0, fitted[1] + y0,
                                                          fitted[2]), borders, area, refine=False)
                    if found is not None:
                        candidates.append(replace(found, fitted=True))
        return candidates

    def _outline_circle(self, blob: np.ndarray,
                        outline: np.ndarray) -> tuple[float, float, float] | None:
        """A circle fitted through the part of a blob's outline that is round: a ball merged
        with thinner same-coloured clutter (foliage through the closing) or partly hidden
        keeps most of its rim. Started from the blob's largest inscribed circle (at least
        ``outline_fit_radius``), the outline points near it are fitted by least squares and
        the points off the fit dropped, four times. Crop coordinates; None when the blob is
        too thin or the fit finds no circle."""
        dist = cv2.distanceTransform(blob, cv2.DIST_L2, 3)
        _, inscribed, _, centre = cv2.minMaxLoc(dist)
        if inscribed < max(self.params.outline_fit_radius, float(self.params.min_radius)):
            return None
        points = outline.reshape(-1, 2).astype(np.float64)
        dx, dy = points[:, 0], points[:, 1]
        reach = np.hypot(dx - centre[0], dy - centre[1])
        keep = (reach > inscribed - 1.5) & (reach < 1.3 * inscribed + 1.5)
        circle = None
        for _ in range(OUTLINE_FIT_STEPS):
            if np.count_nonzero(keep) < 8:
                return None
            xs, ys = dx[keep], dy[keep]
            solution, *_ = np.linalg.lstsq(np.column_stack([xs, ys, np.ones_like(xs)]),
                                           xs ** 2 + ys ** 2, rcond=None)
            cx, cy = solution[0] / 2, solution[1] / 2
            radius_sq = solution[2] + cx ** 2 + cy ** 2
            if radius_sq <= 0:
                return None
            radius = float(np.sqrt(radius_sq))
            circle = (float(cx), float(cy), radius + 0.5)
            keep = np.abs(np.hypot(dx - cx, dy - cy) - radius) < max(1.0, 0.1 * radius)
        # No larger than anything of this crop (the rank bound of _rank_bound holds).
        if circle is None or circle[2] > 0.71 * max(blob.shape):
            return None
        return circle

    def _hough(self, blob: np.ndarray, x0: int, y0: int,
               borders: tuple[bool, bool, bool, bool]) -> list[_Candidate]:
        """Fig. 2's Gaussian blur + HoughCircles, on the blob's crop only (bounded work)."""
        params = self.params
        size = max(blob.shape)
        if size < 2 * params.min_radius + 4:
            return []
        # Bounded work: a large crop is voted on at reduced resolution (the circle is large
        # then, so the coarser accumulator costs little accuracy).
        scale = min(1.0, HOUGH_MAX_SIDE / size)
        small = blob if scale == 1.0 else cv2.resize(blob, None, fx=scale, fy=scale,
                                                     interpolation=cv2.INTER_AREA)
        blurred = cv2.GaussianBlur(small, (params.blur_ksize, params.blur_ksize),
                                   params.blur_sigma)
        circles = cv2.HoughCircles(blurred, cv2.HOUGH_GRADIENT, params.hough_dp,
                                   params.hough_min_dist * scale, param1=params.hough_param1,
                                   param2=params.hough_param2,
                                   minRadius=max(int(params.min_radius * scale), 3),
                                   maxRadius=min(int(params.max_radius * scale),
                                                 max(small.shape) // 2 + 2))
        if circles is None:
            return []
        circles = circles.reshape(-1, 3) / scale
        area = cv2.countNonZero(blob)
        found = [self._evaluate(blob, x0, y0, (x + x0, y + y0, r), borders, area, refine=False)
                 for x, y, r in circles[:3]]
        return [c for c in found if c is not None]

    def _evaluate(self, blob: np.ndarray, x0: int, y0: int,
                  circle: tuple[float, float, float], borders: tuple[bool, bool, bool, bool],
                  area: int, refine: bool = True) -> _Candidate | None:
        """Score = fill x outline: the ball-coloured fraction of the disc, times the fraction
        of the outline where the inside is ball-coloured and just outside is not. Samples
        outside the frame do not count (edge-cut balls)."""
        params = self.params
        x, y, radius = circle
        if not params.min_radius <= radius <= params.max_radius:
            return None
        height, width = blob.shape

        inner = max(radius - max(1.0, 0.2 * radius), 0.0)
        outer = radius + max(1.5, 0.25 * radius)
        n_grid, n_ring = len(_GRID), len(_RING)
        points = _SAMPLES * np.array([radius, inner, outer])[_SAMPLE_BLOCK] + (x, y)
        # Nearest pixel of each sample in the crop; samples off the crop are not ball-coloured.
        pixels = np.floor(points + (0.5 - x0, 0.5 - y0)).astype(np.intp)
        px, py = pixels[:, 0], pixels[:, 1]
        if x - outer - x0 >= 0.0 and y - outer - y0 >= 0.0 \
                and x + outer - x0 <= width - 1 and y + outer - y0 <= height - 1:
            values = blob[py, px] > 0  # every sample in the crop (cheap)
        else:
            in_crop = (px >= 0) & (px < width) & (py >= 0) & (py < height)
            values = np.zeros(len(points), bool)
            values[in_crop] = blob[py[in_crop], px[in_crop]] > 0
        frame_w, frame_h = self._extent
        if (x - outer >= -0.5 or not borders[0]) and (y - outer >= -0.5 or not borders[1]) \
                and (x + outer <= frame_w - 0.5 or not borders[2]) \
                and (y + outer <= frame_h - 0.5 or not borders[3]):
            valid = None  # the whole circle lies in the frame (the common case: cheap)
        else:
            gx, gy = points[:, 0], points[:, 1]
            valid = np.ones(len(points), bool)
            for cut, inside in ((borders[0], gx >= -0.5), (borders[1], gy >= -0.5),
                                (borders[2], gx <= frame_w - 0.5),
                                (borders[3], gy <= frame_h - 0.5)):
                if cut:
                    valid &= inside
        disc = values[:n_grid]
        in_ring, out_ring = values[n_grid:n_grid + n_ring], values[n_grid + n_ring:]
        edge = in_ring & ~out_ring
        if valid is None:
            visible = 1.0
            fill = np.count_nonzero(disc) / n_grid
            outline = np.count_nonzero(edge) / n_ring
        else:
            disc_ok = valid[:n_grid]
            visible = np.count_nonzero(disc_ok) / n_grid
            if visible < 0.15:
                return None  # most of this circle lies outside the frame: too little evidence
            fill = np.count_nonzero(disc & disc_ok) / np.count_nonzero(disc_ok)
            ok = valid[n_grid:n_grid + n_ring] & valid[n_grid + n_ring:]
            n_ok = np.count_nonzero(ok)
            if n_ok < 0.25 * n_ring:
                return None
            outline = np.count_nonzero(edge & ok) / n_ok
        if outline < params.min_outline:
            return None  # not bounded by a circle here (a square's corners, a merged blob)
        score = fill * outline
        if refine and fill >= params.min_fill and outline >= CLEAN_OUTLINE and not (
                (borders[0] and x - radius < x0 + 0.5) or (borders[1] and y - radius < y0 + 0.5)
                or (borders[2] and x + radius > x0 + width - 1.5)
                or (borders[3] and y + radius > y0 + height - 1.5)):
            # The blob is this circle alone: centroid and area-equivalent radius (sub-pixel).
            moments = cv2.moments(blob, binaryImage=True)
            if moments['m00'] > 0:
                x = moments['m10'] / moments['m00'] + x0
                y = moments['m01'] / moments['m00'] + y0
                radius = float(np.sqrt(area / np.pi))
        return _Candidate(float(x), float(y), float(radius), float(score), float(visible),
                          float(fill), float(outline), not refine)


def _chroma(frame: np.ndarray, mask: np.ndarray, candidate: _Candidate) -> float:
    """How coloured a candidate is: the CIELAB chroma (a*b* distance from grey) of the mean
    colour of the ball-coloured pixels of the square inscribed in its disc (half side 0.7 r,
    at least 1 px); infinite when there is none (nothing to judge). HSV saturation is
    (max - min) / max, so a dark pixel with a faint tint, or with sensor noise, has a high
    saturation: dark clutter and faintly tinted walls pass the HSV band while hardly being
    coloured at all."""
    height, width = mask.shape
    half = max(0.7 * candidate.radius, 1.0)
    x0, x1 = max(int(candidate.x - half + 0.5), 0), min(int(candidate.x + half + 0.5) + 1, width)
    y0, y1 = max(int(candidate.y - half + 0.5), 0), min(int(candidate.y + half + 0.5) + 1, height)
    if x1 <= x0 or y1 <= y0:
        return float('inf')
    inside = mask[y0:y1, x0:x1]
    if not cv2.countNonZero(inside):
        return float('inf')
    return lab_chroma(cv2.mean(frame[y0:y1, x0:x1], mask=inside)[:3])


def _surround(raw: np.ndarray, candidate: _Candidate) -> float:
    """How much of a candidate's surroundings is ball-coloured: the fraction of 96 points on
    the circles of 1.5 and 2 radii around it (those inside the searched region) whose pixel is
    in the HSV band before the opening. A ball stands apart: its surroundings are of another
    colour (floor, field, wall, hand), whereas a ball-sized piece of a banner, a poster, a
    shirt or foliage is surrounded by more of the same colour (also where the opening or the
    outline test cut it out of a larger region)."""
    height, width = raw.shape
    x, y, reach = candidate.x, candidate.y, 2.0 * candidate.radius + 0.5
    pixels = np.floor(_SURROUND_UNITS * candidate.radius + (x + 0.5, y + 0.5)).astype(np.intp)
    px, py = pixels[:, 0], pixels[:, 1]
    if x - reach >= 0.0 and y - reach >= 0.0 and x + reach <= width - 1 \
            and y + reach <= height - 1:
        return np.count_nonzero(raw[py, px]) / len(pixels)  # all inside (the common case)
    inside = (px >= 0) & (px < width) & (py >= 0) & (py < height)
    n = np.count_nonzero(inside)
    if not n:
        return 0.0
    return float(np.count_nonzero(raw[py[inside], px[inside]])) / n


def lab_chroma(bgr: tuple[float, ...] | np.ndarray) -> float:
    """CIELAB chroma (distance of a*b* from grey) of one BGR colour (0..255): how coloured
    it is, whatever its brightness. One 8-bit conversion (OpenCV's 8-bit Lab: a* + 128,
    b* + 128; its float conversion costs about 0.4 ms per call on one thread)."""
    blue, green, red = (float(v) for v in bgr)
    lab = cv2.cvtColor(np.array([[[blue + 0.5, green + 0.5, red + 0.5]]], np.uint8),
                       cv2.COLOR_BGR2LAB)[0, 0]
    return math.hypot(int(lab[1]) - 128, int(lab[2]) - 128)


def _priority(contour: np.ndarray, box: tuple[int, int, int, int]) -> float:
    """Which blobs are examined first (only ``max_candidates`` are): bounding-box area times
    the square of the blob's compactness (its pixel area over the disc of its longer side).
    By area alone a small far ball loses its place to larger same-coloured clutter (banners,
    shirts, foliage); a compact blob keeps its area, a ragged or elongated one drops back.
    Measured on the calibration and dev splits of all three photo sources: RoboCup 0.41 ->
    0.49 found (tennis and teal sets unchanged), the yellow clip's ball in all visible frames."""
    _, _, w, h = box
    area = cv2.contourArea(contour) + 0.5 * len(contour)  # pixel area, outline included
    compact = min(1.0, area / (0.25 * np.pi * max(w, h) ** 2))
    return w * h * compact * compact


def _surround_factor(share: float, power: float) -> float:
    """What the surround test multiplies a rank (or a blob's priority) by: (1 - share)^power,
    but never below SURROUND_FLOOR, so that a ball in front of same-coloured clutter (the yellow
    clip's foliage) is at most halved and still beats an isolated 2 px speck."""
    return max(SURROUND_FLOOR, (1.0 - share) ** power)


def _box_surround(raw: np.ndarray, box: tuple[int, int, int, int]) -> float:
    """The surround test of a blob before it is examined (cheap: two pixel counts): the share
    of pixels in the HSV band in the frame of width (w + h) / 4 (at least 2 px) around its
    bounding box, clipped to the searched region."""
    x, y, w, h = box
    height, width = raw.shape
    margin = max(2, (w + h) // 4)
    x0, y0 = max(x - margin, 0), max(y - margin, 0)
    x1, y1 = min(x + w + margin, width), min(y + h + margin, height)
    ring = (x1 - x0) * (y1 - y0) - w * h
    if ring <= 0:
        return 0.0
    around = cv2.countNonZero(raw[y0:y1, x0:x1]) - cv2.countNonZero(raw[y:y + h, x:x + w])
    return around / ring


# Unit-circle samples of the surround test (_surround): 48 directions at 1.5 and 2 radii.
_SURROUND_UNITS = np.concatenate([_RING * 1.5, _RING * 2.0])


def _grow_crop(x: int, y: int, w: int, h: int, width: int,
               height: int) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of the crop a blob with this bounding box is grown and voted in."""
    pad = _grow_pad(w, h)
    return max(x - pad, 0), max(y - pad, 0), min(x + w + pad, width), min(y + h + pad, height)


def _grow_pad(w: int, h: int) -> int:
    """Margin (px) around a w x h blob's box in the crop it is grown and voted in."""
    return max(3, (w + h) // 3)


def _band_share_on_circle(hsv: np.ndarray, band: tuple[int, int, int, int, int, int],
                          cx: float, cy: float, radius: float) -> float:
    """Share of 48 points on a circle (those inside the frame) whose pixel is in an HSV band
    (h_min, s_min, v_min, h_max, s_max, v_max; the hue may wrap around 180); 1 when fewer
    than WIDE_MIN_INSIDE of them are inside the frame."""
    height, width = hsv.shape[:2]
    pixels = np.floor(_RING * radius + (cx + 0.5, cy + 0.5)).astype(np.intp)
    inside = (pixels[:, 0] >= 0) & (pixels[:, 0] < width) & (pixels[:, 1] >= 0) \
        & (pixels[:, 1] < height)
    if np.count_nonzero(inside) < WIDE_MIN_INSIDE * len(inside):
        return 1.0  # too little of it in the frame to tell
    values = hsv[pixels[inside, 1], pixels[inside, 0]]
    return cv2.countNonZero(_hsv_band(values.reshape(1, -1, 3), *band)) / len(values)


def _wide_reach(radius: float) -> int:
    """Radius (px) of the wide growth's limit around a blob of this enclosing radius."""
    return int(np.ceil(WIDE_REACH * radius + 2.0))


def _grown_side(w: int, h: int) -> int:
    """Upper bound of the side of the box a blob of w x h px can grow to (_grow)."""
    if max(w, h) < MIN_GROW_SIDE:
        return max(w, h)
    return max(max(w, h), 2 * _wide_reach(0.5 * float(np.hypot(w, h))) + 1)


def _rank_bound(box: tuple[int, int, int, int]) -> float:
    """Upper bound of the rank of a candidate of a blob with this bounding box (score and
    visible fraction are at most 1): the enclosing circle of anything inside the crop the blob
    grows in (``_grow``: side S) has a radius of at most S / sqrt(2), and Hough's at most
    S / 2 plus 2 px of the (possibly downsampled) accumulator. Edge-fitted circles are
    bounded by the same crop: larger ones find no outline inside it. A wide growth
    (``_grow``) is re-framed in the crop of its grown box, at most ``_grown_side`` across."""
    _, _, w, h = box
    grown = _grown_side(w, h)
    side = grown + 2 * (_grow_pad(w, h) if grown == max(w, h) else _grow_pad(grown, grown))
    reach = max(0.71 * side, side / 2.0 + 2.0 * max(1.0, side / HOUGH_MAX_SIDE))
    return 1.0 - float(np.exp(-reach / 4.0))


def _rank(candidate: _Candidate) -> float:
    """Choice among passing candidates: the score, discounted for tiny circles, whose
    roundness says little (a 2 px speck is always "round"), and for circles mostly outside the
    frame (an edge fragment must not outrank a whole ball)."""
    return candidate.score * candidate.visible * (1.0 - np.exp(-candidate.radius / 4.0))


def _fit_circle(points: np.ndarray) -> tuple[float, float, float] | None:
    """Least-squares (Kasa) circle through outline points; None when too few points or when
    they are not on a circle (RMS residual above 15 % of the radius; real balls with shadows and
    highlights reach ~11 %)."""
    if len(points) < 8:
        return None
    xs, ys = points[:, 0], points[:, 1]
    # Kasa's linear system in coordinates about the points' mean (well conditioned), solved
    # by its 3x3 normal equations (cheaper than lstsq, which is kept for a singular system).
    mx, my = float(xs.mean()), float(ys.mean())
    design = np.column_stack([xs - mx, ys - my, np.ones_like(xs)])
    target = design[:, 0] ** 2 + design[:, 1] ** 2
    try:
        solution = np.linalg.solve(design.T @ design, design.T @ target)
    except np.linalg.LinAlgError:
        solution, *_ = np.linalg.lstsq(design, target, rcond=None)
    cx, cy = solution[0] / 2, solution[1] / 2
    radius_sq = solution[2] + cx ** 2 + cy ** 2
    if radius_sq <= 0:
        return None
    radius = float(np.sqrt(radius_sq))
    cx, cy = cx + mx, cy + my
    residual = np.sqrt(np.mean((np.hypot(xs - cx, ys - cy) - radius) ** 2))
    if residual > 0.15 * radius:
        return None
    return float(cx), float(cy), radius + 0.5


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
