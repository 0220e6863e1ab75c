"""Scenarios of the simulated world: YAML files, validation, and a random generator.

A scenario describes the arena, the robot's start, the obstacles (static, moving, sudden,
glass), the person carrying the ball, lighting and noise. The paper's three test environments
(section 5.6) ship as ``env1``..``env3``; docs/scenarios.md explains every field.
"""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from follower_core.sim.camera import CameraConfig, Lighting
from follower_core.sim.geometry import point_in_rects, point_segment_distance, rect_corners
from follower_core.sim.robot_model import RobotModelConfig
from follower_core.sim.sonar import SonarConfig

SCENARIO_DIR = Path(__file__).resolve().parent.parent / 'scenarios'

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
_OBSTACLE_COLOURS = ('brown', 'grey', 'blue', 'white', 'black')


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the offending field."""


# --------------------------------------------------------------------------------- data model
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

    @property
    def glass(self) -> bool:
        """True for a transparent obstacle (drawn faintly, does not hide the ball)."""
        return self.material == 'glass'

    def active(self, t: float) -> bool:
        """The obstacle exists at time t."""
        return t >= self.appear_at

    def centre_at(self, t: float) -> tuple[float, float]:
        """Centre at time t (m); motion starts when the obstacle appears."""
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


# --------------------------------------------------------------------------------- parsing
_KNOWN_FIELDS: dict[str, set[str]] = {
    '': {'name', 'description', 'duration', 'seed', 'world', 'robot', 'sonar', 'camera',
         'lighting', 'ball', 'obstacles', 'distractors'},
    'world': {'x_min', 'x_max', 'y_min', 'y_max', 'walls', 'wall_height', 'wall_colour'},
    'robot': {'start', 'motor_time_constant', 'max_wheel_acceleration', 'slip_std',
              'encoder_noise_std', 'footprint_length', 'footprint_width', 'footprint_offset_x'},
    'robot.start': {'x', 'y', 'theta', 'theta_deg'},
    'sonar': {'left_mount', 'right_mount', 'field_of_view', 'min_range', 'max_range',
              'noise_std', 'missed_echo_probability'},
    'camera': {'horizontal_fov_deg', 'mount_x', 'mount_y', 'mount_z', 'tilt', 'noise_std'},
    'lighting': {'brightness', 'colour_cast', 'shadow'},
    'lighting.shadow': {'columns', 'factor'},
    'ball': {'radius', 'colour', 'path'},
    'ball.path': {'waypoints', 'speed', 'pause', 'height', 'start_delay'},
    'obstacles[]': {'name', 'centre', 'size', 'yaw', 'yaw_deg', 'height', 'material', 'colour',
                    'appear_at', 'velocity', 'waypoints', 'speed', 'loop'},
    'distractors[]': {'kind', 'position', 'colour', 'radius', 'size', 'yaw', 'yaw_deg'},
}


class _Section:
    """Reads one mapping of a scenario file and names every bad field in its errors."""

    def __init__(self, data: Any, where: str, source: str) -> None:
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ScenarioError(f'{source}: field {where or "<top>"!s} must be a mapping, '
                                f'got {type(data).__name__}')
        self.data, self.where, self.source, self.used = data, where, source, set()
        known = _KNOWN_FIELDS.get(re.sub(r'\[\d+\]', '[]', where))
        if known is not None:
            unknown = sorted(str(key) for key in set(data) - known)
            if unknown:
                raise ScenarioError(f'{source}: unknown field {self.name(unknown[0])} '
                                    f'(known here: {sorted(known)})')

    def name(self, key: str) -> str:
        return f'{self.where}.{key}' if self.where else key

    def fail(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f'{self.source}: field {self.name(key)}: {message}')

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def number(self, key: str, default: float | None = None, low: float = -math.inf,
               high: float = math.inf, strict_low: bool = False) -> float:
        value = self.raw(key, default)
        if value is None:
            raise self.fail(key, 'is required (a number)')
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f'must be a number, got {value!r}')
        value = float(value)
        if not math.isfinite(value) or value < low or value > high or \
                (strict_low and value <= low):
            bound = f'({low}, {high}]' if strict_low else f'[{low}, {high}]'
            raise self.fail(key, f'must be a finite number in {bound}, got {value!r}')
        return value

    def integer(self, key: str, default: int | None = None) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f'must be an integer, got {value!r}')
        return int(value)

    def boolean(self, key: str, default: bool) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.fail(key, f'must be true or false, got {value!r}')
        return value

    def text(self, key: str, default: str, choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or (choices and value not in choices):
            allowed = f' one of {list(choices)}' if choices else ' a string'
            raise self.fail(key, f'must be{allowed}, got {value!r}')
        return value

    def vector(self, key: str, length: int, default: Any = None) -> tuple[float, ...]:
        value = self.raw(key, default)
        if value is None:
            raise self.fail(key, f'is required (a list of {length} numbers)')
        return _vector(value, length, lambda msg: self.fail(key, msg))

    def points(self, key: str, default: Any = None, minimum: int = 1) -> tuple:
        value = self.raw(key, default)
        if value is None:
            raise self.fail(key, 'is required (a list of [x, y] points)')
        if not isinstance(value, (list, tuple)) or len(value) < minimum:
            raise self.fail(key, f'must be a list of at least {minimum} [x, y] points, '
                                 f'got {value!r}')
        return tuple(_vector(p, 2, lambda msg, i=i: self.fail(f'{key}[{i}]', msg))
                     for i, p in enumerate(value))

    def colour(self, key: str, default: tuple[int, int, int]) -> tuple[int, int, int]:
        value = self.raw(key, default)
        if isinstance(value, str):
            if value not in COLOURS:
                raise self.fail(key, f'unknown colour {value!r}; known: {sorted(COLOURS)} '
                                     'or [b, g, r]')
            return COLOURS[value]
        bgr = _vector(value, 3, lambda msg: self.fail(key, msg))
        if not all(0 <= c <= 255 for c in bgr):
            raise self.fail(key, f'BGR values must be in 0..255, got {value!r}')
        return tuple(int(c) for c in bgr)

    def section(self, key: str) -> '_Section':
        return _Section(self.raw(key, {}), self.name(key), self.source)

    def items(self, key: str) -> list['_Section']:
        value = self.raw(key, [])
        if value is None:
            value = []
        if not isinstance(value, list):
            raise self.fail(key, f'must be a list, got {type(value).__name__}')
        return [_Section(item, f'{self.name(key)}[{i}]', self.source)
                for i, item in enumerate(value)]

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise ScenarioError(f'{self.source}: unknown field {self.name(unknown[0])} '
                                f'(known here: {sorted(self.used)})')


def _vector(value: Any, length: int, fail) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise fail(f'must be a list of {length} numbers, got {value!r}')
    out = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)) or \
                not math.isfinite(float(item)):
            raise fail(f'must be a list of {length} finite numbers, got {value!r}')
        out.append(float(item))
    return tuple(out)


def _angle(section: _Section, key: str, default: float) -> float:
    """An angle given in rad as ``key`` or in degrees as ``key_deg``."""
    if section.has(key + '_deg'):
        if section.has(key):
            raise section.fail(key, f'give either {key} (rad) or {key}_deg, not both')
        return math.radians(section.number(key + '_deg', low=-720.0, high=720.0))
    return section.number(key, default, low=-4.0 * math.pi, high=4.0 * math.pi)


def _per_item(section: _Section, key: str, count: int, default: float, low: float,
              strict: bool) -> tuple[float, ...]:
    value = section.raw(key, default)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value] * count
    if not isinstance(value, list) or len(value) != count:
        raise section.fail(key, f'must be a number or a list of {count} numbers, got {value!r}')
    out = []
    for i, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, (int, float)) or \
                not math.isfinite(item) or item < low or (strict and item <= low):
            raise section.fail(f'{key}[{i}]', f'must be a number {">" if strict else ">="} '
                                              f'{low}, got {item!r}')
        out.append(float(item))
    return tuple(out)


def _parse_ball(section: _Section) -> BallSpec:
    path = section.section('path')
    waypoints = path.points('waypoints', minimum=1)
    n = len(waypoints)
    speeds = _per_item(path, 'speed', max(n - 1, 1), 0.15, 0.0, True)[:max(n - 1, 0)]
    pauses = _per_item(path, 'pause', n, 0.0, 0.0, False)
    ball_path = BallPath(waypoints=waypoints, speeds=speeds or (1.0,), pauses=pauses,
                         height=path.number('height', 0.2, 0.0, 2.0, strict_low=True),
                         start_delay=path.number('start_delay', 0.0, 0.0, 1e4))
    path.done()
    spec = BallSpec(path=ball_path,
                    radius=section.number('radius', 0.035, 0.0, 0.5, strict_low=True),
                    colour=section.colour('colour', COLOURS['yellow']))
    section.done()
    return spec


def _parse_obstacle(section: _Section) -> Obstacle:
    centre = section.vector('centre', 2)
    size = section.vector('size', 2)
    for i, value in enumerate(size):
        if value <= 0.0:
            raise section.fail('size', f'entry {i} must be > 0 m, got {value!r}')
    material = section.text('material', 'opaque', ('opaque', 'glass'))
    obstacle = Obstacle(
        centre=centre, size=size, yaw=_angle(section, 'yaw', 0.0),
        height=section.number('height', 0.3, 0.0, 5.0, strict_low=True),
        material=material,
        colour=section.colour('colour', COLOURS['glass' if material == 'glass' else 'brown']),
        appear_at=section.number('appear_at', 0.0, 0.0, 1e5),
        velocity=section.vector('velocity', 2, (0.0, 0.0)),
        waypoints=section.points('waypoints', [], minimum=0),
        speed=section.number('speed', 0.0, 0.0, 10.0),
        loop=section.boolean('loop', False),
        name=section.text('name', ''))
    if obstacle.waypoints and obstacle.speed <= 0.0:
        raise section.fail('speed', 'must be > 0 m/s when waypoints are given')
    section.done()
    return obstacle


def _parse_distractor(section: _Section) -> Distractor:
    kind = section.text('kind', 'ball', ('ball', 'box'))
    distractor = Distractor(
        kind=kind, position=section.vector('position', 3),
        colour=section.colour('colour', COLOURS['red']),
        radius=section.number('radius', 0.035, 0.0, 1.0, strict_low=True),
        size=section.vector('size', 3, (0.1, 0.1, 0.1)),
        yaw=_angle(section, 'yaw', 0.0))
    if any(v <= 0.0 for v in distractor.size):
        raise section.fail('size', f'entries must be > 0 m, got {list(distractor.size)}')
    section.done()
    return distractor


def _parse_mount(section: _Section, key: str, default: tuple) -> tuple[float, float, float]:
    return section.vector(key, 3, list(default))


def _build(source: str, where: str, cls: type, **fields: Any) -> Any:
    """Construct a config dataclass, reporting its own validation errors as ScenarioError."""
    try:
        return cls(**fields)
    except ValueError as error:
        raise ScenarioError(f'{source}: field {where}: {error}') from None


def parse_scenario(data: Any, source: str = '<scenario>') -> Scenario:
    """Validate a scenario mapping (as read from YAML) and build a :class:`Scenario`."""
    top = _Section(data, '', source)
    name = top.text('name', Path(source).stem if source != '<scenario>' else 'scenario')
    duration = top.number('duration', 20.0, 0.0, 1e5, strict_low=True)
    seed = top.integer('seed', 0)
    description = top.text('description', '')

    arena_s = top.section('world')
    arena = Arena(x_min=arena_s.number('x_min', -0.5), x_max=arena_s.number('x_max', 3.5),
                  y_min=arena_s.number('y_min', -1.5), y_max=arena_s.number('y_max', 1.5),
                  walls=arena_s.boolean('walls', True),
                  wall_height=arena_s.number('wall_height', 0.5, 0.0, 5.0, strict_low=True),
                  wall_colour=arena_s.colour('wall_colour', COLOURS['wall']))
    if arena.x_max - arena.x_min < 0.3 or arena.y_max - arena.y_min < 0.3:
        raise arena_s.fail('x_max', 'the world must be at least 0.3 m in x and y '
                                    '(x_min < x_max, y_min < y_max)')
    arena_s.done()

    robot_s = top.section('robot')
    start = robot_s.section('start')
    robot_start = (start.number('x', 0.0), start.number('y', 0.0), _angle(start, 'theta', 0.0))
    start.done()
    defaults = RobotModelConfig()
    try:
        robot_model = RobotModelConfig(
            motor_time_constant=robot_s.number('motor_time_constant',
                                               defaults.motor_time_constant, 0.0, 5.0),
            max_wheel_acceleration=robot_s.number('max_wheel_acceleration',
                                                  defaults.max_wheel_acceleration, 0.0, 1e5,
                                                  strict_low=True),
            slip_std=robot_s.number('slip_std', defaults.slip_std, 0.0, 0.5),
            encoder_noise_std=robot_s.number('encoder_noise_std', defaults.encoder_noise_std,
                                             0.0, 100.0),
            footprint_length=robot_s.number('footprint_length', defaults.footprint_length,
                                            0.0, 2.0, strict_low=True),
            footprint_width=robot_s.number('footprint_width', defaults.footprint_width,
                                           0.0, 2.0, strict_low=True),
            footprint_offset_x=robot_s.number('footprint_offset_x',
                                              defaults.footprint_offset_x, -1.0, 1.0))
    except ValueError as error:
        raise ScenarioError(f'{source}: field robot: {error}') from None
    robot_s.done()

    sonar_s = top.section('sonar')
    sd = SonarConfig()
    sonar = _build(
        source, 'sonar', SonarConfig,
        left_mount=_parse_mount(sonar_s, 'left_mount', sd.left_mount),
        right_mount=_parse_mount(sonar_s, 'right_mount', sd.right_mount),
        field_of_view=sonar_s.number('field_of_view', sd.field_of_view, 0.0, 3.0,
                                     strict_low=True),
        min_range=sonar_s.number('min_range', sd.min_range, 0.0, 10.0),
        max_range=sonar_s.number('max_range', sd.max_range, 0.0, 20.0, strict_low=True),
        noise_std=sonar_s.number('noise_std', sd.noise_std, 0.0, 1.0),
        missed_echo_probability=sonar_s.number('missed_echo_probability',
                                               sd.missed_echo_probability, 0.0, 1.0))
    if sonar.min_range >= sonar.max_range:
        raise sonar_s.fail('min_range', 'must be below max_range')
    sonar_s.done()

    cam_s = top.section('camera')
    cd = CameraConfig()
    hfov = cd.horizontal_fov
    if cam_s.has('horizontal_fov_deg'):
        hfov = math.radians(cam_s.number('horizontal_fov_deg', low=10.0, high=160.0))
    camera = _build(
        source, 'camera', CameraConfig,
        horizontal_fov=hfov,
        mount_x=cam_s.number('mount_x', cd.mount_x, -1.0, 1.0),
        mount_y=cam_s.number('mount_y', cd.mount_y, -1.0, 1.0),
        mount_z=cam_s.number('mount_z', cd.mount_z, 0.0, 2.0, strict_low=True),
        tilt=cam_s.number('tilt', cd.tilt, -1.0, 1.0),
        noise_std=cam_s.number('noise_std', cd.noise_std, 0.0, 50.0))
    cam_s.done()

    light_s = top.section('lighting')
    shadow = None
    shadow_factor = 0.6
    if light_s.has('shadow'):
        shadow_s = light_s.section('shadow')
        columns = shadow_s.vector('columns', 2)
        if not columns[0] < columns[1]:
            raise shadow_s.fail('columns', f'must be [u0, u1] with u0 < u1, got {columns}')
        shadow = (int(columns[0]), int(columns[1]))
        shadow_factor = shadow_s.number('factor', 0.6, 0.0, 1.0)
        shadow_s.done()
    cast = light_s.vector('colour_cast', 3, [1.0, 1.0, 1.0])
    if not all(0.0 <= g <= 3.0 for g in cast):
        raise light_s.fail('colour_cast', f'gains must be in [0, 3], got {list(cast)}')
    lighting = _build(source, 'lighting', Lighting,
                      brightness=light_s.number('brightness', 1.0, 0.05, 3.0),
                      colour_cast=cast, shadow_columns=shadow, shadow_factor=shadow_factor)
    light_s.done()

    ball = _parse_ball(top.section('ball')) if top.raw('ball') is not None else None
    obstacles = tuple(_parse_obstacle(s) for s in top.items('obstacles'))
    distractors = tuple(_parse_distractor(s) for s in top.items('distractors'))
    top.done()
    return Scenario(name=name, duration=duration, seed=seed, description=description,
                    arena=arena, robot_start=robot_start, robot_model=robot_model, sonar=sonar,
                    camera=camera, lighting=lighting, ball=ball, obstacles=obstacles,
                    distractors=distractors)


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped with follower_core."""
    return sorted(path.stem for path in SCENARIO_DIR.glob('*.yaml'))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name (``'env1'``) or a scenario YAML file by path."""
    candidate = Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') or candidate.is_file():
        path = candidate
    else:
        path = SCENARIO_DIR / f'{name_or_path}.yaml'
        if not path.is_file():
            raise ScenarioError(f'unknown scenario {str(name_or_path)!r}; shipped: '
                                f'{list_scenarios()} (or give a path to a .yaml file)')
    if not path.is_file():
        raise ScenarioError(f'scenario file {path} does not exist')
    with path.open(encoding='utf-8') as stream:
        try:
            data = yaml.safe_load(stream)
        except yaml.YAMLError as error:
            raise ScenarioError(f'{path}: not valid YAML: {error}') from None
    return parse_scenario(data, str(path))


# --------------------------------------------------------------------------------- checks
def ball_path_clearance(scenario: Scenario, samples_per_metre: int = 50) -> float:
    """Smallest distance (m) between the ball's path and any obstacle at its final place."""
    if scenario.ball is None or not scenario.obstacles:
        return math.inf
    points = np.array(scenario.ball.path.waypoints)
    if len(points) > 1:
        dense = [points[0]]
        for a, b in zip(points[:-1], points[1:]):
            count = max(2, int(math.dist(a, b) * samples_per_metre))
            dense.extend(a + (b - a) * s for s in np.linspace(0.0, 1.0, count)[1:])
        points = np.array(dense)
    best = math.inf
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        a, b = corners, np.roll(corners, -1, axis=0)
        d = point_segment_distance(points[:, None, :], a[None], b[None]).min()
        best = min(best, float(d))
    return best


def robot_start_clearance(scenario: Scenario) -> float:
    """Distance (m) from the robot's start position to the nearest obstacle (all appeared)."""
    x, y, _ = scenario.robot_start
    best = math.inf
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        d = point_segment_distance(np.array([x, y]), corners, np.roll(corners, -1, axis=0))
        best = min(best, float(d.min()))
    return best


def free_corridor(scenario: Scenario, robot_radius: float = 0.1, cell: float = 0.02) -> bool:
    """True if a disc of ``robot_radius`` can travel from the start to the ball's last
    waypoint between all (appeared) obstacles and the walls: connected free cells of a grid
    whose distance to the nearest occupied cell exceeds the radius (OpenCV distance transform)."""
    if scenario.ball is None:
        return True
    arena = scenario.arena
    shape = (int(math.ceil((arena.x_max - arena.x_min) / cell)),
             int(math.ceil((arena.y_max - arena.y_min) / cell)))
    # occupancy raster, indexed [i (x), j (y)]; OpenCV points are (col = j, row = i)
    occupied = np.zeros(shape, np.uint8)
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        ij = (corners - [arena.x_min, arena.y_min]) / cell - 0.5
        cv2.fillPoly(occupied, [np.round(ij[:, ::-1] * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
    if arena.walls:
        padded = np.ones((shape[0] + 2, shape[1] + 2), np.uint8)
        padded[1:-1, 1:-1] = occupied
    else:
        padded = np.pad(occupied, 1)
    distance = cv2.distanceTransform((padded == 0).astype(np.uint8), cv2.DIST_L2,
                                     cv2.DIST_MASK_PRECISE)[1:-1, 1:-1] * cell
    grid = distance > robot_radius

    def index(x: float, y: float) -> tuple[int, int]:
        return (int(np.clip((x - arena.x_min) // cell, 0, grid.shape[0] - 1)),
                int(np.clip((y - arena.y_min) // cell, 0, grid.shape[1] - 1)))

    start = index(*scenario.robot_start[:2])
    goal = index(*scenario.ball.path.waypoints[-1])
    if not grid[start] or not grid[goal]:
        return False
    _, labels = cv2.connectedComponents(grid.astype(np.uint8), connectivity=4)
    return bool(labels[start] == labels[goal])


def ball_in_view_at_start(scenario: Scenario, camera_x: float = 0.07,
                          samples: int = 60) -> bool:
    """True if no opaque obstacle present at t = 0 stands on the line of sight from the camera
    at the robot's start to the centre of the ball at its first waypoint (a half-hidden ball is
    still detected, so the line is not widened by the ball's radius).

    A follower that never saw the ball has nothing to follow: section 3.3 only keeps the last
    x_angle, and before the first detection that is the image centre.
    """
    if scenario.ball is None:
        return True
    x, y, theta = scenario.robot_start
    eye = np.array([x + camera_x * math.cos(theta), y + camera_x * math.sin(theta)])
    ball = np.array(scenario.ball.path.waypoints[0])
    rects = np.array([obstacle.rect_at(0.0) for obstacle in scenario.obstacles
                      if not obstacle.glass and obstacle.appear_at <= 0.0], dtype=np.float64)
    if rects.size == 0:
        return True
    for fraction in np.linspace(0.0, 1.0, samples):
        if np.any(point_in_rects(eye + fraction * (ball - eye), rects)):
            return False
    return True


# --------------------------------------------------------------------------------- generator
def random_scenario(seed: int, n_obstacles: int = 3, ball_speed: float = 0.15,
                    length: float = 2.4, lateral_spread: float = 0.35, margin: float = 0.35,
                    glass_probability: float = 0.2, sudden_probability: float = 0.0,
                    max_tries: int = 500) -> Scenario:
    """A random env-like scenario that is always solvable.

    The ball starts 0.8-1.0 m ahead of the robot, in view (no opaque obstacle on the line of
    sight, :func:`ball_in_view_at_start`), and wanders forward to about ``length`` m;
    ``n_obstacles`` rectangles stand near the straight line, each at least ``margin`` m from the
    ball's path and 0.3 m from the robot's start, and a 0.1 m-radius robot can get from the start
    to the ball's end (grid search). Difficulty: more obstacles, faster ball, wider spread,
    glass or sudden obstacles. Raises ValueError if no layout is found in ``max_tries``.
    """
    if n_obstacles < 0 or not 0.01 <= ball_speed <= 1.0 or length < 1.2:
        raise ValueError('random_scenario needs n_obstacles >= 0, ball_speed in [0.01, 1] m/s '
                         f'and length >= 1.2 m; got {n_obstacles}, {ball_speed}, {length}')
    rng = np.random.default_rng(seed)
    start_x = float(rng.uniform(0.8, 1.0))
    count = int(rng.integers(3, 6))
    xs = np.linspace(start_x, length, count)
    ys = np.concatenate([[0.0], rng.uniform(-lateral_spread, lateral_spread, count - 1)])
    waypoints = tuple((float(x), float(y)) for x, y in zip(xs, ys))
    pauses = tuple([float(rng.uniform(1.0, 2.0))] + [float(p) for p in
                   rng.choice([0.0, 0.0, 1.0], count - 1)])
    ball = BallSpec(path=BallPath(waypoints=waypoints, speeds=(ball_speed,) * (count - 1),
                                  pauses=pauses, height=0.2, start_delay=0.0))
    arena = Arena(x_min=-0.5, x_max=length + 0.8, y_min=-1.2, y_max=1.2)
    base = Scenario(name=f'random_{seed}', duration=0.0, seed=int(seed), arena=arena, ball=ball)
    duration = ball.path.end_time + 8.0
    obstacles: list[Obstacle] = []
    tries = 0
    while len(obstacles) < n_obstacles:
        tries += 1
        if tries > max_tries:
            raise ValueError(f'random_scenario(seed={seed}): could not place {n_obstacles} '
                             f'obstacles with margin {margin} m in {max_tries} tries')
        glass = bool(rng.uniform() < glass_probability)
        sudden = bool(rng.uniform() < sudden_probability)
        candidate = Obstacle(
            centre=(float(rng.uniform(0.35, length)), float(rng.normal(0.0, 0.3))),
            size=(float(rng.uniform(0.06, 0.2)), float(rng.uniform(0.1, 0.35))),
            yaw=float(rng.uniform(-0.6, 0.6)),
            material='glass' if glass else 'opaque',
            colour=COLOURS['glass'] if glass else
            COLOURS[_OBSTACLE_COLOURS[int(rng.integers(len(_OBSTACLE_COLOURS)))]],
            appear_at=float(rng.uniform(2.0, 8.0)) if sudden else 0.0,
            name=f'obstacle{len(obstacles)}')
        trial = dataclasses.replace(base, obstacles=tuple(obstacles) + (candidate,))
        if ball_path_clearance(trial) < margin or robot_start_clearance(trial) < 0.3 or \
                not ball_in_view_at_start(trial) or not free_corridor(trial):
            continue
        obstacles.append(candidate)
    return dataclasses.replace(base, obstacles=tuple(obstacles), duration=float(duration),
                               description=f'random scenario (seed {seed}, {n_obstacles} '
                                           f'obstacles, ball {ball_speed} m/s)')
