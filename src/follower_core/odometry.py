"""Wheel-encoder odometry (paper section 4, eqs. 15-21), with the wrap of the tick counter.

Per update, from the tick increments of the two wheels:

    D_l = 2 pi R dtick_l / N,  D_r = 2 pi R dtick_r / N      (eqs. 15-17)
    D_c = (D_r + D_l) / 2                                    (eq. 18)
    da  = (D_r - D_l) / L,     a_new = a_old + da            (eq. 21)

The position update of eqs. 19-20 is a forward-Euler step that uses the *old* heading for the
whole interval, so a robot driving an arc is always placed on the outside of the arc; eq. 20 is
also misprinted as ``y_new = y_old * D_c * sin a`` (a product; the sum is meant). Here the
position is integrated along the exact circular arc that the wheels drive when their speeds are
constant over the interval (the standard exact integration, as in ros2_controllers'
diff_drive_controller odometry):

    x_new = x_old + D_c / da * (sin(a_old + da) - sin(a_old))
    y_new = y_old - D_c / da * (cos(a_old + da) - cos(a_old))

which for da -> 0 becomes the midpoint rule x += D_c cos(a_old + da / 2),
y += D_c sin(a_old + da / 2) (used below a tiny |da| where the arc form loses precision). It
is exact for every piecewise-constant wheel speed, where eq. 19 has an error per step of order
D_c * da / 2.

The twist (``speed_estimate``):

* ``'observer'`` (the default): each wheel's speed from the motor-model observer of
  :mod:`follower_core.speed_estimate`, which predicts the wheel from its speed *command*
  (:meth:`EncoderOdometry.set_wheel_command`, the pi_controller's wheel/command) through the
  motor's first-order lag and corrects it with the counter, then eqs. 10-11. It has neither the
  quantisation noise of tick differences nor the delay of averaging them, which is what lets
  the PI loop of eqs. 5-9 meet the paper's step response (bench/bench_pi_step.py). Until the
  first command is given the twist is the tick difference below (the robot is at rest then);
  the ROS-free callers that never give one keep exactly that.
* ``'ticks'``: distance over time. Per update it is quantised to one tick per interval (with
  N = 192 and a 50 Hz encoder rate, 0.053 m/s and 0.54 rad/s), so ``velocity_window`` can
  average it over the last k intervals: v = sum(D_c) / sum(dt), as diff_drive_controller's
  ``velocity_rolling_window_size`` does (that one averages the per-step velocities; the ratio
  of sums is the same for equal dt and weights short intervals correctly otherwise).

The pose is integrated from the ticks in both cases (eqs. 15-21).

Plausibility (given ``max_wheel_speed``): a wheel cannot turn more than
``margin x max_wheel_speed x dt`` in dt seconds, i.e. ``margin x max_wheel_speed x dt x N / 2 pi``
ticks (plus one tick of quantisation). A reading beyond that (a corrupted message, a counter
reset by a driver restart, a wrong counter width) is rejected: the pose and twist are left as
they were, :attr:`EncoderOdometry.last_fault` says why, and the counters are latched at the
new reading, so a counter reset costs one interval and a single corrupted reading two.

Stalled feedback: a wheel commanded at ``stall_speed`` or faster (the observer's held command)
whose counter has not moved for ``stall_timeout`` s is an unplugged or broken encoder, or a
blocked wheel: either way the counters no longer say what the wheel does, and a controller fed
with a zero speed would wind up its command. From then on the readings are rejected as above
(:attr:`EncoderOdometry.last_fault` names the wheel) until that wheel's counter moves again
or it is no longer commanded (below ``stall_speed``: a wheel standing still then reads what it
does). A fault that held until a tick would keep a robot whose wheels a box blocks stopped for
good: with no odometry the controller stops the wheels, which then never tick (measured: an
outside world's box dropped on the robot's corner, bench/audit_worlds/w4). Whether the wheels
may drive again after such a stop is pi_controller's decision (its ResponseWatch holds them
until the robot is asked to rest); a dead encoder then costs at most ``stall_timeout`` of
blind driving per start, a blocked wheel a stop and a new start. The check is
off unless ``stall_timeout`` is given (the node gives its parameter; the ROS-free closed loop
and benches, whose simulated wheels also stall against an obstacle, keep their behaviour).

``ODOMETRY_TABLE`` is the odometry node's parameter table (the robot rows come from
follower_core.robot.ROBOT_TABLE), the one source of ``follower_drivers/config/odometry.yaml``.
"""
from __future__ import annotations

import collections
import dataclasses
import math

from follower_core.hardware_params import MOTOR_TABLE
from follower_core.parameters import Param, Table, defaults, table

# Below this heading change (rad) the arc formula divides by nearly zero; the midpoint rule
# agrees with it to O(da**2 * D_c), far below a tick there.
_SMALL_ANGLE = 1e-6
# Variance of what a planar odometry does not observe (z, roll, pitch and their rates): large,
# so that a fusing filter ignores it.
UNOBSERVED_VARIANCE = 1e6
DEFAULT_TICK_PLAUSIBILITY_MARGIN = 1.5
# s: an encoder stamp further than this ahead of the odometry's own clock is not a sample
# time (a corrupted stamp; or the clock went back since, when it is the last stamp): such a
# reading is dropped, such a last stamp forgotten. Without it, one stamp 1000 s ahead let a
# 30000-tick jump through (the plausibility limit grows with dt) and every later reading
# was dropped as 'not after the last one'. Generous: /clock and the encoders arrive on
# different topics, so a stamp can lead the clock by a few of its periods under load.
MAX_STAMP_LEAD = 1.0
TICK_SLACK = 1          # ticks: a reading is quantised to one tick either way
SPEED_ESTIMATES = ('observer', 'ticks')
DEFAULT_SPEED_ESTIMATE = 'observer'
DEFAULT_MOTOR_TIME_CONSTANT = 0.06      # s, the wheels' lag (the simulator's motors)
# s: the motor driver stops the wheels after its command_timeout, so the observer assumes it too
DEFAULT_WHEEL_COMMAND_TIMEOUT = defaults(MOTOR_TABLE)['command_timeout']
# rad/s and s of the stalled-feedback check: 4 rad/s is 122 ticks/s at N = 192 (0.13 m/s of
# rim), well above any motor's dead band; a second without one tick is then no quantisation.
DEFAULT_STALL_SPEED = 4.0
DEFAULT_STALL_TIMEOUT = 1.0

# The odometry node's own parameters; every row is live (read where it is used, the velocity
# window resized at once).
ODOMETRY_TABLE: Table = table(
    Param('left_joint_name', 'left_wheel_joint',
          'JointState name of the left wheel in wheel/encoders'),
    Param('right_joint_name', 'right_wheel_joint', 'JointState name of the right wheel'),
    Param('odom_frame_id', 'odom', 'header.frame_id of odom (REP 105)'),
    Param('base_frame_id', 'base_link', 'child_frame_id of odom, the robot body (REP 105)'),
    Param('speed_estimate', DEFAULT_SPEED_ESTIMATE,
          'twist of odom: observer (motor-model observer on the ticks and wheel/command; '
          'no quantisation noise, no averaging delay) or ticks (tick differences over '
          'velocity_rolling_window_size intervals); a change restarts the estimate',
          choices=SPEED_ESTIMATES),
    Param('motor_time_constant', DEFAULT_MOTOR_TIME_CONSTANT,
          "observer: the wheels' first-order lag behind their speed command (measure it: "
          'docs/control.md); a change restarts the estimate', unit='s', low=0.0, high=2.0),
    Param('wheel_command_timeout', DEFAULT_WHEEL_COMMAND_TIMEOUT,
          'observer: a wheel/command older than this counts as zero (the motor_driver has '
          'stopped the motors by then: its command_timeout)', unit='s', low=0.01, high=10.0),
    Param('velocity_rolling_window_size', 1,
          'ticks: encoder intervals the twist is averaged over (1 = per message)',
          unit='intervals', low=1, high=100),
    Param('pose_covariance_diagonal', [1e-3, 1e-3, UNOBSERVED_VARIANCE, UNOBSERVED_VARIANCE,
                                       UNOBSERVED_VARIANCE, 1e-2],
          'x, y, z, roll, pitch, yaw variances (m^2, rad^2); 1e6 = not measured; the twist '
          'variances come from the tick quantisation', low=0.0),
    Param('tick_plausibility_margin', DEFAULT_TICK_PLAUSIBILITY_MARGIN,
          'a tick step beyond margin x max_wheel_speed x dt is rejected (not integrated, '
          'reported on diagnostics)', unit='1', low=1.0, high=100.0),
    Param('stall_speed', DEFAULT_STALL_SPEED,
          'a wheel commanded at least this fast whose counter does not move for stall_timeout '
          'is a dead encoder or a blocked wheel', unit='rad/s', low=0.01, high=1000.0),
    Param('stall_timeout', DEFAULT_STALL_TIMEOUT,
          'a wheel commanded at stall_speed or faster without one tick for this long: readings '
          'rejected (no odom, ERROR on diagnostics) until that wheel ticks or is stopped; 0 = off',
          unit='s', low=0.0, high=60.0),
)


def max_plausible_ticks(max_wheel_speed: float, dt: float, ticks_per_revolution: int,
                        margin: float = DEFAULT_TICK_PLAUSIBILITY_MARGIN) -> float:
    """Largest |tick step| a wheel can make in dt seconds (dt <= 0 or unknown: the slack only)."""
    elapsed = dt if math.isfinite(dt) and dt > 0.0 else 0.0
    return margin * max_wheel_speed * elapsed * ticks_per_revolution / (2.0 * math.pi) \
        + TICK_SLACK


@dataclasses.dataclass(frozen=True)
class OdometryState:
    """Pose in the odom frame and measured body twist (REP 103/105: m, rad, m/s, rad/s)."""

    x: float
    y: float
    theta: float
    v: float
    omega: float


def wrap_angle(angle: float) -> float:
    """Wrap an angle to (-pi, pi] (eq. 21 accumulates without bound)."""
    wrapped = math.remainder(angle, 2.0 * math.pi)   # in [-pi, pi]
    return math.pi if wrapped == -math.pi else wrapped


def _as_tick(value: float, name: str) -> int:
    if not math.isfinite(value):
        raise ValueError(f'{name} encoder counter must be finite, got {value!r}')
    as_int = round(value)
    if abs(value - as_int) > 1e-6:
        raise ValueError(f'{name} encoder counter must be a whole number of ticks, '
                         f'got {value!r}')
    return int(as_int)


def tick_delta(new: float, old: float, counter_bits: int) -> int:
    """Signed tick increment new - old of a counter that wraps at 2**counter_bits.

    Returns the shortest signed difference modulo 2**bits, in [-2**(bits-1), 2**(bits-1)), so
    a counter going 65535 -> 2 (16 bits) is +3 ticks and 2 -> 65535 is -3. Correct as long as
    a wheel turns less than half the counter range between two readings. Raises ValueError
    for a non-finite or fractional counter value.
    """
    if not 2 <= int(counter_bits) <= 63:
        raise ValueError(f'counter_bits must be in 2..63, got {counter_bits!r}')
    modulus = 1 << int(counter_bits)
    difference = (_as_tick(new, 'new') - _as_tick(old, 'old')) % modulus
    return difference - modulus if difference >= modulus // 2 else difference


class EncoderOdometry:
    """Integrate the pose of a differential-drive robot from raw encoder counters (eqs. 15-21)."""

    def __init__(self, wheel_radius: float, wheel_separation: float,
                 ticks_per_revolution: int, counter_bits: int, velocity_window: int = 1,
                 max_wheel_speed: float | None = None,
                 plausibility_margin: float = DEFAULT_TICK_PLAUSIBILITY_MARGIN,
                 speed_estimate: str = DEFAULT_SPEED_ESTIMATE,
                 motor_time_constant: float = DEFAULT_MOTOR_TIME_CONSTANT,
                 stall_speed: float = DEFAULT_STALL_SPEED,
                 stall_timeout: float = 0.0) -> None:
        for name, value in (('wheel_radius', wheel_radius),
                            ('wheel_separation', wheel_separation)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive finite number, got {value!r}')
        if int(ticks_per_revolution) != ticks_per_revolution or ticks_per_revolution <= 0:
            raise ValueError('ticks_per_revolution must be a positive integer, '
                             f'got {ticks_per_revolution!r}')
        if not 2 <= int(counter_bits) <= 63:
            raise ValueError(f'counter_bits must be in 2..63, got {counter_bits!r}')
        if int(velocity_window) != velocity_window or velocity_window < 1:
            raise ValueError(f'velocity_window must be an integer >= 1, got {velocity_window!r}')
        if max_wheel_speed is not None and not (math.isfinite(max_wheel_speed)
                                                and max_wheel_speed > 0.0):
            raise ValueError(f'max_wheel_speed must be a positive finite number, '
                             f'got {max_wheel_speed!r}')
        if not (math.isfinite(plausibility_margin) and plausibility_margin >= 1.0):
            raise ValueError(f'plausibility_margin must be >= 1, got {plausibility_margin!r}')
        self.wheel_separation = float(wheel_separation)
        self.ticks_per_revolution = int(ticks_per_revolution)
        self.counter_bits = int(counter_bits)
        # None: no plausibility check (the simulator's closed loop); both may change live.
        self.max_wheel_speed = None if max_wheel_speed is None else float(max_wheel_speed)
        self.plausibility_margin = float(plausibility_margin)
        # Why the last update was rejected, or None when it was integrated.
        self.last_fault: str | None = None
        # Eqs. 16-17: metres of rim travel per tick.
        self.metres_per_tick = 2.0 * math.pi * float(wheel_radius) / int(ticks_per_revolution)
        self._last_ticks: tuple[int, int] | None = None
        # (D_c, d_theta, dt) of the last velocity_window intervals with a usable dt.
        self._window: collections.deque[tuple[float, float, float]] = collections.deque(
            maxlen=int(velocity_window))
        self._state = OdometryState(0.0, 0.0, 0.0, 0.0, 0.0)
        self.wheel_radius = float(wheel_radius)
        self.motor_time_constant = DEFAULT_MOTOR_TIME_CONSTANT
        self._wheel_command: tuple[float, float] | None = None
        self.set_speed_estimate(speed_estimate, motor_time_constant)
        # Stalled feedback (module docstring): seconds each wheel has been commanded at
        # stall_speed or faster without a tick; stalled once that reaches stall_timeout.
        self._stall_time = [0.0, 0.0]
        self.set_stall_check(stall_speed, stall_timeout)

    def set_stall_check(self, stall_speed: float, stall_timeout: float) -> None:
        """The stalled-feedback limits (module docstring); timeout 0 turns the check off and
        ends a fault."""
        if not (math.isfinite(stall_speed) and stall_speed > 0.0):
            raise ValueError(f'stall_speed must be positive and finite, got {stall_speed!r}')
        if not (math.isfinite(stall_timeout) and stall_timeout >= 0.0):
            raise ValueError(f'stall_timeout must be finite and >= 0, got {stall_timeout!r}')
        self.stall_speed = float(stall_speed)
        self.stall_timeout = float(stall_timeout)
        if self.stall_timeout == 0.0:
            self._stall_time = [0.0, 0.0]

    def set_speed_estimate(self, kind: str, motor_time_constant: float | None = None) -> None:
        """Choose the twist estimate ('observer' or 'ticks', see the module docstring) and the
        observer's motor lag; the estimate restarts from the next reading."""
        if kind not in SPEED_ESTIMATES:
            raise ValueError(f'speed_estimate must be one of {", ".join(SPEED_ESTIMATES)}, '
                             f'got {kind!r}')
        tau = self.motor_time_constant if motor_time_constant is None \
            else motor_time_constant
        if not (math.isfinite(tau) and tau >= 0.0):
            raise ValueError(f'motor_time_constant must be finite and >= 0, got {tau!r}')
        # Imported here: speed_estimate uses tick_delta of this module.
        from follower_core.speed_estimate import EncoderSpeedObserver
        self.speed_estimate = kind
        self.motor_time_constant = float(tau)
        self._observer = EncoderSpeedObserver(
            self.wheel_radius, self.wheel_separation, self.ticks_per_revolution,
            self.counter_bits, tau=self.motor_time_constant) if kind == 'observer' else None
        self._observer_primed = False

    def set_wheel_command(self, left: float, right: float) -> None:
        """The wheel speed commands (rad/s, eq. 14) held from now on: the observer's input.

        Non-finite values raise ValueError (the caller treats the command as missing).
        """
        if not (math.isfinite(left) and math.isfinite(right)):
            raise ValueError(f'wheel command must be finite, got ({left!r}, {right!r})')
        limit = self.max_wheel_speed if self.max_wheel_speed is not None else math.inf
        self._wheel_command = (min(max(float(left), -limit), limit),
                               min(max(float(right), -limit), limit))

    @property
    def observing(self) -> bool:
        """True when the twist comes from the observer (chosen, and a command was given)."""
        return self._observer is not None and self._wheel_command is not None

    @property
    def state(self) -> OdometryState:
        """The latest pose and twist."""
        return self._state

    @property
    def velocity_window_time(self) -> float:
        """Seconds the twist is averaged over (0.0 before the first usable interval)."""
        return sum(sample[2] for sample in self._window)

    def twist_variance(self) -> tuple[float, float] | None:
        """Variances of (v, omega) from the tick quantisation, or None before any interval.

        Each wheel's distance over the velocity window T is known to one tick (variance
        tick**2 / 12 per wheel), so var(v) = tick**2 / (24 T**2) and
        var(omega) = tick**2 / (6 L**2 T**2).
        """
        window_time = self.velocity_window_time
        if window_time <= 0.0:
            return None
        speed_step = self.metres_per_tick / window_time
        return (speed_step ** 2 / 24.0,
                (speed_step / self.wheel_separation) ** 2 / 6.0)

    def set_velocity_window(self, size: int) -> None:
        """Average the twist over ``size`` intervals from now on (the newest ones are kept)."""
        if int(size) != size or size < 1:
            raise ValueError(f'velocity_window must be an integer >= 1, got {size!r}')
        self._window = collections.deque(self._window, maxlen=int(size))

    def reset(self, x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> None:
        """Set the pose (twist and its window zeroed); the latched counters are kept."""
        for name, value in (('x', x), ('y', y), ('theta', theta)):
            if not math.isfinite(value):
                raise ValueError(f'reset {name} must be finite, got {value!r}')
        self._window.clear()
        self._state = OdometryState(float(x), float(y), wrap_angle(float(theta)), 0.0, 0.0)

    def update(self, left_ticks: float, right_ticks: float, dt: float) -> OdometryState:
        """Advance with new raw counter readings taken dt seconds after the previous ones.

        The first call only latches the counters (the pose is unchanged, twist zero). When dt
        is not a positive finite number (a repeated or reordered stamp), the distance is still
        integrated into the pose but the twist keeps its previous value: there is nothing to
        divide by, and the interval stays out of the velocity window. Raises ValueError for
        non-finite or fractional counters (the state is left untouched). With
        ``max_wheel_speed`` set, a tick step no wheel can make in dt is rejected (see the
        module docstring): the state is returned unchanged and :attr:`last_fault` says why.
        """
        ticks = (_as_tick(left_ticks, 'left'), _as_tick(right_ticks, 'right'))
        self.last_fault = None
        if self._last_ticks is None:
            self._last_ticks = ticks
            self._observe(ticks, math.nan)
            return self._state
        steps = (tick_delta(ticks[0], self._last_ticks[0], self.counter_bits),
                 tick_delta(ticks[1], self._last_ticks[1], self.counter_bits))
        self._last_ticks = ticks
        if self.max_wheel_speed is not None:
            limit = max_plausible_ticks(self.max_wheel_speed, dt, self.ticks_per_revolution,
                                        self.plausibility_margin)
            if max(abs(step) for step in steps) > limit:
                self.last_fault = (
                    f'implausible encoder step (left {steps[0]:+d}, right {steps[1]:+d} ticks '
                    f'in dt={dt:g} s; at most {limit:.1f} at {self.plausibility_margin:g} x '
                    f'max_wheel_speed {self.max_wheel_speed:g} rad/s): not integrated')
                self._observer_primed = False     # the observer restarts from this reading
                self._observe(ticks, math.nan)
                return self._state
        stalled = self._check_stall(steps, dt)
        if stalled is not None:
            self.last_fault = stalled
            self._observer_primed = False
            self._observe(ticks, math.nan)
            return self._state
        d_left = self.metres_per_tick * steps[0]                           # eq. 16
        d_right = self.metres_per_tick * steps[1]                          # eq. 17
        d_centre = (d_right + d_left) / 2.0                                 # eq. 18
        d_theta = (d_right - d_left) / self.wheel_separation                # eq. 21
        old = self._state
        if abs(d_theta) < _SMALL_ANGLE:
            heading = old.theta + d_theta / 2.0
            x = old.x + d_centre * math.cos(heading)            # eq. 19, midpoint heading
            y = old.y + d_centre * math.sin(heading)            # eq. 20, typo fixed
        else:
            radius = d_centre / d_theta
            x = old.x + radius * (math.sin(old.theta + d_theta) - math.sin(old.theta))
            y = old.y - radius * (math.cos(old.theta + d_theta) - math.cos(old.theta))
        if math.isfinite(dt) and dt > 0.0:
            self._window.append((d_centre, d_theta, dt))
            window_time = self.velocity_window_time
            v = sum(sample[0] for sample in self._window) / window_time
            omega = sum(sample[1] for sample in self._window) / window_time
        else:
            v, omega = old.v, old.omega
        observed = self._observe(ticks, dt)
        if observed is not None:
            v, omega = observed
        self._state = OdometryState(x, y, wrap_angle(old.theta + d_theta), v, omega)
        return self._state

    def _check_stall(self, steps: tuple[int, int], dt: float) -> str | None:
        """Advance the stalled-feedback check by one interval; the fault, or None."""
        if self.stall_timeout <= 0.0:
            return None
        command = self._wheel_command if self._wheel_command is not None else (0.0, 0.0)
        usable = math.isfinite(dt) and dt > 0.0
        for index, (step, speed) in enumerate(zip(steps, command)):
            if step == 0 and abs(speed) >= self.stall_speed:
                self._stall_time[index] += dt if usable else 0.0
            else:                     # it ticked, or is not commanded: standing still is right
                self._stall_time[index] = 0.0
        wheels = [name for name, seconds in zip(('left', 'right'), self._stall_time)
                  if seconds >= self.stall_timeout]
        if not wheels:
            return None
        return (f'{" and ".join(wheels)} wheel encoder: no tick for {self.stall_timeout:g} s '
                f'while commanded at {self.stall_speed:g} rad/s or faster (encoder unplugged '
                'or broken, or the wheel blocked): readings rejected until it ticks or is stopped')

    def _observe(self, ticks: tuple[int, int], dt: float) -> tuple[float, float] | None:
        """Feed the observer (when chosen); its (v, omega) once a command was given, or None.

        The observer runs from the first reading on (with a zero command until the first one
        arrives: the robot is at rest then), so that it is settled when its twist is first
        used. (Re)starting it (first reading, a new estimate, a rejected reading) latches the
        counters at this reading and keeps the last published twist: no jump.
        """
        if self._observer is None:
            return None
        command = self._wheel_command if self._wheel_command is not None else (0.0, 0.0)
        if not self._observer_primed:
            self._observer.reset()
            self._observer.update(*ticks, *command, math.nan)
            r = self.wheel_radius
            v, omega = self._state.v, self._state.omega
            self._observer.left.speed = (v - omega * self.wheel_separation / 2.0) / r
            self._observer.right.speed = (v + omega * self.wheel_separation / 2.0) / r
            self._observer_primed = True
            return None
        if not (math.isfinite(dt) and dt > 0.0):
            return None
        estimate = self._observer.update(*ticks, *command, dt)
        return estimate if self._wheel_command is not None else None
