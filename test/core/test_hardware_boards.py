"""The board files: every value is a known parameter of its node, valid by its table, and
described by a comment; pins and PWM outputs parse and no pin is used twice."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from follower_core.hardware import parse_pin, parse_pwm
from follower_core.hardware_params import (MOTOR_HARDWARE_TABLE, MOTOR_TABLE,
                                           ULTRASONIC_HARDWARE_TABLE, ULTRASONIC_TABLE)
from follower_core.detection import DetectorParams
from follower_core.parameters import defaults, validate
from follower_core.params_file import node_parameters, sections
from follower_core.planner_config import PLANNER_TABLE
from follower_core.robot import ROBOT_TABLE, RobotParams

BOARDS = Path(__file__).resolve().parents[2] / 'follower_bringup' / 'config' / 'boards'
TABLES = {'ultrasonic': ULTRASONIC_TABLE + ULTRASONIC_HARDWARE_TABLE,
          'motor_driver': MOTOR_TABLE + MOTOR_HARDWARE_TABLE, '/**': ROBOT_TABLE}
OTHER = {'camera': {'backend', 'device', 'frame_rate'},
         'ball_detector': {'frame_width', 'frame_height'}, 'planner': {'backend', 'time_step'},
         'pi_controller': {'control_rate'}}
FILES = sorted(BOARDS.glob('*.yaml'))


def test_the_three_boards_are_shipped():
    assert {path.stem for path in FILES} == {'rpi4', 'rpi5', 'beaglebone_black'}


@pytest.mark.parametrize('path', FILES, ids=[p.stem for p in FILES])
def test_board_values_are_known_valid_described_and_pins_are_unique(path: Path):
    text = path.read_text(encoding='utf-8')
    data = yaml.safe_load(text)
    for section in sections(data, path.name):
        node, values = section.node or section.key, section.parameters
        if node in TABLES:
            assert validate(TABLES[node], values) == [], (node, validate(TABLES[node], values))
        else:
            assert set(values) <= OTHER[node], (node, set(values) - OTHER[node])
    RobotParams(**data['/**']['ros__parameters'])
    ultrasonic = node_parameters(data, 'ultrasonic', every_node=False)
    motor = node_parameters(data, 'motor_driver', every_node=False)
    for line in text.splitlines():
        if re.match(r'^\s+[a-z_0-9]+: \S', line):
            assert '#' in line, f'{path.name}: value without a description: {line.strip()}'
    pins = [parse_pin(v) for k, v in {**ultrasonic, **motor}.items()
            if (k.endswith('_pin') or k[-4:] in ('_in1', '_in2') or '_encoder_' in k
                and not k.endswith('inverted')) and v]
    assert len(pins) == len(set(pins)), f'{path.name}: a GPIO line is used twice'
    outputs = [parse_pwm(motor[k]) for k in ('left_pwm', 'right_pwm', 'left_pwm_reverse',
                                             'right_pwm_reverse') if motor.get(k)]
    assert len(outputs) == len(set(outputs)) == (2 if motor['bridge'] == 'l298n' else 4)


@pytest.mark.parametrize('node,rows', [('ultrasonic', TABLES['ultrasonic']),
                                       ('motor_driver', TABLES['motor_driver'])])
def test_driver_config_files_state_the_table_defaults(node: str, rows):
    path = BOARDS.parents[2] / 'follower_drivers' / 'config' / f'{node}.yaml'
    values = node_parameters(yaml.safe_load(path.read_text(encoding='utf-8')), node)
    defaults = {param.name: param.default for param in rows}
    assert set(values) == set(defaults)
    assert {k: v for k, v in values.items() if defaults[k] != v} == {}


@pytest.mark.parametrize('path', FILES, ids=[p.stem for p in FILES])
def test_board_detector_frame_is_the_one_the_planner_and_networks_take(path: Path):
    """x_angle is in the detector's pixels: a board that shrinks the frame (BeagleBone's first
    rate plan: 160x120) made a centred ball read as left of centre for the planner, whose
    frame_width and networks take 0..320."""
    data = yaml.safe_load(path.read_text(encoding='utf-8'))
    detector = node_parameters(data, 'ball_detector', every_node=False)
    planner = {**defaults(PLANNER_TABLE), **node_parameters(data, 'planner', every_node=False)}
    width = detector.get('frame_width', DetectorParams().frame_width)
    assert width == planner['frame_width'] == DetectorParams().frame_width
