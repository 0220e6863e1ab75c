"""Ball tracking over video frames: continuity rejects flickering clutter, a region of interest
makes the common case cheap.

``BallTracker(detector, params).update(frame)`` is called once per frame, in order (no clock:
a frame is the time step). While a ball is tracked, the detector first searches a region of
interest around its last position (``roi_scale`` radii, at least ``roi_min`` px on each side);
when that finds nothing, or only a weak candidate (score below ``STRONG_SCORE``), the whole frame
is searched and the better one is taken. A ball found while nothing is tracked
is only reported once it has been seen ``confirm_frames`` frames in a row (default 1: at
once) at consistent places (within ``gate_scale`` radii + 4 px of the previous sighting):
same-colour clutter that flickers in and out of the mask (sunlit leaves, reflections) is not
reported. After
``max_misses`` frames without a sighting the track is dropped; missed frames report None
(no extrapolation: the robot must not chase a guess).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from follower_core.detection import Ball, BallDetector
from follower_core.parameters import Table, from_dataclass


# A sighting in the region of interest with a score below this is checked against the whole frame.
STRONG_SCORE = 0.6


@dataclass(frozen=True)
class TrackerParams:
    """Thresholds of :class:`BallTracker`, validated on construction."""

    confirm_frames: int = 1     # frames in a row a new ball must be seen before it is reported
    max_misses: int = 3         # frames without a sighting after which the track is dropped
    roi_scale: float = 3.0      # half side of the search region in ball radii
    roi_min: int = 24           # px, smallest half side of the search region
    gate_scale: float = 2.0     # radii a confirming sighting may move between frames

    def __post_init__(self) -> None:
        problems = [error for error in (param.check(getattr(self, param.name))
                                        for param in TRACKER_TABLE) if error is not None]
        if problems:
            raise ValueError('invalid TrackerParams: ' + '; '.join(problems))

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict."""
        return asdict(self)


# The tracker's parameters (the ball_detector node declares them from here); every row is live.
TRACKER_TABLE: Table = from_dataclass(TrackerParams, {
    'confirm_frames': dict(description='frames in a row a newly found ball must be seen at '
                           'consistent places before it is reported (1 = at once; 2 rejects '
                           'clutter that flickers, at one frame of delay)', unit='frames',
                           low=1, high=30),
    'max_misses': dict(description='frames without a sighting after which the track is '
                       'dropped (missed frames report no ball)', unit='frames', low=0,
                       high=300),
    'roi_scale': dict(description='half side of the search region around the tracked ball, '
                      'in ball radii', low=1.0, high=50.0),
    'roi_min': dict(description='smallest half side of the search region', unit='px', low=4,
                    high=4096),
    'gate_scale': dict(description='radii (+4 px) a sighting may move from the last one and '
                       'still count as the same ball', low=0.1, high=50.0),
})


class BallTracker:
    """Frame-to-frame tracking around a :class:`BallDetector` (see the module docstring)."""

    def __init__(self, detector: BallDetector, params: TrackerParams | None = None) -> None:
        self.detector = detector
        self.params = params if params is not None else TrackerParams()
        self.reset()

    def reset(self) -> None:
        """Forget the track (e.g. after the camera moved abruptly)."""
        self._last: Ball | None = None      # last sighting (tracked or being confirmed)
        self._streak = 0                    # consecutive consistent sightings
        self._misses = 0
        self.tracking = False
        self.roi_searches = 0
        self.full_searches = 0

    def _roi(self, ball: Ball) -> tuple[int, int, int, int]:
        half = max(self.params.roi_scale * ball.radius, self.params.roi_min)
        return (int(ball.x - half), int(ball.y - half), int(np.ceil(ball.x + half)),
                int(np.ceil(ball.y + half)))

    def update(self, frame_bgr: np.ndarray) -> Ball | None:
        """The ball in this frame, or None (not seen, or not yet confirmed)."""
        ball = None
        if self._last is not None:
            self.roi_searches += 1
            ball = self.detector.detect(frame_bgr, roi=self._roi(self._last))
        if ball is None or ball.score < STRONG_SCORE:
            # Nothing near the track, or only weak evidence: the whole frame decides (a weak
            # blob near the last position must not hold the track when the ball is elsewhere).
            self.full_searches += 1
            anywhere = self.detector.detect(frame_bgr)
            if anywhere is not None and (ball is None or anywhere.score > ball.score):
                ball = anywhere
        if ball is None:
            self._misses += 1
            if self._misses > self.params.max_misses or not self.tracking:
                self._last, self._streak, self.tracking = None, 0, False
            return None
        consistent = self._last is not None and np.hypot(
            ball.x - self._last.x, ball.y - self._last.y) <= (
            self.params.gate_scale * max(ball.radius, self._last.radius) + 4.0)
        self._streak = self._streak + 1 if consistent else 1
        self._last, self._misses = ball, 0
        if self.tracking and not consistent:
            # A jump: treat it as a new ball that has to be confirmed.
            self.tracking = False
        if self._streak >= self.params.confirm_frames:
            self.tracking = True
        return ball if self.tracking else None
