"""follower_core.device_health: which readings over what time make which diagnostics level."""
from __future__ import annotations

import math

from follower_core.device_health import (ERROR, FAULT_TIME, MIN_FAILED_READINGS, OK, WARN,
                                         CameraHealth, MotorHealth, SonarPairHealth,
                                         SourceHealth)

NAN = math.nan


def _feed(health: SonarPairHealth, start: float, seconds: float, values, faults=('', ''),
          period: float = 0.1) -> float:
    t = start
    for _ in range(round(seconds / period)):
        t += period
        health.reading(t, values, faults)
    return t


def test_a_sonar_without_an_echo_for_the_fault_time_is_error_naming_it_and_the_fix():
    health = SonarPairHealth()
    t = _feed(health, 0.0, 1.0, (1.0, 2.0))
    assert health.status(t).level == OK
    t = _feed(health, t, 0.5, (NAN, 2.0), ('no echo', ''))
    assert health.status(t).level != ERROR          # not yet: only half the fault time
    t = _feed(health, t, FAULT_TIME, (NAN, 2.0), ('no echo', ''))
    status = health.status(t)
    assert status.level == ERROR
    assert status.message.startswith('left sonar: no echo for 1 s: unplugged or dead')
    assert 'right sonar' not in status.message
    # The message stays the same while the fault does (a status is published on change).
    t = _feed(health, t, 1.0, (NAN, 2.0), ('no echo', ''))
    assert health.status(t).message == status.message
    # Plugged back: intermittent while the window still holds the failures, then OK.
    t = _feed(health, t, 0.3, (1.0, 2.0))
    assert health.status(t).level == WARN
    t = _feed(health, t, FAULT_TIME, (1.0, 2.0))
    assert health.status(t).level == OK and health.status(t).message == 'both sonars answer'


def test_scattered_missed_echoes_stay_ok_and_most_readings_failing_is_warn():
    health = SonarPairHealth()
    t = 0.0
    for index in range(50):                       # one missed echo in ten: a normal sonar
        t += 0.1
        health.reading(t, (NAN if index % 10 == 0 else 1.0, 2.0))
        assert health.status(t).level == OK
    for index in range(30):                       # two in three fail: a loose connector
        t += 0.1
        health.reading(t, (1.0, NAN if index % 3 else 2.0))
    status = health.status(t)
    assert status.level == WARN and status.message.startswith('right sonar: intermittent')
    assert 'missed echo' in status.message


def test_a_stuck_echo_and_a_read_error_are_named_with_their_own_hints():
    health = SonarPairHealth()
    t = _feed(health, 0.0, 1.5, (NAN, NAN), ('echo stuck high (high before the ping)', ''))
    status = health.status(t)
    assert status.level == ERROR and 'divider' in status.message
    assert 'right sonar: missed echo for 1 s' in status.message
    health = SonarPairHealth()
    t = 0.0
    for _ in range(15):
        t += 0.1
        health.read_failed(t, 'sonar thread failed: boom')
    assert 'read error (sonar thread failed: boom)' in health.status(t).message


def test_a_slow_source_needs_several_failed_readings_in_a_row_before_error():
    source = SourceHealth('x')
    for t in (0.0, 5.0):                          # two failed readings 5 s apart
        source.reading(t, 'no echo')
    assert source.status(5.0).level != ERROR
    source.reading(10.0, 'no echo')
    assert MIN_FAILED_READINGS == 3 and source.status(10.0).level == ERROR


def test_the_clock_going_back_forgets_the_window():
    source = SourceHealth('x')
    for index in range(20):
        source.reading(index * 0.1, 'no echo')
    assert source.status(1.9).level == ERROR
    source.reading(0.5, '')
    assert source.status(0.5).level == OK


def test_camera_error_when_frames_stop_and_at_the_end_of_a_file():
    camera = CameraHealth('camera device /dev/video0')
    t = 0.0
    for _ in range(15):
        t += 1 / 15
        camera.grabbed(t, True)
    status = camera.status(t)
    assert status.level == OK and dict(status.values)['frame rate (Hz)'] == '15.0'
    for _ in range(30):
        t += 1 / 15
        camera.grabbed(t, False)
    status = camera.status(t)
    assert status.level == ERROR and status.message.startswith(
        'camera device /dev/video0: no frame for 1 s: check the cable')
    camera.grabbed(t + 0.1, True)
    camera.end_of_file()
    assert camera.status(t + 0.1).level == ERROR
    assert 'end of the file' in camera.status(t + 0.1).message


def test_motor_stopped_by_its_watchdog_is_warn_and_a_write_error_is_error():
    motors = MotorHealth()
    assert motors.status(0.0).level == OK
    motors.command()
    assert motors.status(0.1).message == 'driving on live wheel commands'
    motors.stopped('no wheel command for command_timeout 0.5 s')
    status = motors.status(1.0)
    assert status.level == WARN and status.message == \
        'wheels stopped: no wheel command for command_timeout 0.5 s'
    assert dict(status.values)['watchdog stops'] == '1'
    motors.command()
    assert motors.status(1.1).level == OK
    motors.guard_exited('exit status -9')
    assert motors.status(1.2).level == ERROR and 'PWM guard' in motors.status(1.2).message
    motors.write_failed('[Errno 21] Is a directory')
    assert motors.status(1.3).level == ERROR and 'write error' in motors.status(1.3).message


def test_motor_encoder_reads_failing_for_the_fault_time_is_error():
    motors = MotorHealth()
    motors.command()
    t = 0.0
    for _ in range(60):
        t += 0.02
        motors.encoder_read(t, 'encoder thread failed: x')
    status = motors.status(t)
    assert status.level == ERROR and status.message.startswith(
        'encoders: read failed (encoder thread failed: x) for 1 s')
