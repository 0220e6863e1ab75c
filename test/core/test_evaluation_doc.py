"""docs/evaluation.md quotes only numbers that the benchmark commands wrote to bench/results.

A quoted figure carries its source right after it:
``0.135<!-- json file="bench/results/pi_step.json" path="cases/<name>/settling_time"
fmt="{:.3f}" -->``; the test reads the JSON value at that path, formats it and compares it with
the text before the comment. Tables copied from a command's Markdown output are marked with
``<!-- table file="bench/results/benchmark.md" -->`` and must match that file line for line.
"""
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / 'docs' / 'evaluation.md'
NUMBER = re.compile(r'(\S+?)<!--\s*json\s+file="([^"]+)"\s+path="([^"]+)"\s+fmt="([^"]+)"\s*-->')
TABLE = re.compile(r'<!--\s*table\s+file="([^"]+)"\s*-->\n((?:\|.*\n)+)')


def lookup(document, path: str):
    value = document
    for part in path.split('/'):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


def test_every_quoted_number_is_the_one_in_its_json_file():
    text = DOC.read_text(encoding='utf-8')
    quoted = NUMBER.findall(text)
    assert len(quoted) >= 10, 'docs/evaluation.md quotes too few sourced numbers'
    cache: dict[str, object] = {}
    for shown, file, path, fmt in quoted:
        if file not in cache:
            cache[file] = json.loads((ROOT / file).read_text(encoding='utf-8'))
        expected = fmt.format(lookup(cache[file], path))
        assert shown.strip('*(),') == expected, f'{file}:{path} is {expected}, doc says {shown}'


def test_every_copied_table_is_the_one_its_command_printed():
    text = DOC.read_text(encoding='utf-8')
    tables = TABLE.findall(text)
    assert tables, 'docs/evaluation.md copies no benchmark table'
    for file, table in tables:
        source = (ROOT / file).read_text(encoding='utf-8').splitlines()
        for line in table.strip().splitlines():
            assert line in source, f'{file} has no line {line!r}'
