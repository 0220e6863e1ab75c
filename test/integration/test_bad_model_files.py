"""A bad planner model file stops the planner at start-up: one line, exit 1, no traceback."""
from __future__ import annotations

import json

import pytest

from conftest import ROOT, RosHarness, package_config

SHIPPED = ROOT / 'follower_planner' / 'models' / 'default_planner.json'


def _bad_file(folder, name: str):
    path = folder / f'{name}.json'
    if name == 'nested':
        path.write_text('[' * 100000 + ']' * 100000)       # RecursionError in json before
    elif name == 'not_json':
        path.write_text('{"format": "follower_planner_model", ')
    elif name == 'nan_weights':
        doc = json.loads(SHIPPED.read_text())
        doc['networks']['v']['layers'][0]['weight'][0][0] = float('nan')
        path.write_text(json.dumps(doc, allow_nan=True))
    elif name == 'wrong_kind':
        doc = json.loads(SHIPPED.read_text())
        doc['kind'] = 'transformer'
        path.write_text(json.dumps(doc))
    elif name == 'missing':
        path = folder / 'no_such_model.json'
    return path


@pytest.mark.parametrize('name', ['nested', 'not_json', 'nan_weights', 'wrong_kind', 'missing'])
def test_planner_with_a_bad_model_file_exits_1_with_one_line(
        ros: RosHarness, tmp_path, name: str) -> None:
    path = _bad_file(tmp_path, name)
    planner = ros.start('follower_planner', 'planner', with_robot_yaml=True,
                        param_files=(package_config('follower_planner', 'planner.yaml'),),
                        params={'model_path': str(path)})
    assert planner.wait(timeout=60.0) == 1, planner.output()
    output = planner.output()
    lines = [line for line in output.splitlines() if line.strip()]
    assert 'Traceback' not in output, output
    assert len(lines) == 1, output
    assert str(path) in lines[0], output
