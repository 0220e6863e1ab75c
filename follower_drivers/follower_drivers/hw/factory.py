"""Build the hardware backends of ``ultrasonic`` and ``motor_driver`` from their parameters.

``backend: gpio`` uses the real ``gpiod`` module, ``/dev/gpiochipN`` and ``pwm_sysfs_root``;
``backend: fake`` runs the same classes on fake devices (follower_drivers.hw.fake): fake chips
for every chip the pins name, HC-SR04 look-alikes at fixed distances
(``FOLLOWER_FAKE_SONAR="left_m,right_m"``, default ``1.0,1.5``; ``none`` = no echo,
``stuck`` = echo stuck high; ``@PATH``: a file holding ``left_m,right_m``, read at every ping,
so a test can unplug a sensor and plug it back while the node runs), a fake PWM tree (a
temporary folder, or ``pwm_sysfs_root`` when that is not /sys/class/pwm, so a test can prepare
a broken one) and a motor plant that turns the PWM duty into encoder edges.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from typing import Any

from follower_core.hardware import DutyMap, check_distinct, parse_pin, parse_pwm
from follower_drivers.hw import fake
from follower_drivers.hw.encoder import EqepEncoders, GpioEncoders
from follower_drivers.hw.gpio import real_gpio_library
from follower_drivers.hw.motor import HBridgeMotors
from follower_drivers.hw.sonar import GpioSonarPair

SYS_CLASS_PWM = '/sys/class/pwm'
FAKE_SONAR_ENV = 'FOLLOWER_FAKE_SONAR'
SONAR_PINS = ('left_trigger_pin', 'left_echo_pin', 'right_trigger_pin', 'right_echo_pin')


def _fake_chip(text: str) -> tuple[fake.FakeChip, int]:
    """The fake chip of a pin (created on first use) and the pin's offset."""
    path, line = parse_pin(text)
    chip = fake.CHIPS.get(path) or fake.add_chip(path)
    return chip, chip.offset(line)


def _fake_distance(text: str) -> float | str:
    word = text.strip().lower()
    if word in ('none', 'no_echo'):
        return fake.NO_ECHO
    if word in ('stuck', 'stuck_high'):
        return fake.STUCK_HIGH
    return float(word)


def _fake_distances(setting: str) -> list[Any]:
    """The two fake sensors' distances of FOLLOWER_FAKE_SONAR (see the module docstring)."""
    if setting.startswith('@'):
        path = setting[1:]

        def side(index: int) -> Callable[[], float | str]:
            def distance() -> float | str:
                try:
                    with open(path, encoding='utf-8') as stream:
                        return _fake_distance(stream.read().split(',')[index])
                except (OSError, IndexError, ValueError):
                    return fake.NO_ECHO            # an unreadable file: the sensor is gone
            return distance
        return [side(0), side(1)]
    distances = setting.split(',')
    if len(distances) != 2:
        raise ValueError(f'{FAKE_SONAR_ENV} must be "left_m,right_m", got {distances}')
    return [_fake_distance(distance) for distance in distances]


def make_sonar(backend: str, values: Mapping[str, Any],
               report: Callable[[str], None] | None = None) -> GpioSonarPair:
    """The HC-SR04 pair on real (``gpio``) or fake (``fake``) lines."""
    pins = {name: values[name] for name in SONAR_PINS}
    check_distinct(pins, parse_pin)
    if backend == 'fake':
        gpio: Any = fake
        distances = _fake_distances(os.environ.get(FAKE_SONAR_ENV, '1.0,1.5'))
        for side, distance in zip(('left', 'right'), distances):
            trigger_chip, trigger = _fake_chip(pins[f'{side}_trigger_pin'])
            echo_chip, echo = _fake_chip(pins[f'{side}_echo_pin'])
            if echo_chip is not trigger_chip:
                raise ValueError('the fake sonars need trigger and echo on one chip')
            fake.FakeSonar(trigger_chip, trigger, echo, distance,
                           temperature=values['temperature'])
    else:
        gpio = real_gpio_library()
    return GpioSonarPair(gpio, pins, rate=values['rate'], temperature=values['temperature'],
                         echo_timeout=values['echo_timeout'],
                         min_cycle=values['min_ping_interval'], report=report)


def duty_map(values: Mapping[str, Any]) -> DutyMap:
    """The speed -> duty map of the motor_driver's parameters."""
    return DutyMap(max_wheel_speed=values['max_wheel_speed'], dead_band=values['dead_band'],
                   min_duty=values['min_duty'], max_duty=values['max_duty'])


def motor_pins(values: Mapping[str, Any]) -> tuple[dict[str, str], dict[str, str]]:
    """(PWM outputs, GPIO outputs) the configured bridge uses."""
    if values['bridge'] == 'l298n':
        pwm = {name: values[name] for name in ('left_pwm', 'right_pwm')}
        pins = {name: values[name] for name in ('left_in1', 'left_in2', 'right_in1',
                                                'right_in2')}
    else:
        pwm = {name: values[name] for name in ('left_pwm', 'left_pwm_reverse', 'right_pwm',
                                               'right_pwm_reverse')}
        pins = {}
    if values['standby_pin']:
        pins['standby'] = values['standby_pin']
    return pwm, pins


class _FakeRig:
    """What backend fake adds to the motors: the fake tree's folder and the plant."""

    def __init__(self, folder: str | None, plant: fake.FakeMotorPlant) -> None:
        self.folder = folder
        self.plant = plant

    def close(self) -> None:
        self.plant.close()
        if self.folder:
            shutil.rmtree(self.folder, ignore_errors=True)


class FakeAwareMotors(HBridgeMotors):
    """HBridgeMotors that also stops the fake rig (backend fake) when closed."""

    rig: _FakeRig | None = None

    def close(self) -> None:
        try:
            super().close()
        finally:
            if self.rig is not None:
                self.rig.close()


def make_motors(backend: str, values: Mapping[str, Any]) -> HBridgeMotors:
    """Motors and encoders on real (``gpio``) or fake (``fake``) devices."""
    pwm, pins = motor_pins(values)
    check_distinct(pwm, parse_pwm, 'PWM channel')
    encoder_lines = {f'{side}_encoder_{ch}': values[f'{side}_encoder_{ch}']
                     for side in ('left', 'right') for ch in ('a', 'b')} \
        if values['encoder_type'] != 'eqep' else {}
    check_distinct({**{'standby_pin' if k == 'standby' else k: v for k, v in pins.items()},
                    **encoder_lines}, parse_pin)
    root = values['pwm_sysfs_root']
    rig_folder = None
    tree = None
    if backend == 'fake':
        gpio: Any = fake
        encoder_pins = [values[f'{side}_encoder_{ch}'] for side in ('left', 'right')
                        for ch in ('a', 'b')] if values['encoder_type'] != 'eqep' else []
        for text in list(pins.values()) + encoder_pins:
            if text:
                _fake_chip(text)
        if root == SYS_CLASS_PWM:
            rig_folder = tempfile.mkdtemp(prefix='follower_fake_pwm_')
            root = rig_folder
            chips: dict[str, int] = {}
            outputs = [parse_pwm(text) for text in pwm.values()]
            for chip, channel in outputs:
                chips[chip] = max(chips.get(chip, 0), channel + 1)
            tree = fake.FakePwmTree(root, chips, exported=outputs)
        else:
            tree = fake.FakePwmTree(root)          # a tree the caller prepared
    else:
        gpio = real_gpio_library()
    encoders = _encoders(gpio, values)
    try:
        motors = FakeAwareMotors(
            gpio, bridge=values['bridge'], pwm_root=root, pwm_frequency=values['pwm_frequency'],
            pwm=pwm, pins=pins, duty_map=duty_map(values), stop_mode=values['stop_mode'],
            inverted=(values['left_inverted'], values['right_inverted']), encoders=encoders)
    except BaseException:
        encoders.close()
        if rig_folder:
            shutil.rmtree(rig_folder, ignore_errors=True)
        raise
    if tree is not None:
        motors.rig = _FakeRig(rig_folder, fake.FakeMotorPlant(tree, _fake_chip, dict(values)))
    return motors


def _encoders(gpio: Any, values: Mapping[str, Any]) -> Any:
    inverted = (values['left_encoder_inverted'], values['right_encoder_inverted'])
    bits = values['encoder_counter_bits']
    if values['encoder_type'] == 'eqep':
        return EqepEncoders(values['left_eqep_path'], values['right_eqep_path'], bits, inverted)
    pins = {f'{side}_encoder_{ch}': values[f'{side}_encoder_{ch}']
            for side in ('left', 'right') for ch in ('a', 'b')}
    return GpioEncoders(gpio, pins, values['encoder_type'], bits, inverted)
