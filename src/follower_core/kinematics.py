"""Differential-drive kinematics: body twist <-> wheel angular speeds (paper section 3.5).

Paper erratum: eq. 10, ``v = (v_l + v_r) / 2``, is a rim-speed relation (v_l, v_r in m/s),
while eqs. 11-14 treat v_l, v_r as wheel *angular* speeds (the 1/R in eqs. 12-14). The
physically consistent pair, used here, is

    v     = R (w_l + w_r) / 2            (eq. 10, corrected)
    omega = R (w_r - w_l) / L            (eq. 11)
    w_l   = (2 v - omega L) / (2 R)      (eq. 12)
    w_r   = (2 v + omega L) / (2 R)      (eq. 13, together: eq. 14)

with w_l, w_r in rad/s (REP 103: positive spins the robot forward), v in m/s, omega in rad/s
(counter-clockwise positive), R the wheel radius and L the distance between the wheels' contact
points.
"""
from __future__ import annotations

import math


def _require_finite(**values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f'{name} must be a finite number, got {value!r}')


def _require_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'{name} must be a positive finite number, got {value!r}')


class DiffDriveKinematics:
    """Convert between (v, omega) and (left, right) wheel angular speeds of a two-wheeled robot."""

    def __init__(self, wheel_radius: float, wheel_separation: float) -> None:
        _require_positive(wheel_radius=wheel_radius, wheel_separation=wheel_separation)
        self.wheel_radius = float(wheel_radius)
        self.wheel_separation = float(wheel_separation)

    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """Eqs. 12-14: (left, right) wheel angular speeds in rad/s for v (m/s), omega (rad/s)."""
        _require_finite(v=v, omega=omega)
        half_track_speed = omega * self.wheel_separation / 2.0
        left = (v - half_track_speed) / self.wheel_radius
        right = (v + half_track_speed) / self.wheel_radius
        return left, right

    def body_twist(self, left: float, right: float) -> tuple[float, float]:
        """Eqs. 10-11 (eq. 10 corrected to angular wheel speeds): (v, omega) of the base."""
        _require_finite(left=left, right=right)
        v = self.wheel_radius * (left + right) / 2.0
        omega = self.wheel_radius * (right - left) / self.wheel_separation
        return v, omega


def limit_wheel_speeds(left: float, right: float,
                       max_wheel_speed: float) -> tuple[float, float]:
    """Scale both wheel speeds by one factor so neither exceeds max_wheel_speed (rad/s).

    Scaling both wheels together keeps the ratio right/left, hence the path curvature
    v / omega, as ros2_controllers' diff_drive_controller does: clipping each wheel on its own
    would change the direction the robot turns into. Not in the paper (section 5.4 only
    states the speed limit).
    """
    _require_finite(left=left, right=right)
    _require_positive(max_wheel_speed=max_wheel_speed)
    largest = max(abs(left), abs(right))
    if largest <= max_wheel_speed:
        return left, right
    scale = max_wheel_speed / largest
    return left * scale, right * scale
