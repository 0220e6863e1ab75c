"""Demonstration recording (section 5.2), keyboard teleop and the planner's input assembly."""
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from follower_core.planner_inputs import PlannerInputs, StaleInputs
from follower_core.recording import (COLUMNS, DemonstrationWriter, read_demonstrations,
                                     read_metadata)
from follower_core.teleop import KeyTeleop


def test_rows_and_sidecar_round_trip(tmp_path: Path) -> None:
    path = tmp_path / 'demo.csv'
    with DemonstrationWriter(path, {'time_step': 0.5, 'scenario': 'env1'}) as writer:
        writer.write(120.0, 35.5, 212.0, False, 0.25, -0.4)
        writer.write(400.0, 400.0, 160.0, True, 0.0, 0.0)
    data = read_demonstrations(path)
    np.testing.assert_allclose(data, [[120, 35.5, 212, 0, 0.25, -0.4], [400, 400, 160, 1, 0, 0]])
    meta = read_metadata(path)
    assert meta['time_step'] == 0.5 and meta['scenario'] == 'env1'
    assert meta['columns'] == list(COLUMNS) and meta['units']['v_mps'] == 'm/s'


def test_non_finite_rows_are_refused(tmp_path: Path) -> None:
    with DemonstrationWriter(tmp_path / 'd.csv') as writer:
        with pytest.raises(ValueError, match='omega_radps'):
            writer.write(1, 2, 3, False, 0.1, math.nan)
        assert writer.rows == 0


def test_killed_writer_loses_no_row_already_taken(tmp_path: Path) -> None:
    path = tmp_path / 'killed.csv'
    script = (
        'import sys, time\n'
        'from follower_core.recording import DemonstrationWriter\n'
        f'w = DemonstrationWriter({str(path)!r})\n'
        'for i in range(1000000):\n'
        '    w.write(i, 2, 160, False, 0.1, 0.0)\n'
        '    if i == 49: print("ready", flush=True)\n'
        '    time.sleep(0.001)\n')
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2] / 'src'))
    child = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE, env=env)
    assert child.stdout.readline().strip() == b'ready'
    time.sleep(0.05)
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=10)
    data = read_demonstrations(path)
    assert len(data) >= 50
    np.testing.assert_array_equal(data[:, 0], np.arange(len(data)))   # no gap, no torn row


def test_torn_row_in_the_middle_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / 'bad.csv'
    path.write_text(','.join(COLUMNS) + '\n1,2,3\n1,2,3,0,0.1,0\n')
    with pytest.raises(ValueError, match='bad.csv:2'):
        read_demonstrations(path)


def test_teleop_keys_follow_teleop_twist_keyboard() -> None:
    teleop = KeyTeleop(speed=0.2, turn=1.0)
    teleop.press('i')
    assert teleop.command == (0.2, 0.0)
    teleop.press('j')
    assert teleop.command == (0.0, 1.0)          # left turn is CCW, positive (REP 103)
    teleop.press('o')
    assert teleop.command == (0.2, -1.0)
    teleop.press('q')
    assert teleop.command == pytest.approx((0.22, -1.1))
    assert not teleop.press('?')
    teleop.press('k')
    assert teleop.command == (0.0, 0.0)


def test_teleop_never_exceeds_the_robot_limits() -> None:
    teleop = KeyTeleop(speed=0.9, max_linear_speed=1.0)
    teleop.press('i')
    for _ in range(20):
        teleop.press('q')
    assert teleop.command[0] == 1.0


def test_inputs_follow_rep117_and_keep_the_last_ball_position() -> None:
    inputs = PlannerInputs(sensor_timeout=1.0)
    inputs.update_range('left', math.inf, 0.0)        # nothing within range -> max range
    inputs.update_range('right', 0.35, 0.0)
    inputs.update_close(False, 0.0)
    np.testing.assert_allclose(inputs.features(0.1), [400, 35, 160, 0])   # never seen: centre
    inputs.update_ball(250.0, 0.2)
    inputs.update_close(False, 0.2)
    inputs.update_range('right', -math.inf, 0.3)      # closer than min range -> min range
    inputs.update_range('left', math.nan, 0.3)        # missed echo keeps the last value
    inputs.update_close(False, 0.6)                   # ball lost: detector says no ball
    np.testing.assert_allclose(inputs.features(0.7), [400, 2, 250, 0])


def test_silent_sources_are_named() -> None:
    inputs = PlannerInputs(sensor_timeout=0.5)
    with pytest.raises(StaleInputs, match='left sonar, right sonar, ball detector'):
        inputs.features(0.0)
    inputs.update_range('left', 1.0, 0.0)
    inputs.update_range('right', 1.0, 0.0)
    inputs.update_close(True, 0.0)
    assert inputs.features(0.4)[3] == 1.0
    inputs.update_range('left', math.nan, 0.8)        # a NaN is no sign of life
    with pytest.raises(StaleInputs, match='left sonar'):
        inputs.features(0.9)
