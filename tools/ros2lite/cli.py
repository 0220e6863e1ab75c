"""The ``ros2`` argument parser and the dispatch of its commands and verbs."""
from __future__ import annotations

import argparse
import signal
import sys

from ros2lite import __version__


def _mark_verb_parsers(parser: argparse.ArgumentParser) -> None:
    """Give every (sub)parser's namespace a reference to the parser that parsed it.

    argparse reports arguments no subparser knows through the top-level parser, with the
    top-level usage; ros2cli shows the verb's own usage, so main() reports them through the
    deepest parser that was used.
    """
    parser.set_defaults(_parser=parser)
    for action in parser._actions:  # noqa: SLF001 (argparse has no public walk)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _mark_verb_parsers(sub)


def build_parser() -> argparse.ArgumentParser:
    from ros2lite import interface, node_verbs, param, pkg, service, topic
    parser = argparse.ArgumentParser(
        prog='ros2', description='ros2 is an extensible command-line tool for ROS 2 '
        '(ros2lite: the subset of run, pkg, node, topic, service, param and interface this '
        'project uses).')
    parser.add_argument('--version', action='version', version=f'ros2lite {__version__}')
    commands = parser.add_subparsers(dest='command', metavar='<command>', required=True)
    interface.add_commands(commands)
    node_verbs.add_commands(commands)
    param.add_commands(commands)
    pkg.add_commands(commands)
    service.add_commands(commands)
    topic.add_commands(commands)
    _mark_verb_parsers(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ros2 command; return its exit status.

    As ros2cli 0.32: an error a verb reports is one line on stderr and status 1, a usage error
    status 2 with the verb's usage, Ctrl-C status 2 (signal.SIGINT) without a traceback.
    """
    from rclpy.executors import ExternalShutdownException

    from ros2lite.common import CliError
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        args._parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        return args.func(args)
    except CliError as error:
        print(error, file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return int(signal.SIGINT)
    except BrokenPipeError:  # e.g. 'ros2 topic echo /x | head'
        sys.stderr.close()
        return 0
