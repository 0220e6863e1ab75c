"""The arithmetic of the robot's hardware (section 4), with no device and no clock in it.

The driver backends (``follower_drivers.hw``) do the I/O; everything that can be computed and
tested on paper lives here: HC-SR04 echo time -> distance with the speed of sound at the air
temperature, the firing schedule of several sonars that must not hear each other, the map
from a wheel speed to an H-bridge direction and PWM duty (dead band, minimum and maximum duty),
quadrature decoding of encoder edges and the wrap of a tick counter. Times are passed in
(seconds or kernel nanoseconds); nothing here reads a clock.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

# HC-SR04 datasheet: 2 cm .. 4 m, a >= 10 us trigger pulse, >= 60 ms between measurements so
# that an echo of the previous ping is not taken for the next one.
HCSR04_MIN_RANGE = 0.02          # m
HCSR04_MAX_RANGE = 4.0           # m
HCSR04_TRIGGER_PULSE = 10e-6     # s
HCSR04_MIN_CYCLE = 0.060         # s between two pings of any two sensors that can hear each other
# With nothing in range the module holds its echo pin high for about 38 ms.
HCSR04_NO_OBSTACLE_PULSE = 0.038  # s

# Dry air: c = 331.3 m/s * sqrt(1 + T / 273.15) (the usual ideal-gas approximation; within
# 0.1 % of tabulated values from -20 to 40 C, well under the sensor's 3 mm resolution).
SPEED_OF_SOUND_0C = 331.3        # m/s
ZERO_CELSIUS = 273.15            # K


def speed_of_sound(temperature_c: float) -> float:
    """Speed of sound in dry air at ``temperature_c`` degrees Celsius, m/s."""
    if not math.isfinite(temperature_c) or temperature_c <= -ZERO_CELSIUS:
        raise ValueError(f'temperature must be finite and above absolute zero, got '
                         f'{temperature_c!r} C')
    return SPEED_OF_SOUND_0C * math.sqrt(1.0 + temperature_c / ZERO_CELSIUS)


def echo_to_distance(echo_seconds: float, temperature_c: float = 20.0) -> float:
    """Distance in m of an HC-SR04 echo pulse of ``echo_seconds``: time x speed of sound / 2.

    The pulse lasts the sound's round trip, so the obstacle is half the travelled path away.
    A negative or non-finite pulse is no measurement: NaN (REP 117's "unknown").
    """
    if not math.isfinite(echo_seconds) or echo_seconds < 0.0:
        return math.nan
    return echo_seconds * speed_of_sound(temperature_c) / 2.0


def echo_from_distance(distance_m: float, temperature_c: float = 20.0) -> float:
    """The echo pulse (s) an HC-SR04 gives for an obstacle at ``distance_m`` (for fakes, tests)."""
    return 2.0 * distance_m / speed_of_sound(temperature_c)


def echo_ns_to_distance(rising_ns: int, falling_ns: int, temperature_c: float = 20.0) -> float:
    """Distance of an echo from the kernel timestamps (ns) of its rising and falling edges."""
    return echo_to_distance((int(falling_ns) - int(rising_ns)) * 1e-9, temperature_c)


def sonar_slot(rate: float, sensors: int, min_cycle: float = HCSR04_MIN_CYCLE) -> float:
    """Seconds between two consecutive pings when ``sensors`` sonars are fired in turn.

    The sonars share the air: each ping waits ``min_cycle`` (60 ms) after the previous one of
    any sensor, and faster than ``rate`` per sensor is never needed. At 10 Hz with two sensors
    that is 60 ms (each sensor is then measured every 120 ms, 8.3 Hz): the datasheet wins over
    the rate.
    """
    if rate <= 0.0 or sensors < 1:
        raise ValueError(f'rate must be positive and sensors at least 1, got {rate}, {sensors}')
    return max(1.0 / (rate * sensors), min_cycle)


class FiringSchedule:
    """Which sonar to fire and when: in turn, ``slot`` seconds apart (see :func:`sonar_slot`).

    ``next_ping(now)`` returns (sensor index, time to fire); ``fired(index, at)`` records the
    actual trigger time, so a late ping pushes the next one back and two pings are never
    closer than ``slot``.
    """

    def __init__(self, sensors: int, slot: float) -> None:
        if sensors < 1 or not slot > 0.0:
            raise ValueError(f'need a sensor and a positive slot, got {sensors}, {slot}')
        self.sensors = sensors
        self.slot = slot
        self._next_index = 0
        self._last_fire: float | None = None

    def next_ping(self, now: float) -> tuple[int, float]:
        """(index of the next sensor, earliest time it may fire, >= now)."""
        at = now if self._last_fire is None else max(now, self._last_fire + self.slot)
        return self._next_index, at

    def fired(self, index: int, at: float) -> None:
        """Record that sensor ``index`` was triggered at time ``at`` (s)."""
        self._last_fire = at
        self._next_index = (index + 1) % self.sensors


@dataclasses.dataclass(frozen=True)
class DutyMap:
    """Wheel speed (rad/s) -> H-bridge drive (direction, duty fraction 0..1).

    ``dead_band``: below this speed the motor is stopped (a geared hobby motor does not turn at
    a few percent duty, it only hums and heats). Above it the duty rises linearly from
    ``min_duty`` (the duty that just overcomes static friction) at the dead band to
    ``max_duty`` at ``max_wheel_speed``; ``max_duty`` limits the duty (e.g. a 6 V motor on a
    7.4 V battery: 0.8).
    """

    max_wheel_speed: float
    dead_band: float = 0.5
    min_duty: float = 0.0
    max_duty: float = 1.0

    def __post_init__(self) -> None:
        if not self.max_wheel_speed > 0.0:
            raise ValueError(f'max_wheel_speed must be positive, got {self.max_wheel_speed}')
        if not 0.0 <= self.dead_band < self.max_wheel_speed:
            raise ValueError(f'dead_band must be in 0..max_wheel_speed, got {self.dead_band}')
        if not 0.0 <= self.min_duty <= self.max_duty <= 1.0:
            raise ValueError('need 0 <= min_duty <= max_duty <= 1, got '
                             f'{self.min_duty}, {self.max_duty}')

    def drive(self, speed: float) -> tuple[int, float]:
        """(direction +1 forward / -1 reverse / 0 stop, duty 0..max_duty) of one wheel."""
        if not math.isfinite(speed):
            raise ValueError(f'wheel speed must be finite, got {speed!r}')
        magnitude = abs(speed)
        if magnitude < self.dead_band or magnitude == 0.0:
            return 0, 0.0
        span = self.max_wheel_speed - self.dead_band
        fraction = min(1.0, (magnitude - self.dead_band) / span) if span > 0 else 1.0
        duty = self.min_duty + (self.max_duty - self.min_duty) * fraction
        return (1 if speed > 0 else -1), min(duty, self.max_duty)


def duty_to_ns(duty: float, period_ns: int) -> int:
    """A duty fraction as the PWM sysfs ``duty_cycle`` value in ns (0 <= value <= period)."""
    if not 0.0 <= duty <= 1.0:
        raise ValueError(f'duty must be in 0..1, got {duty!r}')
    return min(int(period_ns), int(round(duty * period_ns)))


def wrap_counter(value: int, bits: int) -> int:
    """A tick count as a ``bits``-wide unsigned hardware counter (wraps at 2**bits)."""
    return int(value) % (1 << int(bits))


# Gray-code order of a quadrature encoder's (A, B) levels when turning forward: 00 01 11 10.
_GRAY = {(0, 0): 0, (0, 1): 1, (1, 1): 2, (1, 0): 3}


class QuadratureDecoder:
    """x4 decoding of a quadrature encoder's channel levels, one edge at a time.

    ``edge(a, b)`` takes the levels after an edge on either channel and returns the step:
    +1 one state forward in the Gray order 00-01-11-10, -1 backward, 0 no change; a jump of
    two states (an edge was missed: both channels changed) counts as an error in ``errors``
    and moves nothing, since its direction is unknown.
    """

    def __init__(self, a: int = 0, b: int = 0) -> None:
        self._state = _GRAY[(int(bool(a)), int(bool(b)))]
        self.count = 0
        self.errors = 0

    def edge(self, a: int, b: int) -> int:
        """Advance to levels (a, b); return the step (-1, 0, +1) and update ``count``."""
        state = _GRAY[(int(bool(a)), int(bool(b)))]
        difference = (state - self._state) % 4
        self._state = state
        if difference == 1:
            step = 1
        elif difference == 3:
            step = -1
        elif difference == 2:
            self.errors += 1
            step = 0
        else:
            step = 0
        self.count += step
        return step


def parse_pin(text: str) -> tuple[str, int | str]:
    """``'gpiochip1:28'`` (``'/dev/gpiochip1:28'``, ``'gpiochip0:GPIO23'``) -> (chip, line).

    A GPIO line is named by its chip and its offset (or name) on that chip, which is how the
    kernel's character device (and libgpiod) addresses it.
    """
    chip, sep, line = str(text).strip().rpartition(':')
    if not sep or not chip or not line:
        raise ValueError(f'GPIO pin {text!r} must be CHIP:LINE, e.g. gpiochip0:23')
    path = chip if chip.startswith('/') else f'/dev/{chip}'
    return path, int(line) if line.isdigit() else line


def check_distinct(pins: Mapping[str, str], parse: Callable[[str], tuple[str, int | str]],
                   kind: str = 'GPIO line') -> None:
    """Refuse a wiring that names one line (or PWM channel) for two roles (empty ones are
    unused): a board file's typo would otherwise make one request fail as "busy", or merge two
    roles into one line. ValueError naming both parameters."""
    seen: dict[tuple[str, int | str], str] = {}
    for role, text in pins.items():
        if not text:
            continue
        key = parse(text)
        if key in seen:
            raise ValueError(f'{seen[key]} and {role} are the same {kind} ({text}): '
                             'each needs its own')
        seen[key] = role


def parse_pwm(text: str) -> tuple[str, int]:
    """``'pwmchip0:1'`` -> ('pwmchip0', 1): a PWM output as its sysfs chip and channel."""
    chip, sep, channel = str(text).strip().partition(':')
    if not sep or not chip.startswith('pwmchip') or not chip[7:].isdigit() \
            or not channel.isdigit():
        raise ValueError(f'PWM output {text!r} must be pwmchipN:CHANNEL, e.g. pwmchip0:1')
    return chip, int(channel)
