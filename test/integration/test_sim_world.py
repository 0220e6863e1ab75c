"""sim_world: the simulated world and its in-process mock drivers, seen from outside."""
from __future__ import annotations

import json
import math
import signal
import statistics
import time

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState, Range
from std_msgs.msg import Bool, Float64

from conftest import RosHarness, package_config
from follower_core.sim.evaluation import REACH_DISTANCE

DRIVER_CONFIGS = tuple(package_config('follower_drivers', name) for name in (
    'sim_world.yaml', 'camera.yaml', 'ultrasonic.yaml', 'motor_driver.yaml'))


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _sim_rate(messages: list) -> float:
    """Messages per simulated second, from the spacing of the header stamps.

    Sensor topics are best effort: a message the (busy) probe lost shows as a double gap, which
    is left out, as long as such gaps stay rare.
    """
    stamps = [_seconds(m.header.stamp) for m in messages]
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    typical = statistics.median(gaps)
    kept = [gap for gap in gaps if 0.0 < gap <= 1.5 * typical]
    assert len(kept) >= 0.8 * len(gaps), f'irregular stamps: {gaps}'
    return 1.0 / statistics.fmean(kept)


def _start_sim(ros: RosHarness, param_files: tuple = (), ros_args: tuple = (), **params):
    """Start sim_world with the shipped configs and `params` for the sim_world node.

    The overrides go in a node-keyed file after sim_world.yaml: ROS lets a node-keyed file
    entry win over a `-p` (which is `/**`-keyed), whatever the order.
    """
    overrides = ros.tmp_path / f'sim_world_overrides_{len(ros.processes)}.yaml'
    overrides.write_text(yaml.safe_dump(
        {'sim_world': {'ros__parameters': {'scenario': 'env1', **params}}}))
    return ros.start('follower_drivers', 'sim_world', with_robot_yaml=True,
                     param_files=DRIVER_CONFIGS + (overrides,) + tuple(param_files),
                     ros_args=tuple(ros_args))


def _clock_time(clock: list) -> float:
    return _seconds(clock[-1].clock) if clock else -1.0


def test_sim_world_publishes_the_robot_topics_and_ground_truth_at_their_sim_rates(
        ros: RosHarness) -> None:
    clock = ros.subscribe('/clock', Clock)
    images = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    left = ros.subscribe('/range/left', Range, qos_profile_sensor_data)
    right = ros.subscribe('/range/right', Range, qos_profile_sensor_data)
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    truth = ros.subscribe('/sim/ground_truth/odom', Odometry)
    ball = ros.subscribe('/sim/ground_truth/ball', PointStamped)
    collision = ros.subscribe('/sim/collision', Bool)
    clearance = ros.subscribe('/sim/min_clearance', Float64)
    topdown = ros.subscribe('/sim/topdown', Image)
    sim = _start_sim(ros, real_time_factor=2.0)
    for received in (images, left, right, encoders, truth, ball, collision, clearance, topdown,
                     clock):                                  # each is matched on its own
        ros.wait_for_messages(received, 1, timeout=30.0)
    start = _clock_time(clock)
    assert ros.spin_until(lambda: _clock_time(clock) >= start + 3.0, 30.0), sim.output()

    assert _sim_rate(images) == pytest.approx(15.0, rel=0.1)
    assert _sim_rate(left) == pytest.approx(10.0, rel=0.1)
    assert _sim_rate(right) == pytest.approx(10.0, rel=0.1)
    assert _sim_rate(encoders) == pytest.approx(50.0, rel=0.1)
    assert _sim_rate(truth) == pytest.approx(50.0, rel=0.1)

    image = images[-1]
    assert (image.width, image.height, image.encoding) == (320, 240, 'bgr8')
    assert image.header.frame_id == 'camera_link'
    for sonar, frame in ((left[-1], 'sonar_left_link'), (right[-1], 'sonar_right_link')):
        assert sonar.header.frame_id == frame
        assert sonar.radiation_type == Range.ULTRASOUND
        assert (sonar.field_of_view, sonar.min_range, sonar.max_range) == pytest.approx(
            (0.26, 0.02, 4.0))
    for reading in (m.range for m in left + right):     # REP 117
        assert math.isnan(reading) or math.isinf(reading) or 0.02 <= reading <= 4.0
    assert sum(math.isfinite(m.range) for m in left + right) > 0, 'no echo at all in env1'
    assert list(encoders[-1].name) == ['left_wheel_joint', 'right_wheel_joint']
    assert all(p == int(p) and p >= 0 for p in encoders[-1].position)   # raw counters
    assert (truth[-1].header.frame_id, truth[-1].child_frame_id) == ('world', 'base_link')
    assert ball[-1].header.frame_id == 'world'
    assert collision and collision[-1].data is False
    assert clearance and clearance[-1].data > 0.0
    assert topdown, 'no /sim/topdown image while subscribed'
    assert topdown[-1].encoding == 'bgr8' and topdown[-1].width >= 100
    assert len(clock) > 100 and all(_seconds(a.clock) <= _seconds(b.clock)
                                    for a, b in zip(clock, clock[1:]))


def _pose(odom: Odometry) -> tuple[float, float, float]:
    q = odom.pose.pose.orientation
    return (odom.pose.pose.position.x, odom.pose.pose.position.y,
            2.0 * math.atan2(q.z, q.w))


def test_wheel_commands_drive_the_robot_forward_and_a_stale_command_stops_it(
        ros: RosHarness) -> None:
    clock = ros.subscribe('/clock', Clock)
    truth = ros.subscribe('/sim/ground_truth/odom', Odometry)
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    command = ros.publisher('/wheel/command', JointState)
    sim = _start_sim(ros, real_time_factor=2.0)
    # Each topic is matched on its own: wait for every one this test reads (CI once saw
    # /wheel/encoders flowing while no ground-truth odom had arrived yet).
    for received in (encoders, truth, clock):
        ros.wait_for_messages(received, 1, timeout=30.0)
    ros.wait_for_subscribers(command)

    # No command: the robot stays where it is.
    start = _clock_time(clock)
    assert ros.spin_until(lambda: _clock_time(clock) >= start + 1.0, 20.0), sim.output()
    x0, y0, theta0 = _pose(truth[-1])
    ticks0 = list(encoders[-1].position)
    assert math.hypot(x0 - _pose(truth[0])[0], y0 - _pose(truth[0])[1]) < 0.005

    # Equal positive wheel speeds for ~1 s of sim time: ticks grow, the robot moves forward.
    start = _clock_time(clock)
    while _clock_time(clock) < start + 1.0:
        command.publish(JointState(name=['left_wheel_joint', 'right_wheel_joint'],
                                   velocity=[6.0, 6.0]))
        ros.spin_for(0.05)
    x1, y1, _ = _pose(truth[-1])
    ticks1 = list(encoders[-1].position)
    forward = (x1 - x0) * math.cos(theta0) + (y1 - y0) * math.sin(theta0)
    assert forward > 0.1, (x0, y0, x1, y1, sim.output())        # 6 rad/s * R ~ 0.2 m/s
    assert abs(-(x1 - x0) * math.sin(theta0) + (y1 - y0) * math.cos(theta0)) < 0.05
    assert all(new > old for new, old in zip(ticks1, ticks0)), (ticks0, ticks1)

    # Commands stop: after command_timeout (0.5 s sim) the wheels stop and so does the robot.
    stop_wait = _clock_time(clock)
    assert ros.spin_until(lambda: _clock_time(clock) >= stop_wait + 1.0, 20.0)
    x2, y2, _ = _pose(truth[-1])
    settle = _clock_time(clock)
    assert ros.spin_until(lambda: _clock_time(clock) >= settle + 1.0, 20.0)
    x3, y3, _ = _pose(truth[-1])
    assert math.hypot(x3 - x2, y3 - y2) < 0.005, 'robot kept moving without commands'
    assert 'no wheel command for' in sim.output()


def test_real_time_factor_params_file_and_end_of_run_summary(ros: RosHarness, tmp_path) -> None:
    camera_yaml = tmp_path / 'camera_5hz.yaml'
    camera_yaml.write_text('camera:\n  ros__parameters:\n    frame_rate: 5.0\n')
    summary = tmp_path / 'summary.json'
    clock = ros.subscribe('/clock', Clock)
    images = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    # Half real time: the pacing, not the CPU, sets the rate (no speed assert on a busy machine).
    sim = _start_sim(ros, param_files=(camera_yaml,), real_time_factor=0.5, duration=24.0,
                     summary_file=str(summary))
    ros.wait_for_messages(clock, 1, timeout=30.0)
    ros.spin_for(0.3)
    wall0, sim0 = time.monotonic(), _clock_time(clock)
    ros.spin_for(2.0)
    wall1, sim1 = time.monotonic(), _clock_time(clock)
    assert 0.3 <= (sim1 - sim0) / (wall1 - wall0) <= 0.6, (sim0, sim1, sim.output())
    # The in-process camera read its own section of the process's --params-file.
    assert _sim_rate(images) == pytest.approx(5.0, rel=0.1)

    (result,) = ros.set_parameters('sim_world', {'real_time_factor': 20.0})   # finish quickly
    assert result.successful, result.reason
    assert sim.wait(timeout=90.0) == 0, sim.output()
    assert 'scenario finished' in sim.output()
    result = json.loads(summary.read_text())
    assert result['duration'] == pytest.approx(24.0, abs=0.02)
    assert {'collisions', 'min_clearance', 'final_ball_distance', 'path_length',
            'ball_reached'} <= set(result)
    assert result['collisions'] == 0 and result['path_length'] < 0.01   # nobody drove it


def _status(name: str, level: bytes) -> DiagnosticArray:
    return DiagnosticArray(status=[DiagnosticStatus(name=name, level=level, message='test')])


def test_the_world_holds_still_until_the_graph_reports_ready(ros: RosHarness, tmp_path) -> None:
    """start_when_ready: the clock runs and the sensors report, the world does not move until
    the listed diagnostics statuses are OK; its run then takes its own duration from there."""
    summary = tmp_path / 'summary.json'
    clock = ros.subscribe('/clock', Clock)
    ball = ros.subscribe('/sim/ground_truth/ball', PointStamped)
    images = ros.subscribe('/camera/image_raw', Image, qos_profile_sensor_data)
    diagnostics = ros.publisher('/diagnostics', DiagnosticArray)
    # env1's ball leaves its start at 2 s of world time; the run lasts 3 s of world time.
    sim = _start_sim(ros, real_time_factor=4.0, duration=3.0, summary_file=str(summary),
                     start_when_ready='planner, pi_controller')
    ros.wait_for_subscribers(diagnostics)
    ros.wait_for_messages(clock, 1, timeout=30.0)
    # The camera's images and the ground truth match on their own discovery, which can take
    # longer than the 1 s of wall time that 4 s of clock last here: wait for them (the world
    # holds meanwhile).
    ros.wait_for_messages(images, 1, timeout=30.0)
    ros.wait_for_messages(ball, 1, timeout=30.0)
    state = {'planner': DiagnosticStatus.WARN}
    ros.node.create_timer(0.1, lambda: diagnostics.publish(_status('planner', state['planner'])))
    assert ros.spin_until(lambda: _clock_time(clock) >= 4.0, 30.0), sim.output()
    assert sim.returncode is None, sim.output()          # 4 s of clock, no end of a 3 s run
    assert images, 'the sensors report while the world holds'
    assert {(m.point.x, m.point.y) for m in ball} == {(ball[0].point.x, ball[0].point.y)}
    state['planner'] = DiagnosticStatus.OK                # one of the two is not enough
    assert ros.spin_until(lambda: _clock_time(clock) >= 6.0, 30.0), sim.output()
    assert sim.returncode is None, sim.output()
    ros.node.create_timer(0.1, lambda: diagnostics.publish(
        _status('pi_controller', DiagnosticStatus.OK)))
    assert ros.spin_until(lambda: sim.returncode is not None, 60.0), sim.output()
    assert sim.returncode == 0, sim.output()
    assert 'graph ready after holding' in sim.output()
    result = json.loads(summary.read_text())
    assert result['start_time'] >= 6.0 and result['duration'] == pytest.approx(3.0, abs=0.02)
    start = result['start_time']
    moved = [m for m in ball if (m.point.x, m.point.y) != (ball[0].point.x, ball[0].point.y)]
    assert moved and _seconds(moved[0].header.stamp) >= start + 2.0 - 0.05   # world time 2 s


def test_a_graph_that_never_reports_ready_starts_after_ready_timeout(
        ros: RosHarness, tmp_path) -> None:
    summary = tmp_path / 'summary.json'
    sim = _start_sim(ros, real_time_factor=4.0, duration=1.0, summary_file=str(summary),
                     start_when_ready='planner', ready_timeout=2.0)
    assert sim.wait(timeout=60.0) == 0, sim.output()
    assert 'without an OK status from planner (ready_timeout)' in sim.output()
    assert json.loads(summary.read_text())['start_time'] == pytest.approx(2.0, abs=0.02)


def test_the_mock_drivers_report_ok_at_most_once_a_second_and_the_world_can_wait_for_them(
        ros: RosHarness, tmp_path) -> None:
    """The in-process camera, ultrasonic and motor_driver report their (simulated) devices on
    diagnostics like the real drivers: OK, so start_when_ready can list them, and on change or
    once a second of simulated time, not with every reading."""
    summary = tmp_path / 'summary.json'
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    clock = ros.subscribe('/clock', Clock)
    sim = _start_sim(ros, real_time_factor=4.0, duration=2.0, summary_file=str(summary),
                     start_when_ready='camera, ultrasonic, motor_driver, probe',
                     ready_timeout=60.0)
    # The probe's own status holds the world until this probe hears the three drivers.
    ros.wait_for_publishers('/diagnostics', count=3)
    gate = ros.publisher('/diagnostics', DiagnosticArray)
    ros.wait_for_subscribers(gate)
    ros.node.create_timer(0.1, lambda: gate.publish(_status('probe', DiagnosticStatus.OK)))
    assert ros.spin_until(lambda: sim.returncode is not None, 60.0), sim.output()
    assert sim.returncode == 0, sim.output()
    assert 'graph ready after holding' in sim.output(), sim.output()   # all four were OK
    assert json.loads(summary.read_text())['start_time'] < 60.0
    ros.spin_for(0.2)
    statuses = {}
    for array in diagnostics:
        for status in array.status:
            if status.name != 'probe':
                statuses.setdefault(status.name, []).append(status)
    assert {'camera', 'ultrasonic', 'motor_driver'} <= set(statuses), statuses.keys()
    span = _clock_time(clock)
    for name in ('camera', 'ultrasonic', 'motor_driver'):
        assert statuses[name][-1].level == DiagnosticStatus.OK, statuses[name][-1]
        assert statuses[name][-1].hardware_id.startswith('simulated'), statuses[name][-1]
        # Matched late, so fewer: never more than one a simulated second plus the changes.
        changes = sum(1 for a, b in zip(statuses[name], statuses[name][1:])
                      if (a.level, a.message) != (b.level, b.message))
        assert len(statuses[name]) <= span + 2 + 2 * changes, (name, len(statuses[name]))


def test_unknown_scenario_exits_1_with_a_clear_message(ros: RosHarness) -> None:
    sim = _start_sim(ros, scenario='no_such_world')
    assert sim.wait(timeout=30.0) == 1, sim.output()
    assert 'no_such_world' in sim.output() and 'cannot start' in sim.output()


def test_in_process_mock_motor_driver_stops_the_simulated_wheels_when_destroyed(
        ros: RosHarness) -> None:
    from follower_drivers.sim_world_node import SimWorldNode, make_mock_drivers
    world_node = SimWorldNode(context=ros.context)
    drivers = make_mock_drivers(world_node, context=ros.context)
    motor = drivers[2]
    for node in (world_node, *drivers):
        ros.executor.add_node(node)
    try:
        command = ros.publisher('/wheel/command', JointState)
        ros.wait_for_subscribers(command)
        world = world_node.world

        def driving() -> bool:
            command.publish(JointState(name=['left_wheel_joint', 'right_wheel_joint'],
                                       velocity=[8.0, 8.0]))
            return min(world.ground_truth().wheel_speeds) > 7.0

        assert ros.spin_until(driving, 20.0), world.ground_truth()
        ros.executor.remove_node(motor)
        motor.destroy_node()
        for _ in range(100):                 # 1 s of physics without any driver
            world.step(0.01)
        assert max(abs(s) for s in world.ground_truth().wheel_speeds) < 0.01
    finally:
        for node in (world_node, *drivers):
            ros.executor.remove_node(node)
            if node is not motor:
                node.destroy_node()


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_a_stop_signal_ends_sim_world_with_status_0_and_no_traceback(
        ros: RosHarness, sig: int) -> None:
    clock = ros.subscribe('/clock', Clock)
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    sim = _start_sim(ros, real_time_factor=2.0)
    for received in (clock, encoders):          # the world and its mock drivers are running
        ros.wait_for_messages(received, 1, timeout=30.0)
    sim.popen.send_signal(sig)
    assert sim.wait(timeout=20.0) == 0, sim.output()
    assert 'Traceback' not in sim.output() and 'RCLError' not in sim.output(), sim.output()


def _sim_per_wall(ros: RosHarness, clock: list, seconds: float) -> float:
    wall0, sim0 = time.monotonic(), _clock_time(clock)
    ros.spin_for(seconds)
    return (_clock_time(clock) - sim0) / (time.monotonic() - wall0)


def test_real_time_factor_is_live_and_the_scenario_is_read_only(ros: RosHarness) -> None:
    clock = ros.subscribe('/clock', Clock)
    sim = _start_sim(ros, real_time_factor=2.0)
    ros.wait_for_messages(clock, 1, timeout=30.0)
    ros.spin_for(0.5)
    # Asked 2: well above 0.5 even on a busy machine (the slower factor is the bound below).
    assert _sim_per_wall(ros, clock, 1.5) > 0.5, sim.output()
    (result,) = ros.set_parameters('sim_world', {'real_time_factor': 0.2})
    assert result.successful, result.reason
    ros.spin_for(0.3)
    assert _sim_per_wall(ros, clock, 2.0) < 0.3, sim.output()   # the pacing never runs ahead

    (result,) = ros.set_parameters('sim_world', {'scenario': 'env2'})
    assert not result.successful and 'read-only' in result.reason.lower()
    (result,) = ros.set_parameters('sim_world', {'ground_truth_rate': 500.0})
    assert not result.successful and 'physics_rate' in result.reason


def test_shortening_the_duration_ends_the_run_with_its_summary(
        ros: RosHarness, tmp_path) -> None:
    summary = tmp_path / 'summary.json'
    clock = ros.subscribe('/clock', Clock)
    sim = _start_sim(ros, real_time_factor=2.0, summary_file=str(summary))   # env1: 60 s
    ros.wait_for_messages(clock, 1, timeout=30.0)
    assert ros.spin_until(lambda: _clock_time(clock) >= 1.0, 30.0), sim.output()
    (result,) = ros.set_parameters('sim_world', {'duration': 2.0})
    assert result.successful, result.reason
    assert sim.wait(timeout=30.0) == 0, sim.output()
    result = json.loads(summary.read_text())
    # Ends at 2 s simulated (or at once if the call arrived later), not after env1's 60 s.
    assert 2.0 - 0.02 <= result['duration'] < 10.0, result
    assert result['ball_reached'] is (result['final_ball_distance'] < REACH_DISTANCE)


def test_sim_topics_follow_the_namespace_and_clock_stays_global(ros: RosHarness) -> None:
    clock = ros.subscribe('/clock', Clock)
    truth = ros.subscribe('/robot1/sim/ground_truth/odom', Odometry)
    collision = ros.subscribe('/robot1/sim/collision', Bool)
    sim = _start_sim(ros, ros_args=('-r', '__ns:=/robot1'))
    for received in (clock, truth, collision):
        ros.wait_for_messages(received, 1, timeout=30.0)
    assert ros.node.count_publishers('/sim/ground_truth/odom') == 0, sim.output()
    assert (truth[-1].header.frame_id, truth[-1].child_frame_id) == ('world', 'base_link')


@pytest.mark.parametrize('text, words', [
    ('', 'empty'),
    ('duration: 10.0\nrobot: {start: {x: 9.0, y: 0.0}}\n', 'robot.start'),
    ('duration: 10.0\nobstacles: [{centre: [1.0, 5.0], size: [0.2, 0.2]}]\n', 'obstacles[0]'),
    ('duration: 10.0\nball: {path: {waypoints: [[1.0, 0.0], [1.0, -4.0]]}}\n',
     'ball.path.waypoints[1]'),
], ids=['empty', 'robot', 'obstacle', 'ball'])
def test_a_bad_scenario_file_exits_1_with_one_line(ros: RosHarness, tmp_path, text: str,
                                                   words: str) -> None:
    path = tmp_path / 'bad_world.yaml'
    path.write_text(text)
    sim = _start_sim(ros, scenario=str(path))
    assert sim.wait(timeout=30.0) == 1, sim.output()
    lines = [line for line in sim.output().splitlines() if line.strip()]
    assert len(lines) == 1, sim.output()
    assert 'cannot start' in lines[0] and words in lines[0] and 'bad_world.yaml' in lines[0]
