"""A hand-written expert driver that stands in for the human demonstrator of section 5.2.

The paper trains its networks on data recorded while a person drove the robot so that it
followed the ball and avoided obstacles (section 5.2); it does not publish that data. This
module replaces the person with a deterministic function of exactly the four planner inputs
(section 3.3: left and right sonar distances in cm, x_angle in px, the close flag), so the
Table 1/2 networks can imitate it. Every term is continuous and piecewise linear or a product
of such terms, which small ReLU networks can fit.

Behaviour (all speeds well below the 1 m/s maximum of section 5.4; the paper's robot moved
slowly, section 5.6):

* close -> (0, 0): the robot rests when the circle is red (section 3.2);
* steering towards the ball: omega = -k * (x_angle - 160) / 160 (REP 103, CCW positive, so a
  ball on the right of the image, x_angle > 160, gives omega < 0);
* each sonar has a "nearness" that ramps linearly from 0 at ``avoid_distance`` to 1 at
  ``stop_distance``; the robot turns away from the nearer side in proportion to the difference
  of the nearness values, and the ball steering fades out as the nearest obstacle gets closer;
* when both sides are near, forward motion stops and the robot turns towards the freer side
  (ties broken towards the ball's side, then to the left);
* forward speed falls when turning hard and when an obstacle is near.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class DemonstratorParams:
    """Gains and distances of the expert driver (SI speeds; sonar distances in cm)."""

    image_width_px: float = 320.0         # frame width, section 5.3 (x_angle 0..320)
    cruise_speed: float = 0.2             # m/s, forward speed with a centred ball, clear path
    # Gains tuned in closed loop (follower_core.closed_loop, bench/bench_closed_loop.py) with the
    # 0.5 s planning step: a ball at the image edge is ~0.5 rad off, so 1.2 rad/s would turn it
    # all in one step (deadbeat) and, with the PI lag, oscillate. 0.4 (was 0.6) turns back
    # towards the ball more slowly after an obstacle has left the sonar cones, so the robot
    # has moved past the obstacle's end before its side swings into it (the glass pane and
    # slalom collisions of the 0.6 setting).
    steer_gain: float = 0.4               # rad/s of omega with the ball at the image edge
    max_angular_speed: float = 1.5        # rad/s, |omega| bound of the expert
    turn_slowdown: float = 0.6            # fraction of v lost at |omega| = max_angular_speed
    obstacle_slowdown: float = 0.5        # fraction of v lost with an obstacle at stop distance
    # A human keeps a margin: turn away decisively (2.0, was 1.0) and, boxed in, pick a side
    # quickly instead of creeping towards the obstacle (1.2 rad/s at 10 cm difference, was
    # 0.6 rad/s at 20 cm: the robot crept for 5 s in front of the glass pane).
    avoid_gain: float = 2.0               # rad/s of turning away at full nearness difference
    escape_gain: float = 1.2              # rad/s of turning to the freer side when boxed in
    escape_difference_cm: float = 10.0    # distance difference that gives the full escape turn
    escape_ball_weight: float = 0.5       # boxed in: preference for the ball's side (0..1)
    escape_left_bias: float = 0.2         # boxed in, symmetric, ball centred: turn left (CCW)
    avoid_distance_cm: float = 80.0       # obstacles nearer than this are avoided
    stop_distance_cm: float = 20.0        # nearness is 1 at and below this distance
    sonar_min_cm: float = 2.0             # HC-SR04 minimum range
    sonar_max_cm: float = 400.0           # HC-SR04 maximum range

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f'demonstrator parameter {field.name} must be a finite number '
                                 f'>= 0, got {value!r}')
        if not self.sonar_min_cm < self.stop_distance_cm < self.avoid_distance_cm \
                <= self.sonar_max_cm:
            raise ValueError('demonstrator distances must satisfy sonar_min_cm < '
                             'stop_distance_cm < avoid_distance_cm <= sonar_max_cm')
        if self.image_width_px <= 0 or self.max_angular_speed <= 0:
            raise ValueError('image_width_px and max_angular_speed must be positive')
        if self.turn_slowdown > 1 or self.obstacle_slowdown > 1:
            raise ValueError('turn_slowdown and obstacle_slowdown are fractions in 0..1')
        if self.cruise_speed >= 1.0:
            raise ValueError('cruise_speed must stay below the 1 m/s maximum (section 5.4)')


def demonstrate_batch(X: np.ndarray, params: DemonstratorParams | None = None) -> np.ndarray:
    """Expert (v, omega) for rows [left_cm, right_cm, x_angle_px, close] -> (N, 2).

    Vectorised form of :func:`demonstrate` (section 5.2 data generation). Distances outside
    the sonar range are clamped to it; non-finite inputs raise ValueError.
    """
    p = params or DemonstratorParams()
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != 4:
        raise ValueError(f'demonstrator inputs must have shape (N, 4), got {X.shape}')
    if not np.all(np.isfinite(X)):
        raise ValueError('demonstrator inputs must be finite (map REP 117 +-inf and NaN first)')
    left = np.clip(X[:, 0], p.sonar_min_cm, p.sonar_max_cm)
    right = np.clip(X[:, 1], p.sonar_min_cm, p.sonar_max_cm)
    centre = p.image_width_px / 2.0
    offset = np.clip((X[:, 2] - centre) / centre, -1.0, 1.0)
    close = X[:, 3] >= 0.5

    span = p.avoid_distance_cm - p.stop_distance_cm
    near_left = np.clip((p.avoid_distance_cm - left) / span, 0.0, 1.0)
    near_right = np.clip((p.avoid_distance_cm - right) / span, 0.0, 1.0)
    danger = np.maximum(near_left, near_right)
    boxed_in = np.minimum(near_left, near_right)

    omega_ball = -p.steer_gain * offset                       # REP 103: ball right -> omega < 0
    omega_avoid = p.avoid_gain * (near_right - near_left)      # obstacle left -> turn right
    # The freer side wins; with equal distances the ball's side, then a small bias to the left,
    # break the tie so a robot boxed in symmetrically does not stand still forever.
    freer = np.clip((left - right) / p.escape_difference_cm - p.escape_ball_weight * offset
                    + p.escape_left_bias, -1.0, 1.0)
    omega_escape = p.escape_gain * boxed_in * freer            # both near: turn to freer side
    omega = np.clip((1.0 - danger) * omega_ball + omega_avoid + omega_escape,
                    -p.max_angular_speed, p.max_angular_speed)

    v = (p.cruise_speed
         * (1.0 - p.turn_slowdown * np.abs(omega) / p.max_angular_speed)
         * (1.0 - p.obstacle_slowdown * danger)
         * (1.0 - boxed_in))
    v = np.where(close, 0.0, v)
    omega = np.where(close, 0.0, omega)
    return np.stack([v, omega], axis=1)


def demonstrate(left_cm: float, right_cm: float, x_angle_px: float, close: float | bool,
                params: DemonstratorParams | None = None) -> tuple[float, float]:
    """Expert (v m/s, omega rad/s) for one set of planner inputs (section 5.2 stand-in)."""
    v, omega = demonstrate_batch(np.array([[left_cm, right_cm, x_angle_px, float(close)]]),
                                 params)[0]
    return float(v), float(omega)
