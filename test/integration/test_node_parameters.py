"""Every node starts alone, shows its parameters (each described, each in the README's tables),
and does nothing harmful without inputs."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
from geometry_msgs.msg import Twist
from rcl_interfaces.srv import DescribeParameters, ListParameters
from sensor_msgs.msg import JointState

from conftest import REAL_VIDEO, ROOT, RosHarness, package_config

README = (ROOT / 'README.md').read_text(encoding='utf-8')
README_PARAMETERS = set(re.findall(r'^\| `([a-z_0-9]+)` \| `', README, flags=re.MULTILINE))
ROS_OWN = {'use_sim_time', 'start_type_description_service'}
VIDEO = str(REAL_VIDEO)

STANDALONE = [
    ('follower_perception', 'ball_detector', 'ball_detector.yaml', {}),
    ('follower_planner', 'planner', 'planner.yaml', {}),
    ('follower_planner', 'recorder', 'recorder.yaml', {'output_path': '{tmp}/demo.csv'}),
    ('follower_control', 'pi_controller', 'pi_controller.yaml', {}),
    ('follower_drivers', 'odometry', 'odometry.yaml', {}),
    ('follower_drivers', 'camera', 'camera.yaml', {'backend': 'video', 'video_path': VIDEO}),
]


def _call(ros: RosHarness, service_type, name: str, request):
    client = ros.node.create_client(service_type, name)
    assert ros.spin_until(client.service_is_ready, 20.0), \
        f'{name} not available\n' + ros.process_outputs()
    future = client.call_async(request)
    assert ros.spin_until(future.done, 20.0), f'{name} did not answer'
    ros.node.destroy_client(client)
    return future.result()


def _check_parameters(ros: RosHarness, node: str) -> list[str]:
    names = list(_call(ros, ListParameters, f'/{node}/list_parameters',
                       ListParameters.Request()).result.names)
    ours = sorted(set(names) - ROS_OWN)
    assert ours, f'{node} declares no parameters'
    missing = [name for name in ours if name not in README_PARAMETERS]
    assert not missing, f'{node} parameters missing from the README tables: {missing}'
    request = DescribeParameters.Request(names=ours)
    descriptors = _call(ros, DescribeParameters, f'/{node}/describe_parameters',
                        request).descriptors
    undocumented = [d.name for d in descriptors if len(d.description) < 10]
    assert not undocumented, f'{node} parameters without a description: {undocumented}'
    return ours


def _config(package: str, name: str) -> Path:
    return package_config(package, name)


@pytest.mark.parametrize('package,executable,config,params', STANDALONE,
                         ids=[entry[1] for entry in STANDALONE])
def test_node_starts_alone_and_shows_described_parameters(
        ros: RosHarness, package: str, executable: str, config: str, params: dict) -> None:
    params = {name: value.format(tmp=ros.tmp_path) if isinstance(value, str) else value
              for name, value in params.items()}
    process = ros.start(package, executable, with_robot_yaml=True, params=params,
                        param_files=(_config(package, config),))
    assert ros.spin_until(lambda: executable in ros.node.get_node_names(), 20.0), \
        ros.process_outputs()
    _check_parameters(ros, executable)
    assert process.returncode is None, process.output()


def test_sim_world_hosts_the_mock_drivers_with_their_parameters(ros: RosHarness) -> None:
    files = tuple(_config('follower_drivers', name) for name in (
        'sim_world.yaml', 'camera.yaml', 'ultrasonic.yaml', 'motor_driver.yaml'))
    ros.start('follower_drivers', 'sim_world', with_robot_yaml=True, param_files=files,
              node_name='sim_world', params={'exit_at_end': False})
    for node in ('sim_world', 'camera', 'ultrasonic', 'motor_driver'):
        assert ros.spin_until(lambda: node in ros.node.get_node_names(), 20.0), \
            ros.process_outputs()
        _check_parameters(ros, node)


def test_without_inputs_nothing_commands_motion(ros: RosHarness) -> None:
    wheels = ros.subscribe('/wheel/command', JointState)
    twists = ros.subscribe('/cmd_vel', Twist)
    ros.start('follower_planner', 'planner', with_robot_yaml=True,
              param_files=(_config('follower_planner', 'planner.yaml'),))
    ros.start('follower_control', 'pi_controller', with_robot_yaml=True,
              param_files=(_config('follower_control', 'pi_controller.yaml'),))
    ros.wait_for_messages(twists, 3, timeout=30.0)
    ros.wait_for_messages(wheels, 20, timeout=30.0)
    assert all(t.linear.x == 0.0 and t.angular.z == 0.0 for t in twists)
    assert all(list(w.velocity) == [0.0, 0.0] for w in wheels)
