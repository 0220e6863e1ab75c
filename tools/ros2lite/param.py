"""``ros2 param list|get|set|describe|dump`` through the nodes' parameter services."""
from __future__ import annotations

import argparse
import sys
from typing import Any

import yaml
from rcl_interfaces.msg import Parameter, ParameterDescriptor, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

from ros2lite.common import (CliError, CliNode, add_strategy_arguments, full_node_name,
                             split_node_name)
from ros2lite.msgconv import to_yaml

TYPE_NAMES = {
    ParameterType.PARAMETER_NOT_SET: 'not set',
    ParameterType.PARAMETER_BOOL: 'boolean',
    ParameterType.PARAMETER_INTEGER: 'integer',
    ParameterType.PARAMETER_DOUBLE: 'double',
    ParameterType.PARAMETER_STRING: 'string',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte array',
    ParameterType.PARAMETER_BOOL_ARRAY: 'boolean array',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer array',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double array',
    ParameterType.PARAMETER_STRING_ARRAY: 'string array',
}
# (label printed by 'param get', ParameterValue field) per type, as the real ros2param.
_GET_LABELS = {
    ParameterType.PARAMETER_BOOL: ('Boolean value is:', 'bool_value'),
    ParameterType.PARAMETER_INTEGER: ('Integer value is:', 'integer_value'),
    ParameterType.PARAMETER_DOUBLE: ('Double value is:', 'double_value'),
    ParameterType.PARAMETER_STRING: ('String value is:', 'string_value'),
    ParameterType.PARAMETER_BYTE_ARRAY: ('Byte values are:', 'byte_array_value'),
    ParameterType.PARAMETER_BOOL_ARRAY: ('Boolean values are:', 'bool_array_value'),
    ParameterType.PARAMETER_INTEGER_ARRAY: ('Integer values are:', 'integer_array_value'),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ('Double values are:', 'double_array_value'),
    ParameterType.PARAMETER_STRING_ARRAY: ('String values are:', 'string_array_value'),
}


def parameter_value_from_string(text: str) -> ParameterValue:
    """A ParameterValue from a command-line string, parsed as YAML like the real CLI.

    bool/int/float map to their types; a list of one element type maps to that array type;
    anything else (including mixed lists and YAML errors) is the string itself.
    """
    value = ParameterValue()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = text
    if isinstance(data, bool):
        value.type, value.bool_value = ParameterType.PARAMETER_BOOL, data
    elif isinstance(data, int):
        value.type, value.integer_value = ParameterType.PARAMETER_INTEGER, data
    elif isinstance(data, float):
        value.type, value.double_value = ParameterType.PARAMETER_DOUBLE, data
    elif isinstance(data, list) and data and all(isinstance(v, bool) for v in data):
        value.type, value.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, data
    elif isinstance(data, list) and data and all(
            isinstance(v, int) and not isinstance(v, bool) for v in data):
        value.type, value.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, data
    elif isinstance(data, list) and data and all(isinstance(v, float) for v in data):
        value.type, value.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, data
    elif isinstance(data, list) and data and all(isinstance(v, str) for v in data):
        value.type, value.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, data
    else:
        value.type, value.string_value = ParameterType.PARAMETER_STRING, text
    return value


def parameter_value_to_python(value: ParameterValue) -> Any:
    """The plain Python value of a ParameterValue (None when not set)."""
    if value.type not in _GET_LABELS:
        return None
    result = getattr(value, _GET_LABELS[value.type][1])
    if value.type == ParameterType.PARAMETER_BYTE_ARRAY:
        return [b[0] if isinstance(b, bytes) else int(b) for b in result]
    if hasattr(result, 'tolist'):
        return result.tolist()
    return list(result) if isinstance(result, (list, tuple)) else result


def _wait_node(cli: CliNode, node_name: str, timeout: float) -> str:
    full = full_node_name(node_name)
    if not cli.wait_for_node(full, timeout):
        raise CliError('Node not found')
    return full


def _list_names(cli: CliNode, node: str, timeout: float) -> list[str]:
    request = ListParameters.Request(depth=ListParameters.Request.DEPTH_RECURSIVE)
    response = cli.call(ListParameters, f'{node}/list_parameters', request, timeout)
    return sorted(response.result.names)


def _get_values(cli: CliNode, node: str, names: list[str], timeout: float) -> list:
    response = cli.call(GetParameters, f'{node}/get_parameters',
                        GetParameters.Request(names=names), timeout)
    return list(response.values)


def _describe(cli: CliNode, node: str, names: list[str], timeout: float) -> list:
    response = cli.call(DescribeParameters, f'{node}/describe_parameters',
                        DescribeParameters.Request(names=names), timeout)
    return list(response.descriptors)


def cmd_list(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        if args.node_name:
            nodes = [_wait_node(cli, args.node_name, args.spin_time)]
        else:
            cli.settle(args.spin_time)
            nodes = sorted(n for n in cli.node_names() if n != cli.own_name()
                           and not split_node_name(n)[1].startswith('_'))
        for node in nodes:
            try:
                names = _list_names(cli, node, args.spin_time)
            except CliError as error:
                if args.node_name:
                    raise
                print(f'{node}: {error}')
                continue
            if args.filter:
                names = [n for n in names if args.filter in n]
            types = {}
            if args.param_type and names:
                types = {d.name: TYPE_NAMES.get(d.type, 'unknown')
                         for d in _describe(cli, node, names, args.spin_time)}
            if not args.node_name:
                print(f'{node}:')
            for name in names:
                print(f'  {name} (type: {types[name]})' if name in types else f'  {name}')
    return 0


def cmd_get(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        node = _wait_node(cli, args.node_name, args.spin_time)
        values = _get_values(cli, node, [args.parameter_name], args.spin_time)
    if not values:  # rclpy answers an undeclared name with no value
        raise CliError('Parameter not set')
    if values[0].type == ParameterType.PARAMETER_NOT_SET:
        print('Parameter not set.')
        return 0
    if values[0].type not in _GET_LABELS:
        raise CliError(f"Unknown parameter type '{values[0].type}'")
    label = _GET_LABELS[values[0].type][0]
    value = parameter_value_to_python(values[0])
    print(value if args.hide_type else f'{label} {value}')
    return 0


def cmd_set(args: argparse.Namespace) -> int:
    """As ros2param 0.32: a value the node rejects is reported on stderr with status 0."""
    parameter = Parameter(name=args.parameter_name,
                          value=parameter_value_from_string(args.value))
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        node = _wait_node(cli, args.node_name, args.spin_time)
        response = cli.call(SetParameters, f'{node}/set_parameters',
                            SetParameters.Request(parameters=[parameter]), args.spin_time)
    result = response.results[0]
    message = 'Set parameter successful' if result.successful else 'Setting parameter failed'
    if result.reason:
        message += f': {result.reason}'
    print(message, file=sys.stdout if result.successful else sys.stderr)
    return 0


def describe_text(descriptor: ParameterDescriptor) -> str:
    """The real 'ros2 param describe' block for one parameter descriptor."""
    lines = [f'Parameter name: {descriptor.name}',
             f"  Type: {TYPE_NAMES.get(descriptor.type, 'unknown')}"]
    if descriptor.description:
        lines.append(f'  Description: {descriptor.description}')
    if (descriptor.read_only or descriptor.additional_constraints
            or descriptor.floating_point_range or descriptor.integer_range):
        lines.append('  Constraints:')
        if descriptor.read_only:
            lines.append('    Read only: true')
        ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
        if ranges:  # the real CLI shows the first range only
            lines.append(f'    Min value: {ranges[0].from_value}')
            lines.append(f'    Max value: {ranges[0].to_value}')
            if ranges[0].step:
                lines.append(f'    Step: {ranges[0].step}')
        if descriptor.additional_constraints:
            lines.append(f'    Additional constraints: {descriptor.additional_constraints}')
    return '\n'.join(lines)


def cmd_describe(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        node = _wait_node(cli, args.node_name, args.spin_time)
        # An undeclared name gets no descriptor from rclpy: nothing printed, status 0.
        descriptors = _describe(cli, node, args.parameter_names, args.spin_time)
    for descriptor in descriptors:
        print(describe_text(descriptor))
    return 0


def dump_dict(node: str, names: list[str], values: list) -> dict[str, Any]:
    """The params-file layout {node: {ros__parameters: {...}}}, dotted names nested."""
    parameters: dict[str, Any] = {}
    for name, value in zip(names, values):
        if value.type not in _GET_LABELS:
            continue
        *groups, leaf = name.split('.')
        level = parameters
        for group in groups:
            level = level.setdefault(group, {})
        level[leaf] = parameter_value_to_python(value)
    return {node: {'ros__parameters': parameters}}


def cmd_dump(args: argparse.Namespace) -> int:
    with CliNode(use_sim_time=args.use_sim_time) as cli:
        node = _wait_node(cli, args.node_name, args.spin_time)
        names = _list_names(cli, node, args.spin_time)
        values = _get_values(cli, node, names, args.spin_time) if names else []
    print(to_yaml(dump_dict(node, names, values)))
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    param = commands.add_parser('param', help='Various param related sub-commands')
    verbs = param.add_subparsers(dest='verb', metavar='<verb>', required=True)

    listing = verbs.add_parser('list', help='Output a list of available parameters')
    listing.add_argument('node_name', nargs='?', help='Name of the ROS node (all if omitted)')
    listing.add_argument('--param-type', action='store_true',
                         help='Print parameter types with parameter names')
    listing.add_argument('--filter', help='Only list parameters whose name contains this')
    add_strategy_arguments(listing)
    listing.set_defaults(func=cmd_list)

    get = verbs.add_parser('get', help='Get parameter')
    get.add_argument('node_name', help='Name of the ROS node')
    get.add_argument('parameter_name', help='Name of the parameter')
    get.add_argument('--hide-type', action='store_true', help='Hide the type information')
    add_strategy_arguments(get)
    get.add_argument('--include-hidden-nodes', action='store_true',
                     help='Consider hidden nodes as well')
    get.set_defaults(func=cmd_get)

    set_ = verbs.add_parser('set', help='Set parameter')
    set_.add_argument('node_name', help='Name of the ROS node')
    set_.add_argument('parameter_name', help='Name of the parameter')
    set_.add_argument('value', help='Value of the parameter (parsed as YAML)')
    add_strategy_arguments(set_)
    set_.add_argument('--include-hidden-nodes', action='store_true',
                      help='Consider hidden nodes as well')
    set_.set_defaults(func=cmd_set)

    describe = verbs.add_parser('describe', help='Show descriptive information about declared '
                                                 'parameters')
    describe.add_argument('node_name', help='Name of the ROS node')
    describe.add_argument('parameter_names', nargs='+', help='Names of the parameters')
    add_strategy_arguments(describe)
    describe.add_argument('--include-hidden-nodes', action='store_true',
                          help='Consider hidden nodes as well')
    describe.set_defaults(func=cmd_describe)

    dump = verbs.add_parser('dump', help='Dump the parameters of a node to the terminal '
                                         '(params-file YAML)')
    dump.add_argument('node_name', help='Name of the ROS node')
    add_strategy_arguments(dump)
    dump.set_defaults(func=cmd_dump)
