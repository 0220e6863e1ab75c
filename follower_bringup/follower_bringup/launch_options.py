"""The options every launcher takes (`sim`, `robot`, `launch_nodes`), parsed in one place.

    --namespace NS    every node under /NS (a ``__ns`` remap; the nodes use relative names)
    --bag DIR         record the graph's topics into a rosbag2 directory (MCAP) while it runs
    --foxglove        serve the graph's topics to Foxglove on a local WebSocket

Unknown options are a usage error (exit status 2), as argparse does: a misspelt option must not
be dropped silently.
"""
from __future__ import annotations

import argparse
import re
from pathlib import Path

from follower_bringup.process_launcher import NodeSpec

_NAMESPACE = re.compile(r'[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*')
DEFAULT_FOXGLOVE_PORT = 8765


def add_launch_options(parser: argparse.ArgumentParser) -> None:
    """Add the shared launcher options to a launcher's parser."""
    group = parser.add_argument_group('graph-wide options')
    group.add_argument('--namespace', default='', metavar='NS',
                       help='start every node under this namespace, e.g. robot1 -> /robot1/...')
    group.add_argument('--bag', default='', metavar='DIR',
                       help='record the graph\'s topics into this rosbag2 directory (MCAP '
                            'storage, metadata.yaml); it must not exist yet')
    group.add_argument('--foxglove', action='store_true',
                       help='serve the graph\'s topics to Foxglove on a local WebSocket')
    group.add_argument('--foxglove-port', type=int, default=DEFAULT_FOXGLOVE_PORT,
                       metavar='PORT',
                       help=f'port of --foxglove (default {DEFAULT_FOXGLOVE_PORT})')


def parse_launch_args(parser: argparse.ArgumentParser,
                      argv: list[str] | None) -> argparse.Namespace:
    """Parse a launcher's command line (the shared options added first); exit 2 on errors."""
    args = parser.parse_args(argv)
    namespace = args.namespace.strip('/')
    if namespace and not _NAMESPACE.fullmatch(namespace):
        parser.error(f'--namespace {args.namespace!r}: expected names of letters, digits and '
                     'underscores separated by /, e.g. robot1')
    args.namespace = namespace
    if args.bag and Path(args.bag).exists():
        parser.error(f'--bag {args.bag}: already exists (a bag is never overwritten)')
    if not 0 < args.foxglove_port < 65536:
        parser.error(f'--foxglove-port {args.foxglove_port}: not a port number')
    return args


def apply_launch_options(specs: list[NodeSpec], args: argparse.Namespace, *,
                         topics: list[str], sim_time: bool) -> list[NodeSpec]:
    """The graph with the shared options applied: namespace, recorder, Foxglove bridge.

    ``topics`` (relative names) are what --bag records and --foxglove serves.
    """
    specs = list(specs)
    if args.bag:
        specs.append(NodeSpec(package='follower_bringup', executable='record',
                              args=['--output', str(Path(args.bag).resolve()), *topics],
                              params={'use_sim_time': True} if sim_time else {}))
    if args.foxglove:
        specs.append(NodeSpec(package='follower_bringup', executable='foxglove_bridge',
                              args=['--port', str(args.foxglove_port), *topics],
                              params={'use_sim_time': True} if sim_time else {}))
    for spec in specs:
        spec.namespace = args.namespace
    return specs
