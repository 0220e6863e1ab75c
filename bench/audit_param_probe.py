"""Outside probe of a running graph's parameters, as ``ros2 param list/describe/set`` would.

For every parameter of every named node: its descriptor, then a set to a valid new value, to
a value above and below its range, to NaN (doubles), to the wrong type, and to a string
outside its allowed set; each accepted set is undone at once. It prints one line per
parameter and flags any out-of-range, wrong-type or not-allowed value that was accepted
(``!!``); it saves every answer to a JSON file. That a valid set *takes effect* is not judged
here (see the node tests and bench/audit_worlds/README.md). Usage, with a graph running on the
same ROS_DOMAIN_ID (e.g. ``ros2 run follower_bringup sim --scenario square --duration 400``)::

    python bench/audit_param_probe.py sim_world,camera,ultrasonic,motor_driver,ball_detector,\
planner,pi_controller,odometry bench/results/audit_params_sim.json
"""
from __future__ import annotations

import json
import math
import sys
from typing import Any

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import (DescribeParameters, GetParameters, ListParameters,
                                SetParameters)
from rclpy.parameter import Parameter as RclpyParameter
from rclpy.parameter import parameter_value_to_python

PT = ParameterType


def to_msg(kind: int, value: Any) -> ParameterValue:
    """A ParameterValue of the given type (rclpy's own conversion; the type may be wrong on
    purpose)."""
    return RclpyParameter('probe', RclpyParameter.Type(kind), value).get_parameter_value()


def from_msg(message: ParameterValue) -> Any:
    value = parameter_value_to_python(message)
    return list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else value


def attempts(descriptor: Any, kind: int, current: Any) -> list[tuple[str, int, Any]]:
    """(label, type, value) of the sets to try on one parameter."""
    if descriptor.read_only:
        return [('readonly', kind, current)]
    if kind == PT.PARAMETER_BOOL:
        return [('valid', kind, not current), ('wrongtype', PT.PARAMETER_STRING, 'yes')]
    if kind == PT.PARAMETER_STRING:
        out = []
        if descriptor.additional_constraints.startswith('one of: '):
            choices = descriptor.additional_constraints[len('one of: '):].split(', ')
            out += [('valid', kind, c) for c in choices if c != current][:1]
            out.append(('not_a_choice', kind, 'banana'))
        else:
            out.append(('valid_free', kind, current + '_x' if current else 'x'))
        return out + [('wrongtype', PT.PARAMETER_INTEGER, 3)]
    if kind == PT.PARAMETER_DOUBLE_ARRAY:
        return [('valid', kind, [x * 1.1 for x in current]), ('wrong_len', kind, [1.0]),
                ('wrongtype', PT.PARAMETER_STRING, 'abc')]
    ranges = descriptor.integer_range if kind == PT.PARAMETER_INTEGER \
        else descriptor.floating_point_range
    low, high = (ranges[0].from_value, ranges[0].to_value) if ranges else (None, None)
    if kind == PT.PARAMETER_INTEGER:
        step = ranges[0].step if ranges and ranges[0].step > 1 else 1
        new = current + step if high is None or current + step <= high else current - step
    else:
        new = current * 1.2 if current != 0 else 0.1
        new = current * 0.8 if high is not None and new > high else new
        new = low if low is not None and new < low else new
    out = [('valid', kind, new)]
    one = 1 if kind == PT.PARAMETER_INTEGER else None
    if high is not None and abs(high) < 2 ** 62:
        out.append(('above', kind, high + (one or abs(high) * 0.5 + 1)))
    if low is not None and abs(low) < 2 ** 62:
        out.append(('below', kind, low - (one or abs(low) * 0.5 + 1)))
    if kind == PT.PARAMETER_DOUBLE:
        out += [('nan', kind, math.nan), ('int_for_double', PT.PARAMETER_INTEGER, round(new))]
    else:
        out.append(('double_for_int', PT.PARAMETER_DOUBLE, float(new) + 0.5))
    return out + [('wrongtype', PT.PARAMETER_STRING, 'abc')]


def main(argv: list[str]) -> int:
    nodes, out_path = argv[0].split(','), argv[1]
    rclpy.init()
    probe = rclpy.create_node('audit_param_probe')

    def call(client: Any, request: Any) -> Any:
        if not client.wait_for_service(timeout_sec=20.0):
            raise RuntimeError(f'no service {client.srv_name}')
        future = client.call_async(request)
        rclpy.spin_until_future_complete(probe, future, timeout_sec=10.0)
        return future.result()

    report: dict[str, Any] = {}
    accepted_bad = 0
    for name in nodes:
        clients = {kind: probe.create_client(kind, f'/{name}/{service}') for kind, service in
                   ((ListParameters, 'list_parameters'), (GetParameters, 'get_parameters'),
                    (SetParameters, 'set_parameters'),
                    (DescribeParameters, 'describe_parameters'))}
        names = list(call(clients[ListParameters], ListParameters.Request()).result.names)
        descriptors = call(clients[DescribeParameters],
                           DescribeParameters.Request(names=names)).descriptors
        values = call(clients[GetParameters], GetParameters.Request(names=names)).values
        rows = {}
        for pname, descriptor, value in zip(names, descriptors, values):
            current, tries = from_msg(value), []
            for label, kind, new in attempts(descriptor, value.type, current):
                request = SetParameters.Request(
                    parameters=[Parameter(name=pname, value=to_msg(kind, new))])
                result = call(clients[SetParameters], request).results[0]
                after = from_msg(call(clients[GetParameters],
                                      GetParameters.Request(names=[pname])).values[0])
                shown = 'nan' if isinstance(new, float) and math.isnan(new) else new
                tries.append({'try': label, 'value': shown, 'ok': result.successful,
                              'reason': result.reason, 'after': after})
                if result.successful and label not in ('valid', 'valid_free'):
                    accepted_bad += 1
                    print(f'!! {name}.{pname}: {label} {new!r} accepted', flush=True)
                if result.successful:         # undo
                    undo = Parameter(name=pname, value=to_msg(value.type, current))
                    call(clients[SetParameters], SetParameters.Request(parameters=[undo]))
            rows[pname] = {'type': value.type, 'read_only': descriptor.read_only,
                           'value': current, 'tries': tries}
            answers = ' '.join(f"{t['try']}:{'OK' if t['ok'] else 'no'}" for t in tries)
            mode = 'ro' if descriptor.read_only else 'live'
            print(f'{name}.{pname} ({mode}) = {current!r}: {answers}', flush=True)
        report[name] = rows
    with open(out_path, 'w', encoding='utf-8') as handle:
        json.dump({'command_line': ['python', 'bench/audit_param_probe.py', *argv],
                   'accepted_bad_values': accepted_bad, 'nodes': report}, handle, indent=1,
                  default=str)
    print(f'{accepted_bad} bad values accepted; saved {out_path}')
    probe.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
