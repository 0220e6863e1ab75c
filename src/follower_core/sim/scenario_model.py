"""Scenario data model: the arena, obstacles, the ball and its walk, distractors (ROS-free).

Plain frozen dataclasses; :mod:`follower_core.sim.scenario_parser` builds them from YAML and
checks them, :mod:`follower_core.sim.scenario_checks` tells whether a layout is solvable and
:mod:`follower_core.sim.scenario_generator` makes random ones. docs/scenarios.md explains every
field.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.sim.camera import CameraConfig, Lighting
from follower_core.sim.robot_model import RobotModelConfig
from follower_core.sim.sonar import SonarConfig

COLOURS: dict[str, tuple[int, int, int]] = {     # BGR
    'yellow': (0, 220, 240),
    'red': (40, 40, 210),
    'green': (60, 170, 40),
    'blue': (200, 90, 30),
    'white': (235, 235, 235),
    'grey': (128, 128, 128),
    'black': (30, 30, 30),
    'brown': (40, 75, 120),
    'orange': (20, 120, 240),
    'purple': (150, 50, 120),
    'glass': (225, 215, 190),
    'wall': (188, 178, 168),
}


# obstacle colours that a yellow-ball detector must not mistake for the ball
OBSTACLE_COLOURS = ('brown', 'grey', 'blue', 'white', 'black')

# Obstacle.appear_rule 'stoppable': a sudden obstacle (a box put down, a person stepping in)
# appears at appear_at or, if the robot could not stop short of it then, as soon as it could:
# the robot's footprint must be at least stopping_distance(v) from it, v its true forward speed.
APPEAR_RULES = ('time', 'stoppable')
STOP_REACTION_TIME = 0.6     # s: one planning period (0.5 s) + 100 ms, the reaction allowance
STOP_DECELERATION = 1.0      # m/s^2 the QuickBot brakes at (the safety layer's accel limit)
STOP_MARGIN = 0.05           # m left between the stopped robot and the obstacle


def stopping_distance(speed: float) -> float:
    """Distance (m) a robot at ``speed`` m/s needs to stop: it goes on for STOP_REACTION_TIME,
    then brakes at STOP_DECELERATION, and keeps STOP_MARGIN."""
    v = max(0.0, float(speed))
    return STOP_MARGIN + v * STOP_REACTION_TIME + v * v / (2.0 * STOP_DECELERATION)


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the offending field."""


@dataclasses.dataclass(frozen=True)
class Arena:
    """The rectangular room, world frame (m). Walls are 0.1 m thick boxes outside the bounds."""

    x_min: float = -0.5
    x_max: float = 3.5
    y_min: float = -1.5
    y_max: float = 1.5
    walls: bool = True
    wall_height: float = 0.5
    wall_colour: tuple[int, int, int] = COLOURS['wall']


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A rectangular obstacle; moving ones follow ``velocity`` or ``waypoints`` at ``speed``."""

    centre: tuple[float, float]
    size: tuple[float, float]              # (length along its x, width along its y), m
    yaw: float = 0.0                       # rad
    height: float = 0.3                    # m
    material: str = 'opaque'               # 'opaque' or 'glass'
    colour: tuple[int, int, int] = COLOURS['brown']
    appear_at: float = 0.0                 # s; before this the obstacle does not exist
    velocity: tuple[float, float] = (0.0, 0.0)   # m/s, from appear_at on
    waypoints: tuple[tuple[float, float], ...] = ()
    speed: float = 0.0                     # m/s along the waypoints
    loop: bool = False                     # go back and forth along the waypoints
    name: str = ''
    appear_rule: str = 'time'              # APPEAR_RULES: exactly at appear_at, or 'stoppable'
    # the person carrying the ball: the obstacle moves with this path, offset (forward along the
    # walk's overall direction, left of it) m from the ball; None = a box (the fields above)
    follow_path: 'BallPath | None' = None
    follow_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.appear_rule not in APPEAR_RULES:
            raise ValueError(f'obstacle appear_rule must be one of {APPEAR_RULES}, '
                             f'got {self.appear_rule!r}')

    @property
    def glass(self) -> bool:
        """True for a transparent obstacle (drawn faintly, does not hide the ball)."""
        return self.material == 'glass'

    def active(self, t: float) -> bool:
        """The obstacle exists at time t."""
        return t >= self.appear_at

    def centre_at(self, t: float) -> tuple[float, float]:
        """Centre at time t (m); motion starts when the obstacle appears."""
        if self.follow_path is not None:
            (x0, y0), (x1, y1) = self.follow_path.waypoints[0], self.follow_path.waypoints[-1]
            heading = math.atan2(y1 - y0, x1 - x0) if (x1, y1) != (x0, y0) else 0.0
            bx, by, _ = self.follow_path.position(t)
            f, left = self.follow_offset
            return (bx + f * math.cos(heading) - left * math.sin(heading),
                    by + f * math.sin(heading) + left * math.cos(heading))
        elapsed = max(0.0, t - self.appear_at)
        if self.waypoints and self.speed > 0.0:
            points = np.array((self.centre,) + self.waypoints, dtype=float)
            lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
            total = float(lengths.sum())
            travelled = elapsed * self.speed
            if total <= 0.0:
                return self.centre
            if self.loop:
                travelled %= 2.0 * total
                if travelled > total:
                    travelled = 2.0 * total - travelled
            travelled = min(travelled, total)
            knots = np.concatenate([[0.0], np.cumsum(lengths)])
            return (float(np.interp(travelled, knots, points[:, 0])),
                    float(np.interp(travelled, knots, points[:, 1])))
        return (self.centre[0] + self.velocity[0] * elapsed,
                self.centre[1] + self.velocity[1] * elapsed)

    @property
    def moving(self) -> bool:
        """True if the obstacle moves (waypoints, a velocity or a followed path)."""
        return bool(self.waypoints and self.speed > 0) or self.velocity != (0.0, 0.0) or \
            self.follow_path is not None

    def rect_at(self, t: float) -> tuple[float, float, float, float, float]:
        """(cx, cy, length, width, yaw) at time t."""
        cx, cy = self.centre_at(t)
        return cx, cy, self.size[0], self.size[1], self.yaw


@dataclasses.dataclass(frozen=True)
class BallPath:
    """The person's walk with the ball: waypoints (m), segment speeds (m/s), pauses (s)."""

    waypoints: tuple[tuple[float, float], ...]
    speeds: tuple[float, ...]              # one per segment
    pauses: tuple[float, ...]              # one per waypoint: wait there before moving on
    height: float = 0.2                    # m, ball centre above the floor
    start_delay: float = 0.0               # s, the ball waits at the first waypoint

    def timeline(self) -> tuple[np.ndarray, np.ndarray]:
        """Knot times (k,) and positions (k, 2) of the piecewise-linear walk."""
        times, points = [0.0], [self.waypoints[0]]
        t = self.start_delay + self.pauses[0]
        if t > 0.0:
            times.append(t)
            points.append(self.waypoints[0])
        for i in range(1, len(self.waypoints)):
            length = math.dist(self.waypoints[i - 1], self.waypoints[i])
            t += length / self.speeds[i - 1]
            times.append(t)
            points.append(self.waypoints[i])
            if self.pauses[i] > 0.0:
                t += self.pauses[i]
                times.append(t)
                points.append(self.waypoints[i])
        return np.array(times), np.array(points, dtype=float)

    def position(self, t: float) -> tuple[float, float, float]:
        """Ball centre (x, y, z) at time t; it stays at the last waypoint at the end."""
        times, points = self._knots
        return (float(np.interp(t, times, points[:, 0])),
                float(np.interp(t, times, points[:, 1])), self.height)

    @property
    def end_time(self) -> float:
        """Time the ball reaches its last waypoint (s)."""
        return float(self._knots[0][-1])

    @property
    def _knots(self) -> tuple[np.ndarray, np.ndarray]:
        cached = self.__dict__.get('_cached_knots')
        if cached is None:
            cached = self.timeline()
            object.__setattr__(self, '_cached_knots', cached)
        return cached


@dataclasses.dataclass(frozen=True)
class BallSpec:
    """The yellow ball: radius (m), BGR colour and its path."""

    path: BallPath
    radius: float = 0.035
    colour: tuple[int, int, int] = COLOURS['yellow']


@dataclasses.dataclass(frozen=True)
class Distractor:
    """A visual-only object of another colour (the camera sees it; sonars and physics do not)."""

    kind: str                              # 'ball' or 'box'
    position: tuple[float, float, float]   # m; ball centre, or box base centre
    colour: tuple[int, int, int]
    radius: float = 0.035                  # ball, m
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)   # box length, width, height (m)
    yaw: float = 0.0


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Everything the World needs to run one experiment."""

    name: str
    duration: float
    seed: int = 0
    description: str = ''
    arena: Arena = Arena()
    robot_start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    robot_model: RobotModelConfig = RobotModelConfig()
    sonar: SonarConfig = SonarConfig()
    camera: CameraConfig = CameraConfig()
    lighting: Lighting = Lighting()
    ball: BallSpec | None = None
    obstacles: tuple[Obstacle, ...] = ()
    distractors: tuple[Distractor, ...] = ()
