"""The parameter tables in follower_core are the one source: every node's config/<node>.yaml and
its README table list the same names with the same defaults.

Table-driven: a node is added with one line in CASES (README heading, table, config file).
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from follower_core.ball_detector_params import BALL_DETECTOR_TABLE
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


@pytest.mark.parametrize('heading, source, config', CASES, ids=[c[2] for c in CASES])
def test_config_file_equals_the_table(heading: str, source: Table, config: str) -> None:
    parameters = _yaml_parameters(config)
    expected = defaults(source)
    assert sorted(parameters) == sorted(expected), f'{config} names differ from the table'
    wrong = {name: (parameters[name], default) for name, default in expected.items()
             if not _same(parameters[name], default)}
    assert not wrong, f'{config}: (yaml, table) defaults differ: {wrong}'


@pytest.mark.parametrize('heading, source, config', CASES, ids=[c[0] for c in CASES])
def test_readme_table_equals_the_table(heading: str, source: Table, config: str) -> None:
    rows = _readme_rows(heading)
    expected = defaults(source)
    assert list(rows) == list(expected), f'README {heading}: names or order differ'
    wrong = {name: (rows[name], default) for name, default in expected.items()
             if rows[name] != default}
    assert not wrong, f'README {heading}: (README, table) defaults differ: {wrong}'


def test_a_changed_default_is_caught() -> None:
    """The checks compare values, not just names (guards the comparison itself)."""
    assert not _same(50, 50.0) and not _same([1.0, 2.0], [1.0]) and _same('odom', 'odom')
