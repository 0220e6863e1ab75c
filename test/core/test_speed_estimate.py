"""The motor-model speed observer: accurate from quantised counters, fast enough for the PI."""
import math

import numpy as np
import pytest

from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds
from follower_core.odometry import EncoderOdometry
from follower_core.pi_controller import VelocityPIController, step_metrics
from follower_core.robot import RobotParams
from follower_core.sim.robot_model import DiffDriveModel, RobotModelConfig
from follower_core.speed_estimate import EncoderSpeedObserver, WheelSpeedObserver

ROBOT = RobotParams()
DT = 0.02


def omega_step(measure: str, motor_tau: float = 0.06) -> tuple[np.ndarray, np.ndarray]:
    """The omega loop of eqs. 5-9 at 50 Hz on the simulator's motors, 2 rad/s step."""
    model = DiffDriveModel(ROBOT, RobotModelConfig(motor_time_constant=motor_tau))
    kinematics = DiffDriveKinematics(ROBOT.wheel_radius, ROBOT.wheel_separation)
    odometry = EncoderOdometry(ROBOT.wheel_radius, ROBOT.wheel_separation,
                               ROBOT.ticks_per_revolution, ROBOT.encoder_counter_bits)
    observer = EncoderSpeedObserver(ROBOT.wheel_radius, ROBOT.wheel_separation,
                                    ROBOT.ticks_per_revolution, ROBOT.encoder_counter_bits)
    odometry.update(*model.encoder_ticks(), 0.0)
    observer.update(*model.encoder_ticks(), 0.0, 0.0, 0.0)
    controller = VelocityPIController()
    measured = (0.0, 0.0)
    t, y = [0.0], [0.0]
    for k in range(75):
        wheels = limit_wheel_speeds(*kinematics.wheel_speeds(
            *controller.update(0.0, 2.0, *measured, DT)), ROBOT.max_wheel_speed)
        model.set_command(*wheels)
        for _ in range(4):
            model.add_rotation(model.advance_wheels(DT / 4))
        ticks = model.encoder_ticks()
        state = odometry.update(*ticks, DT)
        estimate = observer.update(*ticks, *wheels, DT)
        measured = estimate if measure == 'observer' else (state.v, state.omega)
        t.append((k + 1) * DT)
        y.append(model.body_twist()[1])
    return np.array(t), np.array(y)


def test_observer_brings_the_omega_step_within_the_papers_figures():
    encoders = step_metrics(*omega_step('encoders'), 2.0)
    observed = step_metrics(*omega_step('observer'), 2.0)
    assert encoders.settling_time > 0.451            # today's default feedback
    assert observed.rise_time <= 0.254 and observed.settling_time <= 0.451
    assert observed.overshoot_percent < 2.0
    slow_motor = step_metrics(*omega_step('observer', motor_tau=0.09), 2.0)  # model off by 50 %
    assert slow_motor.settling_time <= 0.451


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
