"""`launch_nodes`: start any subset of the follower's nodes together.

    ros2 run follower_bringup launch_nodes ball_detector planner pi_controller --sim-time
    ros2 run follower_bringup launch_nodes camera ball_detector -p camera.device=/dev/video0

Each node gets robot.yaml and its package's parameter file; `-p node.param=value` overrides.
"""
from __future__ import annotations

import argparse
import sys

from follower_bringup.graphs import ALL_NODES, node_spec
from follower_bringup.process_launcher import LaunchError, Launcher


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='launch_nodes', description=__doc__.split('\n\n')[0])
    parser.add_argument('nodes', nargs='+', choices=sorted(ALL_NODES), metavar='NODE',
                        help=f'any of: {", ".join(sorted(ALL_NODES))}')
    parser.add_argument('--sim-time', action='store_true', help='use_sim_time for every node')
    parser.add_argument('-p', '--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                        help='parameter override for one node')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    overrides: dict[str, dict[str, str]] = {}
    for item in args.param:
        target, sep, value = item.partition('=')
        node, dot, name = target.partition('.')
        if not (sep and dot and node in args.nodes and name):
            parser.error(f'-p {item!r}: expected NODE.NAME=VALUE for one of the started nodes')
        overrides.setdefault(node, {})[name] = value
    try:
        specs = [node_spec(node, sim_time=args.sim_time, params=overrides.get(node))
                 for node in dict.fromkeys(args.nodes)]
    except (LaunchError, KeyError) as error:
        print(f'launch_nodes: {error}', file=sys.stderr)
        return 1
    return Launcher(specs).run()


if __name__ == '__main__':
    sys.exit(main())
