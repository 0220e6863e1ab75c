"""Print the README's parameter tables from the packages' config/*.yaml files.

Each parameter line of a config file reads ``name: default  # meaning, units, range``; the
tables list them per node. test/integration/test_node_parameters.py checks that every
parameter a node declares is in the README.

    python tools/param_tables.py > /tmp/tables.md
"""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ['follower_bringup/config/robot.yaml',
           'follower_perception/config/ball_detector.yaml',
           'follower_planner/config/planner.yaml', 'follower_planner/config/recorder.yaml',
           'follower_planner/config/teleop_keyboard.yaml',
           'follower_control/config/pi_controller.yaml',
           'follower_drivers/config/odometry.yaml', 'follower_drivers/config/camera.yaml',
           'follower_drivers/config/ultrasonic.yaml', 'follower_drivers/config/motor_driver.yaml',
           'follower_drivers/config/sim_world.yaml']
NODE = re.compile(r'^(\S[^:]*):\s*$')
PARAM = re.compile(r'^\s{4}([a-z_0-9]+):\s*(.*?)\s*(?:#\s*(.*))?$')


def tables() -> str:
    out = []
    for relative in CONFIGS:
        node = None
        rows = []
        for line in (ROOT / relative).read_text(encoding='utf-8').splitlines():
            if match := NODE.match(line):
                node = match.group(1)
            elif (match := PARAM.match(line)) and match.group(1) != 'ros__parameters':
                name, default, meaning = match.groups()
                rows.append(f'| `{name}` | `{default}` | {meaning or ""} |')
        title = 'every node (robot description)' if node == '/**' else f'`{node}`'
        out += [f'**{title}** (`{relative}`)', '', '| parameter | default | meaning |',
                '|---|---|---|', *rows, '']
    return '\n'.join(out)


if __name__ == '__main__':
    print(tables())
