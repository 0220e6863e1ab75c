"""``ros2 node list`` and ``ros2 node info``."""
from __future__ import annotations

import argparse

from ros2lite.common import (CliError, CliNode, add_strategy_arguments, full_node_name,
                             split_node_name)

ACTION_INFIX = '/_action/'


def cmd_list(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        cli.settle(args.spin_time)
        names = sorted(n for n in cli.node_names() if n != cli.own_name()
                       and (args.all or not split_node_name(n)[1].startswith('_')))
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def _is_hidden(name: str) -> bool:
    return any(token.startswith('_') for token in name.split('/'))


def _section(title: str, entries: list[tuple[str, list[str]]], include_hidden: bool) -> None:
    """One section of 'node info'; an empty one is a blank line, as ros2node prints it."""
    print(f'  {title}:')
    lines = [f"    {name}: {', '.join(types)}" for name, types in sorted(entries)
             if include_hidden or not _is_hidden(name)]
    print('\n'.join(lines))


def _split_actions(services: list[tuple[str, list[str]]]) -> tuple[list, list]:
    """Plain services and actions (an action shows up as '<action>/_action/*' services)."""
    plain = [s for s in services if ACTION_INFIX not in s[0]]
    actions = sorted({(name.split(ACTION_INFIX)[0],
                       tuple(t.replace('_SendGoal', '').replace('/srv/', '/action/')
                             for t in types))
                      for name, types in services if name.endswith(ACTION_INFIX + 'send_goal')})
    return plain, [(name, list(types)) for name, types in actions]


def cmd_info(args: argparse.Namespace) -> int:
    full = full_node_name(args.node_name)
    namespace, name = split_node_name(full)
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        if not cli.wait_for_node(full, args.spin_time):
            raise CliError(f"Unable to find node '{full}'")
        # The node's endpoints may arrive a little after its name: let the graph settle.
        cli.settle(min(args.spin_time, 2.0))
        graph = cli.node
        publishers = graph.get_publisher_names_and_types_by_node(name, namespace)
        subscribers = graph.get_subscriber_names_and_types_by_node(name, namespace)
        servers, action_servers = _split_actions(
            graph.get_service_names_and_types_by_node(name, namespace))
        clients, action_clients = _split_actions(
            graph.get_client_names_and_types_by_node(name, namespace))
    print(full)
    for title, entries in (('Subscribers', subscribers), ('Publishers', publishers),
                           ('Service Servers', servers), ('Service Clients', clients),
                           ('Action Servers', action_servers),
                           ('Action Clients', action_clients)):
        _section(title, entries, args.include_hidden)
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    node = commands.add_parser('node', help='Various node related sub-commands')
    verbs = node.add_subparsers(dest='verb', metavar='<verb>', required=True)
    listing = verbs.add_parser('list', help='Output a list of available nodes')
    listing.add_argument('-a', '--all', action='store_true',
                         help='Display all nodes even hidden ones')
    listing.add_argument('-c', '--count-nodes', action='store_true',
                         help='Only display the number of nodes discovered')
    add_strategy_arguments(listing)
    listing.set_defaults(func=cmd_list)
    info = verbs.add_parser('info', help='Output information about a node')
    info.add_argument('node_name', help='Node name to request information')
    info.add_argument('--include-hidden', action='store_true',
                      help='Display hidden topics, services, and actions as well')
    add_strategy_arguments(info)
    info.set_defaults(func=cmd_info)
