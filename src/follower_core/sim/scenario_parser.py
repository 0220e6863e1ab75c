"""Scenario files: YAML -> :class:`~follower_core.sim.scenario_model.Scenario`, validated.

Every error is a :class:`ScenarioError` of one line that names the file and the offending field:
unknown fields, wrong types, values out of range, an empty file, and anything placed outside the
world (the robot's start, an obstacle, a ball waypoint, a distractor).
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from follower_core.scenario_files import SCENARIO_DIR, list_scenarios  # noqa: F401 (API)
from follower_core.sim.camera import CameraConfig, Lighting
from follower_core.sim.robot_model import RobotModelConfig
from follower_core.sim.scenario_checks import outside_world
from follower_core.sim.scenario_model import (APPEAR_RULES, COLOURS, Arena, BallPath,
                                              BallSpec, Distractor, Obstacle, Scenario,
                                              ScenarioError)
from follower_core.sim.sonar import SonarConfig

_KNOWN_FIELDS: dict[str, set[str]] = {
    '': {'name', 'description', 'duration', 'seed', 'world', 'robot', 'sonar', 'camera',
         'lighting', 'ball', 'obstacles', 'distractors'},
    'world': {'x_min', 'x_max', 'y_min', 'y_max', 'walls', 'wall_height', 'wall_colour'},
    'robot': {'start', 'motor_time_constant', 'max_wheel_acceleration', 'slip_std',
              'encoder_noise_std', 'footprint_length', 'footprint_width', 'footprint_offset_x',
              'motor_dead_band', 'wheel_radius_scale', 'wheel_separation_scale'},
    'robot.start': {'x', 'y', 'theta', 'theta_deg'},
    'sonar': {'left_mount', 'right_mount', 'field_of_view', 'min_range', 'max_range',
              'noise_std', 'missed_echo_probability', 'max_incidence', 'crosstalk_probability',
              'mount_z'},
    'camera': {'horizontal_fov_deg', 'mount_x', 'mount_y', 'mount_z', 'tilt', 'noise_std'},
    'lighting': {'brightness', 'colour_cast', 'shadow'},
    'lighting.shadow': {'columns', 'factor'},
    'ball': {'radius', 'colour', 'path'},
    'ball.path': {'waypoints', 'speed', 'pause', 'height', 'start_delay'},
    'obstacles[]': {'name', 'centre', 'size', 'yaw', 'yaw_deg', 'height', 'material', 'colour',
                    'appear_at', 'appear_rule', 'velocity', 'waypoints', 'speed', 'loop'},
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
        appear_rule=section.text('appear_rule', 'time', APPEAR_RULES),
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
                                              defaults.footprint_offset_x, -1.0, 1.0),
            motor_dead_band=robot_s.number('motor_dead_band', defaults.motor_dead_band,
                                           0.0, 100.0),
            wheel_radius_scale=robot_s.number('wheel_radius_scale', defaults.wheel_radius_scale,
                                              0.5, 2.0),
            wheel_separation_scale=robot_s.number('wheel_separation_scale',
                                                  defaults.wheel_separation_scale, 0.5, 2.0))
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
                                               sd.missed_echo_probability, 0.0, 1.0),
        max_incidence=sonar_s.number('max_incidence', sd.max_incidence, 0.0, math.pi / 2,
                                     strict_low=True),
        crosstalk_probability=sonar_s.number('crosstalk_probability',
                                             sd.crosstalk_probability, 0.0, 1.0),
        mount_z=sonar_s.number('mount_z', sd.mount_z, 0.0, 2.0))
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
    scenario = Scenario(name=name, duration=duration, seed=seed, description=description,
                        arena=arena, robot_start=robot_start, robot_model=robot_model,
                        sonar=sonar, camera=camera, lighting=lighting, ball=ball,
                        obstacles=obstacles, distractors=distractors)
    error = outside_world(scenario)
    if error is not None:
        raise ScenarioError(f'{source}: field {error}')
    return scenario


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
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f'cannot read scenario file {path}: {_one_line(error)}') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ScenarioError(f'{path}: not valid YAML: {_one_line(error)}') from None
    if data is None or data == {}:
        raise ScenarioError(f'{path}: the scenario file is empty')
    return parse_scenario(data, str(path))


def _one_line(error: BaseException) -> str:
    """An exception's message on one line (YAML errors span several)."""
    return ' '.join(str(error).split())
