"""The shipped parameter files apply to their nodes under any namespace, started by hand.

``ros2 run <package> <node> --ros-args -r __ns:=/robot1 --params-file <shipped file>``: a file
keyed by the plain node name (``planner:``) would match ``/planner`` only and be silently
ignored under ``/robot1`` (default pins and limits on a robot). Each case starts a node under
``/robot1`` with a copy of its package's file in which one or two values differ from the
shipped ones (same keys, same layout) and reads them back through the node's parameter
service; the board file is given as shipped. ``follower_core.params_file`` is checked against
rclpy's own reading of the key forms.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from rclpy.context import Context

from conftest import REAL_VIDEO, ROOT, RosHarness, package_config
from follower_core.parameters import defaults
from follower_core.params_file import PARAMETERS, node_parameters, section_key
from follower_core.planner_config import PLANNER_TABLE
from follower_core.hardware_params import ULTRASONIC_HARDWARE_TABLE, ULTRASONIC_TABLE

NAMESPACE = '/robot1'
BOARD = ROOT / 'follower_bringup' / 'config' / 'boards' / 'beaglebone_black.yaml'

# executable's package, executable, [(package of the file, file, node, changed values)].
# The changes keep every node off hardware (backend fake / video) and cheap to run.
CASES: list[tuple[str, str, list[tuple[str, str, str, dict[str, Any]]]]] = [
    ('follower_planner', 'planner',
     [('follower_planner', 'planner.yaml', 'planner', {'time_step': 0.75})]),
    ('follower_perception', 'ball_detector',
     [('follower_perception', 'ball_detector.yaml', 'ball_detector',
       {'close_radius_px': 31.0})]),
    ('follower_drivers', 'camera',
     [('follower_drivers', 'camera.yaml', 'camera',
       {'backend': 'video', 'video_path': str(REAL_VIDEO), 'frame_rate': 5.0})]),
    ('follower_drivers', 'ultrasonic',
     [('follower_drivers', 'ultrasonic.yaml', 'ultrasonic', {'backend': 'fake', 'rate': 4.0})]),
    ('follower_drivers', 'motor_driver',
     [('follower_drivers', 'motor_driver.yaml', 'motor_driver',
       {'backend': 'fake', 'encoder_rate': 20.0})]),
    ('follower_drivers', 'odometry',
     [('follower_drivers', 'odometry.yaml', 'odometry', {'velocity_rolling_window_size': 3})]),
    ('follower_control', 'pi_controller',
     [('follower_control', 'pi_controller.yaml', 'pi_controller', {'control_rate': 20.0})]),
    ('follower_planner', 'recorder',
     [('follower_planner', 'recorder.yaml', 'recorder', {'source': 'namespaced'})]),
    # sim_world's process hosts the mock drivers too: each reads its own package file.
    ('follower_drivers', 'sim_world',
     [('follower_drivers', 'sim_world.yaml', 'sim_world',
       {'real_time_factor': 0.5, 'ground_truth_rate': 20.0}),
      ('follower_drivers', 'camera.yaml', 'camera', {'frame_rate': 5.0}),
      ('follower_drivers', 'ultrasonic.yaml', 'ultrasonic', {'rate': 4.0})]),
]


def _changed_copy(folder: Path, package: str, file_name: str, node: str,
                  changes: dict[str, Any]) -> Path:
    """The shipped file with ``changes`` in the node's section, under the file's own key."""
    document = yaml.safe_load(package_config(package, file_name).read_text(encoding='utf-8'))
    section = document[section_key(document, node)][PARAMETERS]
    unchanged = {name: value for name, value in changes.items() if section[name] == value}
    assert not unchanged, f'{file_name}: the test must change the values {unchanged}'
    section.update(changes)
    path = folder / f'changed_{file_name}'
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding='utf-8')
    return path


@pytest.mark.parametrize('package, executable, files', CASES, ids=[c[1] for c in CASES])
def test_a_shipped_file_applies_under_a_namespace(ros: RosHarness, package: str,
                                                  executable: str, files: list) -> None:
    if executable == 'recorder':    # its CSV in the test's folder, not the working directory
        files = [(*entry[:3], {**entry[3], 'output_path': str(ros.tmp_path / 'rows.csv')})
                 for entry in files]
    paths = [_changed_copy(ros.tmp_path, *entry) for entry in files]
    process = ros.start(package, executable, with_robot_yaml=True, param_files=tuple(paths),
                        ros_args=('-r', f'__ns:={NAMESPACE}'))
    for _, _, node, changes in files:
        values = ros.get_parameters(f'{NAMESPACE}/{node}', list(changes))
        assert values == changes, (node, values, process.output()[-2000:])
    assert process.returncode is None, process.output()


def _override(folder: Path, node: str, values: dict[str, Any]) -> Path:
    """An override file keyed for the node under the namespace, as the launchers write it."""
    path = folder / f'{node}_overrides.yaml'
    path.write_text(yaml.safe_dump({f'{NAMESPACE}/{node}': {PARAMETERS: values}}),
                    encoding='utf-8')
    return path


def test_the_board_file_applies_under_a_namespace(ros: RosHarness) -> None:
    """The BeagleBone's pins, rates and planning period reach namespaced nodes, as shipped."""
    board = yaml.safe_load(BOARD.read_text(encoding='utf-8'))
    sonar = node_parameters(board, 'ultrasonic', every_node=False)
    planner = node_parameters(board, 'planner', every_node=False)
    sonar_defaults = defaults(ULTRASONIC_TABLE + ULTRASONIC_HARDWARE_TABLE)
    names = ['rate', 'left_trigger_pin', 'right_echo_pin']
    assert all(sonar[name] != sonar_defaults[name] for name in names)   # else it proves nothing
    assert planner['time_step'] != defaults(PLANNER_TABLE)['time_step']
    ros_args = ('-r', f'__ns:={NAMESPACE}')
    ros.start('follower_planner', 'planner', with_robot_yaml=True, ros_args=ros_args,
              param_files=(package_config('follower_planner', 'planner.yaml'), BOARD))
    # backend fake instead of the board's gpio, given last (what --fake-devices does).
    ros.start('follower_drivers', 'ultrasonic', with_robot_yaml=True, ros_args=ros_args,
              param_files=(package_config('follower_drivers', 'ultrasonic.yaml'), BOARD,
                           _override(ros.tmp_path, 'ultrasonic', {'backend': 'fake'})))
    assert ros.get_parameters(f'{NAMESPACE}/planner', ['time_step']) == \
        {'time_step': planner['time_step']}
    assert ros.get_parameters(f'{NAMESPACE}/ultrasonic', names + ['backend']) == \
        {**{name: sonar[name] for name in names}, 'backend': 'fake'}


# One document with every key form; each parameter says which section it came from.
KEY_FORMS = {
    '/**': {'every': 'all', 'which': 'all'},
    'planner': {'plain': 'plain', 'which': 'plain'},
    '/**/planner': {'any_ns': 'any_ns', 'which': 'any_ns'},
    '/robot1/planner': {'exact': 'exact', 'which': 'exact'},
    '/*/planner': {'one_level': 'one_level'},
    'robot2': {'planner': {PARAMETERS: {'nested': 'nested', 'which': 'nested'}}},
    '/**/detector': {'other_node': 'other'},
}
NAMES = ['every', 'plain', 'any_ns', 'exact', 'one_level', 'nested', 'other_node', 'which']


def _rclpy_values(files: list[Path], namespace: str, domain: int) -> dict[str, Any]:
    """What rclpy gives a node 'planner' in the namespace from these files."""
    args = ['--ros-args'] + [item for path in files for item in ('--params-file', str(path))]
    context = Context()
    rclpy.init(args=args, context=context, domain_id=domain)
    try:
        node = rclpy.create_node('planner', namespace=namespace, context=context,
                                 automatically_declare_parameters_from_overrides=True)
        values = {name: node.get_parameter(name).value for name in NAMES
                  if node.has_parameter(name)}
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return values


@pytest.mark.parametrize('namespace', ['/', '/robot1', '/robot2', '/a/b'])
def test_params_file_reads_the_key_forms_as_rclpy_does(ros_domain: int, tmp_path: Path,
                                                       namespace: str) -> None:
    document = {key: ({PARAMETERS: value} if key != 'robot2' else value)
                for key, value in KEY_FORMS.items()}
    path = tmp_path / 'forms.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding='utf-8')
    # Across files the order of first appearance decides, not the file order: a later file's
    # '/**/planner' section merges into the place of this file's (a dict update does the same),
    # so under /robot1 the exact section still wins over it.
    later = tmp_path / 'later.yaml'
    later.write_text(yaml.safe_dump({'/**/planner': {PARAMETERS: {'which': 'later'}}}),
                     encoding='utf-8')
    combined = {**document, '/**/planner': {PARAMETERS: {**KEY_FORMS['/**/planner'],
                                                         'which': 'later'}}}
    expected = node_parameters(combined, 'planner', namespace)
    assert _rclpy_values([path, later], namespace, ros_domain) == \
        {name: expected[name] for name in NAMES if name in expected}
    assert 'other_node' not in expected and 'every' in expected
