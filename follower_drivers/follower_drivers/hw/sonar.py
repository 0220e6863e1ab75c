"""Two HC-SR04 ultrasonic sensors on GPIO lines (paper section 4: sensor 1 left, 2 right).

A ping: a 10 us high pulse on TRIG; the module answers with a high pulse on ECHO as long as the
sound's round trip. The pulse is timed from the kernel's edge-event timestamps (libgpiod v2,
monotonic clock), not from Python's clock, so a busy interpreter does not bend the distance.
The sensors are fired in turn by a thread at least 60 ms apart (follower_core.hardware
FiringSchedule), each result is kept with its time, and ``read()`` returns the newest pair:

* a pulse -> metres at the configured air temperature (the node maps it to REP 117: beyond
  max_range +inf, below min_range -inf);
* no rising edge within ``echo_timeout`` -> NaN ("no echo": REP 117's unknown);
* a rising edge without a falling one within ``echo_timeout``, or ECHO already high before the
  ping -> NaN ("echo stuck high": a wiring or power fault, reported);
* a reading older than three rounds (the thread stalled) -> NaN.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from follower_core.hardware import (HCSR04_MIN_CYCLE, HCSR04_TRIGGER_PULSE, FiringSchedule,
                                    echo_ns_to_distance, parse_pin, sonar_slot)
from follower_drivers.backends import SonarBackend
from follower_drivers.hw.gpio import (edge_settings, level, output_settings, request_lines,
                                      value_of)

Reporter = Callable[[str], None]


def _busy_wait(seconds: float) -> None:
    """Hold for ``seconds`` (10 us: far below what time.sleep can do)."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


class HcSr04:
    """One HC-SR04: a trigger output and an echo input with edge events."""

    def __init__(self, gpio: Any, name: str, trigger_pin: str, echo_pin: str) -> None:
        self.gpio = gpio
        self.name = name
        trigger_chip, self.trigger_line = parse_pin(trigger_pin)
        echo_chip, self.echo_line = parse_pin(echo_pin)
        self.trigger = request_lines(gpio, trigger_chip, {self.trigger_line:
                                                          output_settings(gpio)},
                                     f'{name} sonar trigger {trigger_pin}')
        try:
            self.echo = request_lines(gpio, echo_chip, {self.echo_line: edge_settings(gpio)},
                                      f'{name} sonar echo {echo_pin}')
        except Exception:
            self.trigger.release()
            raise
        self.last_trigger: float | None = None   # time.monotonic() once the trigger went high

    def ping(self, temperature_c: float, echo_timeout: float) -> tuple[float, str]:
        """One measurement: (distance m or NaN, '' or the fault)."""
        gpio = self.gpio
        while self.echo.wait_edge_events(0):            # forget edges of an earlier ping
            self.echo.read_edge_events()
        if level(gpio, self.echo.get_value(self.echo_line)):
            return math.nan, 'echo stuck high (high before the ping)'
        self.trigger.set_value(self.trigger_line, gpio.line.Value.ACTIVE)
        self.last_trigger = time.monotonic()
        _busy_wait(HCSR04_TRIGGER_PULSE)
        self.trigger.set_value(self.trigger_line, gpio.line.Value.INACTIVE)
        deadline = time.monotonic() + echo_timeout
        rising = None
        rising_type = gpio.EdgeEvent.Type.RISING_EDGE
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0 or not self.echo.wait_edge_events(remaining):
                break
            for event in self.echo.read_edge_events():
                if event.event_type == rising_type:
                    rising = event.timestamp_ns
                elif rising is not None:
                    return echo_ns_to_distance(rising, event.timestamp_ns, temperature_c), ''
        if rising is None:
            return math.nan, 'no echo'
        return math.nan, f'echo stuck high (no falling edge within {echo_timeout:g} s)'

    def close(self) -> None:
        """Trigger low, lines released."""
        try:
            self.trigger.set_value(self.trigger_line, value_of(self.gpio, 0))
        finally:
            self.trigger.release()
            self.echo.release()


class GpioSonarPair(SonarBackend):
    """Left and right HC-SR04 fired in turn by a background thread (see the module docstring).

    ``temperature`` (C), ``echo_timeout`` (s) may be changed while it runs; ``report`` receives
    a line when a sensor's fault starts or ends.
    """

    def __init__(self, gpio: Any, pins: dict[str, str], *, rate: float = 10.0,
                 temperature: float = 20.0, echo_timeout: float = 0.05,
                 min_cycle: float = HCSR04_MIN_CYCLE, report: Reporter | None = None) -> None:
        self.temperature = temperature
        self.echo_timeout = echo_timeout
        self.report = report or (lambda text: None)
        self.pins = tuple(f"{pins[f'{side}_trigger_pin']}/{pins[f'{side}_echo_pin']}"
                          for side in ('left', 'right'))
        self.sensors: list[HcSr04] = []
        try:
            for side in ('left', 'right'):
                self.sensors.append(HcSr04(gpio, side, pins[f'{side}_trigger_pin'],
                                           pins[f'{side}_echo_pin']))
        except Exception:
            for sensor in self.sensors:
                sensor.close()
            raise
        self.schedule = FiringSchedule(len(self.sensors), sonar_slot(rate, len(self.sensors),
                                                                     min_cycle))
        self._lock = threading.Lock()
        self._latest: list[tuple[float, float]] = [(math.nan, -math.inf)] * len(self.sensors)
        self._faults = [''] * len(self.sensors)
        self._fresh = [True] * len(self.sensors)     # at the last read()
        self.pings: list[tuple[int, float]] = []      # (sensor, trigger time): the last 100
        self._stop = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name='hcsr04', daemon=True)
        self._thread.start()

    @property
    def slot(self) -> float:
        """Seconds between two pings (>= 60 ms)."""
        return self.schedule.slot

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                index, at = self.schedule.next_ping(time.monotonic())
                if self._stop.wait(max(0.0, at - time.monotonic())):
                    break
                sensor = self.sensors[index]
                sensor.last_trigger = None
                fired = time.monotonic()
                distance, fault = sensor.ping(self.temperature, self.echo_timeout)
                # The slot counts from the trigger edge itself: the work before it in ping()
                # varies by tens of microseconds, and two triggers must be 60 ms apart.
                if sensor.last_trigger is not None:
                    fired = sensor.last_trigger
                self.schedule.fired(index, fired)
                with self._lock:
                    self._latest[index] = (distance, fired)
                    self.pings = (self.pings + [(index, fired)])[-100:]
                if fault != self._faults[index]:
                    name = self.sensors[index].name
                    self.report(f'{name} sonar: {fault}' if fault else f'{name} sonar: echo back')
                    self._faults[index] = fault
        except BaseException as exc:  # noqa: BLE001 - read() reports it; the node goes on
            self._error = exc

    def read(self) -> tuple[float, float]:
        if self._error is not None:
            raise RuntimeError(f'sonar thread failed: {self._error}')
        oldest = time.monotonic() - 3.0 * self.schedule.slot * len(self.sensors)
        with self._lock:
            fresh = [at >= oldest for _, at in self._latest]
            values = [distance if ok else math.nan
                      for (distance, _), ok in zip(self._latest, fresh)]
            self._fresh = fresh
        return values[0], values[1]

    def faults(self) -> tuple[str, str]:
        """Each sensor's fault at the last read(): its last ping's ('no echo', 'echo stuck
        high ...'), or 'stalled' when its reading was too old to use."""
        faults = [fault if ok else 'stalled (no new ping for three rounds)'
                  for fault, ok in zip(self._faults, self._fresh)]
        return faults[0], faults[1]

    @property
    def device(self) -> str:
        """'HC-SR04 left TRIG/ECHO pins, right ...' (the diagnostics' hardware_id)."""
        left, right = self.pins
        return f'HC-SR04 left {left}, right {right}'

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        for sensor in self.sensors:
            sensor.close()
