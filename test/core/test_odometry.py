"""Encoder odometry (eqs. 15-21) against closed-form motions, and across the counter wrap."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from follower_core.odometry import EncoderOdometry, tick_delta, wrap_angle
from follower_core.params_file import node_parameters

R, L, N, BITS = 0.0325, 0.099, 192, 16
TICK = 2 * math.pi * R / N          # metres per tick (eqs. 16-17), about 1.06 mm


def drive(odometry, left_angle, right_angle, times, offset=(0, 0), bits=BITS, n=N):
    """Feed the counters of exact wheel angles (rad) sampled at `times`; return the last state."""
    modulus = 1 << bits
    state = None
    previous = None
    for t, a_left, a_right in zip(times, left_angle, right_angle):
        ticks = [(math.floor(a * n / (2 * math.pi)) + o) % modulus
                 for a, o in zip((a_left, a_right), offset)]
        state = odometry.update(ticks[0], ticks[1], 0.0 if previous is None else t - previous)
        previous = t
    return state


def test_tick_delta_wraps_both_directions():
    assert tick_delta(2, 65533, 16) == 5
    assert tick_delta(65533, 2, 16) == -5
    assert tick_delta(1000, 900, 16) == 100
    assert tick_delta(100.0, 200.0, 16) == -100


def test_tick_delta_rejects_garbage():
    with pytest.raises(ValueError, match='finite'):
        tick_delta(math.nan, 0, 16)
    with pytest.raises(ValueError, match='whole number'):
        tick_delta(1.5, 0, 16)


def test_first_update_only_latches_the_counters():
    odometry = EncoderOdometry(R, L, N, BITS)
    state = odometry.update(30000, 12, 0.02)
    assert (state.x, state.y, state.theta, state.v, state.omega) == (0, 0, 0, 0, 0)


def test_straight_line():
    odometry = EncoderOdometry(R, L, N, BITS)
    times = np.arange(0, 2.0001, 0.02)
    angle = 0.4 / R * times                     # 0.4 m/s for 2 s: 0.8 m
    state = drive(odometry, angle, angle, times)
    assert state.x == pytest.approx(0.8, abs=TICK)
    assert state.y == pytest.approx(0.0, abs=1e-12)
    assert state.theta == pytest.approx(0.0, abs=1e-12)
    assert state.v == pytest.approx(0.4, abs=TICK / 0.02)


def test_pure_rotation():
    odometry = EncoderOdometry(R, L, N, BITS)
    times = np.arange(0, 1.0001, 0.02)
    omega = 1.5
    wheel = omega * L / 2 / R * times          # right forward, left backward
    state = drive(odometry, -wheel, wheel, times)
    assert math.hypot(state.x, state.y) < TICK
    assert state.theta == pytest.approx(1.5, abs=2 * TICK / L)
    assert state.omega == pytest.approx(omega, abs=2 * TICK / L / 0.02)


@pytest.mark.parametrize('bits, n', [(BITS, N), (32, 1 << 16)])
def test_circle_of_known_radius_matches_the_closed_form(bits, n):
    radius, v, duration = 0.3, 0.3, 4.0        # omega 1 rad/s: 4 rad of arc
    omega = v / radius
    odometry = EncoderOdometry(R, L, n, bits)
    times = np.arange(0, duration + 1e-9, 0.05)
    left = (v - omega * L / 2) / R * times
    right = (v + omega * L / 2) / R * times
    state = drive(odometry, left, right, times, bits=bits, n=n)
    theta = omega * duration
    tick = 2 * math.pi * R / n
    # Each cumulative wheel distance is off by less than one tick, so the heading by less than
    # 2 ticks / L at every sample and the position by at most the path length times that.
    heading_bound = 2 * tick / L
    assert wrap_angle(state.theta - theta) == pytest.approx(0.0, abs=heading_bound)
    position_bound = v * duration * heading_bound + 2 * tick
    assert state.x == pytest.approx(radius * math.sin(theta), abs=position_bound)
    assert state.y == pytest.approx(radius * (1 - math.cos(theta)), abs=position_bound)


def test_exact_arc_beats_the_papers_euler_step_at_a_low_rate():
    # Eq. 19 with the old heading places the robot outside the arc by about D_c * da / 2 per
    # step; at 5 Hz on a 0.3 m circle that is centimetres, the exact arc stays on the circle.
    radius, v, duration, n, bits = 0.3, 0.3, 4.0, 1 << 16, 32
    omega = v / radius
    times = np.arange(0, duration + 1e-9, 0.2)
    left = (v - omega * L / 2) / R * times
    right = (v + omega * L / 2) / R * times
    state = drive(EncoderOdometry(R, L, n, bits), left, right, times, bits=bits, n=n)
    x, y, a = 0.0, 0.0, 0.0
    for _ in times[1:]:                           # the paper's eqs. 19-21 with eq. 20 fixed
        x, y, a = x + v * 0.2 * math.cos(a), y + v * 0.2 * math.sin(a), a + omega * 0.2
    theta = omega * duration
    truth = (radius * math.sin(theta), radius * (1 - math.cos(theta)))
    exact_error = math.dist((state.x, state.y), truth)
    euler_error = math.dist((x, y), truth)
    assert exact_error < 1e-3
    assert euler_error > 0.01


@pytest.mark.parametrize('offset', [(65500, 65480), (30, 10)])
def test_counter_wrap_gives_the_same_pose(offset):
    times = np.arange(0, 2.0001, 0.02)
    # Forward turn for offsets near the top (crossing 2**16 upwards) and backwards for
    # offsets near zero (crossing downwards).
    sign = 1.0 if offset[0] > 1000 else -1.0
    left = sign * 8.0 * times
    right = sign * 10.0 * times
    plain = drive(EncoderOdometry(R, L, N, BITS), left, right, times)
    wrapped = drive(EncoderOdometry(R, L, N, BITS), left, right, times, offset=offset)
    assert abs(8.0 * 2.0 * N / (2 * math.pi)) > 100              # really crosses the wrap
    assert (wrapped.x, wrapped.y, wrapped.theta) == pytest.approx(
        (plain.x, plain.y, plain.theta), abs=1e-12)
    assert math.hypot(plain.x, plain.y) > 0.3


def test_bad_dt_integrates_distance_but_keeps_the_twist():
    odometry = EncoderOdometry(R, L, N, BITS)
    odometry.update(0, 0, 0.0)
    moving = odometry.update(10, 10, 0.02)
    for ticks, bad_dt in ((20, 0.0), (30, -0.02), (40, math.nan)):
        state = odometry.update(ticks, ticks, bad_dt)
        assert (state.v, state.omega) == (moving.v, moving.omega)
    assert odometry.state.x == pytest.approx(40 * TICK)


def test_non_finite_counter_raises_and_leaves_the_pose():
    odometry = EncoderOdometry(R, L, N, BITS)
    odometry.update(0, 0, 0.0)
    before = odometry.update(50, 50, 0.02)
    with pytest.raises(ValueError, match='finite'):
        odometry.update(math.nan, 60, 0.02)
    assert odometry.update(60, 60, 0.02).x == pytest.approx(before.x + 10 * TICK)


def test_heading_is_wrapped_and_reset_sets_the_pose():
    odometry = EncoderOdometry(R, L, N, BITS)
    odometry.update(0, 0, 0.0)
    quarter_turns = round(4.0 * math.pi * L / 2 / TICK)     # about 2 full turns on the spot
    state = odometry.update(-quarter_turns, quarter_turns, 1.0)
    assert -math.pi < state.theta <= math.pi
    odometry.reset(1.0, -2.0, 3 * math.pi)
    assert (odometry.state.x, odometry.state.y) == (1.0, -2.0)
    assert odometry.state.theta == pytest.approx(math.pi)
    assert odometry.update(-quarter_turns, quarter_turns, 0.02).x == 1.0   # no jump after reset


def _speed_trace(window, speed, rate, seconds):
    """Odometry v at each update for a wheel turning at a constant rim speed (m/s)."""
    odometry = EncoderOdometry(R, L, N, BITS, velocity_window=window)
    times = np.arange(0.0, seconds, 1.0 / rate)
    speeds = []
    for t in times:
        ticks = math.floor(speed * t / TICK)
        speeds.append(odometry.update(ticks, ticks, 1.0 / rate).v)
    return np.asarray(speeds[window + 1:])


def test_velocity_window_averages_out_tick_quantisation():
    # 0.2 m/s at 50 Hz is 3.76 ticks per interval: a per-step twist jumps between 3 and 4
    # ticks (0.16 and 0.21 m/s); five intervals average it to within a fifth of that.
    single = _speed_trace(1, 0.2, 50.0, 3.0)
    averaged = _speed_trace(5, 0.2, 50.0, 3.0)
    assert single.max() - single.min() == pytest.approx(TICK * 50.0, rel=1e-6)
    assert averaged.max() - averaged.min() <= TICK * 50.0 / 5 + 1e-9
    assert averaged.mean() == pytest.approx(0.2, abs=0.005)


def test_velocity_window_is_distance_over_time_of_the_last_intervals():
    odometry = EncoderOdometry(R, L, N, BITS, velocity_window=3)
    odometry.update(0, 0, 0.0)
    odometry.update(10, 10, 0.02)
    odometry.update(20, 20, 0.02)
    assert odometry.update(50, 50, 0.04).v == pytest.approx(50 * TICK / 0.08)
    assert odometry.update(50, 50, 0.02).v == pytest.approx(40 * TICK / 0.08)   # 10 dropped
    assert odometry.update(50, 50, math.nan).v == pytest.approx(40 * TICK / 0.08)  # kept
    odometry.reset()
    assert odometry.update(51, 51, 0.02).v == pytest.approx(TICK / 0.02)   # window cleared


@pytest.mark.parametrize('window', [0, -1, 2.5])
def test_velocity_window_must_be_a_positive_integer(window):
    with pytest.raises(ValueError, match='velocity_window'):
        EncoderOdometry(R, L, N, BITS, velocity_window=window)


def test_node_yaml_uses_the_per_interval_twist_that_the_closed_loop_runner_mirrors():
    config = Path(__file__).resolve().parents[2] / 'follower_drivers' / 'config' / 'odometry.yaml'
    params = node_parameters(yaml.safe_load(config.read_text(encoding='utf-8')), 'odometry')
    assert params['velocity_rolling_window_size'] == 1


def test_twist_variance_is_one_tick_over_the_window_and_none_before_any_interval():
    odometry = EncoderOdometry(R, L, N, BITS, velocity_window=2)
    assert odometry.twist_variance() is None
    odometry.update(0, 0, 0.0)
    odometry.update(5, 5, math.nan)              # no usable interval yet
    assert odometry.twist_variance() is None
    odometry.update(10, 10, 0.02)
    assert odometry.twist_variance() == pytest.approx(
        ((TICK / 0.02) ** 2 / 24, (TICK / 0.02 / L) ** 2 / 6))
    odometry.update(20, 20, 0.02)                # a window twice as long: a quarter
    assert odometry.twist_variance() == pytest.approx(
        ((TICK / 0.04) ** 2 / 24, (TICK / 0.04 / L) ** 2 / 6))


def test_a_tick_step_beyond_the_motor_limit_is_rejected_not_integrated():
    # 32 rad/s x 0.02 s x 1.5 = 0.96 rad = 29.3 ticks (+1 of quantisation) per interval.
    odometry = EncoderOdometry(R, L, N, BITS, max_wheel_speed=32.0, plausibility_margin=1.5)
    odometry.update(1000, 1000, 0.02)
    state = odometry.update(1030, 1030, 0.02)                 # 30 ticks: at the limit
    assert odometry.last_fault is None and state.x == pytest.approx(30 * TICK)
    before = odometry.update(1030 + 30000, 1030, 0.02)        # one corrupted reading
    assert 'implausible encoder step' in odometry.last_fault
    assert (before.x, before.y, before.theta, before.v) == (state.x, state.y, state.theta,
                                                            state.v)
    odometry.update(1030, 1030, 0.02)                        # back from it: also rejected
    assert odometry.last_fault is not None
    after = odometry.update(1040, 1040, 0.02)                 # plausible again: integrated
    assert odometry.last_fault is None
    assert after.x == pytest.approx(40 * TICK) and after.v == pytest.approx(10 * TICK / 0.02)


def test_the_plausible_step_grows_with_dt_and_the_limit_is_live():
    odometry = EncoderOdometry(R, L, N, BITS, max_wheel_speed=32.0)
    odometry.update(0, 0, 0.02)
    odometry.update(200, 200, 0.2)       # 200 ticks in 0.2 s: 32 rad/s x 0.2 s x 1.5 = 293
    assert odometry.last_fault is None
    odometry.update(202, 202, 0.0)       # no time passed: only the one-tick slack
    assert odometry.last_fault is not None
    odometry.max_wheel_speed = 1.0       # a live change of the motor limit
    odometry.update(222, 222, 0.02)      # 20 ticks in 0.02 s is 33 rad/s
    assert odometry.last_fault is not None
    plain = EncoderOdometry(R, L, N, BITS)   # no limit given: no check (the closed loop)
    plain.update(0, 0, 0.02)
    plain.update(30000, 0, 0.02)
    assert plain.last_fault is None


def test_velocity_window_can_be_resized():
    odometry = EncoderOdometry(R, L, N, BITS, velocity_window=1)
    odometry.update(0, 0, 0.02)
    odometry.update(10, 10, 0.02)
    odometry.update(30, 30, 0.02)
    assert odometry.state.v == pytest.approx(20 * TICK / 0.02)
    odometry.set_velocity_window(3)
    odometry.update(40, 40, 0.02)
    assert odometry.state.v == pytest.approx(30 * TICK / 0.04)   # the kept interval + the new
    with pytest.raises(ValueError):
        odometry.set_velocity_window(0)


def _wheel_run(odometry, wheel: float, steps: int, command: float | None, start=0.0):
    """Both wheels at `wheel` rad/s for `steps` intervals of 20 ms; the twists (v) seen."""
    angle, seen = start, []
    for _ in range(steps):
        if command is not None:
            odometry.set_wheel_command(command, command)
        angle += wheel * 0.02
        ticks = math.floor(angle * N / (2 * math.pi))
        seen.append(odometry.update(ticks, ticks, 0.02).v)
    return angle, seen


def test_with_wheel_commands_the_twist_is_the_observers_without_them_tick_differences():
    true_v = 3.05 * R                                   # 1.86 ticks per interval
    quantised = EncoderOdometry(R, L, N, BITS)          # default estimate, never commanded
    quantised.update(0, 0, 0.02)
    _, ticks = _wheel_run(quantised, 3.05, 100, None)
    assert all(abs(v / (TICK / 0.02) - round(v / (TICK / 0.02))) < 1e-9 for v in ticks)
    assert max(abs(v - true_v) for v in ticks[50:]) > 0.04
    observed = EncoderOdometry(R, L, N, BITS)
    observed.update(0, 0, 0.02)
    _, seen = _wheel_run(observed, 3.05, 100, 3.05)
    assert observed.observing
    assert max(abs(v - true_v) for v in seen[50:]) < 0.01
    chosen = EncoderOdometry(R, L, N, BITS, speed_estimate='ticks')
    chosen.update(0, 0, 0.02)
    _, seen = _wheel_run(chosen, 3.05, 100, 3.05)      # commands are ignored by 'ticks'
    assert seen == ticks and not chosen.observing


def test_observer_survives_a_rejected_reading_and_bad_choices_are_refused():
    odometry = EncoderOdometry(R, L, N, BITS, max_wheel_speed=32.0)
    odometry.update(0, 0, 0.02)
    angle, seen = _wheel_run(odometry, 3.05, 60, 3.05)
    odometry.update(30000, 30000, 0.02)                 # a corrupted reading: rejected
    assert odometry.last_fault is not None and odometry.state.v == seen[-1]
    _, after = _wheel_run(odometry, 3.05, 30, 3.05, start=angle + 3.05 * 0.02)
    assert max(abs(v - 3.05 * R) for v in after) < 0.01   # no jump from the counter reset
    with pytest.raises(ValueError, match='speed_estimate'):
        EncoderOdometry(R, L, N, BITS, speed_estimate='kalman')
    with pytest.raises(ValueError, match='finite'):
        odometry.set_wheel_command(math.nan, 0.0)


def _stall_odometry(**kwargs) -> EncoderOdometry:
    odometry = EncoderOdometry(R, L, N, 16, max_wheel_speed=32.0, stall_timeout=1.0, **kwargs)
    odometry.update(1000, 1000, math.nan)
    return odometry


def test_a_commanded_wheel_whose_encoder_never_ticks_is_rejected_until_it_ticks_or_stops():
    """An unplugged encoder while the wheels are commanded at 8 rad/s (244 ticks/s): after
    stall_timeout the readings are rejected; the first tick of that wheel ends it, and so does
    a stop of the wheels (else a robot blocked by a box, whose wheels the controller stops for
    want of odometry, would never get odometry back); a new start without a tick faults again
    after stall_timeout."""
    odometry = _stall_odometry()
    odometry.set_wheel_command(8.0, 8.0)
    ticks_right = 1000
    faults = []
    for k in range(60):                                  # 1.2 s at 50 Hz
        ticks_right += 5                                 # the right encoder works
        odometry.update(1000, ticks_right, 0.02)
        faults.append(odometry.last_fault)
    assert faults[:45] == [None] * 45                    # under 1 s: no judgement yet
    assert faults[-1] is not None and 'left wheel encoder: no tick' in faults[-1]
    assert 'right' not in faults[-1]
    pose = odometry.state
    for _ in range(10):                                  # still commanded: still rejected
        odometry.update(1000, ticks_right, 0.02)
        assert odometry.last_fault is not None and odometry.state == pose
    odometry.update(1003, ticks_right, 0.02)             # the left wheel turned: it is back
    assert odometry.last_fault is None and odometry.state != pose   # integrated again

    faults = []
    for _ in range(60):                                  # dead again, 1.2 s
        odometry.update(1003, ticks_right, 0.02)
        faults.append(odometry.last_fault)
    assert faults[-1] is not None
    odometry.set_wheel_command(0.0, 0.0)                 # the controller stops the wheels
    odometry.update(1003, ticks_right, 0.02)
    assert odometry.last_fault is None                   # odometry again, the pose integrated
    for _ in range(50):                                  # 1 s stopped: the estimate settles
        odometry.update(1003, ticks_right, 0.02)
    assert abs(odometry.state.v) < 0.01 and odometry.last_fault is None
    odometry.set_wheel_command(8.0, 8.0)                 # a new start, the encoder still dead
    faults = []
    for _ in range(60):
        ticks_right += 5
        odometry.update(1003, ticks_right, 0.02)
        faults.append(odometry.last_fault)
    assert faults[:45] == [None] * 45 and 'left wheel encoder' in faults[-1]


def test_no_stall_below_stall_speed_nor_while_both_wheels_tick_and_the_check_is_live():
    odometry = _stall_odometry()
    odometry.set_wheel_command(3.9, 3.9)                 # below 4 rad/s: may not overcome friction
    for _ in range(200):
        odometry.update(1000, 1000, 0.02)
        assert odometry.last_fault is None
    odometry.set_wheel_command(8.0, -8.0)
    left = right = 1000
    for _ in range(200):
        left, right = left + 5, right - 5
        odometry.update(left, right, 0.02)
        assert odometry.last_fault is None
    odometry.set_stall_check(4.0, 0.5)
    for k in range(30):
        odometry.update(left, right, 0.02)
    assert 'left and right wheel encoder' in odometry.last_fault
    odometry.set_stall_check(4.0, 0.0)                   # off: the latched fault ends
    odometry.update(left, right, 0.02)
    assert odometry.last_fault is None
    with pytest.raises(ValueError, match='stall_timeout'):
        odometry.set_stall_check(4.0, -1.0)
