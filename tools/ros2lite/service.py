"""``ros2 service list|type|call``, as ros2service 0.32 prints them."""
from __future__ import annotations

import argparse
import importlib
import time

from ros2lite.common import CliError, CliNode, add_strategy_arguments
from ros2lite.msgconv import parse_yaml_values, set_message_fields


def _is_hidden(name: str) -> bool:
    return any(token.startswith('_') for token in name.split('/'))


def _services(cli: CliNode, include_hidden: bool) -> list[tuple[str, list[str]]]:
    return sorted((name, list(types)) for name, types in cli.node.get_service_names_and_types()
                  if include_hidden or not _is_hidden(name))


def cmd_list(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        cli.settle(args.spin_time)
        services = _services(cli, args.include_hidden_services)
    if args.count_services:
        print(len(services))
        return 0
    for name, types in services:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def cmd_type(args: argparse.Namespace) -> int:
    """The service's type; an unknown service prints nothing and exits 1, as ros2service."""
    name = args.service_name if args.service_name.startswith('/') else '/' + args.service_name
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        types = cli.spin_until(lambda: dict(_services(cli, True)).get(name), args.spin_time)
    if not types:
        return 1
    print(types[0])
    return 0


def service_class(type_name: str) -> type:
    """The service class of 'pkg/srv/Name' or 'pkg/Name'."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'srv', parts[1]]
    try:
        module = importlib.import_module('.'.join(parts[:-1]))
        srv = getattr(module, parts[-1])
    except (AttributeError, ModuleNotFoundError, ValueError):
        raise CliError('The passed service type is invalid') from None
    if not (hasattr(srv, 'Request') and hasattr(srv, 'Response')):
        raise CliError('The passed type is not a service')
    return srv


def cmd_call(args: argparse.Namespace) -> int:
    srv = service_class(args.service_type)
    request = srv.Request()
    try:
        set_message_fields(request, parse_yaml_values(args.values))
    except ValueError as error:
        raise CliError(f'Failed to populate field: {error}') from None
    period = None if args.rate is None else 1.0 / args.rate
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        client = cli.node.create_client(srv, args.service_name)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
            cli.spin_until(client.service_is_ready, float('inf'))
        while True:
            print(f'requester: making request: {request!r}\n', flush=True)
            last_call = time.monotonic()
            future = client.call_async(request)
            cli.spin_until(future.done, float('inf'))
            if future.result() is None:
                raise CliError(f'Exception while calling service: {future.exception()!r}')
            print(f'response:\n{future.result()!r}\n', flush=True)
            if period is None:
                return 0
            cli.spin_for(max(0.0, last_call + period - time.monotonic()))


def add_commands(commands: argparse._SubParsersAction) -> None:
    service = commands.add_parser('service', help='Various service related sub-commands')
    verbs = service.add_subparsers(dest='verb', metavar='<verb>', required=True)

    listing = verbs.add_parser('list', help='Output a list of available services')
    add_strategy_arguments(listing)
    listing.add_argument('-t', '--show-types', action='store_true',
                         help='Additionally show the service type')
    listing.add_argument('-c', '--count-services', action='store_true',
                         help='Only display the number of services discovered')
    listing.add_argument('--include-hidden-services', action='store_true',
                         help='Consider hidden services as well')
    listing.set_defaults(func=cmd_list)

    type_ = verbs.add_parser('type', help="Output a service's type")
    add_strategy_arguments(type_)
    type_.add_argument('service_name',
                       help="Name of the ROS service to get type (e.g. "
                            "'/ball_detector/list_parameters')")
    type_.add_argument('--include-hidden-services', action='store_true',
                       help='Consider hidden services as well')
    type_.set_defaults(func=cmd_type)

    call = verbs.add_parser('call', help='Call a service')
    add_strategy_arguments(call)
    call.add_argument('service_name',
                      help="Name of the ROS service to call to (e.g. '/add_two_ints')")
    call.add_argument('service_type',
                      help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    call.add_argument('values', nargs='?', default='{}',
                      help='Values to fill the service request with in YAML format (e.g. '
                           "'{a: 1, b: 2}'), otherwise the service request will be published "
                           'with default values')
    call.add_argument('-r', '--rate', metavar='N', type=float,
                      help='Repeat the call at a specific rate in Hz')
    call.set_defaults(func=cmd_call)
