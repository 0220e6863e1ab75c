"""Every shipped parameter file keys its node sections so they apply under any namespace, and
follower_core.params_file reads a node's values whatever the keys' form.

A plain ``planner:`` key matches ``/planner`` only: ``--ros-args -r __ns:=/robot1`` would
silently ignore it (default pins and limits on a robot). The shipped files say ``/**/<node>``
and ``/**`` (test/integration/test_params_any_namespace.py starts the nodes under /robot1;
test_params_file_reads_the_key_forms_as_rclpy_does there checks the matching against rclpy).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
import yaml

from follower_core.color_calibration import params_yaml
from follower_core.detection import DetectorParams
from follower_core.params_file import (EVERY_NODE, key_line, node_key, node_parameters,
                                       section_key, sections)

ROOT = Path(__file__).resolve().parents[2]
# Not the repository's own files, or outputs of past runs kept as records (bench/results).
SKIP_DIRS = {'.git', '.venv', 'build', 'install', 'log', '__pycache__', 'node_modules'}
SKIP_PATHS = {ROOT / 'bench' / 'results'}


def _yaml_files() -> list[Path]:
    found = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS
                         and Path(folder, d) not in SKIP_PATHS)
        found += [Path(folder, f) for f in sorted(files) if f.endswith(('.yaml', '.yml'))]
    return found


def _params_files() -> list[Path]:
    """Every YAML of the repository that holds a node section (ros__parameters)."""
    out = []
    for path in _yaml_files():
        text = path.read_text(encoding='utf-8')
        if 'ros__parameters' in text:
            out.append(path)
    return out


PARAMS_FILES = _params_files()
NODES = {'ball_detector', 'planner', 'recorder', 'teleop_keyboard', 'pi_controller',
         'odometry', 'camera', 'ultrasonic', 'motor_driver', 'sim_world'}


def test_every_package_config_and_board_file_is_checked() -> None:
    shipped = {p.relative_to(ROOT).as_posix() for p in ROOT.glob('follower_*/config/**/*.yaml')}
    checked = {p.relative_to(ROOT).as_posix() for p in PARAMS_FILES}
    assert len(shipped) >= 14 and shipped <= checked, shipped - checked
    assert 'follower_bringup/config/boards/beaglebone_black.yaml' in checked


@pytest.mark.parametrize('path', PARAMS_FILES, ids=[p.relative_to(ROOT).as_posix()
                                                    for p in PARAMS_FILES])
def test_node_sections_are_keyed_for_any_namespace(path: Path) -> None:
    text = path.read_text(encoding='utf-8')
    found = sections(yaml.safe_load(text), path.name)
    assert found, f'{path.name}: no node section'
    for section in found:
        assert section.key == EVERY_NODE or (section.node in NODES
                                             and section.key == node_key(section.node)), \
            f'{path.name}: key {section.key!r} (use {EVERY_NODE!r} or /**/<node>: a plain ' \
            'node key only matches the root namespace)'
    # Written as odometry.yaml writes it: the key line with its reason.
    for line in text.splitlines():
        if line.startswith('/**/'):
            node = re.match(r'/\*\*/([a-z_0-9]+):', line).group(1)
            assert line == key_line(node), f'{path.name}: {line!r}, expected {key_line(node)!r}'


def test_calibrate_color_writes_a_section_for_any_namespace() -> None:
    text = params_yaml(DetectorParams(), note='test')
    document = yaml.safe_load(text)
    assert list(document) == [node_key('ball_detector')]
    assert key_line('ball_detector') in text.splitlines()
    assert node_parameters(document, 'ball_detector', '/robot1')['h_min'] == DetectorParams().h_min


def test_key_line_puts_the_comment_where_the_shipped_files_have_it() -> None:
    assert key_line('odometry') == \
        '/**/odometry:          # any namespace (a plain key only matches /odometry)'
    assert key_line('pi_controller') == \
        '/**/pi_controller:     # any namespace (a plain key only matches /pi_controller)'


DOCUMENT = {
    '/**': {'ros__parameters': {'a': 1, 'common': True}},
    'planner': {'ros__parameters': {'a': 2, 'plain': True}},
    '/**/planner': {'ros__parameters': {'a': 3, 'any': True}},
    '/robot1/planner': {'ros__parameters': {'a': 4}},
    'robot2': {'planner': {'ros__parameters': {'a': 5}}},
    '/**/camera': {'ros__parameters': {'a': 6}},
}


@pytest.mark.parametrize('namespace, expected', [
    ('/', {'a': 3, 'common': True, 'plain': True, 'any': True}),
    ('', {'a': 3, 'common': True, 'plain': True, 'any': True}),
    ('/robot1', {'a': 4, 'common': True, 'any': True}),
    ('robot2', {'a': 5, 'common': True, 'any': True}),
    ('/a/b', {'a': 3, 'common': True, 'any': True}),
])
def test_node_parameters_merge_the_matching_sections_in_file_order(namespace, expected):
    assert node_parameters(DOCUMENT, 'planner', namespace) == expected


def test_a_plain_key_is_ignored_under_a_namespace_and_sections_of_every_node_can_be_left_out():
    plain = {'planner': {'ros__parameters': {'time_step': 1.0}}}
    assert node_parameters(plain, 'planner') == {'time_step': 1.0}
    assert node_parameters(plain, 'planner', '/robot1') == {}
    assert node_parameters(DOCUMENT, 'camera', every_node=False) == {'a': 6}
    assert node_parameters(DOCUMENT, 'odometry') == {'a': 1, 'common': True}
    assert node_parameters(None, 'planner') == {}


def test_section_key_finds_the_nodes_own_section_whatever_its_form():
    assert section_key(DOCUMENT, 'camera') == '/**/camera'
    assert section_key({'planner': {'ros__parameters': {}}}, 'planner') == 'planner'
    with pytest.raises(KeyError, match='odometry'):
        section_key(DOCUMENT, 'odometry')


@pytest.mark.parametrize('document', [[1, 2], {'planner': 3},
                                      {'planner': {'ros__parameters': [1]}}])
def test_a_document_that_is_not_a_params_file_is_a_clear_error(document):
    with pytest.raises(ValueError, match='bad.yaml'):
        sections(document, 'bad.yaml')
