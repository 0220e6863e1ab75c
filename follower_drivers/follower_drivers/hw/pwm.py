"""One PWM output through the Linux PWM sysfs interface (kernel ABI: sysfs-class-pwm).

``<root>/pwmchipN/export`` takes a channel number and creates ``pwmchipN/pwmM/`` with
``period``, ``duty_cycle`` (both in ns) and ``enable``. The folder may appear a moment after the
export (udev then fixes its permissions), so it is waited for. Writes are plain text; an
``OSError`` from any of them is the caller's to handle (the motor backend turns every output
off and fails). ``root`` is a parameter so the tests run this code on a fake tree.
"""
from __future__ import annotations

import time
from pathlib import Path

from follower_drivers.hw.gpio import BackendUnavailable, check_access

PWM_HINT = ('enable the PWM outputs first (Raspberry Pi: dtoverlay=pwm-2chan in '
            '/boot/firmware/config.txt; BeagleBone: config-pin P9_14 pwm); see docs/hardware.md')


def write_text(path: Path, value: int | str) -> None:
    """Write one sysfs attribute (no newline: the kernel parses the number)."""
    with open(path, 'w', encoding='ascii') as stream:
        stream.write(str(value))


class SysfsPwm:
    """A PWM channel: exported, period set, duty 0, enabled; ``set_duty_ns`` changes the duty."""

    def __init__(self, root: str | Path, chip: str, channel: int, period_ns: int,
                 export_timeout: float = 2.0) -> None:
        self.name = f'{chip}:{channel}'
        chip_dir = Path(root) / chip
        if not chip_dir.is_dir():
            raise BackendUnavailable(f'PWM {self.name}: {chip_dir} not found; {PWM_HINT}')
        self.path = self.folder(root, chip, channel)
        if not self.path.is_dir():
            check_access(str(chip_dir / 'export'), f'PWM {self.name}')
            try:
                write_text(chip_dir / 'export', channel)
            except OSError as exc:
                raise BackendUnavailable(f'PWM {self.name}: export failed: {exc}') from exc
            deadline = time.monotonic() + export_timeout
            while not self.path.is_dir() and time.monotonic() < deadline:
                time.sleep(0.02)
            if not self.path.is_dir():
                raise BackendUnavailable(f'PWM {self.name}: {self.path} did not appear after '
                                         f'the export; {PWM_HINT}')
        for attribute in ('period', 'duty_cycle', 'enable'):
            check_access(str(self.path / attribute), f'PWM {self.name}')
        self.period_ns = int(period_ns)
        self.duty_ns = 0
        # duty <= period at every step: duty 0 first, then the period, then on.
        write_text(self.path / 'duty_cycle', 0)
        write_text(self.path / 'period', self.period_ns)
        write_text(self.path / 'enable', 1)

    @staticmethod
    def folder(root: str | Path, chip: str, channel: int) -> Path:
        """The sysfs folder of a channel once exported: <root>/pwmchipN/pwmM."""
        return Path(root) / chip / f'pwm{channel}'

    def set_duty_ns(self, duty_ns: int) -> None:
        """Set the high time in ns (0..period); only changed values are written."""
        duty_ns = max(0, min(int(duty_ns), self.period_ns))
        if duty_ns != self.duty_ns:
            write_text(self.path / 'duty_cycle', duty_ns)
            self.duty_ns = duty_ns

    def off(self) -> None:
        """Duty 0 and disabled (the output low): the always-safe state."""
        self.duty_ns = 0
        try:
            write_text(self.path / 'duty_cycle', 0)
        finally:
            write_text(self.path / 'enable', 0)
