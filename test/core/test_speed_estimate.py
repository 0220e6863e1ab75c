"""The motor-model speed observer: accurate from quantised counters, fast enough for the PI."""
import math

import numpy as np
import pytest

from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds
from follower_core.odometry import EncoderOdometry
from follower_core.pi_controller import VelocityPIController, step_metrics
from follower_core.robot import RobotParams
from follower_core.sim.robot_model import DiffDriveModel, RobotModelConfig
from follower_core.speed_estimate import WheelSpeedObserver

ROBOT = RobotParams()
DT = 0.02


def step(which: str, target: float, measure: str, motor_tau: float = 0.06,
         **gains: float) -> tuple[np.ndarray, np.ndarray]:
    """A v or omega step of eqs. 5-9 at 50 Hz on the simulator's motors (true response).

    measure 'default': EncoderOdometry as the odometry node runs it by default (its default
    speed_estimate, given the wheel commands it gets on wheel/command); 'ticks': tick
    differences.
    """
    model = DiffDriveModel(ROBOT, RobotModelConfig(motor_time_constant=motor_tau))
    kinematics = DiffDriveKinematics(ROBOT.wheel_radius, ROBOT.wheel_separation)
    odometry = EncoderOdometry(ROBOT.wheel_radius, ROBOT.wheel_separation,
                               ROBOT.ticks_per_revolution, ROBOT.encoder_counter_bits,
                               max_wheel_speed=ROBOT.max_wheel_speed,
                               **({'speed_estimate': 'ticks'} if measure == 'ticks' else {}))
    odometry.update(*model.encoder_ticks(), 0.0)
    controller = VelocityPIController(**gains)
    measured = (0.0, 0.0)
    desired = (target, 0.0) if which == 'v' else (0.0, target)
    t, y = [0.0], [0.0]
    for k in range(100):
        wheels = limit_wheel_speeds(*kinematics.wheel_speeds(
            *controller.update(*desired, *measured, DT)), ROBOT.max_wheel_speed)
        model.set_command(*wheels)
        odometry.set_wheel_command(*wheels)
        for _ in range(4):
            model.add_rotation(model.advance_wheels(DT / 4))
        state = odometry.update(*model.encoder_ticks(), DT)
        measured = (state.v, state.omega)
        t.append((k + 1) * DT)
        y.append(model.body_twist()[0 if which == 'v' else 1])
    return np.array(t), np.array(y)


@pytest.mark.parametrize('which, target', [('v', 0.5), ('v', 0.2), ('v', -0.3),
                                           ('omega', 2.0), ('omega', 1.0), ('omega', -3.0)])
def test_default_feedback_meets_the_papers_step_response_without_overshoot(which, target):
    metrics = step_metrics(*step(which, target, 'default'), target)
    assert metrics.rise_time <= 0.254 and metrics.settling_time <= 0.451
    assert metrics.overshoot_percent == 0.0
    assert abs(metrics.steady_state_error) < 0.02 * abs(target)


def test_tick_differences_or_the_plain_integral_do_not():
    ticks = step_metrics(*step('omega', 2.0, 'ticks'), 2.0)
    assert ticks.settling_time > 0.451 and ticks.overshoot_percent > 1.0
    plain = step_metrics(*step('omega', 2.0, 'default', reference_time_constant=0.0), 2.0)
    assert plain.overshoot_percent > 0.2          # eq. 5's integral of e overshoots


def test_a_motor_slower_than_the_observers_model_still_meets_the_figures():
    slow_motor = step_metrics(*step('omega', 2.0, 'default', motor_tau=0.09), 2.0)
    assert slow_motor.settling_time <= 0.451 and slow_motor.overshoot_percent == 0.0


def test_observer_tracks_a_wheel_far_better_than_tick_differences():
    wheel = WheelSpeedObserver(192, 16)
    angle, speed, errors_observer, errors_difference = 0.0, 0.0, [], []
    last = 0
    wheel.update(0, 0.0, 0.0)
    for k in range(300):
        command = 3.0 + 2.0 * math.sin(0.05 * k)             # rad/s
        speed = command + (speed - command) * math.exp(-DT / 0.06)
        angle += speed * DT
        ticks = int(math.floor(angle * 192 / (2 * math.pi)))
        estimate = wheel.update(ticks % 2 ** 16, command, DT)
        if k > 20:
            errors_observer.append(estimate - speed)
            errors_difference.append((ticks - last) * 2 * math.pi / 192 / DT - speed)
        last = ticks
    rms = lambda e: float(np.sqrt(np.mean(np.square(e))))  # noqa: E731
    assert rms(errors_observer) < 0.25 * rms(errors_difference)
    assert rms(errors_observer) < 0.3


def test_observer_follows_the_counter_wrap_and_rejects_bad_input():
    wheel = WheelSpeedObserver(192, 8)
    wheel.update(250, 0.0, 0.0)
    true_speed = 2 * 2 * math.pi / 192 / DT                    # 2 ticks per 20 ms
    for k in range(1, 60):                                     # wraps at 256 after 3 steps
        estimate = wheel.update((250 + 2 * k) % 256, true_speed, DT)
    assert estimate == pytest.approx(true_speed, rel=0.05)
    with pytest.raises(ValueError):
        wheel.update(float('nan'), 0.0, DT)
    with pytest.raises(ValueError):
        WheelSpeedObserver(0, 16)


def _stalled_run(command: float, seconds: float, counter_moves: bool = False):
    n = ROBOT.ticks_per_revolution
    odometry = EncoderOdometry(ROBOT.wheel_radius, ROBOT.wheel_separation, n,
                               ROBOT.encoder_counter_bits, max_wheel_speed=32.0,
                               speed_estimate='observer')
    odometry.update(0, 0, math.nan)
    odometry.set_wheel_command(command, command)
    ticks, angle, states = 0, 0.0, []
    for _ in range(int(round(seconds / 0.02))):
        if counter_moves:
            angle += command * 0.02
            ticks = math.floor(angle * n / (2 * math.pi))
        states.append(odometry.update(ticks, ticks, 0.02))
    return states


def test_a_stalled_wheel_reads_zero_speed_not_the_models_guess():
    """Both wheels commanded 20 rad/s (0.65 m/s) and the counters standing still (the robot
    pushing a wall, a dead encoder): before, the observer reported 0.47 m/s for as long as
    the stall lasted, too little of a correction for pi_controller's ResponseWatch to hold the
    wheels (bench/audit_worlds: pushing an unseen glass pane); after STALL_TIME of a still
    counter the twist is zero."""
    from follower_core.speed_estimate import STALL_TIME
    states = _stalled_run(20.0, 2.0)
    after = [state for k, state in enumerate(states) if (k + 1) * 0.02 > STALL_TIME + 0.02]
    assert after and all(state.v == 0.0 and state.omega == 0.0 for state in after)
    # A wheel that turns is never taken for stalled, down to a slow 0.3 rad/s.
    for command in (20.0, 3.0, 0.3):
        moving = _stalled_run(command, 2.0, counter_moves=True)
        assert moving[-1].v == pytest.approx(command * ROBOT.wheel_radius, rel=0.2), command
