"""The ros2 command-line stand-in (scripts/bin/ros2 -> tools/ros2lite) against a live graph.

The CLI runs as a subprocess on the test's ROS domain while the probe node is spun in the test,
so that it can discover the probe's topics and answer its parameter services. The second half
runs it against the simulated follower graph and compares its output with what the real
ros2cli 0.32 printed against the same graph (test/data/ros2cli_outputs/, see its README):
the same lines once the values that vary between runs (numbers, stamps, GIDs) are normalised,
and the same exit status.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass

import pytest
import yaml
from conftest import ROOT, RosHarness, _next_domain
from geometry_msgs.msg import PointStamped, PoseStamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rcl_interfaces.srv import ListParameters
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, Range
from std_msgs.msg import Bool, String

BIN = ROOT / 'scripts' / 'bin'
REFERENCE = ROOT / 'test' / 'data' / 'ros2cli_outputs'
# s a CLI process may take to exit after Ctrl-C before it is killed: tearing down a DDS
# participant takes seconds when both cores are busy (issue 8 item 7).
CTRL_C_EXIT_TIMEOUT = 30.0


@dataclass
class CliResult:
    returncode: int
    stdout: str
    stderr: str

    def __str__(self) -> str:
        return (f'exit {self.returncode}\n--- stdout ---\n{self.stdout}\n'
                f'--- stderr ---\n{self.stderr}')


def _env(ros: RosHarness) -> dict[str, str]:
    return dict(ros.env, PATH=f"{BIN}{os.pathsep}{ros.env.get('PATH', '')}")


class CliProcess:
    """`ros2 <args>` started on the test's domain, output in files (no pipe can fill up)."""

    _count = 0

    def __init__(self, ros: RosHarness, *args: str) -> None:
        CliProcess._count += 1
        self.ros = ros
        self.out_path = ros.tmp_path / f'cli_{CliProcess._count}.out'
        self.err_path = ros.tmp_path / f'cli_{CliProcess._count}.err'
        with self.out_path.open('wb') as out, self.err_path.open('wb') as err:
            self.popen = subprocess.Popen(['ros2', *args], env=_env(ros), stdout=out,
                                          stderr=err, stdin=subprocess.DEVNULL)

    def stdout(self) -> str:
        return self.out_path.read_text(encoding='utf-8', errors='replace')

    def finish(self, timeout: float = 30.0) -> CliResult:
        """Spin the probe node until the command exits by itself (killed after timeout s)."""
        self.ros.spin_until(lambda: self.popen.poll() is not None, timeout)
        if self.popen.poll() is None:
            self.popen.kill()
        self.popen.wait(timeout=5.0)
        return CliResult(self.popen.returncode, self.stdout(),
                         self.err_path.read_text(encoding='utf-8', errors='replace'))


def ros2(ros: RosHarness, *args: str, timeout: float = 30.0) -> CliResult:
    return CliProcess(ros, *args).finish(timeout)


def _probe_name(ros: RosHarness) -> str:
    return ros.node.get_fully_qualified_name()


@pytest.fixture
def sensors(ros: RosHarness) -> RosHarness:
    """The probe publishes /flag (Bool, reliable) and /range/left (Range, best effort) at 10 Hz."""
    flag = ros.publisher('/flag', Bool, 10)
    sonar = ros.publisher('/range/left', Range, qos_profile_sensor_data)

    def tick() -> None:
        flag.publish(Bool(data=True))
        sonar.publish(Range(radiation_type=Range.ULTRASOUND, field_of_view=0.25,
                            min_range=0.02, max_range=4.0, range=1.5))

    ros.node.create_timer(0.1, tick)
    return ros


def test_topic_list_type_and_info_show_the_probe_publishers(sensors: RosHarness) -> None:
    listing = ros2(sensors, 'topic', 'list', '-t')
    assert listing.returncode == 0, listing
    lines = listing.stdout.splitlines()
    assert '/flag [std_msgs/msg/Bool]' in lines, listing
    assert '/range/left [sensor_msgs/msg/Range]' in lines, listing

    type_ = ros2(sensors, 'topic', 'type', '/flag')
    assert type_.stdout.splitlines() == ['std_msgs/msg/Bool'], type_

    info = ros2(sensors, 'topic', 'info', '/range/left', '-v')
    assert info.returncode == 0, info
    assert 'Type: sensor_msgs/msg/Range' in info.stdout
    assert 'Publisher count: 1' in info.stdout
    assert 'Reliability: BEST_EFFORT' in info.stdout, info
    assert f'Node name: {_probe_name(sensors).lstrip("/")}' in info.stdout, info

    unknown = ros2(sensors, 'topic', 'info', '/no_such_topic', '--spin-time', '1')
    assert unknown.returncode == 1 and "Unknown topic '/no_such_topic'" in unknown.stderr


def test_echo_once_prints_fields_of_best_effort_and_reliable_topics(sensors: RosHarness) -> None:
    # A reliable subscription would never match the best-effort sonar: echo must adapt its QoS.
    sonar = ros2(sensors, 'topic', 'echo', '/range/left', '--once')
    assert sonar.returncode == 0, sonar
    assert 'range: 1.5\n' in sonar.stdout and 'max_range: 4.0\n' in sonar.stdout, sonar
    assert 'header:\n  stamp:\n    sec: 0\n' in sonar.stdout, sonar
    assert sonar.stdout.endswith('---\n') and sonar.stdout.count('---') == 1, sonar

    flag = ros2(sensors, 'topic', 'echo', '/flag', 'std_msgs/msg/Bool', '--once')
    assert flag.returncode == 0 and flag.stdout == 'data: true\n---\n', flag


def test_echo_no_arr_prints_image_data_as_its_length(ros: RosHarness) -> None:
    camera = ros.publisher('/camera/image_raw', Image, qos_profile_sensor_data)
    frame = Image(height=240, width=320, encoding='bgr8', step=960, data=bytes(230400))
    ros.node.create_timer(0.1, lambda: camera.publish(frame))
    result = ros2(ros, 'topic', 'echo', '/camera/image_raw', '--once', '--no-arr')
    assert result.returncode == 0, result
    assert "data: '<sequence type: uint8, length: 230400>'" in result.stdout, result
    assert 'encoding: bgr8\n' in result.stdout and len(result.stdout) < 500, result


def test_hz_reports_the_publish_rate_and_ctrl_c_exits_2_quietly(sensors: RosHarness) -> None:
    hz = CliProcess(sensors, 'topic', 'hz', '/flag')
    rates = re.compile(r'average rate: ([0-9.]+)\n\tmin: [0-9.]+s max: [0-9.]+s '
                       r'std dev: [0-9.]+s window: (\d+)')
    assert sensors.spin_until(lambda: len(rates.findall(hz.stdout())) >= 3, 30.0), \
        hz.finish(0.0)
    hz.popen.send_signal(signal.SIGINT)
    result = hz.finish(CTRL_C_EXIT_TIMEOUT)
    assert result.returncode == 2, result   # ros2cli: rc = signal.SIGINT
    assert 'Traceback' not in result.stderr, result
    rate, window = rates.findall(result.stdout)[-1]
    assert 8.0 <= float(rate) <= 12.0, result
    assert int(window) >= 20, result


def test_pub_once_reaches_a_subscriber_and_bad_fields_are_named(ros: RosHarness) -> None:
    received = ros.subscribe('/chatter', String)
    result = ros2(ros, 'topic', 'pub', '--once', '/chatter', 'std_msgs/msg/String',
                  '{data: hello}')
    assert result.returncode == 0, result
    assert [m.data for m in ros.wait_for_messages(received, 1)] == ['hello']

    bad = ros2(ros, 'topic', 'pub', '--once', '/chatter', 'std_msgs/msg/String', '{dta: x}')
    assert bad.returncode == 1, bad
    assert bad.stderr.startswith('Failed to populate field: ') and "'dta'" in bad.stderr, bad
    wrong_type = ros2(ros, 'topic', 'pub', '/chatter', 'std_msgs/msg/Nope', '{}')
    assert wrong_type.returncode == 1, wrong_type
    assert wrong_type.stderr == 'The passed message type is invalid\n', wrong_type


def test_node_list_and_info_show_the_probe(sensors: RosHarness) -> None:
    listing = ros2(sensors, 'node', 'list')
    assert listing.returncode == 0, listing
    assert _probe_name(sensors) in listing.stdout.splitlines(), listing
    assert '_ros2cli' not in listing.stdout  # the CLI's own node is hidden

    info = ros2(sensors, 'node', 'info', _probe_name(sensors))
    assert info.returncode == 0, info
    publishers = info.stdout.split('  Publishers:\n')[1].split('  Service Servers:')[0]
    assert '    /flag: std_msgs/msg/Bool\n' in publishers, info
    assert f'{_probe_name(sensors)}/set_parameters: rcl_interfaces/srv/SetParameters' \
        in info.stdout, info


def test_param_list_get_set_describe_dump(ros: RosHarness) -> None:
    descriptor = ParameterDescriptor(
        description='proportional gain, 1/s, 0 to 2',
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=2.0, step=0.0)])
    ros.node.declare_parameter('kp', 0.5, descriptor)
    node = _probe_name(ros)

    listing = ros2(ros, 'param', 'list', node)
    assert listing.returncode == 0 and '  kp' in listing.stdout.splitlines(), listing
    get = ros2(ros, 'param', 'get', node, 'kp')
    assert get.stdout == 'Double value is: 0.5\n', get

    ok = ros2(ros, 'param', 'set', node, 'kp', '1.5')
    assert ok.returncode == 0 and ok.stdout == 'Set parameter successful\n', ok
    assert ros.node.get_parameter('kp').value == 1.5
    out_of_range = ros2(ros, 'param', 'set', node, 'kp', '5.0')
    assert out_of_range.returncode == 0, out_of_range   # ros2param 0.32 exits 0 here
    assert out_of_range.stderr.startswith('Setting parameter failed: '), out_of_range
    assert out_of_range.stdout == '', out_of_range
    assert ros.node.get_parameter('kp').value == 1.5
    wrong_type = ros2(ros, 'param', 'set', node, 'kp', '1')
    assert wrong_type.returncode == 0, wrong_type
    assert wrong_type.stderr.startswith('Setting parameter failed: Wrong parameter type'), \
        wrong_type

    describe = ros2(ros, 'param', 'describe', node, 'kp')
    assert describe.stdout.splitlines() == [
        'Parameter name: kp', '  Type: double',
        '  Description: proportional gain, 1/s, 0 to 2', '  Constraints:',
        '    Min value: 0.0', '    Max value: 2.0'], describe

    dump = ros2(ros, 'param', 'dump', node)
    assert f'{node}:\n  ros__parameters:\n' in dump.stdout and '    kp: 1.5\n' in dump.stdout

    missing = ros2(ros, 'param', 'get', '/no_such_node', 'kp', '--spin-time', '1')
    assert missing.returncode == 1 and missing.stderr == 'Node not found\n', missing
    not_declared = ros2(ros, 'param', 'get', node, 'no_such_parameter')
    assert (not_declared.returncode, not_declared.stdout, not_declared.stderr) == \
        (1, '', 'Parameter not set\n'), not_declared
    undescribed = ros2(ros, 'param', 'describe', node, 'no_such_parameter')
    assert (undescribed.returncode, undescribed.stdout) == (0, ''), undescribed


def test_run_execs_workspace_executables_and_rejects_unknown_ones(ros: RosHarness) -> None:
    helped = ros2(ros, 'run', 'follower_bringup', 'launch_nodes', '--help')
    assert helped.returncode == 0 and 'usage: launch_nodes' in helped.stdout, helped
    unknown = ros2(ros, 'run', 'no_such_package', 'x')
    assert unknown.returncode == 1, unknown
    assert unknown.stderr.strip() == "Package 'no_such_package' not found"
    no_exe = ros2(ros, 'run', 'follower_bringup', 'no_such_executable')
    assert no_exe.returncode == 1 and no_exe.stderr.strip() == 'No executable found'


def test_pub_fills_nested_fields_from_yaml_and_bad_values_name_the_field(
        ros: RosHarness) -> None:
    received = ros.subscribe('/pose', PoseStamped)
    result = ros2(ros, 'topic', 'pub', '--once', '/pose', 'geometry_msgs/msg/PoseStamped',
                  '{header: {frame_id: odom}, pose: {position: {x: 1, y: -2.5}}}')
    assert result.returncode == 0, result
    pose = ros.wait_for_messages(received, 1)[0]
    assert pose.header.frame_id == 'odom'
    assert (pose.pose.position.x, pose.pose.position.y) == (1.0, -2.5)
    bad = ros2(ros, 'topic', 'pub', '--once', '/pose', 'geometry_msgs/msg/PoseStamped',
               '{pose: {position: {x: far}}}')
    assert bad.returncode == 1 and 'pose.position.x' in bad.stderr, bad


def test_usage_errors_show_the_verbs_usage_and_exit_2(ros: RosHarness) -> None:
    result = ros2(ros, 'topic', 'echo', '--bogus', '/x')
    assert result.returncode == 2, result
    assert result.stderr.startswith('usage: ros2 topic echo '), result
    assert result.stderr.endswith('ros2 topic echo: error: unrecognized arguments: --bogus\n')
    bad_value = ros2(ros, 'topic', 'hz', '/x', '--window', 'ten')
    assert bad_value.returncode == 2 and bad_value.stderr.startswith('usage: ros2 topic hz ')


def test_interface_show_prints_nested_definitions_like_ros2interface(ros: RosHarness) -> None:
    result = ros2(ros, 'interface', 'show', 'geometry_msgs/msg/PointStamped')
    assert result.returncode == 0, result
    assert result.stdout == (REFERENCE / 'iface.txt').read_text(encoding='utf-8'), result
    bare = ros2(ros, 'interface', 'show', '--no-comments', 'sensor_msgs/msg/Range')
    assert '# Single range reading' not in bare.stdout, bare
    assert 'uint8 ULTRASOUND=0\n' in bare.stdout, bare
    assert '\tbuiltin_interfaces/Time stamp\n\t\tint32 sec\n' in bare.stdout, bare
    service = ros2(ros, 'interface', 'show', 'rcl_interfaces/srv/GetParameters')
    assert '\n---\n' in service.stdout and '\tfloat64 double_value\n' in service.stdout
    unknown = ros2(ros, 'interface', 'show', 'geometry_msgs/msg/Nope')
    assert unknown.returncode == 1 and 'Could not find the interface' in unknown.stderr
    listing = ros2(ros, 'interface', 'list')
    lines = listing.stdout.splitlines()
    assert lines[0] == 'Messages:' and '    geometry_msgs/msg/PointStamped' in lines, listing
    assert 'Services:' in lines and '    rcl_interfaces/srv/GetParameters' in lines


def test_service_list_type_and_call(ros: RosHarness) -> None:
    ros.node.declare_parameter('kp', 0.5)
    node = _probe_name(ros)
    listing = ros2(ros, 'service', 'list', '-t')
    assert listing.returncode == 0, listing
    assert f'{node}/get_parameters [rcl_interfaces/srv/GetParameters]' in \
        listing.stdout.splitlines(), listing
    type_ = ros2(ros, 'service', 'type', f'{node}/set_parameters')
    assert type_.stdout == 'rcl_interfaces/srv/SetParameters\n', type_
    unknown = ros2(ros, 'service', 'type', '/no_such_service', '--spin-time', '1')
    assert (unknown.returncode, unknown.stdout, unknown.stderr) == (1, '', ''), unknown

    call = ros2(ros, 'service', 'call', f'{node}/get_parameters',
                'rcl_interfaces/srv/GetParameters', '{names: [kp]}')
    assert call.returncode == 0, call
    output = call.stdout.removeprefix('waiting for service to become available...\n')
    request, response = output.split('\n\nresponse:\n')
    assert request == ("requester: making request: "
                       "rcl_interfaces.srv.GetParameters_Request(names=['kp'])"), call
    assert response.startswith('rcl_interfaces.srv.GetParameters_Response(values=['
                               'rcl_interfaces.msg.ParameterValue(type=3, '), call
    assert 'double_value=0.5' in response and response.endswith(')\n\n'), call
    bad = ros2(ros, 'service', 'call', f'{node}/get_parameters',
               'rcl_interfaces/srv/GetParameters', '{nams: [kp]}')
    assert bad.returncode == 1 and bad.stderr.startswith('Failed to populate field: '), bad


def test_run_reports_a_failing_executable_like_ros2run(ros: RosHarness) -> None:
    result = ros2(ros, 'run', 'follower_bringup', 'launch_nodes', 'planner', '--bogus')
    assert result.returncode == 2, result
    assert result.stdout.endswith('[ros2run]: Process exited with failure 2\n'), result
    assert 'unrecognized arguments: --bogus' in result.stderr, result


# -- against the simulated follower graph, compared with the real CLI's recordings ----------
_GID = re.compile(r'^GID: [0-9a-f.]+$', re.MULTILINE)
_HASH = re.compile(r'RIHS01_[0-9a-f]{64}')
_NUMBER = re.compile(r'(?<![\w.])-?\d+(\.\d+)?(e[-+]?\d+)?(?![\d.])')
_LOST = re.compile(r'A message was lost!!!\n\ttotal count change:\d+\n\ttotal count: \d+---\n')


def normalise(text: str) -> str:
    """The text with what varies between runs replaced: numbers, booleans, GIDs, hashes."""
    text = _LOST.sub('', text)
    text = _GID.sub('GID: <gid>', text)
    text = _HASH.sub('<hash>', text)
    text = re.sub(r'\b(true|false)\b', '<bool>', text)
    return _NUMBER.sub('<n>', text)


def reference(name: str) -> str:
    return (REFERENCE / name).read_text(encoding='utf-8')


def first_block(text: str) -> str:
    """The first message of a recorded `topic echo` (up to and with its '---')."""
    return _LOST.sub('', text).split('---\n')[0] + '---\n'


@pytest.fixture(scope='module')
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RosHarness]:
    """The simulated follower graph (the `sim` launcher, env1) for the whole module."""
    harness = RosHarness(_next_domain(), tmp_path_factory.mktemp('graph'))
    try:
        harness.start('follower_bringup', 'sim', args=(
            '--scenario', 'env1', '--duration', '3600', '--no-video',
            '--output', str(harness.tmp_path / 'run')))
        detections = harness.subscribe('/ball/detection', PointStamped, qos_profile_sensor_data)
        nodes = {'sim_world', 'camera', 'ball_detector', 'planner', 'pi_controller', 'odometry'}
        assert harness.spin_until(lambda: nodes <= set(harness.node.get_node_names()), 60.0), \
            harness.process_outputs()
        harness.wait_for_messages(detections, 1, timeout=60.0)
        yield harness
    finally:
        harness.close()


@pytest.mark.parametrize('topic, recording', [
    ('/ball/detection', 'echo_det.txt'), ('/cmd_vel', 'echo_cmd.txt'),
    ('/range/left', 'range.txt'), ('/odom', 'odom.txt'), ('/ball/close', 'e_ball_close.txt'),
    ('/camera/image_raw', 'e_camera_image_raw.txt'), ('/clock', 'e_clock.txt'),
    ('/sim/collision', 'e_sim_collision.txt'), ('/sim/min_clearance', 'e_sim_min_clearance.txt'),
    ('/wheel/command', 'e_wheel_command.txt'), ('/wheel/encoders', 'e_wheel_encoders.txt')])
def test_echo_once_prints_what_the_real_cli_printed(graph: RosHarness, topic: str,
                                                    recording: str) -> None:
    result = ros2(graph, 'topic', 'echo', topic, '--once')
    assert result.returncode == 0, result
    assert normalise(result.stdout) == normalise(first_block(reference(recording))), result


def test_echo_csv_flow_style_timeout_and_no_str(graph: RosHarness) -> None:
    recorded = yaml.safe_load(first_block(reference('range.txt')).rstrip('-\n'))
    flow = ros2(graph, 'topic', 'echo', '/range/left', '--once', '--flow-style')
    assert flow.returncode == 0 and flow.stdout.count('\n') == 2, flow   # one line and '---'
    flow_data = yaml.safe_load(flow.stdout.split('\n')[0])
    assert list(flow_data) == list(recorded) and list(flow_data['header']) == ['stamp', 'frame_id']

    csv = ros2(graph, 'topic', 'echo', '/range/left', '--once', '--csv')
    assert csv.returncode == 0, csv
    fields = csv.stdout.rstrip('\n').split(',')
    assert len(fields) == 9 and fields[2] == 'sonar_left_link' and '---' not in csv.stdout, csv
    assert [float(v) for v in fields[3:6]] == [
        recorded['radiation_type'], recorded['field_of_view'], recorded['min_range']], csv

    no_str = ros2(graph, 'topic', 'echo', '/range/left', '--once', '--no-arr', '--no-str')
    assert "frame_id: '<string length: <15>>'" in no_str.stdout, no_str
    command = ros2(graph, 'topic', 'echo', '/wheel/command', '--once', '--no-str', '--no-arr')
    assert "frame_id: '<string length: <0>>'" in command.stdout, command
    assert "name: '<sequence type: string, length: 2>'" in command.stdout, command

    nothing = ros2(graph, 'topic', 'echo', '/nobody_publishes', 'std_msgs/msg/Bool',
                   '--timeout', '2', '--spin-time', '1', '--no-lost-messages')
    assert (nothing.returncode, nothing.stdout, nothing.stderr) == (0, '', ''), nothing

    field = ros2(graph, 'topic', 'echo', '/odom', '--once', '--field', 'pose.pose.position')
    assert normalise(field.stdout) == 'x: <n>\ny: <n>\nz: <n>\n---\n', field
    sim_time = ros2(graph, 'topic', 'echo', '-s', '/clock', '--once', '--no-daemon')
    assert sim_time.returncode == 0, sim_time
    assert _LOST.sub('', sim_time.stdout).startswith('clock:\n'), sim_time


def test_echo_ctrl_c_exits_2(graph: RosHarness) -> None:
    echo = CliProcess(graph, 'topic', 'echo', '/cmd_vel')
    assert graph.spin_until(lambda: echo.stdout().count('---') >= 2, 30.0), echo.finish(0.0)
    echo.popen.send_signal(signal.SIGINT)
    result = echo.finish(CTRL_C_EXIT_TIMEOUT)
    assert result.returncode == 2 and 'Traceback' not in result.stderr, result
    blocks = result.stdout.split('---\n')[:2]
    assert [normalise(b) for b in blocks] == \
        [normalise(b) for b in reference('echo_cmd.txt').split('---\n')[:2]], result


def test_hz_prints_the_real_clis_lines(graph: RosHarness) -> None:
    hz = CliProcess(graph, 'topic', 'hz', '/camera/image_raw')
    assert graph.spin_until(lambda: hz.stdout().count('average rate') >= 3, 30.0), \
        hz.finish(0.0)
    hz.popen.send_signal(signal.SIGINT)
    result = hz.finish(CTRL_C_EXIT_TIMEOUT)
    assert result.returncode == 2, result
    lines = normalise(result.stdout).splitlines()
    recorded = normalise(reference('hz_cam.txt')).splitlines()
    assert lines[:6] == recorded[:6], result


def test_topic_info_verbose_is_the_real_clis(graph: RosHarness) -> None:
    # Both endpoints are in the graph (the harness sees them) before the CLI is asked. A new
    # process needs a moment to discover them (--spin-time); on a loaded machine 3 s were once
    # not enough for the subscriber, so a CLI run that has not seen it yet is asked again.
    assert graph.spin_until(lambda: graph.node.count_subscribers('/camera/image_raw') >= 1
                            and graph.node.count_publishers('/camera/image_raw') >= 1, 30.0)
    expected = normalise(reference('info_cam.txt'))
    for _ in range(3):
        result = ros2(graph, 'topic', 'info', '-v', '--spin-time', '3', '/camera/image_raw')
        assert result.returncode == 0, result
        if 'Subscription count: 0' not in result.stdout:
            break
    assert normalise(result.stdout) == expected, result


def test_node_info_is_the_real_clis(graph: RosHarness) -> None:
    result = ros2(graph, 'node', 'info', '/planner')
    assert result.returncode == 0, result

    def sections(text: str) -> dict[str, list[str]]:
        found: dict[str, list[str]] = {}
        current = found.setdefault('', [])
        for line in text.splitlines():
            if line.startswith('  ') and not line.startswith('    '):
                current = found.setdefault(line, [])
            else:
                current.append(line)
        return found

    got, recorded = sections(result.stdout), sections(reference('node_info.txt'))
    assert list(got) == list(recorded), result   # same sections, same order
    assert got['  Service Servers:'] == recorded['  Service Servers:'], result
    assert got['  Service Clients:'] == recorded['  Service Clients:'] == [''], result
    for section in ('  Subscribers:', '  Publishers:'):   # the planner may gain topics
        assert set(recorded[section]) <= set(got[section]), result


def test_param_verbs_print_what_the_real_cli_printed(graph: RosHarness) -> None:
    client = graph.node.create_client(ListParameters, '/ball_detector/list_parameters')
    assert graph.spin_until(client.service_is_ready, 15.0)
    future = client.call_async(ListParameters.Request())
    assert graph.spin_until(future.done, 15.0)
    declared = sorted(future.result().result.names)
    listing = ros2(graph, 'param', 'list', '/ball_detector')
    assert listing.stdout.splitlines() == [f'  {name}' for name in declared], listing
    assert set(reference('plist.txt').splitlines()) <= set(listing.stdout.splitlines())

    describe = ros2(graph, 'param', 'describe', '/ball_detector', 'close_radius_px')
    described = re.sub(r'Description: .*', 'Description: <text>', describe.stdout)
    assert normalise(described) == normalise(
        re.sub(r'Description: .*', 'Description: <text>', reference('pdesc.txt'))), describe

    set_ = ros2(graph, 'param', 'set', '/ball_detector', 'close_radius_px', '30.0')
    assert (set_.returncode, set_.stdout) == (0, reference('pset.txt')), set_
    get = ros2(graph, 'param', 'get', '/pi_controller', 'kp_v')
    assert normalise(get.stdout) == normalise(reference('pget.txt')), get

    dump = ros2(graph, 'param', 'dump', '/planner')
    assert dump.stdout.endswith('\n\n'), dump   # print() of the YAML text, as ros2param
    head, recorded_head = dump.stdout.splitlines()[:2], reference('pdump.txt').splitlines()[:2]
    assert head == recorded_head, dump
    recorded_names = {line.split(':')[0] for line in reference('pdump.txt').splitlines()[2:]}
    names = {line.split(':')[0] for line in dump.stdout.splitlines()[2:]}
    assert recorded_names - {''} <= names, dump


def test_pkg_verbs_print_what_the_real_cli_printed(graph: RosHarness) -> None:
    executables = ros2(graph, 'pkg', 'executables', 'follower_drivers')
    assert executables.stdout == reference('pkgexe.txt'), executables
    listing = ros2(graph, 'pkg', 'list')
    packages = listing.stdout.splitlines()
    assert packages == sorted(packages), listing   # one name a line, sorted
    assert set(reference('pkglist.txt').splitlines()) <= set(packages), listing
