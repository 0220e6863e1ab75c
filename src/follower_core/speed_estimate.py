"""Wheel-speed estimation from quantised encoder counters with a motor-model observer.

Eqs. 15-17 give a wheel's distance per interval in whole ticks: with N = 192 ticks per turn
and 50 Hz, one tick per interval is 0.054 m/s of rim speed, and an omega of 2 rad/s is under
two ticks per interval per wheel. Differencing the counters (follower_core.odometry's twist)
therefore jumps between 1.07 and 2.14 rad/s at a true 2 rad/s; the PI loop of eqs. 8-9 adds
its measurement to its output (v_c = v + u), so that noise reaches the motors amplified by
1 + kp and the omega step response settles in 1.4 s instead of the paper's 0.451 s
(bench/bench_pi_step.py). Averaging over several intervals removes the noise but delays the
measurement, which makes the loop overshoot.

:class:`WheelSpeedObserver` is a steady-state Kalman-type observer per wheel on the state
(wheel angle, wheel speed): it predicts both from the wheel *command* through the first-order
motor model (time constant ``tau``, the lag every DC motor of this size shows; 0.06 s in the
simulator), and corrects them with the difference between the measured counter (the middle of
its tick) and the predicted angle. The estimate has no averaging delay and a fraction of the
quantisation noise; a motor model that is off (tau, slip) only costs a short correction
transient, because the counter keeps pulling the angle back.

A wheel that does not turn at all under its command (stalled against an obstacle, blocked, a
dead encoder, a command inside the motor's dead band) is the exception: the model keeps
pushing the estimate towards the command and the correction only balances it, at about 74 %
of the command for the default gains (a stalled wheel commanded 20 rad/s read 14.6 rad/s for
as long as it stood still). So when the counter has not moved for ``STALL_TIME`` while the
estimate says it should have moved at least ``STALL_TICKS`` ticks in that time, the wheel is
taken as stalled: its speed is the counter's, zero, and the estimate restarts from the
counter.

:class:`EncoderSpeedObserver` runs one per wheel and returns the body twist of eqs. 10-11.
ROS-free; takes dt, reads no clock.
"""
from __future__ import annotations

import math

from follower_core.odometry import tick_delta

DEFAULT_TAU = 0.06              # s, the simulator's motor_time_constant
DEFAULT_ANGLE_GAIN = 0.2        # fraction of the angle innovation added to the angle
DEFAULT_SPEED_GAIN = 1.0        # 1/s: speed correction per rad of angle innovation
# A counter standing still this long (s) while the estimate implies STALL_TICKS ticks in that
# time is a stalled wheel (module docstring); slower wheels (one tick every STALL_TIME /
# STALL_TICKS s) are never taken for stalled.
STALL_TIME = 0.25
STALL_TICKS = 2.0


class WheelSpeedObserver:
    """Angle and speed of one wheel from its tick counter and its speed command."""

    def __init__(self, ticks_per_revolution: int, counter_bits: int, tau: float = DEFAULT_TAU,
                 angle_gain: float = DEFAULT_ANGLE_GAIN,
                 speed_gain: float = DEFAULT_SPEED_GAIN) -> None:
        if not (ticks_per_revolution > 0 and counter_bits > 0 and math.isfinite(tau)
                and tau >= 0 and 0 < angle_gain <= 1 and speed_gain >= 0):
            raise ValueError('WheelSpeedObserver needs ticks_per_revolution > 0, counter_bits '
                             '> 0, tau >= 0, 0 < angle_gain <= 1, speed_gain >= 0')
        self.rad_per_tick = 2.0 * math.pi / ticks_per_revolution
        self.counter_bits = int(counter_bits)
        self.tau = float(tau)
        self.angle_gain = float(angle_gain)
        self.speed_gain = float(speed_gain)
        self.reset()

    def reset(self) -> None:
        """Forget the state (the next counter reading only sets the origin)."""
        self.angle = 0.0            # rad, estimated, relative to the first reading
        self.speed = 0.0            # rad/s, estimated
        self._measured = 0.0        # rad, unwrapped counter, relative to the first reading
        self._last_ticks: int | None = None
        self._still = 0.0           # s since the counter last moved

    def update(self, ticks: float, command: float, dt: float) -> float:
        """One counter reading ``dt`` s after the last, with the wheel speed command (rad/s)
        that was held over that interval; returns the estimated speed (rad/s).

        A non-finite input raises ValueError (the caller stops the robot); dt <= 0 or NaN on
        the first reading only sets the origin.
        """
        if not (math.isfinite(ticks) and math.isfinite(command)):
            raise ValueError(f'observer input must be finite, got ticks={ticks!r}, '
                             f'command={command!r}')
        if self._last_ticks is None or not (math.isfinite(dt) and dt > 0):
            if self._last_ticks is None:
                self._last_ticks = int(ticks)
            return self.speed
        step = tick_delta(int(ticks), self._last_ticks, self.counter_bits)
        self._measured += step * self.rad_per_tick
        self._last_ticks = int(ticks)
        self._still = self._still + dt if step == 0 else 0.0
        # predict over dt with the first-order motor model (exact for a held command)
        if self.tau > 0:
            decay = math.exp(-dt / self.tau)
            self.angle += command * dt + (self.speed - command) * self.tau * (1.0 - decay)
            self.speed = command + (self.speed - command) * decay
        else:
            self.angle += command * dt
            self.speed = command
        # correct with the counter: the true angle lies within the current tick
        innovation = self._measured + 0.5 * self.rad_per_tick - self.angle
        self.angle += self.angle_gain * innovation
        self.speed += self.speed_gain * innovation
        if (self._still >= STALL_TIME
                and abs(self.speed) * STALL_TIME >= STALL_TICKS * self.rad_per_tick):
            # The counter says the wheel stands: believe it, not the model.
            self.speed = 0.0
            self.angle = self._measured + 0.5 * self.rad_per_tick
        return self.speed


class EncoderSpeedObserver:
    """Body twist (v, omega) of eqs. 10-11 from two :class:`WheelSpeedObserver`."""

    def __init__(self, wheel_radius: float, wheel_separation: float, ticks_per_revolution: int,
                 counter_bits: int, tau: float = DEFAULT_TAU,
                 angle_gain: float = DEFAULT_ANGLE_GAIN,
                 speed_gain: float = DEFAULT_SPEED_GAIN) -> None:
        if not (wheel_radius > 0 and wheel_separation > 0):
            raise ValueError('wheel_radius and wheel_separation must be > 0')
        self.wheel_radius = float(wheel_radius)
        self.wheel_separation = float(wheel_separation)
        self.left = WheelSpeedObserver(ticks_per_revolution, counter_bits, tau, angle_gain,
                                       speed_gain)
        self.right = WheelSpeedObserver(ticks_per_revolution, counter_bits, tau, angle_gain,
                                        speed_gain)

    def reset(self) -> None:
        """Forget both wheels' state."""
        self.left.reset()
        self.right.reset()

    def update(self, left_ticks: float, right_ticks: float, left_command: float,
               right_command: float, dt: float) -> tuple[float, float]:
        """(v m/s, omega rad/s) after one encoder reading; commands in rad/s (eq. 14)."""
        left = self.left.update(left_ticks, left_command, dt)
        right = self.right.update(right_ticks, right_command, dt)
        r = self.wheel_radius
        return r * (left + right) / 2.0, r * (right - left) / self.wheel_separation
