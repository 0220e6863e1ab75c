"""The launcher scripts start separate node processes and leave none behind.

Everything goes through the launchers' real command lines (the installed console scripts).
"""
from __future__ import annotations

import json
import os
import re
import signal
import time

import pytest
from conftest import ManagedProcess, RosHarness
from rcl_interfaces.srv import GetParameters
from rclpy.qos import qos_profile_sensor_data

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


@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_asked_for_by_the_user_exits_0_and_leaves_no_process(
        ros: RosHarness, stop_signal: signal.Signals) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=tuple(NODES))
    pids = _started_pids(launcher, len(NODES), ros)
    _wait_nodes(ros, NODES)
    assert all(_alive(pid) for pid in pids.values())

    launcher.popen.send_signal(stop_signal)
    assert launcher.wait(timeout=30.0) == 0, launcher.output()
    assert _wait_gone(list(pids.values()), 5.0) == [], launcher.output()
    assert 'interrupted; stopping all nodes' in launcher.output()
    assert 'every node exited cleanly' in launcher.output()


def test_a_dying_node_stops_the_others_with_a_failure_status(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=('planner', 'pi_controller'))
    pids = _started_pids(launcher, 2, ros)
    _wait_nodes(ros, ['planner', 'pi_controller'])

    os.kill(pids['planner'], signal.SIGKILL)
    assert launcher.wait(timeout=30.0) == 1, launcher.output()
    assert 'planner exited with status -9' in launcher.output()
    assert 'every node exited cleanly' not in launcher.output()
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


@pytest.mark.parametrize('argv', [('sim', '--scenario', 'env1', '--durration', '5'),
                                  ('robot', '--video', 'x.avi', '--bogus'),
                                  ('launch_nodes', 'planner', '--sim_time'),
                                  ('launch_nodes', 'planner', '--namespace', '1bad')])
def test_unknown_or_bad_options_are_refused_with_usage_and_start_nothing(
        ros: RosHarness, argv: tuple[str, ...]) -> None:
    launcher = ros.start('follower_bringup', argv[0], args=argv[1:])
    assert launcher.wait(timeout=30.0) == 2, launcher.output()
    output = launcher.output()
    assert output.startswith(f'usage: {argv[0]}'), output
    assert 'unrecognized arguments' in output or '--namespace' in output, output
    assert '[launcher] started' not in output, output


def test_sim_help_names_every_shipped_scenario(ros: RosHarness) -> None:
    from follower_core.sim import list_scenarios
    launcher = ros.start('follower_bringup', 'sim', args=('--help',))
    assert launcher.wait(timeout=30.0) == 0, launcher.output()
    text = ' '.join(launcher.output().split())           # argparse wraps the lines
    names = list_scenarios()
    assert 'square' in names
    assert f'shipped scenario name ({", ".join(names)}) or a YAML path' in text, text


@pytest.mark.parametrize('at_once', [False, True])
def test_sim_duration_ends_the_run_after_that_much_simulated_time(ros: RosHarness,
                                                                  at_once: bool) -> None:
    output = ros.tmp_path / 'run'
    launcher = ros.start('follower_bringup', 'sim', args=(
        '--scenario', 'env1', '--duration', '3', '--no-video', '--output', str(output))
        + (('--start-at-once',) if at_once else ()))
    assert launcher.wait(timeout=120.0) == 0, launcher.output()
    summary = json.loads((output / 'summary.json').read_text(encoding='utf-8'))
    simulated = summary.get('sim_time', summary.get('duration'))
    assert simulated == pytest.approx(3.0, abs=0.05), summary   # env1's own is 25 s
    # The world held still until the planner's first step on live inputs, or did not wait.
    if at_once:
        assert summary['start_time'] == 0.0, summary
    else:
        assert summary['start_time'] >= 0.5 - 0.01, summary
        assert 'graph ready after holding' in launcher.output()
    assert 'scenario env1: 3.0 s simulated' in launcher.output()
    assert 'every node exited cleanly' in launcher.output()


def test_sim_stopped_by_the_user_before_the_end_exits_0(ros: RosHarness) -> None:
    """Ctrl-C during a run: before, 'the run ended but wrote no summary' and status 1."""
    from rosgraph_msgs.msg import Clock
    clock = ros.subscribe('/clock', Clock, qos_profile_sensor_data)
    launcher = ros.start('follower_bringup', 'sim', args=(
        '--scenario', 'env1', '--no-video', '--start-at-once', '--output',
        str(ros.tmp_path / 'run')))
    ros.wait_for_messages(clock, 20, timeout=60.0)
    launcher.popen.send_signal(signal.SIGINT)
    assert launcher.wait(timeout=60.0) == 0, launcher.output()
    assert 'stopped before the end of the run' in launcher.output()
    assert 'every node exited cleanly' in launcher.output()


def test_namespace_starts_every_node_under_it_with_its_parameters(ros: RosHarness) -> None:
    launcher = ros.start('follower_bringup', 'launch_nodes', args=(
        'planner', 'pi_controller', '--namespace', 'robot1', '-p', 'planner.time_step=0.25'))
    _started_pids(launcher, 2, ros)

    def namespaced() -> set[tuple[str, str]]:
        return set(ros.node.get_node_names_and_namespaces())

    assert ros.spin_until(lambda: {('planner', '/robot1'), ('pi_controller', '/robot1')}
                          <= namespaced(), 30.0), (namespaced(), launcher.output())
    assert not {name for name, ns in namespaced() if ns == '/'} & {'planner', 'pi_controller'}

    client = ros.node.create_client(GetParameters, '/robot1/planner/get_parameters')
    assert ros.spin_until(client.service_is_ready, 15.0), launcher.output()
    future = client.call_async(GetParameters.Request(names=['time_step']))
    assert ros.spin_until(future.done, 15.0)
    # The node-keyed override file reached /robot1/planner (a key 'planner' would not).
    assert [v.double_value for v in future.result().values] == [0.25]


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
