"""The ros2 command-line stand-in (scripts/bin/ros2 -> tools/ros2lite) against a live graph.

The CLI runs as a subprocess on the test's ROS domain while the probe node is spun in the test,
so that it can discover the probe's topics and answer its parameter services.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from dataclasses import dataclass

import pytest
from conftest import ROOT, RosHarness
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, Range
from std_msgs.msg import Bool, String

sys.path.insert(0, str(ROOT / 'tools'))
from ros2lite.msgconv import message_to_dict, set_message_fields  # noqa: E402

BIN = ROOT / 'scripts' / 'bin'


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


def test_hz_reports_the_publish_rate_and_ctrl_c_exits_quietly(sensors: RosHarness) -> None:
    hz = CliProcess(sensors, 'topic', 'hz', '/flag')
    rates = re.compile(r'average rate: ([0-9.]+)\n\tmin: [0-9.]+s max: [0-9.]+s '
                       r'std dev: [0-9.]+s window: (\d+)')
    assert sensors.spin_until(lambda: len(rates.findall(hz.stdout())) >= 3, 30.0), \
        hz.finish(0.0)
    hz.popen.send_signal(signal.SIGINT)
    result = hz.finish(10.0)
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
    assert bad.returncode == 1 and "no field 'dta'" in bad.stderr, bad
    wrong_type = ros2(ros, 'topic', 'pub', '/chatter', 'std_msgs/msg/Nope', '{}')
    assert wrong_type.returncode == 1 and 'std_msgs/msg/Nope' in wrong_type.stderr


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
    assert out_of_range.returncode == 1, out_of_range
    assert out_of_range.stderr.startswith('Set parameter failed'), out_of_range
    assert ros.node.get_parameter('kp').value == 1.5

    describe = ros2(ros, 'param', 'describe', node, 'kp')
    assert describe.stdout.splitlines() == [
        'Parameter name: kp', '  Type: double',
        '  Description: proportional gain, 1/s, 0 to 2', '  Constraints:',
        '    Min value: 0.0', '    Max value: 2.0'], describe

    dump = ros2(ros, 'param', 'dump', node)
    assert f'{node}:\n  ros__parameters:\n' in dump.stdout and '    kp: 1.5\n' in dump.stdout

    missing = ros2(ros, 'param', 'get', '/no_such_node', 'kp', '--spin-time', '1')
    assert missing.returncode == 1 and 'Node not found: /no_such_node' in missing.stderr


def test_run_execs_workspace_executables_and_rejects_unknown_ones(ros: RosHarness) -> None:
    helped = ros2(ros, 'run', 'follower_bringup', 'launch_nodes', '--help')
    assert helped.returncode == 0 and 'usage: launch_nodes' in helped.stdout, helped
    unknown = ros2(ros, 'run', 'no_such_package', 'x')
    assert unknown.returncode == 1, unknown
    assert unknown.stderr.strip() == "Package 'no_such_package' not found"
    no_exe = ros2(ros, 'run', 'follower_bringup', 'no_such_executable')
    assert no_exe.returncode == 1 and no_exe.stderr.strip() == 'No executable found'


def test_yaml_values_fill_nested_messages_and_bad_values_name_the_field() -> None:
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    pose = set_message_fields(PoseStamped(), {'header': {'frame_id': 'odom'},
                                              'pose': {'position': {'x': 1, 'y': -2.5}}})
    assert pose.header.frame_id == 'odom' and pose.pose.position.x == 1.0
    as_dict = message_to_dict(pose)
    assert as_dict['pose']['position'] == {'x': 1.0, 'y': -2.5, 'z': 0.0}

    joints = set_message_fields(JointState(), {'name': ['l', 'r'], 'position': [1, 2.5]})
    assert message_to_dict(joints)['position'] == [1.0, 2.5]
    assert message_to_dict(joints, truncate_length=1)['name'] == ['l', '...']
    with pytest.raises(ValueError, match=r"pose\.position\.x"):
        set_message_fields(PoseStamped(), {'pose': {'position': {'x': 'far'}}})
