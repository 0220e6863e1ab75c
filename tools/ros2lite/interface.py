"""``ros2 interface list|show``: the installed interface files, through the ament index.

Parsed with rosidl_adapter (installed with the ROS wheels), as ros2interface 0.32 does: `show`
prints the file with every nested type expanded below its field, indented by tabs; comments
and blank lines of nested types are left out unless --all-comments.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterator

from ament_index_python.packages import (PackageNotFoundError, get_package_share_directory,
                                         get_resource, get_resources)

from ros2lite.common import CliError

KINDS = (('msg', 'Messages'), ('srv', 'Services'), ('action', 'Actions'))


def get_interfaces() -> dict[str, list[str]]:
    """{package: ['msg/Point', 'srv/...', ...]} of every package with interfaces."""
    interfaces = {}
    for package in get_resources('rosidl_interfaces'):
        content, _ = get_resource('rosidl_interfaces', package)
        interfaces[package] = sorted({line.rsplit('.', 1)[0] for line in content.splitlines()
                                      if line.endswith(('.idl', '.msg', '.srv', '.action'))})
    return interfaces


def interface_path(identifier: str) -> str:
    """The .msg/.srv/.action file of 'pkg/kind/Name' (ValueError, LookupError as rosidl)."""
    parts = identifier.split('/')
    if len(parts) != 3:
        raise ValueError(f"Invalid name '{identifier}'. Expected three parts separated by '/'")
    package, kind, name = parts
    try:
        share = get_package_share_directory(package)
    except PackageNotFoundError:
        raise LookupError(f"Unknown package '{package}'") from None
    path = os.path.join(share, kind, f'{name}.{kind}')
    if not os.path.exists(path):
        raise LookupError(f"Could not find the interface '{path}'")
    return path


class _Line:
    """One line of an interface file, parsed to know whether it is a comment or a field."""

    def __init__(self, package: str, name: str, text: str) -> None:
        from rosidl_adapter.parser import (ACTION_REQUEST_RESPONSE_SEPARATOR,
                                           SERVICE_REQUEST_RESPONSE_SEPARATOR,
                                           parse_message_string)
        self.text = text
        self.spec = None
        if text not in (SERVICE_REQUEST_RESPONSE_SEPARATOR, ACTION_REQUEST_RESPONSE_SEPARATOR):
            self.spec = parse_message_string(pkg_name=package, msg_name=name,
                                             message_string=text)

    @property
    def field(self):   # noqa: ANN201 (rosidl_adapter.parser.Field or None)
        return self.spec.fields[0] if self.spec is not None and self.spec.fields else None

    def is_comment(self) -> bool:
        return bool(self.spec is not None and self.spec.annotations['comment'])

    def trailing_comment(self) -> str | None:
        if self.field is not None and self.field.annotations['comment']:
            return self.field.annotations['comment'][0]
        return None

    def nested_type(self) -> str | None:
        if self.field is None or '/' not in str(self.field.type):
            return None
        type_name = str(self.field.type)
        if self.field.type.is_array:
            type_name = type_name[:type_name.find('[')]
        return type_name.replace('/', '/msg/')


def _lines(identifier: str) -> Iterator[_Line]:
    path = interface_path(identifier)
    package, _, name = identifier.split('/')
    with open(path, encoding='utf-8') as handle:
        for text in handle:
            yield _Line(package, name, text.rstrip())


def show(identifier: str, comments: bool, nested_comments: bool, indent: int = 0) -> None:
    """Print an interface with its nested types (ros2interface's show)."""
    for line in _lines(identifier):
        text = line.text
        if not comments:
            trailing = line.trailing_comment()
            if not text or line.is_comment():
                text = None
            elif trailing is not None:
                text = text[:text.find(trailing) - 1].strip()
        if text is not None:
            print(f"{indent * chr(9)}{text}" if text else '')
        nested = line.nested_type()
        if nested:
            show(nested, nested_comments, nested_comments, indent + 1)


def cmd_show(args: argparse.Namespace) -> int:
    type_name = args.type
    if type_name == '-':
        if sys.stdin.isatty():
            args._parser.error('expected stdin pipe')
        type_name = sys.stdin.readline().strip()
    if not type_name:
        args._parser.error('the passed value is empty')
    try:
        show(type_name, not args.no_comments, args.all_comments)
    except (ValueError, LookupError) as error:
        raise CliError(str(error)) from None
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    interfaces = get_interfaces()
    only = [kind for kind, flag in (('msg', args.only_msgs), ('srv', args.only_srvs),
                                    ('action', args.only_actions)) if flag]
    for kind, title in KINDS:
        if only and kind not in only:
            continue
        print(f'{title}:')
        for package in sorted(interfaces):
            for name in interfaces[package]:
                if name.startswith(kind + '/'):
                    print(f'    {package}/{name}')
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    interface = commands.add_parser('interface', help='Show information about ROS interfaces')
    verbs = interface.add_subparsers(dest='verb', metavar='<verb>', required=True)

    listing = verbs.add_parser('list', help='List all interface types available')
    group = listing.add_mutually_exclusive_group()
    group.add_argument('-m', '--only-msgs', action='store_true',
                       help='Print out only the message types')
    group.add_argument('-s', '--only-srvs', action='store_true',
                       help='Print out only the service types')
    group.add_argument('-a', '--only-actions', action='store_true',
                       help='Print out only the action types')
    listing.set_defaults(func=cmd_list)

    show_ = verbs.add_parser('show', help='Output the interface definition')
    comments = show_.add_mutually_exclusive_group()
    comments.add_argument('--all-comments', action='store_true',
                          help='Show all comments, including for nested interface definitions')
    comments.add_argument('--no-comments', action='store_true',
                          help='Show no comments or whitespace')
    show_.add_argument('type', help="Show an interface definition (e.g. "
                                    "'geometry_msgs/msg/PointStamped'). Passing '-' reads the "
                                    "argument from stdin (e.g. 'ros2 topic type /ball/detection "
                                    "| ros2 interface show -').")
    show_.set_defaults(func=cmd_show)
