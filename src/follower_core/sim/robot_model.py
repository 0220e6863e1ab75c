"""The simulated QuickBot: motors, wheel encoders and exact differential-drive motion (section 4).

The robot's origin (``base_link``) is the midpoint of the wheel axle, x forward, y left (REP 103).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.robot import RobotParams
from follower_core.sim.geometry import rect_corners


@dataclasses.dataclass(frozen=True)
class RobotModelConfig:
    """Physical imperfections and the footprint of the simulated robot (SI units)."""

    motor_time_constant: float = 0.06       # s, first-order lag of wheel speed; 0 = ideal motor
    max_wheel_acceleration: float = 300.0   # rad/s^2, motor acceleration limit
    slip_std: float = 0.0                   # relative wheel slip, std of |N(0, s)| per sub-step
    encoder_noise_std: float = 0.0          # ticks, std of the encoder read-out jitter
    footprint_length: float = 0.15          # m, along x
    footprint_width: float = 0.12           # m, along y
    footprint_offset_x: float = 0.0         # m, footprint centre ahead of the axle
    max_substep: float = 0.005              # s, internal integration step
    # A real build differs from its description (robustness benchmark; defaults: it does not):
    motor_dead_band: float = 0.0            # rad/s, set-points smaller than this do not turn
    wheel_radius_scale: float = 1.0         # true wheel radius / the robot description's R
    wheel_separation_scale: float = 1.0     # true wheel separation / the description's L

    def __post_init__(self) -> None:
        for name in ('motor_time_constant', 'slip_std', 'encoder_noise_std', 'motor_dead_band'):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ValueError(f'robot model {name} must be finite and >= 0, '
                                 f'got {getattr(self, name)!r}')
        for name in ('max_wheel_acceleration', 'footprint_length', 'footprint_width',
                     'max_substep', 'wheel_radius_scale', 'wheel_separation_scale'):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0.0):
                raise ValueError(f'robot model {name} must be finite and > 0, '
                                 f'got {getattr(self, name)!r}')


def arc_pose(x: float, y: float, theta: float, d_left: float, d_right: float,
             wheel_separation: float) -> tuple[float, float, float]:
    """Pose after the wheels roll ``d_left``/``d_right`` metres at constant speeds.

    This is the exact circular-arc solution; eqs. 18-21 of the paper are its first-order
    (Euler) approximation, and eq. 20 has a typo (``y_old * D_c`` must be ``y_old + D_c``).
    """
    d_centre = 0.5 * (d_left + d_right)
    d_theta = (d_right - d_left) / wheel_separation
    if abs(d_theta) < 1e-9:
        mid = theta + 0.5 * d_theta
        return (float(x + d_centre * math.cos(mid)), float(y + d_centre * math.sin(mid)),
                float(theta + d_theta))
    radius = d_centre / d_theta
    new_theta = theta + d_theta
    return (float(x + radius * (math.sin(new_theta) - math.sin(theta))),
            float(y - radius * (math.cos(new_theta) - math.cos(theta))),
            float(new_theta))


class DiffDriveModel:
    """Wheel dynamics and encoders of the differential-drive robot.

    Wheel speeds follow the set-points through a first-order lag with speed and acceleration
    limits; the wheel angles are integrated exactly for the lag (trapezoid while the acceleration
    limit is active). Encoders count ``ticks_per_revolution`` per wheel turn on a counter that
    wraps at ``2**encoder_counter_bits``.
    """

    def __init__(self, robot: RobotParams, config: RobotModelConfig) -> None:
        self.robot = robot
        self.config = config
        self.command = np.zeros(2)          # rad/s set-points (left, right)
        self.wheel_speed = np.zeros(2)      # rad/s actual
        self.wheel_angle = np.zeros(2)      # rad, cumulative
        self._encoder_jitter = np.zeros(2)  # ticks

    def set_command(self, left: float, right: float) -> None:
        """Set the wheel speed set-points (rad/s); they are clipped to max_wheel_speed."""
        for name, value in (('left', left), ('right', right)):
            if not math.isfinite(value):
                raise ValueError(f'wheel command {name} must be finite, got {value!r}')
        limit = self.robot.max_wheel_speed
        self.command = np.clip(np.array([left, right], dtype=float), -limit, limit)

    def advance_wheels(self, h: float) -> np.ndarray:
        """Advance the motors by ``h`` seconds; return the wheel rotation (2,) in rad."""
        tau = self.config.motor_time_constant
        w0 = self.wheel_speed
        target = self.command
        if self.config.motor_dead_band > 0.0:
            target = np.where(np.abs(target) < self.config.motor_dead_band, 0.0, target)
        if tau > 0.0:
            decay = math.exp(-h / tau)
            w1 = target + (w0 - target) * decay
            rotation = target * h + (w0 - target) * tau * (1.0 - decay)
        else:
            w1 = target.copy()
            rotation = target * h
        max_change = self.config.max_wheel_acceleration * h
        limited = np.abs(w1 - w0) > max_change
        if np.any(limited):
            w1_limited = w0 + np.clip(w1 - w0, -max_change, max_change)
            rotation = np.where(limited, 0.5 * (w0 + w1_limited) * h, rotation)
            w1 = np.where(limited, w1_limited, w1)
        self.wheel_speed = w1
        return rotation

    def stall(self) -> None:
        """Stop both wheels at once (the robot hit something)."""
        self.wheel_speed = np.zeros(2)

    def add_rotation(self, rotation: np.ndarray) -> None:
        """Accumulate wheel rotation (rad) into the encoder shafts."""
        self.wheel_angle = self.wheel_angle + rotation

    def set_encoder_jitter(self, jitter: np.ndarray) -> None:
        """Set the current read-out jitter of both encoders (ticks)."""
        self._encoder_jitter = np.asarray(jitter, dtype=float)

    def encoder_ticks(self) -> tuple[int, int]:
        """Raw encoder counters (left, right), wrapped at 2**encoder_counter_bits (eq. 15)."""
        counts = np.floor(self.wheel_angle * self.robot.ticks_per_revolution / (2.0 * math.pi)
                          + self._encoder_jitter + 1e-9)
        modulus = 2 ** int(self.robot.encoder_counter_bits)
        return int(counts[0]) % modulus, int(counts[1]) % modulus

    def body_twist(self) -> tuple[float, float]:
        """Body (v, omega) from the actual wheel speeds (eqs. 10-11).

        The paper's eq. 10 averages wheel *rim* speeds while eq. 11 multiplies by R as if v_l,
        v_r were wheel *angular* rates; with angular rates both need R:
        v = R (w_l + w_r) / 2, omega = R (w_r - w_l) / L (consistent with eqs. 12-14).
        """
        r, sep = self.true_wheel_radius, self.true_wheel_separation
        left, right = self.wheel_speed
        return r * (left + right) / 2.0, r * (right - left) / sep

    @property
    def true_wheel_radius(self) -> float:
        """The build's wheel radius (m): the description's, scaled by the model config."""
        return self.robot.wheel_radius * self.config.wheel_radius_scale

    @property
    def true_wheel_separation(self) -> float:
        """The build's wheel separation (m): the description's, scaled by the model config."""
        return self.robot.wheel_separation * self.config.wheel_separation_scale

    @property
    def footprint_reach(self) -> float:
        """Distance (m) from base_link to the footprint's farthest corner."""
        config = self.config
        return math.hypot(abs(config.footprint_offset_x) + 0.5 * config.footprint_length,
                          0.5 * config.footprint_width)

    def footprint(self, x: float, y: float, theta: float) -> np.ndarray:
        """Footprint rectangle corners (4, 2) at a pose."""
        off = self.config.footprint_offset_x
        return rect_corners(x + off * math.cos(theta), y + off * math.sin(theta),
                            self.config.footprint_length, self.config.footprint_width, theta)
