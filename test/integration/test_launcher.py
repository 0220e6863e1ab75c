"""The launcher scripts start separate node processes and leave none behind."""
from __future__ import annotations

import os
import re
import signal
import time

from conftest import ManagedProcess, RosHarness

NODES = ['odometry', 'ball_detector', 'planner', 'pi_controller']


def _started_pids(process: ManagedProcess, count: int, harness: RosHarness) -> dict[str, int]:
    pattern = re.compile(r'\[launcher\] started (\S+) \(pid (\d+)\)')
    found: dict[str, int] = {}

    def parse() -> bool:
        found.update({name: int(pid) for name, pid in pattern.findall(process.output())})
        return len(found) >= count

    assert harness.spin_until(parse, 30.0), process.output()
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as stat:
            return stat.read().split(') ')[1][0] != 'Z'
    except FileNotFoundError:
        return False


def _wait_gone(pids: list[int], timeout: float) -> list[int]:
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


def _wait_nodes(ros: RosHarness, names: list[str], timeout: float = 30.0) -> None:
    def all_there() -> bool:
        return set(names) <= set(ros.node.get_node_names())

    assert ros.spin_until(all_there, timeout), (
        f'nodes {names} not all in the graph; seen {ros.node.get_node_names()}\n'
        + ros.process_outputs())


def test_interrupt_stops_every_node_and_leaves_no_process(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=tuple(NODES))
    pids = _started_pids(launcher, len(NODES), ros)
    _wait_nodes(ros, NODES)
    assert all(_alive(pid) for pid in pids.values())

    launcher.popen.send_signal(signal.SIGINT)
    assert launcher.wait(timeout=30.0) == 130, launcher.output()
    assert _wait_gone(list(pids.values()), 5.0) == [], launcher.output()
    assert 'interrupted; stopping all nodes' in launcher.output()


def test_a_dying_node_stops_the_others_with_a_failure_status(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=('planner', 'pi_controller'))
    pids = _started_pids(launcher, 2, ros)
    _wait_nodes(ros, ['planner', 'pi_controller'])

    os.kill(pids['planner'], signal.SIGKILL)
    assert launcher.wait(timeout=30.0) == 1, launcher.output()
    assert 'planner exited with status -9' in launcher.output()
    assert _wait_gone(list(pids.values()), 5.0) == [], launcher.output()


def test_killed_launcher_takes_its_children_along(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=('pi_controller',))
    pids = _started_pids(launcher, 1, ros)
    _wait_nodes(ros, ['pi_controller'])

    launcher.popen.send_signal(signal.SIGKILL)
    launcher.wait(timeout=10.0)
    assert _wait_gone(list(pids.values()), 15.0) == []


def test_unknown_node_is_a_clear_usage_error(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=('no_such_node',))
    assert launcher.wait(timeout=30.0) == 2
    assert "invalid choice: 'no_such_node'" in launcher.output()


def test_robot_graph_without_sonar_hardware_stops_cleanly_and_says_why(ros: RosHarness) -> None:
    from conftest import REAL_VIDEO
    launcher = ros.start('follower_bringup', 'robot', args=('--video', str(REAL_VIDEO)))
    pids = _started_pids(launcher, 7, ros)
    assert launcher.wait(timeout=60.0) == 1, launcher.output()
    output = launcher.output()
    # No GPIO chip on this machine: the real gpio backends say so in one line.
    assert 'ultrasonic cannot start' in output or 'motor_driver cannot start' in output, output
    assert 'GPIO chip /dev/gpiochip0 not found' in output, output
    assert 'exited with status 1; stopping the other nodes' in output
    assert _wait_gone(list(pids.values()), 5.0) == [], output
