"""Declare a node's parameters from its table (follower_core.parameters) and keep them live.

``declare_table`` gives every row a ``ParameterDescriptor`` (description with unit, range or
allowed values, read-only flag), checks the start-up values (a bad one raises ValueError: the
runner logs one line and exits 1), and installs a set-parameters callback that validates a
change by the table and by the node's own cross-parameter check, then hands the new values to
the node's ``apply`` callback before the change is accepted. So ``ros2 param set`` either
changes the behaviour at once or fails with a reason; read-only rows fail in rclpy itself.
"""
from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from follower_core.parameters import Param, Table

# apply(values, changed): make the node use ``values`` (every row, new ones included); raise
# ValueError with a reason to refuse the change (nothing is changed then).
ApplyCallback = Callable[[dict[str, Any], set[str]], None]
# check(values) -> reason the combination is invalid, or None.
CheckCallback = Callable[[Mapping[str, Any]], 'str | None']

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


def descriptor(param: Param) -> ParameterDescriptor:
    """The ROS descriptor of one table row (ranges let rclpy itself refuse most bad values)."""
    out = ParameterDescriptor(name=param.name, description=param.describe(),
                              read_only=param.read_only)
    if param.kind in _TYPES:
        out.type = _TYPES[param.kind]
    elif param.kind in (list, tuple):
        out.type = ParameterType.PARAMETER_DOUBLE_ARRAY
    if param.choices is not None:
        out.additional_constraints = 'one of: ' + ', '.join(param.choices)
    if param.kind in (int, float) and (param.low is not None or param.high is not None):
        if param.kind is int:
            low = -sys.maxsize if param.low is None else int(param.low)
            high = sys.maxsize if param.high is None else int(param.high)
            step = 2 if param.odd and low % 2 == 1 else 1
            out.integer_range = [IntegerRange(from_value=low, to_value=high, step=step)]
        else:
            low = -sys.float_info.max if param.low is None else float(param.low)
            high = sys.float_info.max if param.high is None else float(param.high)
            out.floating_point_range = [FloatingPointRange(from_value=low, to_value=high,
                                                           step=0.0)]
    return out


def _plain(param: Param, value: Any) -> Any:
    """A parameter value as the table's Python type (arrays -> list, ints for floats)."""
    if param.kind in (list, tuple):
        return [float(item) for item in value]
    if param.kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


class LiveParameters(Mapping[str, Any]):
    """The node's current parameter values, updated in place when a change is accepted.

    Read ``values['name']`` where the value is used (e.g. in a timer) and a change takes
    effect on the next use with no callback at all.
    """

    def __init__(self, node: Node, source: Table, apply: ApplyCallback | None,
                 check: CheckCallback | None) -> None:
        self._node = node
        self._rows = {param.name: param for param in source}
        self._apply = apply
        self._check = check
        self._values: dict[str, Any] = {}
        for param in source:
            value = node.declare_parameter(param.name, param.default, descriptor(param)).value
            value = _plain(param, value)
            error = param.check(value)
            if error is not None:
                raise ValueError(error)
            self._values[param.name] = value
        if check is not None:
            error = check(self._values)
            if error is not None:
                raise ValueError(error)
        node.add_on_set_parameters_callback(self._on_set)

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def as_dict(self) -> dict[str, Any]:
        """A copy of the current values."""
        return dict(self._values)

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        updates = {}
        for parameter in parameters:
            param = self._rows.get(parameter.name)
            if param is None:
                continue                      # use_sim_time and other rclpy parameters
            if param.read_only:
                # rclpy refuses these before calling us; a second line of defence.
                return self._refuse(f'{param.name} is read-only (set it at start-up)')
            value = _plain(param, parameter.value)
            error = param.check(value)
            if error is not None:
                return self._refuse(error)
            updates[param.name] = value
        if not updates:
            return SetParametersResult(successful=True)
        values = dict(self._values)
        values.update(updates)
        if self._check is not None:
            error = self._check(values)
            if error is not None:
                return self._refuse(error)
        if self._apply is not None:
            try:
                self._apply(values, set(updates))
            except ValueError as exc:
                return self._refuse(str(exc))
        self._values = values
        self._node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{k}={v!r}' for k, v in updates.items()))
        return SetParametersResult(successful=True)

    def _refuse(self, reason: str) -> SetParametersResult:
        self._node.get_logger().warning(f'parameter change refused: {reason}')
        return SetParametersResult(successful=False, reason=reason)


def declare_table(node: Node, source: Table, apply: ApplyCallback | None = None,
                  check: CheckCallback | None = None) -> LiveParameters:
    """Declare every row of ``source`` on ``node``; return the live values.

    ``check`` refuses combinations (e.g. h_min..h_max, timeouts above a period); ``apply`` is
    called with the full new values before a change is accepted (rebuild a controller,
    recreate a timer); a row whose value is read where it is used needs neither.
    """
    return LiveParameters(node, source, apply, check)
