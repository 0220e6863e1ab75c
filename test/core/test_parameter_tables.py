"""The parameter tables in follower_core are the one source: every node's config/<node>.yaml and
its README table list the same names with the same defaults.

Table-driven: a node is added with one line in CASES (README heading, table, config file).
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

import subprocess
import sys

from follower_core.ball_detector_params import BALL_DETECTOR_TABLE
from follower_core.camera_params import CAMERA_TABLE
from follower_core.hardware_params import (MOTOR_HARDWARE_TABLE, MOTOR_TABLE,
                                           ULTRASONIC_HARDWARE_TABLE, ULTRASONIC_TABLE)
from follower_core.parameters import merge
from follower_core.planner_config import PLANNER_TABLE
from follower_core.sim.node_parameters import SIM_WORLD_TABLE
from follower_core.odometry import ODOMETRY_TABLE
from follower_core.parameters import Table, defaults
from follower_core.pi_controller import PI_TABLE
from follower_core.recording import RECORDER_TABLE
from follower_core.robot import ROBOT_TABLE
from follower_core.teleop import TELEOP_TABLE

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / 'README.md').read_text(encoding='utf-8')

# (README heading between ** **, the node's own table, its parameter file)
CASES: list[tuple[str, Table, str]] = [
    ('every node (robot description)', ROBOT_TABLE, 'follower_bringup/config/robot.yaml'),
    ('`pi_controller`', PI_TABLE, 'follower_control/config/pi_controller.yaml'),
    ('`odometry`', ODOMETRY_TABLE, 'follower_drivers/config/odometry.yaml'),
    ('`recorder`', RECORDER_TABLE, 'follower_planner/config/recorder.yaml'),
    ('`teleop_keyboard`', TELEOP_TABLE, 'follower_planner/config/teleop_keyboard.yaml'),
    ('`ball_detector`', BALL_DETECTOR_TABLE, 'follower_perception/config/ball_detector.yaml'),
    ('`planner`', PLANNER_TABLE, 'follower_planner/config/planner.yaml'),
    ('`camera`', CAMERA_TABLE, 'follower_drivers/config/camera.yaml'),
    ('`ultrasonic`', merge(ULTRASONIC_TABLE, ULTRASONIC_HARDWARE_TABLE),
     'follower_drivers/config/ultrasonic.yaml'),
    ('`motor_driver`', merge(MOTOR_TABLE, MOTOR_HARDWARE_TABLE),
     'follower_drivers/config/motor_driver.yaml'),
    ('`sim_world`', SIM_WORLD_TABLE, 'follower_drivers/config/sim_world.yaml'),
]
ROW = re.compile(r'^\| `([a-z_0-9]+)` \| `(.*?)` \| .* \|$')


def _yaml_parameters(relative: str) -> dict:
    """The ros__parameters of a node's parameter file (one node key: /**/<node>, /**...)."""
    data = yaml.safe_load((ROOT / relative).read_text(encoding='utf-8'))
    assert isinstance(data, dict) and len(data) == 1, f'{relative}: one node key expected'
    (entry,) = data.values()
    return entry['ros__parameters']


def _readme_rows(heading: str) -> dict[str, object]:
    """name -> default of the README table under the line starting with **heading**."""
    lines = README.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith(f'**{heading}**')]
    assert len(starts) == 1, f'README needs exactly one **{heading}** heading'
    rows: dict[str, object] = {}
    index = starts[0] + 1
    while index < len(lines) and not lines[index].startswith('|'):
        index += 1                                   # the blank line after the heading
    while index < len(lines) and lines[index].startswith('|'):
        if match := ROW.match(lines[index]):
            name, text = match.groups()
            assert name not in rows, f'README {heading}: {name} twice'
            rows[name] = yaml.safe_load(text) if text else ''
        index += 1
    return rows


def _same(value: object, default: object) -> bool:
    """Equal value of the same kind (a YAML 50 for a float parameter would declare an int)."""
    if isinstance(default, list):
        return isinstance(value, list) and len(value) == len(default) and \
            all(_same(v, d) for v, d in zip(value, default))
    return type(value) is type(default) and value == default


ROBOT_NAMES = {param.name for param in ROBOT_TABLE}


def _own(heading: str, source: Table) -> dict:
    """The node's own rows (robot description rows come from robot.yaml, listed once)."""
    if heading.startswith('every node'):
        return defaults(source)
    return {name: value for name, value in defaults(source).items() if name not in ROBOT_NAMES}


@pytest.mark.parametrize('heading, source, config', CASES, ids=[c[2] for c in CASES])
def test_config_file_equals_the_table(heading: str, source: Table, config: str) -> None:
    parameters = _yaml_parameters(config)
    expected = _own(heading, source)
    assert sorted(parameters) == sorted(expected), f'{config} names differ from the table'
    wrong = {name: (parameters[name], default) for name, default in expected.items()
             if not _same(parameters[name], default)}
    assert not wrong, f'{config}: (yaml, table) defaults differ: {wrong}'


@pytest.mark.parametrize('heading, source, config', CASES, ids=[c[0] for c in CASES])
def test_readme_table_equals_the_table(heading: str, source: Table, config: str) -> None:
    rows = _readme_rows(heading)
    expected = _own(heading, source)
    assert list(rows) == list(expected), f'README {heading}: names or order differ'
    wrong = {name: (rows[name], default) for name, default in expected.items()
             if rows[name] != default}
    assert not wrong, f'README {heading}: (README, table) defaults differ: {wrong}'


def test_readme_parameter_section_is_what_the_generator_writes() -> None:
    """Descriptions, units, ranges and mutability too: `python tools/param_tables.py --write`."""
    generated = subprocess.run([sys.executable, str(ROOT / 'tools' / 'param_tables.py')],
                               check=True, capture_output=True, text=True).stdout.strip()
    assert generated in README, ('README parameter tables differ from follower_core\'s: run '
                                 '`python tools/param_tables.py --write`')


def test_a_changed_default_is_caught() -> None:
    """The checks compare values, not just names (guards the comparison itself)."""
    assert not _same(50, 50.0) and not _same([1.0, 2.0], [1.0]) and _same('odom', 'odom')
