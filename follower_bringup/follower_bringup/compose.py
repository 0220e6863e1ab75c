"""`compose`: run any set of the follower's nodes as separate nodes in ONE process.

    ros2 run follower_bringup compose ultrasonic motor_driver odometry pi_controller
    ros2 run follower_bringup compose planner ball_detector -p planner.time_step=1.0
    ros2 run follower_bringup compose camera ultrasonic motor_driver --board rpi4

The single-process mode for small boards (rclpy's manual composition): each node is its own
rclpy Node with its own name, topics and parameters, all spun by one SingleThreadedExecutor
(follower_ros.runner.run_nodes), so a BeagleBone's 512 MB carry one Python interpreter and one
DDS participant instead of seven. Parameters: robot.yaml, each node's package file, the board
file and the overrides are given to the process as --params-file; rcl applies a node-keyed
entry to the node of that name only, exactly as in separate processes. SIGINT/SIGTERM: every
node is destroyed in reverse start order (motor_driver last started, first stopped: outputs
zero) and the status is 0; a node that cannot start: one line, status 1.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import yaml

from follower_bringup.graphs import node_spec
from follower_bringup.process_launcher import LaunchError, NodeSpec

# executable -> (module, class) of the node it runs; imported only when the node is started.
NODE_CLASSES = {
    'camera': ('follower_drivers.camera_node', 'CameraNode'),
    'ultrasonic': ('follower_drivers.ultrasonic_node', 'UltrasonicNode'),
    'motor_driver': ('follower_drivers.motor_driver_node', 'MotorDriverNode'),
    'odometry': ('follower_drivers.odometry_node', 'OdometryNode'),
    'ball_detector': ('follower_perception.ball_detector_node', 'BallDetectorNode'),
    'planner': ('follower_planner.planner_node', 'PlannerNode'),
    'pi_controller': ('follower_control.pi_controller_node', 'PiControllerNode'),
}


def node_factory(executable: str) -> Callable[[], object]:
    """A no-argument factory of the node class behind an executable (named like the node)."""
    if executable not in NODE_CLASSES:
        raise LaunchError(f'{executable!r} cannot run in the single process; composable: '
                          f'{sorted(NODE_CLASSES)}')
    module, cls = NODE_CLASSES[executable]

    def factory() -> object:
        return getattr(importlib.import_module(module), cls)()
    factory.__name__ = executable
    return factory


def ros_arguments(specs: Sequence[NodeSpec], late_files: Sequence[Path], folder: Path) -> list:
    """--ros-args of the one process: every spec's files once, then ``late_files`` (the board),
    then one node-keyed file with every spec's overrides (the multi-process order)."""
    files: list[Path] = []
    late = [Path(p) for p in late_files]
    for spec in specs:
        for path in spec.param_files:
            if Path(path) not in files and Path(path) not in late:
                files.append(Path(path))
    files += late
    overrides = {spec.name: {'ros__parameters': dict(spec.params)} for spec in specs
                 if spec.params}
    if overrides:
        path = folder / 'overrides.yaml'
        path.write_text(yaml.safe_dump(overrides), encoding='utf-8')
        files.append(path)
    args = ['--ros-args']
    for path in files:
        args += ['--params-file', str(path)]
    return args


def run_specs(specs: Sequence[NodeSpec], late_files: Sequence[Path] = ()) -> int:
    """Run the nodes of ``specs`` in this process on one executor; the exit status."""
    from follower_ros.runner import run_nodes
    for spec in specs:
        if spec.name != spec.executable:
            raise LaunchError(f'{spec.name}: renamed nodes cannot share the process')
    factories = [node_factory(spec.executable) for spec in specs]
    with tempfile.TemporaryDirectory(prefix='follower_compose_') as folder:
        args = ['compose'] + ros_arguments(specs, late_files, Path(folder))
        return run_nodes(factories, args=args, name='compose')


def board_file(board: str) -> Path:
    """A board's YAML: a shipped name (rpi4, rpi5, beaglebone_black) or a path."""
    from follower_bringup.process_launcher import package_share
    path = Path(board)
    if path.suffix in ('.yaml', '.yml') or '/' in board:
        if not path.is_file():
            raise LaunchError(f'board file {path} not found')
        return path.resolve()
    shipped = package_share('follower_bringup') / 'config' / 'boards' / f'{board}.yaml'
    if not shipped.is_file():
        names = sorted(p.stem for p in shipped.parent.glob('*.yaml'))
        raise LaunchError(f'unknown board {board!r}; shipped: {names} (or give a path)')
    return shipped


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='compose', description=__doc__.split('\n\n')[0])
    parser.add_argument('nodes', nargs='+', choices=sorted(NODE_CLASSES), metavar='NODE',
                        help=f'any of: {", ".join(sorted(NODE_CLASSES))}')
    parser.add_argument('--board', default='', help='board file: rpi4, rpi5, '
                        'beaglebone_black or a path')
    parser.add_argument('--fake-devices', action='store_true',
                        help='ultrasonic and motor_driver on fake devices (backend fake)')
    parser.add_argument('--sim-time', action='store_true', help='use_sim_time for every node')
    parser.add_argument('-p', '--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                        help='parameter override for one node (YAML value)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    overrides: dict[str, dict] = {}
    for item in args.param:
        target, sep, value = item.partition('=')
        node, dot, name = target.partition('.')
        if not (sep and dot and node in args.nodes and name):
            parser.error(f'-p {item!r}: expected NODE.NAME=VALUE for one of the started nodes')
        overrides.setdefault(node, {})[name] = yaml.safe_load(value)
    try:
        late = [board_file(args.board)] if args.board else []
        specs = []
        for node in dict.fromkeys(args.nodes):
            params = dict(overrides.get(node, {}))
            if args.fake_devices and node in ('ultrasonic', 'motor_driver'):
                params['backend'] = 'fake'
            specs.append(node_spec(node, sim_time=args.sim_time, params=params))
        return run_specs(specs, late)
    except (LaunchError, KeyError) as error:
        print(f'compose: {error}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
