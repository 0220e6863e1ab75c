"""The two wheel motors behind an H-bridge (PWM sysfs + gpiod direction lines) and their encoders.

Bridges (``bridge`` parameter):

* ``l298n``: per motor IN1, IN2 (GPIO) and ENA (PWM). Forward IN1=1 IN2=0, reverse IN1=0
  IN2=1, duty on ENA. Brake: IN1=IN2=0 with ENA full on (datasheet: "fast motor stop",
  Ven=H, C=D); coast: ENA=0 (free running).
* ``two_pwm`` (DRV8833, or a TB6612FNG with PWMx tied high): per motor two PWM inputs.
  Forward PWM on IN1 and IN2 low, reverse the other way round; brake both full on; coast both
  off. An optional ``standby_pin`` (TB6612 STBY) is driven high while running.

Speed -> (direction, duty) is follower_core.hardware.DutyMap (dead band, minimum duty, duty
limit). Stopping brakes or coasts (``stop_mode``). Every output goes to zero (duty 0, PWM
disabled, all direction lines low) on close and on any write error; a write error is then
raised again (OSError) so that the node stops with status 1 rather than drive blind. A process
that dies without closing (SIGKILL, a crash in C) leaves the kernel's PWM running: a guard
process (follower_drivers.hw.pwm_guard) then disables every PWM channel.
"""
from __future__ import annotations

from typing import Any

from follower_core.hardware import DutyMap, duty_to_ns, parse_pin, parse_pwm
from follower_drivers.backends import MotorBackend
from follower_drivers.hw.gpio import output_settings, request_lines, value_of
from follower_drivers.hw.pwm import SysfsPwm
from follower_drivers.hw.pwm_guard import PwmGuard

BRIDGES = ('l298n', 'two_pwm')
STOP_MODES = ('brake', 'coast')


class _Outputs:
    """Direction lines (GPIO outputs), requested per chip, all starting low."""

    def __init__(self, gpio: Any, pins: dict[str, str]) -> None:
        self.gpio = gpio
        self.lines: dict[str, tuple[Any, int | str]] = {}
        self._requests: list[Any] = []
        by_chip: dict[str, dict[int | str, str]] = {}
        for role, text in pins.items():
            chip, line = parse_pin(text)
            by_chip.setdefault(chip, {})[line] = role
        try:
            for chip, lines in by_chip.items():
                request = request_lines(gpio, chip, {line: output_settings(gpio)
                                                     for line in lines},
                                        f'motor lines {sorted(lines.values())}')
                self._requests.append(request)
                for line, role in lines.items():
                    self.lines[role] = (request, line)
        except Exception:
            self.release()
            raise

    def set(self, role: str, on: int) -> None:
        request, line = self.lines[role]
        request.set_value(line, value_of(self.gpio, on))

    def all_low(self) -> None:
        for role in self.lines:
            self.set(role, 0)

    def release(self) -> None:
        for request in self._requests:
            request.release()
        self._requests = []


class _Motor:
    """One motor's bridge inputs."""

    def __init__(self, bridge: str, pwm: list[SysfsPwm], outputs: _Outputs, side: str) -> None:
        self.bridge = bridge
        self.pwm = pwm
        self.outputs = outputs
        self.side = side

    def drive(self, direction: int, duty: float, stop_mode: str) -> None:
        pwm = self.pwm
        if self.bridge == 'l298n':
            if direction == 0:
                self.outputs.set(f'{self.side}_in1', 0)
                self.outputs.set(f'{self.side}_in2', 0)
                pwm[0].set_duty_ns(pwm[0].period_ns if stop_mode == 'brake' else 0)
                return
            # Duty down first, then the direction, then the new duty: no full-speed reversal.
            pwm[0].set_duty_ns(min(pwm[0].duty_ns, duty_to_ns(duty, pwm[0].period_ns)))
            self.outputs.set(f'{self.side}_in1', 1 if direction > 0 else 0)
            self.outputs.set(f'{self.side}_in2', 0 if direction > 0 else 1)
            pwm[0].set_duty_ns(duty_to_ns(duty, pwm[0].period_ns))
            return
        forward, reverse = pwm
        if direction == 0:
            full = stop_mode == 'brake'
            forward.set_duty_ns(forward.period_ns if full else 0)
            reverse.set_duty_ns(reverse.period_ns if full else 0)
            return
        on, off = (forward, reverse) if direction > 0 else (reverse, forward)
        off.set_duty_ns(0)
        on.set_duty_ns(duty_to_ns(duty, on.period_ns))


class HBridgeMotors(MotorBackend):
    """Both wheels: set-points in rad/s through the duty map, ticks from ``encoders``."""

    def __init__(self, gpio: Any, *, bridge: str, pwm_root: str, pwm_frequency: float,
                 pwm: dict[str, str], pins: dict[str, str], duty_map: DutyMap,
                 stop_mode: str = 'brake', inverted: tuple[bool, bool] = (False, False),
                 encoders: Any = None) -> None:
        if bridge not in BRIDGES:
            raise ValueError(f'bridge must be one of {BRIDGES}, got {bridge!r}')
        self.bridge = bridge
        self.duty_map = duty_map
        self.stop_mode = stop_mode
        self.inverted = inverted
        self.encoders = encoders
        self.faulted = False
        period_ns = int(round(1e9 / pwm_frequency))
        self.channels: list[SysfsPwm] = []
        self.outputs: _Outputs | None = None
        self.guard: PwmGuard | None = None
        names = ['left_pwm', 'right_pwm'] if bridge == 'l298n' else \
            ['left_pwm', 'left_pwm_reverse', 'right_pwm', 'right_pwm_reverse']
        outputs = [parse_pwm(pwm[name]) for name in names]
        self.pwm_names = [pwm[name] for name in names]
        try:
            # The guard first: from the first enabled channel on, a dead process stops them.
            self.guard = PwmGuard([SysfsPwm.folder(pwm_root, chip, channel)
                                   for chip, channel in outputs])
            for chip, channel in outputs:
                self.channels.append(SysfsPwm(pwm_root, chip, channel, period_ns))
            self.outputs = _Outputs(gpio, pins)
            if 'standby' in pins:
                self.outputs.set('standby', 1)
        except BaseException:
            self._all_off()
            self._release_guard()
            raise
        split = 1 if bridge == 'l298n' else 2
        self.motors = (_Motor(bridge, self.channels[:split], self.outputs, 'left'),
                       _Motor(bridge, self.channels[split:], self.outputs, 'right'))
        self.drives = ((0, 0.0), (0, 0.0))

    def set_wheel_velocity(self, left: float, right: float) -> None:
        if self.faulted:
            raise OSError('motor outputs are off after an earlier write error')
        drives = []
        for speed, flip in ((left, self.inverted[0]), (right, self.inverted[1])):
            direction, duty = self.duty_map.drive(speed)
            drives.append((-direction if flip else direction, duty))
        try:
            for motor, (direction, duty) in zip(self.motors, drives):
                motor.drive(direction, duty, self.stop_mode)
        except OSError:
            self.faulted = True
            self._all_off()
            raise
        self.drives = tuple(drives)
        if self.encoders is not None:
            self.encoders.set_direction(*(d if not f else -d for (d, _), f in
                                          zip(drives, self.inverted)))

    @property
    def device(self) -> str:
        """'l298n bridge, PWM pwmchip0:0, pwmchip0:1' (the diagnostics' hardware_id)."""
        return f'{self.bridge} bridge, PWM {", ".join(self.pwm_names)}'

    def guard_status(self) -> str:
        """'' while the PWM guard process runs, else its exit status."""
        if self.guard is None:
            return 'not running'
        code = self.guard.process.poll()
        return '' if code is None else f'exit status {code}'

    def read_ticks(self) -> tuple[int, int]:
        if self.encoders is None:
            raise RuntimeError('no encoders configured')
        return self.encoders.read()

    def _all_off(self) -> None:
        """Every output to zero, as far as the hardware lets us (errors do not stop it)."""
        for channel in self.channels:
            try:
                channel.off()
            except OSError:
                pass
        if self.outputs is not None:
            for role in list(self.outputs.lines):
                try:
                    self.outputs.set(role, 0)
                except OSError:
                    pass

    def _release_guard(self) -> None:
        if self.guard is not None:
            self.guard.close()
            self.guard = None

    def close(self) -> None:
        """All outputs zero (not braking: the board may lose power next), lines released."""
        self._all_off()
        self._release_guard()
        if self.outputs is not None:
            self.outputs.release()
        if self.encoders is not None:
            self.encoders.close()
