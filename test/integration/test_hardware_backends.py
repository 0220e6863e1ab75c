"""The hardware backends' real code paths on fake devices: a fake gpiod chip with scheduled,
timestamped edges and a fake /sys/class/pwm tree in a temporary folder."""
from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from follower_core.hardware import DutyMap
from follower_drivers.backends import BackendUnavailable
from follower_drivers.hw import fake
from follower_drivers.hw.encoder import EqepEncoders, GpioEncoders
from follower_drivers.hw.factory import make_sonar
from follower_drivers.hw.motor import HBridgeMotors
from follower_drivers.hw.pwm import SysfsPwm
from follower_drivers.hw.sonar import GpioSonarPair, HcSr04

CHIP = '/dev/gpiochip0'
SONAR_PINS = {'left_trigger_pin': 'gpiochip0:23', 'left_echo_pin': 'gpiochip0:24',
              'right_trigger_pin': 'gpiochip0:25', 'right_echo_pin': 'gpiochip0:8'}
L298N_PINS = {'left_in1': 'gpiochip0:5', 'left_in2': 'gpiochip0:6',
              'right_in1': 'gpiochip0:16', 'right_in2': 'gpiochip0:20'}


@pytest.fixture
def chip():
    fake.reset()
    yield fake.add_chip(CHIP)
    fake.reset()


def _wait(predicate, timeout=5.0):
    end = time.monotonic() + timeout
    while not predicate() and time.monotonic() < end:
        time.sleep(0.01)
    return predicate()


# -- sonars ---------------------------------------------------------------------------------

def test_an_echo_of_5_83_ms_timed_by_the_kernel_stamps_is_one_metre_at_20_c(chip):
    def echo(offset, level, now_ns):          # an HC-SR04 answering after 0.4 ms
        if level == 0:
            chip.schedule(24, 1, now_ns + 400_000)
            chip.schedule(24, 0, now_ns + 400_000 + 5_830_000)
    chip.on_output(23, echo)
    sensor = HcSr04(fake, 'left', 'gpiochip0:23', 'gpiochip0:24')
    time.sleep(0.02)                          # Python is late: the stamps are not
    distance, fault = sensor.ping(20.0, 0.05)
    assert fault == '' and distance == pytest.approx(1.00, abs=0.001)
    # The trigger: high then low, at least 10 us apart.
    (rise, high), (fall, low) = [(ns, lvl) for off, lvl, ns in chip.writes if off == 23][-2:]
    assert (high, low) == (1, 0) and fall - rise >= 10_000
    distance, _ = sensor.ping(0.0, 0.05)       # cold air: the same pulse is a shorter path
    assert distance == pytest.approx(0.9657, abs=0.001)
    sensor.close()


def test_two_sonars_fire_in_turn_60_ms_apart_and_read_their_distances(chip):
    left = fake.FakeSonar(chip, 23, 24, 1.0)
    right = fake.FakeSonar(chip, 25, 8, 2.5)
    sonars = GpioSonarPair(fake, SONAR_PINS, rate=10.0)
    try:
        assert _wait(lambda: len(left.triggers) >= 4 and len(right.triggers) >= 4)
        reading = sonars.read()
    finally:
        sonars.close()
    assert reading == (pytest.approx(1.0, abs=0.003), pytest.approx(2.5, abs=0.003))
    pings = sorted([(t, 'L') for t, _ in left.triggers] + [(t, 'R') for t, _ in right.triggers])
    order = ''.join(side for _, side in pings)
    assert order.startswith('LRLR') and 'LL' not in order and 'RR' not in order, order
    gaps = [(b - a) * 1e-9 for (a, _), (b, _) in zip(pings, pings[1:])]
    assert min(gaps) >= 0.060, gaps
    assert all(width >= 10_000 for _, width in left.triggers + right.triggers)


def test_missing_and_stuck_echoes_are_nan_and_reported(chip):
    fake.FakeSonar(chip, 23, 24, fake.NO_ECHO)
    fake.FakeSonar(chip, 25, 8, fake.STUCK_HIGH)
    reports = []
    sonars = GpioSonarPair(fake, SONAR_PINS, rate=10.0, echo_timeout=0.02,
                           report=reports.append)
    try:
        assert _wait(lambda: len(reports) >= 2)
        left, right = sonars.read()
    finally:
        sonars.close()
    assert math.isnan(left) and math.isnan(right)
    assert 'left sonar: no echo' in reports
    assert any(r.startswith('right sonar: echo stuck high') for r in reports), reports


def test_an_echo_line_already_high_is_a_stuck_echo(chip):
    chip.levels[24] = 1
    sensor = HcSr04(fake, 'left', 'gpiochip0:23', 'gpiochip0:24')
    distance, fault = sensor.ping(20.0, 0.02)
    sensor.close()
    assert math.isnan(distance) and 'stuck high' in fault
    assert not [w for w in chip.writes if w[0] == 23 and w[1] == 1], 'pinged anyway'


def test_missing_chip_and_permission_denied_say_what_to_do(chip):
    with pytest.raises(BackendUnavailable, match='GPIO chip /dev/gpiochip7 not found'):
        HcSr04(fake, 'left', 'gpiochip7:23', 'gpiochip7:24')
    fake.add_chip('/dev/gpiochip1', permission_denied=True)
    with pytest.raises(BackendUnavailable, match='permission denied on /dev/gpiochip1: add '
                                                 'the user to the gpio group'):
        GpioSonarPair(fake, {**SONAR_PINS, 'right_echo_pin': 'gpiochip1:3'})
    assert not chip.requested, 'the lines of the first sensor were not released'


def test_a_line_held_by_another_program_is_named_with_what_to_do(chip):
    other = fake.request_lines(CHIP, {8: fake.LineSettings()})      # e.g. spi0 CS0 on BCM 8
    try:
        with pytest.raises(BackendUnavailable, match=r'right sonar echo gpiochip0:8: line 8 of '
                           r'/dev/gpiochip0 is in use by another program.*gpioinfo'):
            GpioSonarPair(fake, SONAR_PINS)
    finally:
        other.release()
    assert not chip.requested, 'the lines requested before the busy one were not released'


def test_a_wiring_that_names_one_line_twice_is_refused_naming_both(chip):
    with pytest.raises(ValueError, match='left_echo_pin and right_trigger_pin are the same '
                                         'GPIO line'):
        make_sonar('fake', {**SONAR_PINS, 'right_trigger_pin': '/dev/gpiochip0:24',
                            'rate': 10.0, 'temperature': 20.0, 'echo_timeout': 0.05,
                            'min_ping_interval': 0.06})
    assert not chip.requested


# -- motors ---------------------------------------------------------------------------------

def _tree(tmp_path, channels=2, exported=True):
    return fake.FakePwmTree(tmp_path / 'pwm', {'pwmchip0': channels},
                            exported=[('pwmchip0', c) for c in range(channels)] if exported
                            else [])


def _l298n(tmp_path, tree, **kwargs):
    return HBridgeMotors(fake, bridge='l298n', pwm_root=str(tree.root), pwm_frequency=20000.0,
                         pwm={'left_pwm': 'pwmchip0:0', 'right_pwm': 'pwmchip0:1'},
                         pins=L298N_PINS, duty_map=DutyMap(32.0, 1.0, 0.2, 0.8), **kwargs)


def test_l298n_exact_writes_forward_reverse_brake_coast_and_off(chip, tmp_path):
    tree = _tree(tmp_path)
    motors = _l298n(tmp_path, tree)
    assert tree.read('pwmchip0', 0) == {'period': 50000, 'duty_cycle': 0, 'enable': 1}

    def lines():
        return tuple(chip.levels[o] for o in (5, 6, 16, 20))
    motors.set_wheel_velocity(16.5, -32.0)
    assert tree.read('pwmchip0', 0)['duty_cycle'] == 25000       # 0.5 of 50 us
    assert tree.read('pwmchip0', 1)['duty_cycle'] == 40000       # max_duty 0.8
    assert lines() == (1, 0, 0, 1)
    motors.set_wheel_velocity(0.5, 0.0)                          # dead band: stop = brake
    assert lines() == (0, 0, 0, 0)
    assert tree.read('pwmchip0', 0)['duty_cycle'] == 50000       # ENA high, IN1=IN2: brake
    motors.stop_mode = 'coast'
    motors.stop()
    assert tree.read('pwmchip0', 0)['duty_cycle'] == 0
    motors.set_wheel_velocity(-16.5, 16.5)
    assert lines() == (0, 1, 1, 0)
    motors.close()
    for channel in (0, 1):
        assert tree.read('pwmchip0', channel) == {'period': 50000, 'duty_cycle': 0,
                                                  'enable': 0}
    assert lines() == (0, 0, 0, 0)


def test_two_pwm_bridge_drives_one_input_per_direction_and_brakes_on_both(chip, tmp_path):
    tree = _tree(tmp_path, channels=4)
    motors = HBridgeMotors(
        fake, bridge='two_pwm', pwm_root=str(tree.root), pwm_frequency=1000.0,
        pwm={'left_pwm': 'pwmchip0:0', 'left_pwm_reverse': 'pwmchip0:1',
             'right_pwm': 'pwmchip0:2', 'right_pwm_reverse': 'pwmchip0:3'},
        pins={'standby': 'gpiochip0:12'}, duty_map=DutyMap(10.0), inverted=(False, True))
    assert chip.levels[12] == 1                                  # TB6612 out of standby
    motors.set_wheel_velocity(5.25, 5.25)                        # right motor mounted mirrored
    duties = [tree.read('pwmchip0', c)['duty_cycle'] for c in range(4)]
    assert duties == [500000, 0, 0, 500000] and tree.read('pwmchip0', 0)['period'] == 1000000
    motors.stop()
    assert [tree.read('pwmchip0', c)['duty_cycle'] for c in range(4)] == [1000000] * 4
    motors.close()
    assert [tree.read('pwmchip0', c)['enable'] for c in range(4)] == [0] * 4
    assert chip.levels[12] == 0


def test_a_pwm_write_error_turns_every_output_off_and_keeps_failing(chip, tmp_path):
    tree = _tree(tmp_path)
    motors = _l298n(tmp_path, tree)
    motors.set_wheel_velocity(16.5, 16.5)
    broken = tree.root / 'pwmchip0' / 'pwm1' / 'duty_cycle'
    broken.unlink()
    broken.mkdir()                                               # the write now fails (EISDIR)
    with pytest.raises(OSError):
        motors.set_wheel_velocity(20.0, 20.0)
    assert tree.read('pwmchip0', 0) == {'period': 50000, 'duty_cycle': 0, 'enable': 0}
    assert all(chip.levels[o] == 0 for o in (5, 6, 16, 20))
    with pytest.raises(OSError, match='off after an earlier write error'):
        motors.set_wheel_velocity(1.5, 1.5)
    assert tree.read('pwmchip0', 0)['enable'] == 0


def test_a_pwm_that_cannot_be_written_at_start_fails_before_driving(chip, tmp_path):
    tree = _tree(tmp_path)
    enable = tree.root / 'pwmchip0' / 'pwm1' / 'enable'
    enable.unlink()
    enable.mkdir()
    with pytest.raises(OSError):
        _l298n(tmp_path, tree)
    assert tree.read('pwmchip0', 0)['enable'] == 0
    assert not chip.requested


def test_the_pwm_guard_turns_the_outputs_off_when_its_process_is_killed(chip, tmp_path):
    tree = _tree(tmp_path)
    script = ('import os, signal, sys\n'
              'from follower_core.hardware import DutyMap\n'
              'from follower_drivers.hw import fake\n'
              'from follower_drivers.hw.motor import HBridgeMotors\n'
              'fake.add_chip("/dev/gpiochip0")\n'
              f'motors = HBridgeMotors(fake, bridge="l298n", pwm_root={str(tree.root)!r}, '
              'pwm_frequency=20000.0, pwm={"left_pwm": "pwmchip0:0", "right_pwm": '
              f'"pwmchip0:1"}}, pins={L298N_PINS!r}, duty_map=DutyMap(32.0, 1.0, 0.2, 0.8))\n'
              'motors.set_wheel_velocity(32.0, -16.5)\n'
              'print("driving", flush=True)\n'
              'sys.stdin.read()\n')
    child = subprocess.Popen([sys.executable, '-c', script], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == 'driving'
        assert tree.read('pwmchip0', 0) == {'period': 50000, 'duty_cycle': 40000, 'enable': 1}
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10.0)
        off = {'period': 50000, 'duty_cycle': 0, 'enable': 0}
        assert _wait(lambda: all(tree.read('pwmchip0', c) == off for c in (0, 1))), \
            [tree.read('pwmchip0', c) for c in (0, 1)]
    finally:
        child.kill()
        child.wait()


def test_closing_the_motors_ends_their_pwm_guard(chip, tmp_path):
    motors = _l298n(tmp_path, _tree(tmp_path))
    guard = motors.guard.process
    assert guard.poll() is None
    motors.close()
    assert guard.poll() is not None and guard.returncode == 0


def test_pwm_export_and_a_missing_chip(tmp_path):
    tree = _tree(tmp_path, exported=False)
    with pytest.raises(BackendUnavailable, match='did not appear after the export'):
        SysfsPwm(tree.root, 'pwmchip0', 1, 50000, export_timeout=0.1)
    assert (tree.root / 'pwmchip0' / 'export').read_text() == '1'
    with pytest.raises(BackendUnavailable, match='pwmchip3 not found; enable the PWM'):
        SysfsPwm(tree.root, 'pwmchip3', 0, 50000)
    shutil.rmtree(tree.root)


# -- encoders -------------------------------------------------------------------------------

def _turn(chip, a, b, steps, start_phase=0):
    """Schedule quadrature edges for ``steps`` (signed) x4 steps from ``start_phase``."""
    phase, now = start_phase, time.monotonic_ns()
    for _ in range(abs(steps)):
        phase += 1 if steps > 0 else -1
        level_a, level_b = ((0, 0), (0, 1), (1, 1), (1, 0))[phase % 4]
        chip.schedule(a, level_a, now)
        chip.schedule(b, level_b, now)
        now += 1000
    return phase


def test_quadrature_counter_counts_both_ways_and_wraps_at_the_counter_width(chip):
    pins = {'left_encoder_a': 'gpiochip0:17', 'left_encoder_b': 'gpiochip0:27',
            'right_encoder_a': 'gpiochip0:22', 'right_encoder_b': 'gpiochip0:26'}
    encoders = GpioEncoders(fake, pins, 'quadrature', 16, inverted=(False, True))
    try:
        left = _turn(chip, 17, 27, -3)                             # backwards across zero
        _turn(chip, 22, 26, 10)
        assert _wait(lambda: encoders.read() == (65533, 65526)), encoders.read()
        _turn(chip, 17, 27, 5, start_phase=left)                  # and forward across the wrap
        assert _wait(lambda: encoders.read()[0] == 2), encoders.read()
        assert encoders.decode_errors == 0
    finally:
        encoders.close()


def test_single_channel_counts_rising_edges_in_the_commanded_direction(chip):
    pins = {'left_encoder_a': 'gpiochip0:17', 'left_encoder_b': '',
            'right_encoder_a': 'gpiochip0:22', 'right_encoder_b': ''}
    encoders = GpioEncoders(fake, pins, 'single', 16)
    try:
        now = time.monotonic_ns()
        for i in range(4):
            chip.schedule(17, 1, now + 10 * i)
            chip.schedule(17, 0, now + 10 * i + 5)
        assert _wait(lambda: encoders.read() == (4, 0))
        encoders.set_direction(-1, 0)
        now = time.monotonic_ns()
        for i in range(6):
            chip.schedule(17, 1, now + 10 * i)
            chip.schedule(17, 0, now + 10 * i + 5)
        assert _wait(lambda: encoders.read() == (65534, 0)), encoders.read()
    finally:
        encoders.close()


def test_single_channel_takes_the_direction_from_channel_b_when_it_is_wired(chip):
    pins = {'left_encoder_a': 'gpiochip0:17', 'left_encoder_b': 'gpiochip0:27',
            'right_encoder_a': 'gpiochip0:22', 'right_encoder_b': ''}
    encoders = GpioEncoders(fake, pins, 'single', 16)
    try:
        encoders.set_direction(-1, 1)              # ignored for the left wheel: B is wired
        now = time.monotonic_ns()
        chip.schedule(27, 1, now)                  # B high at A's rising edge: forward
        for i in range(3):
            chip.schedule(17, 1, now + 10 + 10 * i)
            chip.schedule(17, 0, now + 15 + 10 * i)
        assert _wait(lambda: encoders.read() == (3, 0)), encoders.read()
        now = time.monotonic_ns()
        chip.schedule(27, 0, now)                  # B low: backward
        for i in range(5):
            chip.schedule(17, 1, now + 10 + 10 * i)
            chip.schedule(17, 0, now + 15 + 10 * i)
        assert _wait(lambda: encoders.read() == (65534, 0)), encoders.read()
    finally:
        encoders.close()


def test_eqep_counters_are_read_from_sysfs_and_wrapped(tmp_path):
    left, right = tmp_path / 'left', tmp_path / 'right'
    left.write_text(f'{2**32 - 2}\n')
    right.write_text('70000\n')
    encoders = EqepEncoders(str(left), str(right), 16)
    assert encoders.read() == (65534, 70000 - 65536)
    right.write_text('garbage')
    with pytest.raises(ValueError, match='not a count'):
        encoders.read()
    with pytest.raises(BackendUnavailable, match='eQEP counter .* not found'):
        EqepEncoders(str(tmp_path / 'missing'), str(right), 16)
