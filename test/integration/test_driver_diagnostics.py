"""The driver nodes' device health on /diagnostics, as an operator's `ros2 topic echo
diagnostics` shows it: which device failed, why, what to check, and OK again after it
recovers (ultrasonic and motor_driver on fake devices, the camera on a video file and on a
failing backend). A status is sent on change, else once a second."""
from __future__ import annotations

import os
import signal
from pathlib import Path

import cv2
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config
from follower_drivers.backends import CameraBackend
from follower_drivers.camera_node import CameraNode
from follower_drivers.hw import fake
from follower_drivers.hw.factory import FAKE_SONAR_ENV

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def _statuses(diagnostics: list, name: str) -> list[DiagnosticStatus]:
    return [status for array in diagnostics for status in array.status if status.name == name]


def _latest(diagnostics: list, name: str) -> DiagnosticStatus | None:
    found = _statuses(diagnostics, name)
    return found[-1] if found else None


def _wait_status(ros: RosHarness, diagnostics: list, name: str, level: bytes,
                 text: str = '', timeout: float = 10.0) -> DiagnosticStatus:
    """The newest status of ``name`` once it has ``level`` and holds ``text``."""
    def seen() -> bool:
        status = _latest(diagnostics, name)
        return status is not None and status.level == level and text in status.message
    assert ros.spin_until(seen, timeout), (
        f'{name}: no {level!r} status with {text!r}; got '
        f'{[(s.level, s.message) for s in _statuses(diagnostics, name)][-5:]}\n'
        + ros.process_outputs())
    return _latest(diagnostics, name)


def _set_sonars(path: Path, text: str) -> None:
    """What the fake sonars read at their next ping (FOLLOWER_FAKE_SONAR=@path)."""
    temporary = path.with_suffix('.tmp')
    temporary.write_text(text, encoding='utf-8')
    os.replace(temporary, path)                  # atomic: a ping never reads half a file


def test_an_unplugged_sonar_is_error_naming_it_and_ok_again_when_plugged_back(ros: RosHarness):
    distances = ros.tmp_path / 'sonars.txt'
    _set_sonars(distances, '1.0,1.5')
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    ros.env[FAKE_SONAR_ENV] = f'@{distances}'
    ros.start('follower_drivers', 'ultrasonic',
              param_files=(package_config('follower_drivers', 'ultrasonic.yaml'),),
              params={'backend': 'fake'})
    ros.wait_for_publishers('/diagnostics')
    ok = _wait_status(ros, diagnostics, 'ultrasonic', OK, 'both sonars answer')
    assert ok.hardware_id == 'HC-SR04 left gpiochip0:23/gpiochip0:24, right ' \
        'gpiochip0:25/gpiochip0:8'
    values = {pair.key: pair.value for pair in ok.values}
    assert values['left range (m)'] == '1.000' and float(values['ping interval (s)']) >= 0.06

    _set_sonars(distances, 'none,1.5')           # the left HC-SR04 unplugged
    error = _wait_status(ros, diagnostics, 'ultrasonic', ERROR, 'left sonar: no echo')
    assert 'unplugged or dead' in error.message and 'right sonar' not in error.message
    _set_sonars(distances, '1.0,1.5')            # plugged back
    _wait_status(ros, diagnostics, 'ultrasonic', OK, 'both sonars answer')


def _pwm_tree(tmp_path: Path) -> fake.FakePwmTree:
    return fake.FakePwmTree(tmp_path / 'pwm', {'pwmchip0': 2},
                            exported=[('pwmchip0', 0), ('pwmchip0', 1)])


def _motor_driver(ros: RosHarness, tree: fake.FakePwmTree, **params):
    return ros.start('follower_drivers', 'motor_driver', with_robot_yaml=True,
                     param_files=(package_config('follower_drivers', 'motor_driver.yaml'),),
                     params={'backend': 'fake', 'pwm_sysfs_root': str(tree.root), **params})


WHEELS = ['left_wheel_joint', 'right_wheel_joint']


def test_motor_driver_says_it_stopped_the_wheels_because_commands_stopped(ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path)
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    command = ros.publisher('/wheel/command', JointState)
    _motor_driver(ros, tree, command_timeout=0.3, stop_mode='coast')
    ros.wait_for_subscribers(command, timeout=20.0)
    ros.wait_for_publishers('/diagnostics')
    first = _wait_status(ros, diagnostics, 'motor_driver', OK, 'no wheel command yet')
    assert first.hardware_id == 'l298n bridge, PWM pwmchip0:0, pwmchip0:1'

    timer = ros.node.create_timer(0.05, lambda: command.publish(
        JointState(name=WHEELS, velocity=[10.0, 10.0])))
    driving = _wait_status(ros, diagnostics, 'motor_driver', OK, 'driving')
    assert float({p.key: p.value for p in driving.values}['duty left']) > 0.0
    timer.cancel()                               # the controller goes quiet
    stopped = _wait_status(ros, diagnostics, 'motor_driver', WARN, 'wheels stopped')
    assert stopped.message == ('wheels stopped: no wheel command for command_timeout 0.3 s: '
                               'is the pi_controller running?'), stopped.message
    assert tree.read('pwmchip0', 0)['duty_cycle'] == 0                # coasting
    command.publish(JointState(name=WHEELS, velocity=[float('nan'), 1.0]))
    bad = _wait_status(ros, diagnostics, 'motor_driver', WARN, 'bad wheel command')
    assert "velocity of 'left_wheel_joint' is not finite" in bad.message
    command.publish(JointState(name=WHEELS, velocity=[5.0, 5.0]))
    _wait_status(ros, diagnostics, 'motor_driver', OK, 'driving')


def test_motor_driver_reports_a_write_error_before_it_exits_and_a_dead_pwm_guard(
        ros: RosHarness):
    tree = _pwm_tree(ros.tmp_path)
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    command = ros.publisher('/wheel/command', JointState)
    process = _motor_driver(ros, tree, command_timeout=5.0)
    ros.wait_for_subscribers(command, timeout=20.0)
    ros.wait_for_publishers('/diagnostics')
    _wait_status(ros, diagnostics, 'motor_driver', OK)
    # The guard that would switch the PWM off after a crash dies: the safety net is gone.
    guards = [pid for pid in _children(process.popen.pid) if 'pwm_guard' in _cmdline(pid)]
    assert len(guards) == 1, process.output()
    os.kill(guards[0], signal.SIGKILL)
    guard = _wait_status(ros, diagnostics, 'motor_driver', ERROR, 'PWM guard ended')
    assert 'a killed driver would leave the wheels turning' in guard.message
    duty = tree.root / 'pwmchip0' / 'pwm1' / 'duty_cycle'
    duty.unlink()
    duty.mkdir()                                 # the right PWM cannot be written any more
    command.publish(JointState(name=WHEELS, velocity=[10.0, 10.0]))
    error = _wait_status(ros, diagnostics, 'motor_driver', ERROR, 'write error')
    assert 'motor outputs off' in error.message and 'the node exits' in error.message
    assert process.wait(timeout=20.0) == 1, process.output()


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / 'stat').read_text()
            except OSError:
                continue
            if int(stat.rsplit(')', 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _cmdline(pid: int) -> str:
    try:
        return (Path('/proc') / str(pid) / 'cmdline').read_text().replace('\0', ' ')
    except OSError:
        return ''


def test_a_video_file_that_ends_is_error_on_diagnostics(ros: RosHarness):
    path = ros.tmp_path / 'short.avi'
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 15.0, (320, 240))
    for index in range(5):
        writer.write(np.full((240, 320, 3), 40 * index, np.uint8))
    writer.release()
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    ros.start('follower_drivers', 'camera',
              param_files=(package_config('follower_drivers', 'camera.yaml'),),
              params={'backend': 'video', 'video_path': str(path), 'loop': False,
                      'frame_rate': 15.0})
    ros.wait_for_publishers('/diagnostics')
    # Sent once a second after the end (the frames stopped, the status goes on).
    ended = _wait_status(ros, diagnostics, 'camera', ERROR, 'end of the file')
    assert ended.hardware_id == f"video file '{path}'"
    assert ended.message.startswith(f"video file '{path}': end of the file")
    assert {p.key: p.value for p in ended.values}['frames'] == '5'


class UnpluggableCamera(CameraBackend):
    """A webcam whose cable can be pulled: no frame while unplugged, as VideoCapture.read."""

    what = 'camera device /dev/video7'

    def __init__(self) -> None:
        self.plugged = True

    def grab(self):
        return np.zeros((240, 320, 3), np.uint8) if self.plugged else None


def test_a_camera_that_stops_giving_frames_is_error_and_ok_when_they_return(ros: RosHarness):
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    camera = UnpluggableCamera()
    from rclpy.parameter import Parameter
    node = CameraNode(backend=camera, context=ros.context,
                      parameter_overrides=[Parameter('frame_rate', value=20.0)])
    ros.executor.add_node(node)
    try:
        ros.wait_for_publishers('/diagnostics')
        ok = _wait_status(ros, diagnostics, 'camera', OK, 'frames arrive')
        assert ok.hardware_id == 'camera device /dev/video7'
        camera.plugged = False
        error = _wait_status(ros, diagnostics, 'camera', ERROR)
        assert error.message.startswith('camera device /dev/video7: no frame for 1 s: check '
                                        'the cable'), error.message
        camera.plugged = True
        _wait_status(ros, diagnostics, 'camera', OK, 'frames arrive')
    finally:
        ros.executor.remove_node(node)
        node.destroy_node()
