"""Fake devices that behave like the real ones, so the hardware code paths run on any machine.

* A fake of the ``gpiod`` (v2) module: the same names the backends use (``request_lines``,
  ``LineSettings``, ``line.Direction/Value/Edge/Clock``, ``EdgeEvent.Type``) on in-process
  fake chips (:class:`FakeChip`, registered by path). Output writes are recorded with their
  monotonic time; edges are *scheduled* with kernel-style timestamps (ns of
  ``time.monotonic_ns``) and delivered by ``wait_edge_events``/``read_edge_events`` when
  their time has come, exactly as the kernel queues them.
* :class:`FakeSonar`: an HC-SR04 on a fake chip: a trigger pulse schedules the echo pulse for an
  obstacle at ``distance`` (or no echo, or an echo stuck high).
* :class:`FakePwmTree`: a ``/sys/class/pwm`` look-alike in a folder (plain files).
* :class:`FakeMotorPlant`: reads the fake PWM files and direction lines and turns them into
  quadrature edges on the fake encoder lines (a wheel speed proportional to the duty), so the
  whole graph can run closed-loop on fakes.

The drivers use these with ``backend: fake`` (see docs/drivers.md); the tests use them directly.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from follower_core.hardware import echo_from_distance

__version__ = '2.5.0-fake'


class Direction(enum.Enum):
    AS_IS = 1
    INPUT = 2
    OUTPUT = 3


class Value(enum.Enum):
    INACTIVE = 0
    ACTIVE = 1


class Edge(enum.Enum):
    NONE = 1
    RISING = 2
    FALLING = 3
    BOTH = 4


class Clock(enum.Enum):
    MONOTONIC = 1
    REALTIME = 2
    HTE = 3


line = SimpleNamespace(Direction=Direction, Value=Value, Edge=Edge, Clock=Clock)


@dataclasses.dataclass
class LineSettings:
    """The subset of gpiod.LineSettings the backends set."""

    direction: Direction = Direction.AS_IS
    edge_detection: Edge = Edge.NONE
    event_clock: Clock = Clock.MONOTONIC
    output_value: Value = Value.INACTIVE
    active_low: bool = False


class EdgeEvent:
    """A kernel edge event: type, timestamp (ns), line offset."""

    class Type(enum.Enum):
        RISING_EDGE = 1
        FALLING_EDGE = 2

    def __init__(self, event_type: 'EdgeEvent.Type', timestamp_ns: int, line_offset: int,
                 seqno: int) -> None:
        self.event_type = event_type
        self.timestamp_ns = timestamp_ns
        self.line_offset = line_offset
        self.global_seqno = seqno
        self.line_seqno = seqno

    def __repr__(self) -> str:
        return f'EdgeEvent({self.event_type.name}, {self.timestamp_ns}, {self.line_offset})'


class RequestReleasedError(Exception):
    """Used after release(), like gpiod's."""


OutputListener = Callable[[int, int, int], None]   # (offset, new level, monotonic ns)


class FakeChip:
    """A GPIO chip: line levels, scheduled edges, recorded output writes."""

    def __init__(self, path: str, num_lines: int = 64, names: dict[str, int] | None = None,
                 permission_denied: bool = False) -> None:
        self.path = path
        self.num_lines = num_lines
        self.names = dict(names or {})
        self.permission_denied = permission_denied
        self.levels = [0] * num_lines
        self.requested: dict[int, 'FakeLineRequest'] = {}
        self.writes: list[tuple[int, int, int]] = []     # (offset, level, ns) of outputs
        self._scheduled: list[tuple[int, int, int]] = []  # (ns, offset, level)
        self._listeners: dict[int, list[OutputListener]] = {}
        self.condition = threading.Condition()
        self._seqno = 0

    def offset(self, line_id: int | str) -> int:
        if isinstance(line_id, str):
            if line_id not in self.names:
                raise ValueError(f'no line named {line_id!r} on {self.path}')
            return self.names[line_id]
        if not 0 <= int(line_id) < self.num_lines:
            raise ValueError(f'offset {line_id} out of range on {self.path}')
        return int(line_id)

    def schedule(self, offset: int, level: int, at_ns: int) -> None:
        """Make input ``offset`` change to ``level`` at monotonic time ``at_ns``."""
        with self.condition:
            self._scheduled.append((int(at_ns), offset, int(level)))
            self._scheduled.sort()
            self.condition.notify_all()

    def on_output(self, offset: int, listener: OutputListener) -> None:
        """Call ``listener(offset, level, ns)`` whenever the line is driven."""
        self._listeners.setdefault(offset, []).append(listener)

    def next_due(self) -> int | None:
        with self.condition:
            return self._scheduled[0][0] if self._scheduled else None

    def settle(self, now_ns: int | None = None) -> None:
        """Apply every scheduled change whose time has come; queue its edge event."""
        now_ns = time.monotonic_ns() if now_ns is None else now_ns
        with self.condition:
            while self._scheduled and self._scheduled[0][0] <= now_ns:
                at, offset, level = self._scheduled.pop(0)
                if self.levels[offset] == level:
                    continue
                self.levels[offset] = level
                self._seqno += 1
                request = self.requested.get(offset)
                if request is not None:
                    request._edge(offset, level, at, self._seqno)

    def drive(self, offset: int, level: int) -> None:
        now = time.monotonic_ns()
        with self.condition:
            self.levels[offset] = level
            self.writes.append((offset, level, now))
        for listener in self._listeners.get(offset, []):
            listener(offset, level, now)


CHIPS: dict[str, FakeChip] = {}


def add_chip(path: str, num_lines: int = 64, **kwargs: Any) -> FakeChip:
    """Register (or replace) a fake chip at ``path`` (e.g. '/dev/gpiochip0')."""
    CHIPS[path] = FakeChip(path, num_lines, **kwargs)
    return CHIPS[path]


def reset() -> None:
    """Forget every fake chip."""
    CHIPS.clear()


class FakeLineRequest:
    """gpiod.LineRequest on a fake chip."""

    def __init__(self, chip: FakeChip, config: dict[int | str, LineSettings]) -> None:
        self.chip = chip
        self.lines = list(config)
        self.offsets = [chip.offset(line_id) for line_id in self.lines]
        self.settings = {chip.offset(k): v or LineSettings() for k, v in config.items()}
        self._events: list[EdgeEvent] = []
        self.released = False

    @property
    def chip_name(self) -> str:
        return self.chip.path.rsplit('/', 1)[-1]

    def _check(self) -> None:
        if self.released:
            raise RequestReleasedError('GPIO lines have been released')

    def _edge(self, offset: int, level: int, at_ns: int, seqno: int) -> None:
        edge = self.settings[offset].edge_detection
        rising = level == 1
        if edge is Edge.BOTH or (edge is Edge.RISING and rising) or \
                (edge is Edge.FALLING and not rising):
            kind = EdgeEvent.Type.RISING_EDGE if rising else EdgeEvent.Type.FALLING_EDGE
            self._events.append(EdgeEvent(kind, at_ns, offset, seqno))

    def set_value(self, line_id: int | str, value: Value) -> None:
        self._check()
        offset = self.chip.offset(line_id)
        if self.settings[offset].direction is not Direction.OUTPUT:
            raise PermissionError(1, 'Operation not permitted: not an output line')
        self.chip.drive(offset, 1 if value == Value.ACTIVE else 0)

    def get_value(self, line_id: int | str) -> Value:
        self._check()
        self.chip.settle()
        return Value.ACTIVE if self.chip.levels[self.chip.offset(line_id)] else Value.INACTIVE

    def get_values(self, lines: Iterable[int | str] | None = None) -> list[Value]:
        return [self.get_value(line_id) for line_id in (lines or self.lines)]

    def wait_edge_events(self, timeout: float | None = None) -> bool:
        """True when an edge event can be read; waits at most ``timeout`` s."""
        self._check()
        end = time.monotonic_ns() + int((0.0 if timeout is None else float(
            timeout.total_seconds() if hasattr(timeout, 'total_seconds') else timeout)) * 1e9)
        while True:
            self.chip.settle()
            with self.chip.condition:
                if self._events:
                    return True
                now = time.monotonic_ns()
                if now >= end:
                    return False
                due = self.chip.next_due()
                wake = end if due is None else min(end, due)
                self.chip.condition.wait(max(0.0, (wake - now) * 1e-9))

    def read_edge_events(self, max_events: int | None = None) -> list[EdgeEvent]:
        self._check()
        self.chip.settle()
        with self.chip.condition:
            count = len(self._events) if max_events is None else max_events
            out, self._events = self._events[:count], self._events[count:]
        return out

    def release(self) -> None:
        if self.released:
            return
        for offset in self.offsets:
            self.chip.requested.pop(offset, None)
        self.released = True


def request_lines(path: str, config: dict, consumer: str | None = None,
                  event_buffer_size: int | None = None,
                  output_values: dict | None = None) -> FakeLineRequest:
    """gpiod.request_lines on a registered fake chip (missing: FileNotFoundError, like gpiod)."""
    chip = CHIPS.get(path)
    if chip is None:
        raise FileNotFoundError(2, 'No such file or directory', path)
    if chip.permission_denied:
        raise PermissionError(13, 'Permission denied', path)
    flat: dict[int | str, LineSettings] = {}
    for key, settings in config.items():
        for line_id in (key if isinstance(key, (tuple, list)) else (key,)):
            flat[line_id] = settings
    request = FakeLineRequest(chip, flat)
    busy = [offset for offset in request.offsets if offset in chip.requested]
    if busy:
        raise OSError(16, 'Device or resource busy', path)
    for offset in request.offsets:
        chip.requested[offset] = request
        settings = request.settings[offset]
        if settings.direction is Direction.OUTPUT:
            value = (output_values or {}).get(offset, settings.output_value)
            chip.drive(offset, 1 if value == Value.ACTIVE else 0)
    return request


# -- devices ------------------------------------------------------------------------------

NO_ECHO = 'no_echo'
STUCK_HIGH = 'stuck_high'


class FakeSonar:
    """An HC-SR04: after a trigger pulse the echo line goes high for the sound's round trip.

    ``distance`` is metres, or NO_ECHO (the echo never comes) or STUCK_HIGH (the echo rises and
    never falls); a callable is asked at every ping. ``triggers`` records (rise ns, width ns).
    """

    ECHO_DELAY = 450_000   # ns from the trigger's end to the echo's rise (8 cycles at 40 kHz)

    def __init__(self, chip: FakeChip, trigger: int, echo: int,
                 distance: float | str | Callable[[], float | str] = 1.0,
                 temperature: float = 20.0) -> None:
        self.chip = chip
        self.echo = echo
        self.distance = distance
        self.temperature = temperature
        self.triggers: list[tuple[int, int]] = []
        self._rise: int | None = None
        chip.on_output(trigger, self._on_trigger)

    def _on_trigger(self, offset: int, level: int, now_ns: int) -> None:
        if level:
            self._rise = now_ns
            return
        if self._rise is None:
            return
        self.triggers.append((self._rise, now_ns - self._rise))
        self._rise = None
        distance = self.distance() if callable(self.distance) else self.distance
        if distance == NO_ECHO:
            return
        start = now_ns + self.ECHO_DELAY
        self.chip.schedule(self.echo, 1, start)
        if distance == STUCK_HIGH:
            return
        width = int(round(echo_from_distance(float(distance), self.temperature) * 1e9))
        self.chip.schedule(self.echo, 0, start + width)


class FakePwmTree:
    """A /sys/class/pwm look-alike in ``root``: pwmchipN/{export,unexport,npwm[,pwmM/...]}.

    ``chips`` maps a chip folder to its channel count (none: an existing tree is used as is);
    ``exported`` channels get their folder at once, as after a boot-time export.
    """

    def __init__(self, root: str | Path, chips: dict[str, int] | None = None,
                 exported: Iterable[tuple[str, int]] = ()) -> None:
        self.root = Path(root)
        for chip, channels in (chips or {}).items():
            folder = self.root / chip
            folder.mkdir(parents=True, exist_ok=True)
            (folder / 'npwm').write_text(f'{channels}\n')
            for name in ('export', 'unexport'):
                (folder / name).write_text('')
        for chip, channel in exported:
            self.export(chip, channel)

    def export(self, chip: str, channel: int) -> Path:
        """What the kernel does on a write to export: the channel's folder, period 0, off."""
        folder = self.root / chip / f'pwm{channel}'
        folder.mkdir(parents=True, exist_ok=True)
        for name, value in (('period', '0'), ('duty_cycle', '0'), ('enable', '0'),
                            ('polarity', 'normal')):
            (folder / name).write_text(value + '\n')
        return folder

    def read(self, chip: str, channel: int) -> dict[str, int]:
        """period, duty_cycle, enable of one channel as numbers."""
        folder = self.root / chip / f'pwm{channel}'
        return {name: int((folder / name).read_text().strip() or 0)
                for name in ('period', 'duty_cycle', 'enable')}


class FakeMotorPlant:
    """Wheels driven by the fake PWM tree and lines, with encoders on a fake chip.

    Each wheel turns at ``max_wheel_speed`` x (signed duty / max_duty) rad/s (a motor with no
    lag: enough to close the loop), and its encoder emits quadrature edges (or rising pulses
    on A in single mode) with the wheel's angle, ``ticks_per_revolution`` per turn.
    """

    def __init__(self, tree: FakePwmTree, chip_of: Callable[[str], tuple[FakeChip, int]],
                 values: dict[str, Any], period: float = 0.01) -> None:
        self.tree = tree
        self.chip_of = chip_of
        self.values = values
        self.period = period
        self.angle = [0.0, 0.0]
        self._phase = [0, 0]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='fake_plant', daemon=True)
        self._thread.start()

    def _duty(self, text: str) -> float:
        chip, channel = text.split(':')
        try:
            state = self.tree.read(chip, int(channel))
        except (OSError, ValueError):
            return 0.0
        if not state['enable'] or not state['period']:
            return 0.0
        return state['duty_cycle'] / state['period']

    def _level(self, pin: str) -> int:
        chip, offset = self.chip_of(pin)
        return chip.levels[offset]

    def wheel_effort(self, side: str) -> float:
        """Signed drive of one wheel, -1..1 (brake and coast: 0)."""
        values = self.values
        if values['bridge'] == 'l298n':
            in1, in2 = self._level(values[f'{side}_in1']), self._level(values[f'{side}_in2'])
            duty = self._duty(values[f'{side}_pwm'])
            sign = 1 if (in1, in2) == (1, 0) else -1 if (in1, in2) == (0, 1) else 0
        else:
            forward = self._duty(values[f'{side}_pwm'])
            reverse = self._duty(values[f'{side}_pwm_reverse'])
            duty, sign = abs(forward - reverse), (1 if forward > reverse else -1)
            if min(forward, reverse) > 0.0:   # both on: brake
                duty = 0.0
        flip = -1 if values[f'{side}_inverted'] else 1
        return flip * sign * duty

    def _run(self) -> None:
        values = self.values
        last = time.monotonic()
        while not self._stop.wait(self.period):
            now = time.monotonic()
            dt, last = now - last, now
            for index, side in enumerate(('left', 'right')):
                effort = self.wheel_effort(side) / max(values['max_duty'], 1e-9)
                self.angle[index] += effort * values['max_wheel_speed'] * dt
                self._emit(index, side)

    def _emit(self, index: int, side: str) -> None:
        values = self.values
        ticks = math.floor(self.angle[index] / (2.0 * math.pi) * values['ticks_per_revolution'])
        flip = -1 if values[f'{side}_encoder_inverted'] else 1
        target = flip * ticks
        chip_a, a = self.chip_of(values[f'{side}_encoder_a'])
        now = time.monotonic_ns()
        while self._phase[index] != target:
            step = 1 if target > self._phase[index] else -1
            self._phase[index] += step
            if values['encoder_type'] == 'single':
                if values[f'{side}_encoder_b']:       # B's level tells the direction
                    chip_b, b = self.chip_of(values[f'{side}_encoder_b'])
                    chip_b.schedule(b, 1 if step > 0 else 0, now)
                    now += 1
                chip_a.schedule(a, 1, now)
                chip_a.schedule(a, 0, now + 1)
                now += 2
                continue
            chip_b, b = self.chip_of(values[f'{side}_encoder_b'])
            state = self._phase[index] % 4                # Gray order 00 01 11 10
            level_a, level_b = ((0, 0), (0, 1), (1, 1), (1, 0))[state]
            chip_a.schedule(a, level_a, now)
            chip_b.schedule(b, level_b, now)
            now += 1

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
