"""Message class lookup and message <-> plain data (YAML) conversion.

The real ros2cli uses rosidl_runtime_py for this; it is not available from PyPI, so these are
small equivalents of ``get_message``, ``message_to_yaml`` and ``set_message_fields``.
"""
from __future__ import annotations

import array
import importlib
from collections.abc import Callable
from typing import Any

import numpy as np
import yaml

ARRAY_TYPES = (list, tuple, array.array, np.ndarray)


class MessageTypeError(ValueError):
    """The message type name is malformed or names no installed message."""


def normalize_type_name(type_name: str, kind: str = 'msg') -> tuple[str, str, str]:
    """Split 'pkg/msg/Name', 'pkg/Name' or 'pkg.msg.Name' into (pkg, kind, Name)."""
    parts = type_name.replace('.', '/').strip('/').split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != kind:
        raise MessageTypeError(
            f"The passed {'message' if kind == 'msg' else 'service'} type '{type_name}' is "
            f"invalid: expected '<package>/{kind}/<Name>'")
    return parts[0], parts[1], parts[2]


def get_interface(type_name: str, kind: str = 'msg') -> type:
    """Import and return the message (kind 'msg') or service ('srv') class of a type name."""
    package, kind, name = normalize_type_name(type_name, kind)
    try:
        module = importlib.import_module(f'{package}.{kind}')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise MessageTypeError(
            f"The passed {'message' if kind == 'msg' else 'service'} type '{type_name}' is "
            f"invalid: no such interface is installed") from None


def get_message(type_name: str) -> type:
    """Import and return the message class of 'pkg/msg/Name'."""
    return get_interface(type_name, 'msg')


def type_name_of(msg_class: type) -> str:
    """'pkg/msg/Name' of a message class."""
    package = msg_class.__module__.split('.')[0]
    return f'{package}/msg/{msg_class.__name__}'


def _is_message(value: Any) -> bool:
    return hasattr(value, 'get_fields_and_field_types')


def _abbreviate_array(value: Any, field_type: str) -> str:
    """The real echo's --no-arr placeholder, e.g. '<sequence type: uint8, length: 230400>'."""
    if field_type.startswith('sequence<'):
        inner = field_type[len('sequence<'):-1]
        if ',' in inner:  # bounded sequence 'sequence<int32, 5>'
            base, bound = (s.strip() for s in inner.split(','))
            return f'<sequence type: {base}[{bound}], length: {len(value)}>'
        return f'<sequence type: {inner}, length: {len(value)}>'
    return f'<array type: {field_type}>'


def _plain(value: Any, truncate_length: int | None, no_arr: bool, no_str: bool) -> Any:
    """One field value as plain Python data (dicts, lists, scalars) for YAML."""
    if _is_message(value):
        return message_to_dict(value, truncate_length=truncate_length, no_arr=no_arr,
                               no_str=no_str)
    if isinstance(value, bytes):  # 'byte' / 'octet' values: characters, as rosidl_runtime_py
        if truncate_length is not None and len(value) > truncate_length:
            return ''.join(chr(c) for c in value[:truncate_length]) + '...'
        return ''.join(chr(c) for c in value)
    if isinstance(value, str):
        if no_str:
            return f'<string length: <{len(value)}>>'
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, ARRAY_TYPES):
        items = value.tolist() if isinstance(value, (np.ndarray, array.array)) else list(value)
        truncated = truncate_length is not None and len(items) > truncate_length
        if truncated:
            items = items[:truncate_length]
        items = [_plain(v, truncate_length, no_arr, no_str) for v in items]
        return items + ['...'] if truncated else items
    if isinstance(value, np.generic):
        return value.item()
    return value


def message_to_dict(msg: Any, *, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False) -> dict[str, Any]:
    """A message as an ordered dict of plain data, in field order (like message_to_ordereddict).

    truncate_length cuts strings and arrays longer than that many elements ('...' marks the
    cut); no_arr prints only the type and length of array fields; no_str does so for strings.
    """
    result: dict[str, Any] = {}
    for name, field_type in msg.get_fields_and_field_types().items():
        value = getattr(msg, name)
        if no_arr and isinstance(value, ARRAY_TYPES):
            result[name] = _abbreviate_array(value, field_type)
        elif no_arr and isinstance(value, bytes) and ('[' in field_type or '<' in field_type):
            result[name] = _abbreviate_array(value, field_type)
        else:
            result[name] = _plain(value, truncate_length, no_arr, no_str)
    return result


def to_yaml(data: Any, flow_style: bool = False) -> str:
    """YAML in insertion order, block style unless flow_style, as the real ros2cli prints it."""
    return yaml.safe_dump(data, default_flow_style=flow_style, sort_keys=False,
                          allow_unicode=True, width=1 << 30)


def message_to_yaml(msg: Any, *, flow_style: bool = False, **options: Any) -> str:
    """A message as YAML text (other options as for message_to_dict)."""
    return to_yaml(message_to_dict(msg, **options), flow_style=flow_style)


def message_to_csv(msg: Any, *, truncate_length: int | None = None, no_arr: bool = False,
                   no_str: bool = False) -> str:
    """A message as one line of comma-separated values (``topic echo --csv``).

    Every leaf in field order, nested messages flattened; Python's str() of each value, as
    rosidl_runtime_py.message_to_csv (so booleans are True/False).
    """
    def to_string(value: Any, field_type: str | None = None) -> str:
        if isinstance(value, ARRAY_TYPES):
            if no_arr and field_type is not None:
                return _abbreviate_array(value, field_type)
            parts = []
            for index, item in enumerate(value):
                if truncate_length is not None and index >= truncate_length:
                    parts.append('...')
                    break
                parts.append(to_string(item))
            return ','.join(parts)
        if isinstance(value, (bool, bytes, float, int, str, np.number)):
            if no_str and isinstance(value, str):
                value = f'<string length: <{len(value)}>>'
            elif isinstance(value, (bytes, str)) and truncate_length is not None \
                    and len(value) > truncate_length:
                value = value[:truncate_length] + (b'...' if isinstance(value, bytes) else '...')
            return str(value)
        return message_to_csv(value, truncate_length=truncate_length, no_arr=no_arr,
                              no_str=no_str)

    return ','.join(to_string(getattr(msg, name), field_type)
                    for name, field_type in msg.get_fields_and_field_types().items())


def _element_type(field_type: str) -> str:
    """Element type of an array field type: 'sequence<T>', 'sequence<T, N>' or 'T[N]'."""
    if field_type.startswith('sequence<'):
        return field_type[len('sequence<'):-1].split(',')[0].strip()
    return field_type.split('[')[0]


def _is_array_type(field_type: str) -> bool:
    return field_type.startswith('sequence<') or field_type.endswith(']')


def _coerce_scalar(value: Any, template: Any, path: str) -> Any:
    """Convert a YAML scalar to the Python type of the field's current value."""
    if isinstance(template, bool):
        if not isinstance(value, bool):
            raise ValueError(f"field '{path}' is boolean, got {value!r}")
        return value
    if isinstance(template, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"field '{path}' is a floating point number, got {value!r}")
        return float(value)
    if isinstance(template, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"field '{path}' is an integer, got {value!r}")
        return value
    if isinstance(template, str):
        return str(value)
    if isinstance(template, bytes):
        if isinstance(value, int):
            return bytes([value])
        return value
    return value


_FLOAT_TYPES = {'float', 'double', 'float32', 'float64', 'long double'}


def _coerce_array(values: Any, field_type: str, path: str) -> list[Any]:
    if not isinstance(values, list):
        raise ValueError(f"field '{path}' is an array ({field_type}), got {values!r}")
    element = _element_type(field_type)
    if element in _FLOAT_TYPES:
        return [_coerce_scalar(v, 0.0, f'{path}[{i}]') for i, v in enumerate(values)]
    if element == 'boolean':
        return [_coerce_scalar(v, False, f'{path}[{i}]') for i, v in enumerate(values)]
    if element.startswith('string') or element.startswith('wstring'):
        return [str(v) for v in values]
    if element in ('byte', 'octet'):
        return [bytes([v]) if isinstance(v, int) else v for v in values]
    if element in ('char',) or element.startswith(('int', 'uint')):
        return [_coerce_scalar(v, 0, f'{path}[{i}]') for i, v in enumerate(values)]
    return values


def set_message_fields(msg: Any, values: dict[str, Any], *,
                       now: Callable[[], Any] | None = None, _path: str = '') -> Any:
    """Fill msg from a dict of field values (YAML data); return msg.

    Nested messages take dicts, arrays take lists (of dicts for message arrays); integers are
    accepted for floating point fields. With ``now`` (a callable returning a
    builtin_interfaces/Time), a Time field may be given as 'now' and a Header as 'auto' (stamp
    now, empty frame_id), like the real ``ros2 topic pub``. Raises ValueError naming the field.
    """
    if values is None:
        return msg
    if not isinstance(values, dict):
        where = _path or type_name_of(type(msg))
        raise ValueError(f"expected a mapping of field names for '{where}', got {values!r}")
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        path = f'{_path}.{name}' if _path else str(name)
        if name not in fields:
            raise ValueError(f"{type_name_of(type(msg))} has no field '{path}' "
                             f"(fields: {', '.join(fields)})")
        field_type = fields[name]
        current = getattr(msg, name)
        try:
            if _is_message(current):
                setattr(msg, name, _message_value(type(current), field_type, value, now, path))
            elif _is_array_type(field_type) and '/' in _element_type(field_type):
                element_class = get_message(_element_type(field_type))
                if not isinstance(value, list):
                    raise ValueError(f"field '{path}' is an array of messages, got {value!r}")
                setattr(msg, name, [
                    _message_value(element_class, _element_type(field_type), item, now,
                                   f'{path}[{i}]') for i, item in enumerate(value)])
            elif _is_array_type(field_type):
                setattr(msg, name, _coerce_array(value, field_type, path))
            else:
                setattr(msg, name, _coerce_scalar(value, current, path))
        except (AssertionError, TypeError) as error:
            raise ValueError(f"field '{path}' ({field_type}): {error}") from None
    return msg


def _message_value(msg_class: type, field_type: str, value: Any,
                   now: Callable[[], Any] | None, path: str) -> Any:
    if now is not None and value == 'now' and field_type == 'builtin_interfaces/Time':
        return now()
    if now is not None and value == 'auto' and field_type == 'std_msgs/Header':
        header = msg_class()
        header.stamp = now()
        return header
    return set_message_fields(msg_class(), value, now=now, _path=path)


def parse_yaml_values(text: str) -> Any:
    """Parse the YAML argument of ``topic pub``; '' means all defaults."""
    try:
        data = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as error:
        raise ValueError(f'the message values are not valid YAML: {error}') from None
    return {} if data is None else data
