"""The health of the driver nodes' devices, as their ``diagnostics`` statuses report it.

ROS-free and clock-free: the nodes feed readings and events with their own times (seconds of
the node's clock) and publish what :meth:`status` says. The levels are diagnostic_msgs'
(:data:`OK`, :data:`WARN`, :data:`ERROR`); a message names the device, what failed and what
to check, and stays the same while the state does (a status is published on change, so a
message with a running count in it would flood the topic; the counts go in the values).

The rules, as a robotics engineer reads a device:

* a data source (one sonar, the camera, the encoders) that has given no valid reading for
  :data:`FAULT_TIME` and at least :data:`MIN_FAILED_READINGS` readings in a row is ERROR: it
  gives the graph no data;
* one whose failed readings are more than :data:`DEGRADED_FRACTION` of those of the last
  :data:`FAULT_TIME` is WARN (intermittent: a loose connector); a single missed echo or dropped
  frame is normal and stays OK;
* the motor_driver that stopped the wheels because the commands stopped (its watchdog) or were
  bad is WARN: the safe fallback works, but nothing drives the robot; a write error that turned
  the outputs off is ERROR; so is a PWM guard that ended (a killed driver would leave the
  wheels turning).
"""
from __future__ import annotations

import collections
import dataclasses
import math

OK, WARN, ERROR = 0, 1, 2          # diagnostic_msgs/DiagnosticStatus levels

FAULT_TIME = 1.0                   # s without a valid reading: the source gives no data
MIN_FAILED_READINGS = 3            # and at least this many failed readings in a row
DEGRADED_FRACTION = 0.5            # more failed readings than this in FAULT_TIME: intermittent

SONAR_HINTS = (
    ('no echo', 'unplugged or dead (an HC-SR04 with nothing in range still answers): check '
                'its 5 V, GND, TRIG and ECHO wires'),
    ('echo stuck high', 'check the ECHO wire and its 5 V -> 3.3 V divider, and the '
                        "module's 5 V supply"),
    ('stalled', 'the ping thread is late: is the CPU overloaded?'),
    ('missed echo', 'check the sensor and that nothing covers it'),
)
CAMERA_HINT = ('check the cable and that no other program holds the device '
               '(v4l2-ctl --list-devices)')
ENCODER_HINT = 'check the encoder wiring and the encoder_type / eQEP paths'


@dataclasses.dataclass(frozen=True)
class Health:
    """One status: level, message, and the numbers worth showing as (key, value) text pairs."""

    level: int
    message: str
    values: tuple[tuple[str, str], ...] = ()


def sonar_hint(fault: str) -> str:
    """What to check for a sonar fault (the backend's text, e.g. 'no echo')."""
    for start, hint in SONAR_HINTS:
        if fault.startswith(start):
            return hint
    return 'check the sensor and its wiring'


def worst(healths: list[Health]) -> Health:
    """The most severe of several statuses (the first of equal ones), with every value."""
    top = max(healths, key=lambda health: health.level)
    values = tuple(pair for health in healths for pair in health.values)
    faults = [health.message for health in healths if health.level == top.level]
    return Health(top.level, '; '.join(faults) if top.level != OK else top.message, values)


class SourceHealth:
    """One data source fed one reading at a time: ``reading(now, fault)``, ``fault`` '' for a
    valid reading, else what went wrong ('no echo'); ``status(now)`` per the module's rules."""

    def __init__(self, name: str, hint=lambda fault: '') -> None:
        self.name = name
        self.hint = hint
        self.fault_time = FAULT_TIME
        self._window: collections.deque[tuple[float, bool]] = collections.deque()
        self.readings = 0
        self.failed = 0                      # failed readings in total
        self.run = 0                         # failed readings in a row
        self.run_start: float | None = None  # when the current run of failures began
        self.last_fault = ''

    def reading(self, now: float, fault: str = '') -> None:
        """One reading at ``now`` (s): valid when ``fault`` is empty."""
        if self._window and now < self._window[-1][0]:
            self._window.clear()             # the clock went back: start over
            self.run, self.run_start = 0, None
        self.readings += 1
        self._window.append((now, not fault))
        if fault:
            self.failed += 1
            if self.run == 0:
                self.run_start = now
            self.run += 1
            self.last_fault = fault
        else:
            self.run, self.run_start = 0, None
        self._forget(now)

    def _forget(self, now: float) -> None:
        while self._window and self._window[0][0] < now - self.fault_time:
            self._window.popleft()

    def valid_rate(self, now: float) -> float:
        """Valid readings per second over the last ``fault_time`` (0 without any)."""
        self._forget(now)
        return sum(1 for _, valid in self._window if valid) / self.fault_time

    def status(self, now: float) -> Health:
        """ERROR with no data, WARN when intermittent, else OK (see the module docstring)."""
        self._forget(now)
        recent = len(self._window)
        recent_failed = sum(1 for _, valid in self._window if not valid)
        values = ((f'{self.name} failed readings', str(self.failed)),
                  (f'{self.name} failed in the last {self.fault_time:g} s',
                   f'{recent_failed} of {recent}'))
        fault, hint = self.last_fault, self.hint(self.last_fault)
        tail = f': {hint}' if hint else ''
        if self.run >= MIN_FAILED_READINGS and self.run_start is not None \
                and now - self.run_start >= self.fault_time:
            return Health(ERROR, f'{self.name}: {fault} for {self.fault_time:g} s{tail}',
                          values)
        if recent_failed >= MIN_FAILED_READINGS and \
                recent_failed > DEGRADED_FRACTION * recent:
            return Health(WARN, f'{self.name}: intermittent, most readings of the last '
                                f'{self.fault_time:g} s failed ({fault}){tail}', values)
        return Health(OK, f'{self.name}: ok', values)


class SonarPairHealth:
    """The two sonars of the ``ultrasonic`` node: one :class:`SourceHealth` each."""

    def __init__(self) -> None:
        self.sensors = (SourceHealth('left sonar', sonar_hint),
                        SourceHealth('right sonar', sonar_hint))

    def reading(self, now: float, values: tuple[float, float],
                faults: tuple[str, str] = ('', '')) -> None:
        """One read of both: REP 117 values (NaN: no measurement) and the backend's faults
        ('' where it knows of none: a NaN is then a 'missed echo')."""
        for sensor, value, fault in zip(self.sensors, values, faults):
            if not fault and isinstance(value, float) and math.isnan(value):
                fault = 'missed echo'
            sensor.reading(now, fault)

    def read_failed(self, now: float, error: str) -> None:
        """The backend's read raised: neither sensor gave a reading."""
        for sensor in self.sensors:
            sensor.reading(now, f'read error ({error})')

    def status(self, now: float) -> Health:
        """The worse sensor's status; OK says both work."""
        left, right = (sensor.status(now) for sensor in self.sensors)
        if left.level == right.level == OK:
            return Health(OK, 'both sonars answer', left.values + right.values)
        return worst([left, right])


class CameraHealth:
    """The ``camera`` node's device: grabs (a frame or none), the end of a video file."""

    def __init__(self, device: str) -> None:
        self.source = SourceHealth(device, lambda fault: CAMERA_HINT)
        self.ended = False

    def grabbed(self, now: float, frame: bool, fault: str = 'no frame') -> None:
        """One grab at ``now``: a frame, or none (``fault`` says why)."""
        self.source.reading(now, '' if frame else fault)

    def end_of_file(self) -> None:
        """A video file without loop ended: no frame will come again."""
        self.ended = True

    def status(self, now: float) -> Health:
        values = (('frames', str(self.source.readings - self.source.failed)),
                  ('frame rate (Hz)', f'{self.source.valid_rate(now):.1f}'))
        if self.ended:
            return Health(ERROR, f'{self.source.name}: end of the file, no more frames (set loop: '
                                 'true to restart it)', values)
        health = self.source.status(now)
        if health.level == OK:
            return Health(OK, f'{self.source.name}: frames arrive', values + health.values)
        return Health(health.level, health.message, values + health.values)


class MotorHealth:
    """The ``motor_driver``: its watchdog, bad commands, writes, encoder reads, PWM guard."""

    def __init__(self) -> None:
        self.encoders = SourceHealth('encoders', lambda fault: ENCODER_HINT)
        self.stop_cause = ''                 # why the watchdog stopped the wheels ('' driving)
        self.write_error = ''
        self.guard_ended = ''
        self.commands = 0
        self.stops = 0                       # watchdog or bad-command stops

    def command(self) -> None:
        """A valid wheel command was applied: the wheels drive again."""
        self.commands += 1
        self.stop_cause = ''

    def stopped(self, cause: str) -> None:
        """The wheels were stopped for ``cause`` (no commands, a bad command) until the next
        valid command."""
        if not self.stop_cause:
            self.stops += 1
        self.stop_cause = cause

    def write_failed(self, error: str) -> None:
        """A write to the motor outputs failed: every output is off, the node ends."""
        self.write_error = error

    def guard_exited(self, detail: str) -> None:
        """The PWM guard process is gone (``detail``: its exit status)."""
        self.guard_ended = detail

    def encoder_read(self, now: float, error: str = '') -> None:
        """One encoder read at ``now``: '' when it worked, else the error."""
        self.encoders.reading(now, error and f'read failed ({error})')

    def status(self, now: float) -> Health:
        values = (('commands', str(self.commands)), ('watchdog stops', str(self.stops)))
        if self.write_error:
            return Health(ERROR, f'motor outputs off after a write error ({self.write_error}):'
                                 ' check the PWM and GPIO wiring and permissions; the node '
                                 'exits', values)
        health = self.encoders.status(now)
        faults = [health] if health.level != OK else []
        if self.guard_ended:
            faults.append(Health(ERROR, f'PWM guard ended ({self.guard_ended}): a killed '
                                        'driver would leave the wheels turning; restart '
                                        'motor_driver'))
        if self.stop_cause:
            faults.append(Health(WARN, f'wheels stopped: {self.stop_cause}'))
        if faults:
            merged = worst(faults)
            return Health(merged.level, merged.message, values + health.values)
        if self.commands == 0:
            return Health(OK, 'wheels stopped: no wheel command yet', values + health.values)
        return Health(OK, 'driving on live wheel commands', values + health.values)
