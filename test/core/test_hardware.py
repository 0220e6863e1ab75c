"""follower_core.hardware: the sonar, motor and encoder arithmetic of the real robot."""
from __future__ import annotations

import math

import pytest

from follower_core.hardware import (HCSR04_MIN_CYCLE, DutyMap, FiringSchedule,
                                    QuadratureDecoder, duty_to_ns, echo_from_distance,
                                    echo_ns_to_distance, echo_to_distance, sonar_slot,
                                    speed_of_sound, wrap_counter)


def test_an_echo_of_5_83_ms_is_one_metre_at_20_c_and_the_air_temperature_matters():
    assert speed_of_sound(20.0) == pytest.approx(343.2, abs=0.1)
    assert echo_to_distance(5.83e-3, 20.0) == pytest.approx(1.00, abs=0.001)
    # The same pulse in freezing air is 3.5 % shorter a path: 96.6 cm.
    assert echo_to_distance(5.83e-3, 0.0) == pytest.approx(0.9657, abs=0.001)
    assert echo_ns_to_distance(1_000_000, 1_000_000 + 5_830_000, 20.0) == \
        pytest.approx(1.00, abs=0.001)
    assert echo_to_distance(echo_from_distance(2.5, 35.0), 35.0) == pytest.approx(2.5)


def test_impossible_echoes_and_temperatures_are_refused():
    assert math.isnan(echo_to_distance(-1e-3))
    assert math.isnan(echo_to_distance(math.nan))
    assert math.isnan(echo_ns_to_distance(2000, 1000))
    with pytest.raises(ValueError, match='absolute zero'):
        speed_of_sound(-300.0)


def test_two_sonars_fire_in_turn_at_least_60_ms_apart_even_when_late():
    slot = sonar_slot(10.0, 2)
    assert slot == HCSR04_MIN_CYCLE          # 10 Hz x 2 would be 50 ms: too close
    assert sonar_slot(2.0, 2) == pytest.approx(0.25)
    schedule = FiringSchedule(2, slot)
    fired = []
    now = 0.0
    for late in (0.0, 0.0, 0.013, 0.0, 0.002):
        index, at = schedule.next_ping(now)
        at += late                                   # the thread woke up late
        schedule.fired(index, at)
        fired.append((index, at))
        now = at + 0.001                             # the next question comes soon after
    assert [index for index, _ in fired] == [0, 1, 0, 1, 0]
    gaps = [b - a for (_, a), (_, b) in zip(fired, fired[1:])]
    assert all(gap >= slot - 1e-12 for gap in gaps), gaps


def test_duty_map_dead_band_minimum_duty_and_limit():
    duty = DutyMap(max_wheel_speed=32.0, dead_band=1.0, min_duty=0.2, max_duty=0.8)
    assert duty.drive(0.0) == (0, 0.0)
    assert duty.drive(0.9) == (0, 0.0)           # in the dead band: stopped, not humming
    assert duty.drive(-0.9) == (0, 0.0)
    assert duty.drive(1.0) == (1, pytest.approx(0.2))
    assert duty.drive(-32.0) == (-1, pytest.approx(0.8))
    assert duty.drive(16.5) == (1, pytest.approx(0.5))
    assert duty.drive(100.0) == (1, pytest.approx(0.8))   # never above max_duty
    with pytest.raises(ValueError):
        duty.drive(math.nan)
    with pytest.raises(ValueError):
        DutyMap(max_wheel_speed=10.0, min_duty=0.9, max_duty=0.5)
    assert duty_to_ns(0.5, 50_000) == 25_000
    assert duty_to_ns(1.0, 50_000) == 50_000


def test_quadrature_decoding_both_directions_and_a_missed_edge():
    decoder = QuadratureDecoder(0, 0)
    forward = [(0, 1), (1, 1), (1, 0), (0, 0)] * 3
    assert [decoder.edge(a, b) for a, b in forward] == [1] * 12
    backward = [(1, 0), (1, 1), (0, 1), (0, 0)]
    assert [decoder.edge(a, b) for a, b in backward] == [-1] * 4
    assert decoder.count == 8
    assert decoder.edge(1, 1) == 0 and decoder.errors == 1    # both changed: unknown direction
    assert decoder.count == 8


def test_the_counter_wraps_at_its_width_both_ways():
    assert wrap_counter(65535 + 3, 16) == 2
    assert wrap_counter(-1, 16) == 65535
    assert wrap_counter(2**32 + 7, 16) == 7      # a 32-bit eQEP count seen as 16 bits


def test_pins_and_pwm_outputs_are_named_by_chip_and_line():
    from follower_core.hardware import parse_pin, parse_pwm
    assert parse_pin('gpiochip1:28') == ('/dev/gpiochip1', 28)
    assert parse_pin('/dev/gpiochip4:GPIO23') == ('/dev/gpiochip4', 'GPIO23')
    assert parse_pwm('pwmchip2:1') == ('pwmchip2', 1)
    for bad in ('23', 'gpiochip0:', ':4'):
        with pytest.raises(ValueError, match='CHIP:LINE'):
            parse_pin(bad)
    for bad in ('pwm0:1', 'pwmchip0', 'pwmchipX:1', 'pwmchip0:a'):
        with pytest.raises(ValueError, match='pwmchipN:CHANNEL'):
            parse_pwm(bad)


def test_the_duty_parameters_must_make_a_map():
    from follower_core.hardware_params import duty_check
    ok = {'min_duty': 0.2, 'max_duty': 0.8, 'dead_band': 0.5, 'max_wheel_speed': 32.0}
    assert duty_check(ok) is None
    assert 'min_duty' in duty_check({**ok, 'min_duty': 0.9})
    assert 'dead_band' in duty_check({**ok, 'dead_band': 40.0})
