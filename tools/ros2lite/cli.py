"""The ``ros2`` argument parser and the dispatch of its commands and verbs."""
from __future__ import annotations

import argparse
import sys

from ros2lite import __version__


def build_parser() -> argparse.ArgumentParser:
    from ros2lite import node_verbs, param, pkg, topic
    parser = argparse.ArgumentParser(
        prog='ros2', description='ros2 is an extensible command-line tool for ROS 2 '
        '(ros2lite: the subset of run, pkg, node, topic and param this project uses).')
    parser.add_argument('--version', action='version', version=f'ros2lite {__version__}')
    commands = parser.add_subparsers(dest='command', metavar='<command>', required=True)
    pkg.add_commands(commands)
    node_verbs.add_commands(commands)
    topic.add_commands(commands)
    param.add_commands(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ros2 command; return the exit status (1 on errors, 130 on Ctrl-C)."""
    from rclpy.executors import ExternalShutdownException

    from ros2lite.common import CliError
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except CliError as error:
        print(error, file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    except BrokenPipeError:  # e.g. 'ros2 topic echo /x | head'
        sys.stderr.close()
        return 0
