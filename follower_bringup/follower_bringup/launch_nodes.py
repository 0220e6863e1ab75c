"""`launch_nodes`: start any subset of the follower's nodes together.

    ros2 run follower_bringup launch_nodes ball_detector planner pi_controller --sim-time
    ros2 run follower_bringup launch_nodes camera ball_detector -p camera.device=/dev/video0
    ros2 run follower_bringup launch_nodes planner pi_controller --namespace robot1 --bag run1

Each node gets robot.yaml and its package's parameter file; `-p node.param=value` overrides.
"""
from __future__ import annotations

import argparse
import sys

import yaml

from follower_bringup.graphs import ALL_NODES, GRAPH_TOPICS, SIM_TOPICS, node_spec
from follower_bringup.launch_options import (add_launch_options, apply_launch_options,
                                             parse_launch_args)
from follower_bringup.process_launcher import LaunchError, Launcher


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='launch_nodes', description=__doc__.split('\n\n')[0])
    parser.add_argument('nodes', nargs='+', choices=sorted(ALL_NODES), metavar='NODE',
                        help=f'any of: {", ".join(sorted(ALL_NODES))}')
    parser.add_argument('--sim-time', action='store_true', help='use_sim_time for every node')
    parser.add_argument('-p', '--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                        help='parameter override for one node')
    add_launch_options(parser)
    args = parse_launch_args(parser, sys.argv[1:] if argv is None else argv)
    overrides: dict[str, dict[str, str]] = {}
    for item in args.param:
        target, sep, value = item.partition('=')
        node, dot, name = target.partition('.')
        if not (sep and dot and node in args.nodes and name):
            parser.error(f'-p {item!r}: expected NODE.NAME=VALUE for one of the started nodes')
        try:   # typed like the value of a `--ros-args -p name:=value` (YAML): 30 int, 30.0
            typed = yaml.safe_load(value) if value.strip() else value
        except yaml.YAMLError:
            typed = value
        overrides.setdefault(node, {})[name] = value if isinstance(typed, (dict, type(None))) \
            else typed
    try:
        specs = [node_spec(node, sim_time=args.sim_time, params=overrides.get(node))
                 for node in dict.fromkeys(args.nodes)]
        topics = SIM_TOPICS if 'sim_world' in args.nodes else GRAPH_TOPICS
        specs = apply_launch_options(specs, args, topics=topics, sim_time=args.sim_time)
    except (LaunchError, KeyError) as error:
        print(f'launch_nodes: {error}', file=sys.stderr)
        return 1
    return Launcher(specs).run()


if __name__ == '__main__':
    sys.exit(main())
