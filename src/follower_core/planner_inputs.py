"""The planner's input vector [left cm, right cm, x_angle px, close] from asynchronous readings.

Section 3.3: the networks take the two sonar distances (centimetres, section 5.1), the ball's
horizontal pixel position and the red/green flag; "if the object is lost, the last updated
x_angle is taken into consideration". The planner node, the demonstration recorder and the
closed-loop runner all build their rows here, so what the robot was trained on and what it
drives on are the same.

Input ranges (a reading outside them is dropped, never used):

* Sonar readings follow REP 117 and are read against the limits the reading itself carries
  (``Range.min_range``/``max_range``; the HC-SR04 defaults when the caller gives none):
  +inf (no echo within range) reads as the maximum range, -inf (closer than the minimum) as
  the minimum range, a finite value is clamped into the limits, NaN (a missed echo) keeps the
  last valid value and is counted as a missed echo (:meth:`missed_echo_since`). Limits that
  make no sense (non-finite, negative, min >= max) drop the reading.
* A detection's x_angle must be a finite number inside the frame, 0..``frame_width`` px
  (the detector's ``frame_width``, 320 px by default); anything else is dropped.

A source silent for longer than ``sensor_timeout`` makes :meth:`features` raise
:class:`StaleInputs`, on which the caller stops the robot; :meth:`stale_sources` is the same
check without the exception, cheap enough for a fast watchdog. Times are seconds of the
caller's clock, passed in: nothing here reads a clock.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.freshness import is_stale

SIDES = ('left', 'right')


class StaleInputs(RuntimeError):
    """An input has not been heard from recently enough to drive on it."""


@dataclasses.dataclass
class PlannerInputs:
    """Latest planner inputs, with time stamps in seconds of the caller's clock."""

    sensor_timeout: float = 1.0      # s without a valid sonar reading / detector output
    initial_x_angle: float = 160.0   # px, before the ball was ever seen: straight ahead
    min_range_cm: float = 2.0        # HC-SR04 limits (section 5.1), for readings without any
    max_range_cm: float = 400.0
    frame_width: float = 320.0       # px, detections must have 0 <= x_angle <= frame_width

    def __post_init__(self) -> None:
        if not (self.sensor_timeout > 0 and self.max_range_cm > self.min_range_cm >= 0):
            raise ValueError('PlannerInputs needs sensor_timeout > 0 and '
                             'max_range_cm > min_range_cm >= 0')
        if not (math.isfinite(self.frame_width) and self.frame_width > 0
                and 0.0 <= self.initial_x_angle <= self.frame_width):
            raise ValueError('PlannerInputs needs frame_width > 0 and '
                             '0 <= initial_x_angle <= frame_width')
        self._range_cm: dict[str, float | None] = {side: None for side in SIDES}
        self._range_stamp = {side: -math.inf for side in SIDES}
        self._too_close = {side: False for side in SIDES}
        self._missed_since: dict[str, float | None] = {side: None for side in SIDES}
        self.x_angle = float(self.initial_x_angle)
        self.ball_seen_stamp = -math.inf
        self.close = False
        self._close_stamp = -math.inf
        self.dropped = 0                 # readings refused as out of range (for logs/tests)

    # -- updates --------------------------------------------------------------------------
    def update_range(self, side: str, range_m: float, stamp: float,
                     min_range: float | None = None, max_range: float | None = None) -> bool:
        """A sonar reading in metres (REP 117) with its own limits; False if it was dropped.

        A NaN (missed echo) keeps the last valid value and returns True (the reading is
        understood, it just carries no distance).
        """
        if side not in SIDES:
            raise ValueError(f'sonar side must be one of {SIDES}, got {side!r}')
        low = self.min_range_cm if min_range is None else float(min_range) * 100.0
        high = self.max_range_cm if max_range is None else float(max_range) * 100.0
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high):
            self.dropped += 1
            return False
        range_m = float(range_m)
        if math.isnan(range_m):
            if self._missed_since[side] is None:
                self._missed_since[side] = stamp
            return True                              # missed echo: keep the last valid one
        centimetres = range_m * 100.0
        self._too_close[side] = centimetres <= low   # -inf, or at/below the minimum range
        self._range_cm[side] = min(max(centimetres, low), high)
        self._range_stamp[side] = stamp
        self._missed_since[side] = None
        return True

    def update_ball(self, x_angle: float, stamp: float) -> bool:
        """A detection: the ball's horizontal pixel position; False (dropped) if outside the
        frame or not a number."""
        x_angle = float(x_angle)
        if not (math.isfinite(x_angle) and 0.0 <= x_angle <= self.frame_width):
            self.dropped += 1
            return False
        self.x_angle = x_angle
        self.ball_seen_stamp = stamp
        return True

    def update_close(self, close: bool, stamp: float) -> None:
        """The detector's red/green flag, published for every processed frame."""
        self.close = bool(close)
        self._close_stamp = stamp

    # -- queries --------------------------------------------------------------------------
    def range_m(self, side: str) -> float | None:
        """The last valid range of one sonar in metres (clamped into its limits), or None."""
        value = self._range_cm[side]
        return None if value is None else value / 100.0

    def too_close(self, side: str) -> bool:
        """True while the last valid reading of ``side`` was -inf or at its minimum range."""
        return self._too_close[side]

    def missed_echo_since(self, side: str) -> float | None:
        """Stamp of the first of the current run of NaN readings of ``side``, or None."""
        return self._missed_since[side]

    def range_stamp(self, side: str) -> float:
        """Stamp of the last valid reading of ``side`` (-inf before the first)."""
        return self._range_stamp[side]

    def stale_sources(self, now: float) -> list[str]:
        """The inputs silent for longer than ``sensor_timeout`` at ``now`` (empty: all fresh).

        A reading stamped after ``now`` came before the clock went back: it is forgotten (as
        if never received), so the source stays stale until it is heard again on the new
        clock instead of counting as fresh once the clock catches up with its stamp
        (follower_core.freshness).
        """
        for side in SIDES:
            if self._range_stamp[side] > now:
                self._range_stamp[side] = -math.inf
        if self._close_stamp > now:
            self._close_stamp = -math.inf
        stale = [f'{side} sonar' for side in SIDES
                 if self._range_cm[side] is None
                 or is_stale(now - self._range_stamp[side], self.sensor_timeout)]
        if is_stale(now - self._close_stamp, self.sensor_timeout):
            stale.append('ball detector')
        return stale

    def features(self, now: float) -> np.ndarray:
        """The input row in the paper's order; StaleInputs names a silent source."""
        stale = self.stale_sources(now)
        if stale:
            raise StaleInputs(f'no recent data from {", ".join(stale)} '
                              f'(timeout {self.sensor_timeout} s)')
        return np.array([self._range_cm['left'], self._range_cm['right'], self.x_angle,
                         1.0 if self.close else 0.0])
