"""Parameter tables: the one place where a node's parameter facts live (ROS-free).

A node's parameters are a tuple of :class:`Param` rows: name, default, unit, range or allowed
values, a description, and whether the value may change while the node runs. The ROS side
(``follower_ros.params.declare_table``) turns a table into declared parameters with
descriptors and live validation; tests check the YAML files and the README against the same
tables, so a default or a range is written once. This mirrors generate_parameter_library's
parameter YAML (ros2_controllers), written as Python data because the wheels cannot run its
code generator.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any

Table = tuple['Param', ...]


@dataclasses.dataclass(frozen=True)
class Param:
    """One parameter: its default, unit, valid values, meaning and mutability.

    ``low``/``high`` bound numbers (inclusive); ``choices`` lists the allowed strings;
    ``odd`` asks for an odd integer (filter apertures); ``read_only`` parameters are set at
    start-up only (``ros2 param set`` fails with a reason); every other parameter takes effect
    at once when set.
    """

    name: str
    default: Any
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    odd: bool = False
    finite: bool = True          # floats: NaN and infinities are refused

    def __post_init__(self) -> None:
        error = self.check(self.default)
        if error is not None:
            raise ValueError(f'default of parameter {self.name}: {error}')

    @property
    def kind(self) -> type:
        """The Python type of the value (bool, int, float, str, or list)."""
        return type(self.default)

    def check(self, value: Any) -> str | None:
        """None when ``value`` is valid for this parameter, else the reason it is not."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is bool and not isinstance(value, bool):
            return f'{self.name} must be true or false, got {value!r}'
        if kind in (int, float) and (isinstance(value, bool) or not isinstance(value, kind)):
            return f'{self.name} must be {"an integer" if kind is int else "a number"}, ' \
                   f'got {value!r}'
        if kind in (list, tuple):
            return self._check_sequence(value)
        if kind is str and not isinstance(value, str):
            return f'{self.name} must be a string, got {value!r}'
        if kind is float and self.finite and not math.isfinite(value):
            return f'{self.name} must be finite, got {value!r}'
        if kind in (int, float):
            if self.low is not None and value < self.low:
                return f'{self.name} must be at least {self.low:g}{self._unit()}, got {value!r}'
            if self.high is not None and value > self.high:
                return f'{self.name} must be at most {self.high:g}{self._unit()}, got {value!r}'
            if self.odd and int(value) % 2 != 1:
                return f'{self.name} must be odd, got {value!r}'
        if self.choices is not None and value not in self.choices:
            return f'{self.name} must be one of {", ".join(self.choices)}; got {value!r}'
        return None

    def _check_sequence(self, value: Any) -> str | None:
        """Number lists (covariance diagonals): same length as the default, finite numbers."""
        try:
            items = list(value)
        except TypeError:
            return f'{self.name} must be a list of numbers, got {value!r}'
        if len(items) != len(self.default):
            return f'{self.name} must have {len(self.default)} entries, got {len(items)}'
        for item in items:
            if isinstance(item, bool) or not isinstance(item, (int, float)) \
                    or not math.isfinite(item):
                return f'{self.name} must hold finite numbers, got {item!r}'
            if self.low is not None and item < self.low:
                return f'{self.name} entries must be at least {self.low:g}, got {item!r}'
        return None

    def _unit(self) -> str:
        return f' {self.unit}' if self.unit else ''

    def describe(self) -> str:
        """The description with unit, range or choices, and mutability (for descriptors)."""
        parts = [self.description]
        if self.unit:
            parts.append(f'unit: {self.unit}')
        if self.low is not None or self.high is not None:
            low = '-inf' if self.low is None else f'{self.low:g}'
            high = 'inf' if self.high is None else f'{self.high:g}'
            parts.append(f'range {low}..{high}{" (odd)" if self.odd else ""}')
        if self.choices is not None:
            parts.append('one of: ' + ', '.join(self.choices))
        parts.append('read-only (set at start-up)' if self.read_only else 'live')
        return '; '.join(parts)


def table(*params: Param) -> Table:
    """A table with unique names (a duplicate is a programming error, caught at import)."""
    names = [param.name for param in params]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ValueError(f'duplicate parameter names {duplicates}')
    return tuple(params)


def merge(*tables: Table) -> Table:
    """Several tables as one (a node's own table plus the robot description)."""
    return table(*(param for part in tables for param in part))


def select(source: Table, names: Iterable[str]) -> Table:
    """The rows of ``source`` with the given names, in that order."""
    rows = {param.name: param for param in source}
    return tuple(rows[name] for name in names)


def replace(source: Table, name: str, **changes: Any) -> Table:
    """``source`` with one row changed (e.g. the same limit with another default)."""
    return tuple(dataclasses.replace(param, **changes) if param.name == name else param
                 for param in source)


def defaults(source: Table) -> dict[str, Any]:
    """name -> default of every row."""
    return {param.name: param.default for param in source}


def validate(source: Table, values: Mapping[str, Any]) -> list[str]:
    """The reasons ``values`` (a subset of the table's names) are invalid; empty when valid."""
    rows = {param.name: param for param in source}
    errors = []
    for name, value in values.items():
        if name not in rows:
            errors.append(f'unknown parameter {name}')
            continue
        error = rows[name].check(value)
        if error is not None:
            errors.append(error)
    return errors


def from_dataclass(cls: type, rows: Mapping[str, Mapping[str, Any]]) -> Table:
    """Rows whose defaults are the dataclass's field defaults (the one source of a default).

    ``rows`` maps a field name to the other :class:`Param` arguments (description, unit,
    range...); a name that is no field of ``cls`` is an error.
    """
    fields = {field.name: field for field in dataclasses.fields(cls)}
    out = []
    for name, arguments in rows.items():
        if name not in fields:
            raise ValueError(f'{cls.__name__} has no field {name}')
        field = fields[name]
        default = field.default if field.default is not dataclasses.MISSING \
            else field.default_factory()  # type: ignore[misc]
        out.append(Param(name=name, default=default, **arguments))
    return table(*out)
