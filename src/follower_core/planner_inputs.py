"""The planner's input vector [left cm, right cm, x_angle px, close] from asynchronous readings.

Section 3.3: the networks take the two sonar distances (centimetres, section 5.1), the ball's
horizontal pixel position and the red/green flag; "if the object is lost, the last updated
x_angle is taken into consideration". The planner node and the demonstration recorder both
build their rows here, so what the robot was trained on and what it drives on are the same.

Sonar readings follow REP 117: +inf (no echo within range) reads as the maximum range, -inf
(closer than the minimum) as the minimum range, NaN (a missed echo) keeps the last valid value.
A source silent for longer than ``sensor_timeout`` makes :meth:`features` raise
:class:`StaleInputs`, on which the caller stops the robot.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

SIDES = ('left', 'right')


class StaleInputs(RuntimeError):
    """An input has not been heard from recently enough to drive on it."""


@dataclasses.dataclass
class PlannerInputs:
    """Latest planner inputs, with time stamps in seconds of the caller's clock."""

    sensor_timeout: float = 1.0      # s without a valid sonar reading / detector output
    initial_x_angle: float = 160.0   # px, before the ball was ever seen: straight ahead
    min_range_cm: float = 2.0        # HC-SR04 limits, section 5.1
    max_range_cm: float = 400.0

    def __post_init__(self) -> None:
        if not (self.sensor_timeout > 0 and self.max_range_cm > self.min_range_cm >= 0):
            raise ValueError('PlannerInputs needs sensor_timeout > 0 and '
                             'max_range_cm > min_range_cm >= 0')
        self._range_cm = {side: None for side in SIDES}
        self._range_stamp = {side: -math.inf for side in SIDES}
        self.x_angle = float(self.initial_x_angle)
        self.ball_seen_stamp = -math.inf
        self.close = False
        self._close_stamp = -math.inf

    def update_range(self, side: str, range_m: float, stamp: float) -> None:
        """A sonar reading in metres (REP 117 conventions)."""
        if side not in SIDES:
            raise ValueError(f'sonar side must be one of {SIDES}, got {side!r}')
        if math.isnan(range_m):
            return                                   # missed echo: keep the last valid one
        centimetres = range_m * 100.0
        centimetres = min(max(centimetres, self.min_range_cm), self.max_range_cm)
        self._range_cm[side] = centimetres
        self._range_stamp[side] = stamp

    def update_ball(self, x_angle: float, stamp: float) -> None:
        """A detection: the ball's horizontal pixel position."""
        if not math.isfinite(x_angle):
            raise ValueError(f'x_angle must be finite, got {x_angle}')
        self.x_angle = float(x_angle)
        self.ball_seen_stamp = stamp

    def update_close(self, close: bool, stamp: float) -> None:
        """The detector's red/green flag, published for every processed frame."""
        self.close = bool(close)
        self._close_stamp = stamp

    def features(self, now: float) -> np.ndarray:
        """The input row in the paper's order; StaleInputs names a silent source."""
        stale = [f'{side} sonar' for side in SIDES
                 if self._range_cm[side] is None
                 or now - self._range_stamp[side] > self.sensor_timeout]
        if now - self._close_stamp > self.sensor_timeout:
            stale.append('ball detector')
        if stale:
            raise StaleInputs(f'no recent data from {", ".join(stale)} '
                              f'(timeout {self.sensor_timeout} s)')
        return np.array([self._range_cm['left'], self._range_cm['right'], self.x_angle,
                         1.0 if self.close else 0.0])
