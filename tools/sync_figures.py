"""Refresh the sourced figures of README.md, docs/evaluation.md and docs/hardware.md.

A quoted figure carries its source right after it (test/core/test_evaluation_doc.py checks them):
``0.135<!-- json file="bench/results/pi_step.json" path="cases/<name>/settling_time"
fmt="{:.3f}" -->``, and a copied table follows ``<!-- table file="bench/results/x.md" -->``.
A threshold the code defines is quoted the same way from its one place,
``0.25<!-- code name="follower_core.speed_estimate:STALL_TIME" fmt="{:g}" -->``: ``module:NAME``
(a module attribute, dotted for a class attribute) or ``module:TABLE/row`` (the default of a
parameter table's row), so the docs cannot drift from the code (needs the workspace's
``source scripts/env.sh``).
After a benchmark has been re-run, ``python tools/sync_figures.py --write`` puts the new values
in place (each copied row by the file's row with the same first cell); without ``--write`` it
lists what would change, and ``--check`` also exits 1 then (the tests run it). The prose around
a figure is not touched: read the diff.
"""
from __future__ import annotations

import argparse
import importlib
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = ('README.md', 'docs/evaluation.md', 'docs/hardware.md', 'docs/control.md',
             'docs/planner.md')
NUMBER = re.compile(r'(\S+?)(<!--\s*json\s+file="([^"]+)"\s+path="([^"]+)"\s+fmt="([^"]+)"\s*-->)')
CODE = re.compile(r'(\S+?)(<!--\s*code\s+name="([^"]+)"\s+fmt="([^"]+)"\s*-->)')
TABLE = re.compile(r'(<!--\s*table\s+file="([^"]+)"\s*-->\n)((?:\|.*\n)+)')
WRAP = '*(),'


def _lookup(document: object, path: str) -> object:
    value = document
    for part in path.split('/'):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


def code_value(name: str) -> object:
    """The value a ``code`` marker names: ``module:NAME[.attr...]`` or ``module:TABLE/row``
    (that parameter row's default)."""
    module_name, _, attribute = name.partition(':')
    attribute, _, row = attribute.partition('/')
    value: object = importlib.import_module(module_name)
    for part in attribute.split('.'):
        value = getattr(value, part)
    if row:
        matches = [param.default for param in value if param.name == row]
        if len(matches) != 1:
            raise KeyError(f'{module_name}:{attribute} has no row {row!r}')
        value = matches[0]
    return value


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.split('|')[1:-1]]


def _fresh_table(source: str, rows: str) -> str:
    """The doc's table ``rows`` as the source file has it now: from the source tables with the
    same header, the rows with the doc rows' key (the first cell, or the first two where the
    first repeats, as source and detector do), in the doc's order."""
    lines = rows.splitlines()
    table_rows = [line for block in re.findall(r'(?:^\|.*\n)+', source, flags=re.MULTILINE)
                  if block.splitlines()[0] == lines[0] for line in block.splitlines()[2:]]
    if not table_rows:
        raise ValueError(f'no table with the header {lines[0]!r}')
    firsts = [_cells(line)[0] for line in table_rows]

    def key(line: str) -> tuple[str, ...]:
        cells = _cells(line)
        return tuple(cells[:2]) if firsts.count(cells[0]) > 1 else (cells[0],)

    by_key = {key(line): line for line in table_rows}
    kept = [by_key.get(key(line)) for line in lines[2:]]
    return '\n'.join(lines[:2] + [line for line in kept if line is not None]) + '\n'


def sync(text: str) -> tuple[str, list[str]]:
    """The text with every sourced figure and copied table refreshed, and what changed."""
    cache: dict[str, object] = {}
    changes: list[str] = []

    def refreshed(match: re.Match, shown: str, marker: str, value: str, source: str) -> str:
        core = shown.strip(WRAP)
        if core == value:
            return match.group(0)
        start = shown.find(core)
        changes.append(f'{source}: {core} -> {value}')
        return shown[:start] + value + shown[start + len(core):] + marker

    def number(match: re.Match) -> str:
        shown, marker, file, path, fmt = match.groups()
        if file not in cache:
            cache[file] = json.loads((ROOT / file).read_text(encoding='utf-8'))
        return refreshed(match, shown, marker, fmt.format(_lookup(cache[file], path)),
                         f'{file}:{path}')

    def constant(match: re.Match) -> str:
        shown, marker, name, fmt = match.groups()
        return refreshed(match, shown, marker, fmt.format(code_value(name)), name)

    def table(match: re.Match) -> str:
        marker, file, rows = match.groups()
        fresh = _fresh_table((ROOT / file).read_text(encoding='utf-8'), rows)
        if fresh != rows:
            changes.append(f'{file}: table')
        return marker + fresh

    return CODE.sub(constant, NUMBER.sub(number, TABLE.sub(table, text))), changes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--write', action='store_true', help='rewrite the documents')
    parser.add_argument('--check', action='store_true',
                        help='exit 1 if a figure differs from its source')
    args = parser.parse_args(argv)
    stale = False
    for name in DOCUMENTS:
        path = ROOT / name
        text, changes = sync(path.read_text(encoding='utf-8'))
        for change in changes:
            print(f'{name}: {change}')
        stale = stale or bool(changes)
        if args.write and changes:
            path.write_text(text, encoding='utf-8')
    return 1 if args.check and stale and not args.write else 0


if __name__ == '__main__':
    sys.exit(main())
