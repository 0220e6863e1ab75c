"""GPIO lines through libgpiod's v2 Python bindings (``gpiod`` >= 2), with clear start-up errors.

The backends never import ``gpiod`` themselves: they get a *GPIO library* object, the real
``gpiod`` module or ``follower_drivers.hw.fake`` (the same names: ``request_lines``,
``LineSettings``, ``line.Direction``, ``line.Value``, ``line.Edge``, ``line.Clock``,
``EdgeEvent.Type``), so the tests run the very code that drives the robot.
"""
from __future__ import annotations

import errno
import os
from collections.abc import Mapping
from typing import Any

from follower_core.hardware import parse_pin
from follower_drivers.backends import BackendUnavailable

CONSUMER = 'follower'
PERMISSION_HINT = ('add the user to the gpio group (sudo usermod -aG gpio $USER, then log in '
                   'again) or install the udev rule of docs/hardware.md')


def real_gpio_library() -> Any:
    """The ``gpiod`` module (v2 API), or BackendUnavailable saying how to get it."""
    try:
        import gpiod
    except ImportError as exc:
        raise BackendUnavailable(
            'the gpiod Python bindings (libgpiod v2) are not installed: pip install '
            'gpiod==2.5.0 (requirements.txt)') from exc
    if not hasattr(gpiod, 'request_lines'):
        raise BackendUnavailable(f'gpiod {getattr(gpiod, "__version__", "?")} is the old v1 '
                                 'API; the drivers need gpiod >= 2 (requirements.txt)')
    return gpiod


def group_pins(pins: Mapping[str, str]) -> dict[str, dict[str, int | str]]:
    """{role: 'chip:line'} -> {chip path: {role: line}} (one line request per chip)."""
    chips: dict[str, dict[str, int | str]] = {}
    for role, text in pins.items():
        path, line = parse_pin(text)
        chips.setdefault(path, {})[role] = line
    return chips


def request_lines(gpio: Any, chip: str, config: Mapping[int | str, Any],
                  what: str, output_values: Mapping[int | str, Any] | None = None) -> Any:
    """``gpio.request_lines`` with the start-up failures turned into one readable reason."""
    try:
        return gpio.request_lines(chip, consumer=CONSUMER, config=dict(config),
                                  output_values=dict(output_values) if output_values else None)
    except FileNotFoundError as exc:
        raise BackendUnavailable(f'{what}: GPIO chip {chip} not found (gpiodetect lists the '
                                 'chips of this board; check the board file)') from exc
    except PermissionError as exc:
        raise BackendUnavailable(f'{what}: permission denied on {chip}: {PERMISSION_HINT}') \
            from exc
    except (OSError, ValueError) as exc:
        lines = sorted(map(str, config))
        if getattr(exc, 'errno', None) == errno.EBUSY:
            raise BackendUnavailable(
                f'{what}: line {", ".join(lines)} of {chip} is in use by another program, '
                'another follower node or a kernel driver (gpioinfo shows its consumer; on a '
                'Raspberry Pi, dtparam=spi=on takes BCM 7-11 and i2c takes 2-3): free it or '
                'choose another line in the board file') from exc
        # EINVAL: no such line on the chip; ValueError: an unknown line name.
        raise BackendUnavailable(f'{what}: cannot request lines {lines} of {chip}: {exc} '
                                 '(gpioinfo lists the lines of each chip)') from exc


def output_settings(gpio: Any) -> Any:
    """Push-pull output, starting inactive (low): motors and triggers off until commanded."""
    return gpio.LineSettings(direction=gpio.line.Direction.OUTPUT,
                             output_value=gpio.line.Value.INACTIVE)


def edge_settings(gpio: Any, edge: str = 'both') -> Any:
    """Input with edge events stamped by the kernel's monotonic clock."""
    edges = {'both': gpio.line.Edge.BOTH, 'rising': gpio.line.Edge.RISING}
    return gpio.LineSettings(direction=gpio.line.Direction.INPUT, edge_detection=edges[edge],
                             event_clock=gpio.line.Clock.MONOTONIC)


def level(gpio: Any, value: Any) -> int:
    """A line value (gpiod.line.Value) as 0 or 1."""
    return 1 if value == gpio.line.Value.ACTIVE else 0


def value_of(gpio: Any, on: int | bool) -> Any:
    """0/1 as a gpiod.line.Value."""
    return gpio.line.Value.ACTIVE if on else gpio.line.Value.INACTIVE


def check_access(path: str, what: str, group: str = 'gpio') -> None:
    """A sysfs file or folder we must write: missing or not writable -> a reason to act on."""
    if not os.path.exists(path):
        raise BackendUnavailable(f'{what}: {path} not found')
    if not os.access(path, os.W_OK):
        raise BackendUnavailable(f'{what}: permission denied on {path}: add the user to the '
                                 f'{group} group or install the udev rule of docs/hardware.md')
