"""Node sections of ROS 2 parameter files (``--params-file``), read as rcl reads them (ROS-free).

A parameter file maps node keys to ``{ros__parameters: {...}}``. rcl matches a key against the
node's fully qualified name: a plain ``planner`` means ``/planner`` (the root namespace only,
so ``-r __ns:=/robot1`` silently ignores it), ``/**/planner`` means a node named ``planner`` in
any namespace, ``/**`` every node; ``*`` stands for one name, ``**`` for any number of them.
Nested mappings (``robot1: {planner: {ros__parameters: ...}}``) are namespaces. Sections apply
in the order of their first appearance in the files given (a later one wins), which is the
order :func:`node_parameters` merges them in.

The shipped files key every node section ``/**/<node>`` (:func:`node_key`) and the robot
description ``/**``; this module is the one place of that form and of reading any form, for
the tools and tests that read or write a node's section. The launchers' own override files
key the exact node name instead (``/<ns>/<node>``, process_launcher; ``<node>`` in the root
namespace, compose): they are written for one node, and are not read back here.
"""
from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Any

PARAMETERS = 'ros__parameters'
EVERY_NODE = '/**'


def node_key(node: str) -> str:
    """The key the shipped files give a node's section: ``/**/<node>``, any namespace."""
    return f'{EVERY_NODE}/{node}'


def key_comment(node: str) -> str:
    """The comment the shipped files put after a node key (why it is not the plain name)."""
    return f'# any namespace (a plain key only matches /{node})'


def key_line(node: str) -> str:
    """A node key line as the shipped files write it, the comment in column 24."""
    return f'{node_key(node) + ":":<22} {key_comment(node)}'


@dataclasses.dataclass(frozen=True)
class Section:
    """One node section of a parameter file."""

    key: str              # the key as written (outer namespace keys joined with '/')
    pattern: str          # the absolute name pattern rcl matches: '/planner', '/**/planner'
    parameters: dict      # its ros__parameters (nested mappings for dotted names)

    @property
    def node(self) -> str | None:
        """The node name it is for, or None for a section of every node (``/**``, ``/*``)."""
        last = self.pattern.rsplit('/', 1)[-1]
        return None if '*' in last else last


def _absolute(key: str) -> str:
    return key if key.startswith('/') else '/' + key


def sections(document: Any, where: str = 'parameter file') -> list[Section]:
    """Every node section of a loaded parameter file, in file order; ValueError if it is not
    the params-file layout."""
    if document is None:
        return []
    if not isinstance(document, Mapping):
        raise ValueError(f'{where}: expected a mapping of node keys, '
                         f'got {type(document).__name__}')
    found: list[Section] = []

    def walk(mapping: Mapping, prefix: str) -> None:
        for key, value in mapping.items():
            name = f'{prefix}/{str(key).strip("/")}' if prefix else str(key)
            if not isinstance(value, Mapping):
                raise ValueError(f'{where}: {name}: expected {PARAMETERS} or a namespace '
                                 'mapping')
            if PARAMETERS in value:
                parameters = value[PARAMETERS]
                if not isinstance(parameters, Mapping):
                    raise ValueError(f'{where}: {name}: {PARAMETERS} must be a mapping')
                found.append(Section(name, _absolute(name), dict(parameters)))
            else:
                walk(value, name)
    walk(document, '')
    return found


def _regex(pattern: str) -> re.Pattern:
    """rcl's wildcards: ``/**`` any number of names (also none), ``*`` within one name."""
    parts = []
    for token in pattern.strip('/').split('/'):
        if token == '**':
            parts.append('(?:/[^/]+)*')
        else:
            parts.append('/' + '[^/]*'.join(re.escape(piece) for piece in token.split('*')))
    return re.compile(''.join(parts))


def full_name(node: str, namespace: str = '/') -> str:
    """The fully qualified name of a node: ``/robot1/planner``."""
    namespace = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{namespace}/{node}'


def matches(section: Section, node: str, namespace: str = '/') -> bool:
    """Whether rcl applies the section to the node ``node`` in ``namespace``."""
    return _regex(section.pattern).fullmatch(full_name(node, namespace)) is not None


def node_parameters(document: Any, node: str, namespace: str = '/', *,
                    every_node: bool = True) -> dict:
    """The parameters a params-file document gives the node, whatever the keys' form
    (``node``, ``/node``, ``/**/node``, ``/ns/node``, ``/**``): every section that matches,
    merged in file order as rcl does. ``every_node=False`` leaves out sections of every node
    (``/**``), e.g. to read a board file's ``motor_driver`` section alone."""
    merged: dict = {}
    for section in sections(document):
        if (every_node or section.node is not None) and matches(section, node, namespace):
            merged.update(section.parameters)
    return merged


def section_key(document: Any, node: str) -> Any:
    """The key of the document's own section for ``node`` (its name as the last part, as in
    ``/**/node`` or ``node``), to edit that section in place; KeyError if it has none."""
    if isinstance(document, Mapping):
        for key, value in document.items():
            if isinstance(value, Mapping) and PARAMETERS in value and \
                    str(key).rsplit('/', 1)[-1] == node:
                return key
    raise KeyError(f'no section for node {node!r} in the parameter file')
