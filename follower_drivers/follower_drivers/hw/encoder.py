"""Wheel encoders: gpiod edge events counted by a thread, or the BeagleBone's eQEP counter.

* ``quadrature``: channels A and B, both edges of both (x4): a state machine
  (follower_core.hardware.QuadratureDecoder) gives the direction from the order of the edges;
  ticks_per_revolution counts all four edges of a cycle.
* ``single``: rising edges of channel A (x1). The direction comes from the second channel
  when it is wired (B's level at A's rising edge: high forward, low backward, by the
  quadrature order 00-01-11-10), else from the sign of the last motor command
  (``set_direction``), as on the QuickBot's single-channel encoders.
* ``eqep``: the hardware quadrature counter of the AM335x (kernel counter subsystem,
  ``/sys/bus/counter/devices/counterN/count0/count``, or the older ``.../eqep/position``):
  read on demand, no thread.

``read()`` is the raw counter wrapped at ``2**counter_bits``, as /wheel/encoders publishes it.
"""
from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from follower_core.hardware import QuadratureDecoder, parse_pin, wrap_counter
from follower_drivers.backends import BackendUnavailable
from follower_drivers.hw.gpio import edge_settings, level, request_lines

ENCODER_TYPES = ('quadrature', 'single', 'eqep')


class _Wheel:
    def __init__(self, inverted: bool) -> None:
        self.sign = -1 if inverted else 1
        self.count = 0
        self.direction = 1
        self.decoder: QuadratureDecoder | None = None


class GpioEncoders:
    """Both wheels' encoders counted from edge events by one thread per GPIO chip."""

    def __init__(self, gpio: Any, pins: dict[str, str], mode: str, counter_bits: int,
                 inverted: tuple[bool, bool] = (False, False)) -> None:
        if mode not in ('quadrature', 'single'):
            raise ValueError(f'GPIO encoder mode must be quadrature or single, got {mode!r}')
        self.gpio = gpio
        self.mode = mode
        self.bits = counter_bits
        self.wheels = {'left': _Wheel(inverted[0]), 'right': _Wheel(inverted[1])}
        by_chip: dict[str, dict[int | str, tuple[str, str]]] = {}
        self.b_wired = {side: bool(pins.get(f'{side}_encoder_b')) for side in self.wheels}
        for side in self.wheels:
            for channel in ('a', 'b'):
                if channel == 'b' and not self.b_wired[side]:
                    continue              # single-channel: the command gives the direction
                chip, line = parse_pin(pins[f'{side}_encoder_{channel}'])
                by_chip.setdefault(chip, {})[line] = (side, channel)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._requests: list[tuple[Any, dict]] = []
        self.error: BaseException | None = None
        try:
            for chip, lines in by_chip.items():
                request = request_lines(gpio, chip, {line: edge_settings(gpio, 'both')
                                                     for line in lines},
                                        f'wheel encoders on {chip}')
                # Events carry offsets; a line may have been named: map through the request.
                by_offset = {offset: lines[line]
                             for offset, line in zip(request.offsets, request.lines)}
                self._requests.append((request, by_offset))
        except Exception:
            self._release()
            raise
        self._levels_now = self._levels()
        if mode == 'quadrature':
            for side, wheel in self.wheels.items():
                wheel.decoder = QuadratureDecoder(self._levels_now[(side, 'a')],
                                                  self._levels_now[(side, 'b')])
        self._threads = [threading.Thread(target=self._count, args=(request, lines),
                                          name='encoders', daemon=True)
                         for request, lines in self._requests]
        for thread in self._threads:
            thread.start()

    def _levels(self) -> dict[tuple[str, str], int]:
        out = {}
        for request, lines in self._requests:
            for offset, role in lines.items():
                out[role] = level(self.gpio, request.get_value(offset))
        return out

    def _count(self, request: Any, lines: dict) -> None:
        rising = self.gpio.EdgeEvent.Type.RISING_EDGE
        try:
            while not self._stop.is_set():
                if not request.wait_edge_events(0.1):
                    continue
                for event in request.read_edge_events():
                    side, channel = lines[event.line_offset]
                    wheel = self.wheels[side]
                    with self._lock:
                        self._levels_now[(side, channel)] = int(event.event_type == rising)
                        if self.mode == 'single':
                            if channel == 'a' and event.event_type == rising:
                                direction = wheel.direction if not self.b_wired[side] else \
                                    (1 if self._levels_now[(side, 'b')] else -1)
                                wheel.count += direction * wheel.sign
                            continue
                        step = wheel.decoder.edge(self._levels_now[(side, 'a')],
                                                  self._levels_now[(side, 'b')])
                        wheel.count += step * wheel.sign
        except BaseException as exc:  # noqa: BLE001 - read() reports it
            self.error = exc

    def set_direction(self, left: int, right: int) -> None:
        """Single-channel mode: the commanded sign of each wheel (0 keeps the last one)."""
        with self._lock:
            for wheel, direction in ((self.wheels['left'], left), (self.wheels['right'], right)):
                if direction:
                    wheel.direction = 1 if direction > 0 else -1

    def read(self) -> tuple[int, int]:
        if self.error is not None:
            raise RuntimeError(f'encoder thread failed: {self.error}')
        with self._lock:
            return (wrap_counter(self.wheels['left'].count, self.bits),
                    wrap_counter(self.wheels['right'].count, self.bits))

    @property
    def decode_errors(self) -> int:
        """Quadrature steps of two states (a missed edge): a sign of too fast or noisy lines."""
        return sum(w.decoder.errors for w in self.wheels.values() if w.decoder is not None)

    def _release(self) -> None:
        for request, _ in self._requests:
            request.release()
        self._requests = []

    def close(self) -> None:
        self._stop.set()
        for thread in getattr(self, '_threads', []):
            thread.join(timeout=1.0)
        self._release()


class EqepEncoders:
    """The AM335x eQEP counters through sysfs (BeagleBone Black), read on demand."""

    def __init__(self, left_path: str, right_path: str, counter_bits: int,
                 inverted: tuple[bool, bool] = (False, False)) -> None:
        self.paths = (Path(left_path), Path(right_path))
        self.signs = tuple(-1 if flag else 1 for flag in inverted)
        self.bits = counter_bits
        for path in self.paths:
            if not path.is_file():
                raise BackendUnavailable(
                    f'eQEP counter {path} not found (load the eQEP overlay / ti-eqep driver and '
                    'check the board file; docs/hardware.md)')
        self.read()

    def set_direction(self, left: int, right: int) -> None:
        """The hardware counts both directions itself."""

    def read(self) -> tuple[int, int]:
        values = []
        for path, sign in zip(self.paths, self.signs):
            text = path.read_text(encoding='ascii').strip()
            try:
                raw = int(text)
            except ValueError as exc:
                raise ValueError(f'eQEP counter {path} holds {text!r}, not a count') from exc
            values.append(wrap_counter(sign * raw, self.bits))
        return values[0], values[1]

    def close(self) -> None:
        """Nothing to release."""
