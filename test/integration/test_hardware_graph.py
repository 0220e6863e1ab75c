"""`ros2 run follower_bringup robot --board ...` on fake devices: the whole graph runs, as
separate processes and in one process (compose), and Ctrl-C leaves every motor output zero."""
from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, Range

from conftest import ROOT, RosHarness
from follower_core.params_file import PARAMETERS, section_key
from follower_drivers.hw import fake

NODES = {'camera', 'ultrasonic', 'motor_driver', 'odometry', 'ball_detector', 'planner',
         'pi_controller'}


def _video(path: Path) -> Path:
    """Two seconds of a small yellow ball left of centre on a grey floor (looped)."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 15, (320, 240))
    for i in range(30):
        frame = np.full((240, 320, 3), 90, np.uint8)
        cv2.circle(frame, (110 + i, 130), 14, (0, 220, 255), -1)
        writer.write(frame)
    writer.release()
    return path


def _board(tmp_path: Path) -> tuple[Path, fake.FakePwmTree]:
    """The Raspberry Pi 4 board file with its PWM outputs on a fake tree we can read."""
    tree = fake.FakePwmTree(tmp_path / 'pwm', {'pwmchip0': 2},
                            exported=[('pwmchip0', 0), ('pwmchip0', 1)])
    board = yaml.safe_load((ROOT / 'follower_bringup' / 'config' / 'boards' / 'rpi4.yaml')
                           .read_text(encoding='utf-8'))
    board[section_key(board, 'motor_driver')][PARAMETERS]['pwm_sysfs_root'] = str(tree.root)
    path = tmp_path / 'rpi4_fake_pwm.yaml'
    path.write_text(yaml.safe_dump(board), encoding='utf-8')
    return path, tree


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = Path(f'/proc/{entry}/stat').read_text()
            except OSError:
                continue
            if int(stat.rsplit(')', 1)[1].split()[1]) == pid:
                out.append(int(entry))
    return out


@pytest.mark.parametrize('single_process', [False, True], ids=['processes', 'one_process'])
def test_robot_graph_on_fake_devices_runs_and_stops_with_the_motors_off(
        ros: RosHarness, single_process: bool) -> None:
    board, tree = _board(ros.tmp_path)
    video = _video(ros.tmp_path / 'ball.avi')
    ranges = ros.subscribe('/range/left', Range, qos_profile_sensor_data)
    encoders = ros.subscribe('/wheel/encoders', JointState, qos_profile_sensor_data)
    odom = ros.subscribe('/odom', Odometry, qos_profile_sensor_data)
    cmd_vel = ros.subscribe('/cmd_vel', Twist)
    wheel = ros.subscribe('/wheel/command', JointState)
    ros.env['FOLLOWER_FAKE_SONAR'] = '1.0,1.5'
    args = ('--board', str(board), '--fake-devices', '--video', str(video))
    process = ros.start('follower_bringup', 'robot',
                        args=args + (('--single-process',) if single_process else ()))
    assert ros.spin_until(lambda: NODES <= set(ros.node.get_node_names()), 60.0), \
        process.output()
    for received, count in ((ranges, 5), (encoders, 20), (odom, 10), (cmd_vel, 2),
                            (wheel, 20)):
        ros.wait_for_messages(received, count, timeout=60.0)
    assert ranges[-1].range == pytest.approx(1.0, abs=0.01)
    # The planner drives towards the ball: the fake wheels turn and the odometry moves.
    assert ros.spin_until(lambda: any(abs(m.velocity[0]) > 0.5 for m in wheel), 30.0)
    assert ros.spin_until(lambda: abs(odom[-1].pose.pose.position.x) > 0.005
                          or abs(odom[-1].pose.pose.orientation.z) > 0.01, 30.0), \
        process.output()
    if single_process:
        # The one process holds every node; its only child is motor_driver's PWM guard, a
        # small process without ROS that turns the PWM off if this one is killed.
        children = {child: Path(f'/proc/{child}/cmdline').read_bytes().split(b'\0')
                    for child in _children(process.popen.pid)}
        assert [c for c, argv in children.items()
                if b'follower_drivers.hw.pwm_guard' not in argv] == [], \
            f'compose started other processes: {children}'
        assert len(children) == 1, children
        maps = Path(f'/proc/{process.popen.pid}/maps').read_text()
        assert 'librcl' in maps and 'torch' not in maps     # numpy inference only
    status = process.interrupt(timeout=30.0)
    output = process.log_path.read_text(encoding='utf-8', errors='replace')
    assert status == 0, output            # a stop asked for by the user, nodes exited cleanly
    for channel in (0, 1):
        assert tree.read('pwmchip0', channel) == {'period': 50000, 'duty_cycle': 0,
                                                  'enable': 0}, output[-3000:]
    assert 'Traceback' not in output, output


def test_robot_with_an_unknown_board_or_a_missing_chip_stops_at_once(ros: RosHarness) -> None:
    process = ros.start('follower_bringup', 'robot', args=('--board', 'rpi9'))
    assert process.wait(timeout=30.0) == 1
    assert "unknown board 'rpi9'; shipped: ['beaglebone_black', 'rpi4', 'rpi5']" in \
        process.output()
    # The real gpio backend on this machine (no /dev/gpiochip0): one line, status 1.
    process = ros.start('follower_bringup', 'compose', args=('ultrasonic', '--board', 'rpi4'))
    assert process.wait(timeout=30.0) == 1, process.output()
    assert 'ultrasonic cannot start' in process.output()
    assert 'GPIO chip /dev/gpiochip0 not found' in process.output()


def test_compose_gives_each_node_its_own_parameters_and_sigterm_exits_0(ros: RosHarness):
    import signal

    process = ros.start('follower_bringup', 'compose',
                        args=('odometry', 'pi_controller', '-p', 'pi_controller.kp_v=2.5',
                              '-p', 'odometry.odom_frame_id=my_odom'))
    assert ros.spin_until(lambda: {'odometry', 'pi_controller'} <=
                          set(ros.node.get_node_names()), 30.0), process.output()

    def value(node: str, name: str):
        return ros.get_parameters(f'/{node}', [name])[name]
    assert value('pi_controller', 'kp_v') == 2.5
    assert value('pi_controller', 'ki_v') == 0.15        # its package file
    assert value('odometry', 'odom_frame_id') == 'my_odom'
    assert value('odometry', 'wheel_radius') == 0.0325   # robot.yaml
    process.popen.send_signal(signal.SIGTERM)
    assert process.wait(timeout=30.0) == 0, process.output()
