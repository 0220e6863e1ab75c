"""Digital PI velocity control (paper section 3.4, eqs. 5-9) and step-response metrics (5.5).

    u_v     = kp_v e_v + ki_v integral(e_v)        e_v = v_desired - v_actual         (eq. 5)
    u_omega = kp_w e_w + ki_w integral(e_w)        e_w = omega_desired - omega_actual (eq. 7)
    v_c     = v_actual + u_v                                                         (eq. 8)
    omega_c = omega_actual + u_omega                                                 (eq. 9)

Because of eqs. 8-9 the controller commands a *change* of speed: with a motor that follows its
set-point through a first-order lag (time constant tau), d v_actual / dt = u_v / tau, so the
plant seen by the PI law is an integrator and the proportional term alone already removes a
constant error, with the first-order response v / v_d = 1 / (tau / kp s + 1) and no overshoot.
The integral term removes the error that is left when the motors do not quite reach their
set-point (load, battery sag, a gain error); but eq. 5's integral of e makes the loop type 2,
whose error integral must vanish, so on a motor that the P term handles every step overshoots.
Therefore the integral accumulates the error of a *reference model* instead (a 2-DOF PI):

    u_v = kp_v e_v + ki_v integral(m_v - v_actual),   m_v -> v_desired with lag T

(``reference_time_constant`` T; T = 0 is eq. 5 as printed). On a motor the P term handles,
v_actual follows m_v and the integral stays near zero; on a weak motor it still removes the
offset. T (0.12 s) is at or above the slowest P-loop lag expected (motor lag up to 0.09 s at
kp = 1.5), so the model never leads the plant and the integral never pushes past the
set-point: the response approaches from below (docs/control.md, bench/bench_pi_step.py).
The gains stay kp = 1.5 (> 1, section 3.4) and ki = 0.15.

``PI_TABLE`` is the pi_controller node's parameter table (defaults, units, ranges), the one
source of ``follower_control/config/pi_controller.yaml`` and the README's rows (a test checks
both). ``implausible_twist`` is the physical-limit check the node applies to /odom.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.parameters import Param, Table, table

# Defaults of the gains and limits (PI_TABLE below declares them as node parameters).
DEFAULT_KP_V = 1.5
DEFAULT_KI_V = 0.15
DEFAULT_KP_OMEGA = 1.5
DEFAULT_KI_OMEGA = 0.15
DEFAULT_MAX_CORRECTION_V = 2.0        # m/s, |u_v| limit
DEFAULT_MAX_CORRECTION_OMEGA = 8.0    # rad/s, |u_omega| limit
DEFAULT_MAX_INTEGRAL_V = 0.5          # m/s, |ki_v * integral(e_v)| limit
DEFAULT_MAX_INTEGRAL_OMEGA = 2.0      # rad/s, |ki_omega * integral(e_omega)| limit
DEFAULT_REFERENCE_TIME_CONSTANT = 0.12  # s, reference model of the integral (2-DOF), see above


DEFAULT_PLAUSIBILITY_MARGIN = 1.5    # measured speed beyond margin x limit is a sensor fault
# The wheels must follow the controller: a correction |u| (v_c - v_actual, eqs. 8-9) above these
# for RESPONSE_TIME s means the measurement does not respond to the commands (ResponseWatch).
RESPONSE_TIME = 1.0                 # s; a step settles in about 0.45 s (section 5.5)
RESPONSE_SPEED_ERROR = 0.25         # m/s
RESPONSE_TURN_ERROR = 1.0           # rad/s
# A desired twist within these is a request to rest (clears a ResponseWatch fault).
REST_REQUEST_SPEED = 0.01           # m/s
REST_REQUEST_TURN = 0.05            # rad/s

# The pi_controller node's own parameters (the robot description rows come from
# follower_core.robot.ROBOT_TABLE). Every row is live: gains and limits retune the controller,
# control_rate recreates the timer, the timeouts and the margin are read where they are used.
PI_TABLE: Table = table(
    Param('kp_v', DEFAULT_KP_V, 'proportional gain of the v loop (eq. 5)', unit='1',
          low=0.0, high=100.0),
    Param('ki_v', DEFAULT_KI_V, 'integral gain of the v loop (eq. 5)', unit='1/s',
          low=0.0, high=1000.0),
    Param('kp_omega', DEFAULT_KP_OMEGA, 'proportional gain of the omega loop (eq. 7)',
          unit='1', low=0.0, high=100.0),
    Param('ki_omega', DEFAULT_KI_OMEGA, 'integral gain of the omega loop (eq. 7)', unit='1/s',
          low=0.0, high=1000.0),
    Param('max_correction_v', DEFAULT_MAX_CORRECTION_V, 'limit of |u_v|', unit='m/s',
          low=0.001, high=100.0),
    Param('max_correction_omega', DEFAULT_MAX_CORRECTION_OMEGA, 'limit of |u_omega|',
          unit='rad/s', low=0.001, high=100.0),
    Param('max_integral_v', DEFAULT_MAX_INTEGRAL_V,
          'limit of |ki_v * integral(e_v)| (anti-windup clamp)', unit='m/s',
          low=0.001, high=100.0),
    Param('max_integral_omega', DEFAULT_MAX_INTEGRAL_OMEGA,
          'limit of |ki_omega * integral(e_omega)|', unit='rad/s', low=0.001, high=100.0),
    Param('reference_time_constant', DEFAULT_REFERENCE_TIME_CONSTANT,
          'lag of the reference model whose error the integrals accumulate (2-DOF PI, no '
          "overshoot from the integral); 0 = eq. 5's own error", unit='s', low=0.0, high=10.0),
    Param('control_rate', 50.0, 'timer rate of eqs. 5-9 (a change recreates the timer)',
          unit='Hz', low=1.0, high=1000.0),
    Param('cmd_vel_timeout', 1.25, 'no /cmd_vel for this long -> desired zero, integrators '
          'reset (2.5 planner time steps)', unit='s', low=0.01, high=10.0),
    Param('odom_timeout', 0.5, 'no /odom for this long -> zero wheel command (never drive '
          'blind)', unit='s', low=0.01, high=10.0),
    Param('odom_plausibility_margin', DEFAULT_PLAUSIBILITY_MARGIN,
          '/odom with |v| > margin x max_linear_speed or |omega| > margin x max_angular_speed '
          'is a fault -> zero wheel command until plausible odometry returns', unit='1',
          low=1.0, high=100.0),
)


def implausible_twist(v: float, omega: float, max_linear_speed: float,
                      max_angular_speed: float,
                      margin: float = DEFAULT_PLAUSIBILITY_MARGIN) -> str | None:
    """Why a measured twist cannot be the robot's, or None when it is physically plausible.

    A robot limited to max_linear_speed / max_angular_speed cannot move faster than that by
    more than ``margin`` (overshoot, tick quantisation, a push); a measurement beyond it is a
    sensor or software fault, and controlling towards it (eqs. 8-9 add the measurement to the
    command) would drive the motors with garbage. NaN and infinities are implausible too.
    """
    if not (math.isfinite(v) and math.isfinite(omega)):
        return f'non-finite odometry twist (v={v}, omega={omega})'
    if abs(v) > margin * max_linear_speed:
        return (f'odometry v={v:g} m/s is beyond {margin:g} x max_linear_speed '
                f'({margin * max_linear_speed:g} m/s)')
    if abs(omega) > margin * max_angular_speed:
        return (f'odometry omega={omega:g} rad/s is beyond {margin:g} x max_angular_speed '
                f'({margin * max_angular_speed:g} rad/s)')
    return None


class ResponseWatch:
    """Does the measured twist respond to the controlled one? A fault when it does not.

    Eqs. 8-9 command the measurement plus a correction, so a measurement that does not follow
    (a dead encoder or frozen odometry reading 0 while the robot drives: the correction and
    the integral push the wheels up to full speed; odometry stuck at 0.9 m/s with cmd_vel at
    zero: full reverse after the integral winds up; wheels stalled against an obstacle) keeps
    the correction large. A correction above ``speed_error`` (m/s) or ``turn_error`` (rad/s)
    for ``time`` s is that fault. It stays until the robot is asked to rest (the desired twist
    within REST_REQUEST_SPEED, REST_REQUEST_TURN) and the measurement says it rests (below the
    thresholds): a dead encoder stops the robot until the next stop command instead of letting
    it drive on blind, wheels stalled against an obstacle stop pushing.
    """

    def __init__(self, time: float = RESPONSE_TIME, speed_error: float = RESPONSE_SPEED_ERROR,
                 turn_error: float = RESPONSE_TURN_ERROR) -> None:
        if not (time > 0 and speed_error > 0 and turn_error > 0):
            raise ValueError('ResponseWatch needs time, speed_error and turn_error > 0')
        self.time, self.speed_error, self.turn_error = float(time), float(speed_error), \
            float(turn_error)
        self.reset()

    def reset(self) -> None:
        """No fault, nothing accumulated."""
        self._since = 0.0
        self.fault: str | None = None

    def update(self, controlled: tuple[float, float], measured: tuple[float, float],
               desired: tuple[float, float], dt: float) -> str | None:
        """One control step (dt s): the fault's reason while there is one, else None."""
        (v_c, omega_c), (v, omega), (v_d, omega_d) = controlled, measured, desired
        if self.fault is not None:
            if (abs(v_d) <= REST_REQUEST_SPEED and abs(omega_d) <= REST_REQUEST_TURN
                    and abs(v) < self.speed_error and abs(omega) < self.turn_error):
                self.reset()                     # asked to rest, and resting
            return self.fault
        if abs(v_c - v) > self.speed_error or abs(omega_c - omega) > self.turn_error:
            self._since += dt if math.isfinite(dt) and dt > 0 else 0.0
        else:
            self._since = 0.0
        if self._since >= self.time:
            self.fault = (f'the wheels do not respond: odometry reads v={v:.3g} m/s, '
                          f'omega={omega:.3g} rad/s while v_c={v_c:.3g} m/s, '
                          f'omega_c={omega_c:.3g} rad/s was commanded for {self.time:g} s '
                          '(stalled wheels, a dead encoder or frozen odometry)')
        return self.fault


def watched_update(controller: VelocityPIController, watch: ResponseWatch,
                   desired: tuple[float, float], measured: tuple[float, float],
                   dt: float) -> tuple[float, float] | None:
    """One PI step (eqs. 5-9) under ``watch``: (v_c, omega_c), or None while the watch holds
    the wheels stopped (the integrators are then reset). The pi_controller node and the
    ROS-free closed loop both step through here, so the benchmarks drive what the robot does."""
    if watch.fault is not None and watch.update((0.0, 0.0), measured, desired, dt) is not None:
        controller.reset()
        return None
    v_c, omega_c = controller.update(desired[0], desired[1], measured[0], measured[1], dt)
    if watch.update((v_c, omega_c), measured, desired, dt) is not None:
        controller.reset()
        return None
    return v_c, omega_c


def _clamp(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


class PIController:
    """Eqs. 5 and 7: u = kp e + ki integral(e), with output clamp and anti-windup.

    The integral is stored as the integral *term* ki * integral(e) (in output units) and is
    clamped to [integral_min, integral_max], as control_toolbox's i_clamp does; changing ki
    therefore never makes the output jump. Anti-windup is conditional integration: a step that
    would push an already saturated output further into saturation is not integrated, so the
    integral does not grow while the output is clamped and the release does not overshoot.
    """

    def __init__(self, kp: float, ki: float, output_min: float = -math.inf,
                 output_max: float = math.inf, integral_min: float = -math.inf,
                 integral_max: float = math.inf) -> None:
        for name, value in (('kp', kp), ('ki', ki)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        for name, low, high in (('output', output_min, output_max),
                                ('integral', integral_min, integral_max)):
            if math.isnan(low) or math.isnan(high) or low > high:
                raise ValueError(f'{name}_min ({low!r}) must be <= {name}_max ({high!r})')
        self.kp = float(kp)
        self.ki = float(ki)
        self.output_min = float(output_min)
        self.output_max = float(output_max)
        self.integral_min = float(integral_min)
        self.integral_max = float(integral_max)
        self._integral_term = 0.0

    @property
    def integral_term(self) -> float:
        """The current ki * integral(e), in output units."""
        return self._integral_term

    def reset(self) -> None:
        """Forget the accumulated integral (e.g. after a stop or a stale input)."""
        self._integral_term = 0.0

    def set_integral_term(self, value: float) -> None:
        """Start from ``value`` (clamped to the integral limits): carries a retuned loop on."""
        self._integral_term = _clamp(float(value), self.integral_min, self.integral_max) \
            if math.isfinite(value) else 0.0

    def compute_command(self, error: float, dt: float, *, output_min: float | None = None,
                        output_max: float | None = None,
                        integral_error: float | None = None) -> float:
        """Return u for this error after dt seconds; integrate with the rectangle rule.

        output_min/output_max narrow the constructor's limits for this call only (used by
        VelocityPIController, whose limit on v_c = v_actual + u moves with v_actual).
        ``integral_error`` is what the integral accumulates instead of ``error`` (the 2-DOF
        form: VelocityPIController passes the reference model's error). If dt is not a
        positive finite number the integral is not advanced and the proportional part is
        returned with the integral term so far (clamped; the integral is the controller's
        state, dropping it would make the output jump); a non-finite error returns 0.0 (no
        correction) and does not integrate.
        """
        low, high = self.output_min, self.output_max
        if output_min is not None:     # narrowed into the constructor's window, never wider
            low = _clamp(output_min, self.output_min, self.output_max)
        if output_max is not None:
            high = _clamp(output_max, self.output_min, self.output_max)
        high = max(low, high)
        if not math.isfinite(error):
            return 0.0
        proportional = self.kp * error
        if not (math.isfinite(dt) and dt > 0.0):
            return _clamp(proportional + self._integral_term, low, high)
        integrated = error if integral_error is None or not math.isfinite(integral_error) \
            else integral_error
        candidate = _clamp(self._integral_term + self.ki * integrated * dt,
                           self.integral_min, self.integral_max)
        unclamped = proportional + candidate
        pushes_high = unclamped > high and candidate > self._integral_term
        pushes_low = unclamped < low and candidate < self._integral_term
        if not (pushes_high or pushes_low):
            self._integral_term = candidate
        return _clamp(proportional + self._integral_term, low, high)


class VelocityPIController:
    """Eqs. 5-9 for v and omega: returns the controlled twist (v_c, omega_c).

    v_c and omega_c are clamped to +-max_linear_speed and +-max_angular_speed (section 5.4);
    the PI outputs see that clamp as their saturation, so the anti-windup acts on it too.
    """

    def __init__(self, kp_v: float = DEFAULT_KP_V, ki_v: float = DEFAULT_KI_V,
                 kp_omega: float = DEFAULT_KP_OMEGA, ki_omega: float = DEFAULT_KI_OMEGA,
                 max_linear_speed: float = 1.0, max_angular_speed: float = 4.0,
                 max_correction_v: float = DEFAULT_MAX_CORRECTION_V,
                 max_correction_omega: float = DEFAULT_MAX_CORRECTION_OMEGA,
                 max_integral_v: float = DEFAULT_MAX_INTEGRAL_V,
                 max_integral_omega: float = DEFAULT_MAX_INTEGRAL_OMEGA,
                 reference_time_constant: float = DEFAULT_REFERENCE_TIME_CONSTANT) -> None:
        if not (math.isfinite(reference_time_constant) and reference_time_constant >= 0.0):
            raise ValueError('reference_time_constant must be a finite number >= 0, got '
                             f'{reference_time_constant!r}')
        self.reference_time_constant = float(reference_time_constant)
        # The reference models' outputs (v, omega); None: start from the measurement.
        self._model: list[float | None] = [None, None]
        for name, value in (('max_linear_speed', max_linear_speed),
                            ('max_angular_speed', max_angular_speed),
                            ('max_correction_v', max_correction_v),
                            ('max_correction_omega', max_correction_omega),
                            ('max_integral_v', max_integral_v),
                            ('max_integral_omega', max_integral_omega)):
            if not value > 0.0:
                raise ValueError(f'{name} must be > 0, got {value!r}')
        self.max_linear_speed = float(max_linear_speed)
        self.max_angular_speed = float(max_angular_speed)
        self.v_loop = PIController(kp_v, ki_v, -max_correction_v, max_correction_v,
                                   -max_integral_v, max_integral_v)
        self.omega_loop = PIController(kp_omega, ki_omega, -max_correction_omega,
                                       max_correction_omega, -max_integral_omega,
                                       max_integral_omega)

    def reset(self) -> None:
        """Reset both integrators (the reference models restart from the next measurement)."""
        self.v_loop.reset()
        self.omega_loop.reset()
        self._model = [None, None]

    def carry_integrals_from(self, other: 'VelocityPIController') -> None:
        """Take over another controller's integral terms and reference models (a live
        retune must not jump)."""
        self.v_loop.set_integral_term(other.v_loop.integral_term)
        self.omega_loop.set_integral_term(other.omega_loop.integral_term)
        self._model = list(other._model)

    def _loop(self, index: int, loop: PIController, desired: float, actual: float,
              limit: float, dt: float) -> float:
        """One loop of eqs. 5/7 and 8/9 with the reference model's integral error."""
        model = self._model[index]
        if model is None or not math.isfinite(model):
            model = actual
        if self.reference_time_constant > 0.0:
            if math.isfinite(dt) and dt > 0.0:
                model += (1.0 - math.exp(-dt / self.reference_time_constant)) \
                    * (desired - model)
        else:
            model = desired                     # T = 0: the paper's eq. 5, integral of e
        low, high = -limit - actual, limit - actual
        u = loop.compute_command(desired - actual, dt, output_min=low, output_max=high,
                                 integral_error=model - actual)
        # Saturated: the plant cannot follow the model; restart the model from the plant so
        # that its lead does not wind the integral up after the release.
        low, high = max(low, loop.output_min), min(high, loop.output_max)
        saturated = self.reference_time_constant > 0.0 and (u <= low or u >= high)
        self._model[index] = actual if saturated else model
        return _clamp(actual + u, -limit, limit)

    def update(self, v_desired: float, omega_desired: float, v_actual: float,
               omega_actual: float, dt: float) -> tuple[float, float]:
        """Eqs. 5-9: the controlled (v_c, omega_c) in m/s and rad/s.

        A non-finite input returns (0.0, 0.0), a stop, and resets the integrators: without a
        valid set-point or measurement there is nothing safe to correct towards.
        """
        if not all(math.isfinite(value)
                   for value in (v_desired, omega_desired, v_actual, omega_actual)):
            self.reset()
            return 0.0, 0.0
        v_desired = _clamp(v_desired, -self.max_linear_speed, self.max_linear_speed)
        omega_desired = _clamp(omega_desired, -self.max_angular_speed, self.max_angular_speed)
        v_c = self._loop(0, self.v_loop, v_desired, v_actual, self.max_linear_speed,
                         dt)                                          # eqs. 5 and 8
        omega_c = self._loop(1, self.omega_loop, omega_desired, omega_actual,
                             self.max_angular_speed, dt)              # eqs. 7 and 9
        return v_c, omega_c


@dataclasses.dataclass(frozen=True)
class StepMetrics:
    """Section 5.5's figures of a step response: seconds and percent of the step size."""

    rise_time: float          # 10 % -> 90 % of the step, s (inf if never reached)
    settling_time: float      # from the step until it stays within the band, s (inf if never)
    overshoot_percent: float  # peak beyond the target, % of the step (0 if none)
    steady_state_error: float  # target - last sample, output units


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time the (increasing-normalised) response reaches level, linearly interpolated."""
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return math.inf
    index = int(above[0])
    if index == 0:
        return float(t[0])
    t0, t1, y0, y1 = t[index - 1], t[index], y[index - 1], y[index]
    return float(t0 + (level - y0) * (t1 - t0) / (y1 - y0))


def step_metrics(t: np.ndarray, y: np.ndarray, target: float, initial: float = 0.0,
                 band: float = 0.02, step_time: float = 0.0) -> StepMetrics:
    """Rise time (10-90 %), settling time (band, default 2 %) and overshoot of a sampled step.

    The metrics of section 5.5 (rise 0.254 s, settling 0.451 s, no overshoot), relative to
    the step from initial to target applied at step_time; works for steps down as well.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 2:
        raise ValueError('t and y must be 1-D arrays of the same length (at least 2 samples)')
    step = target - initial
    if step == 0.0 or not math.isfinite(step):
        raise ValueError(f'the step from {initial!r} to {target!r} has no finite size')
    if not np.all(np.isfinite(y)):
        raise ValueError('the response contains non-finite samples')
    normalised = (y - initial) / step        # 0 -> 1 whatever the direction of the step
    rise = _first_crossing(t, normalised, 0.9) - _first_crossing(t, normalised, 0.1)
    outside = np.nonzero(np.abs(normalised - 1.0) > band)[0]
    if outside.size == 0:
        settling = 0.0
    elif int(outside[-1]) == t.size - 1:
        settling = math.inf
    else:
        last = int(outside[-1])
        t0, t1, y0, y1 = t[last], t[last + 1], normalised[last], normalised[last + 1]
        edge = 1.0 + band if y0 > 1.0 else 1.0 - band
        settling = float(t0 + (edge - y0) * (t1 - t0) / (y1 - y0)) - step_time
    overshoot = max(0.0, float(np.max(normalised)) - 1.0) * 100.0
    return StepMetrics(rise, settling, overshoot, float(target - y[-1]))


class FirstOrderMotor:
    """A wheel-velocity motor model: the speed follows its set-point with time constant tau.

    Exact zero-order-hold discretisation, y += (1 - exp(-dt/tau)) (gain * command - y), the
    model the simulator's motors use (default tau 0.06 s). gain < 1 models a motor that falls
    short of its set-point. For tests and benches of eqs. 5-9 (section 5.5).
    """

    def __init__(self, tau: float, gain: float = 1.0, initial: float = 0.0) -> None:
        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(f'tau must be a positive finite time constant, got {tau!r}')
        self.tau = float(tau)
        self.gain = float(gain)
        self.speed = float(initial)

    def step(self, command: float, dt: float) -> float:
        """Advance by dt seconds with the set-point held; return the new speed."""
        self.speed += (1.0 - math.exp(-dt / self.tau)) * (self.gain * command - self.speed)
        return self.speed


def simulate_velocity_step(target: float, tau: float, duration: float = 1.5,
                           rate: float = 50.0, which: str = 'v', gain: float = 1.0,
                           controller: VelocityPIController | None = None,
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Sampled step response of the v (or omega) loop of eqs. 5-9 on FirstOrderMotor.

    The controller runs at rate Hz with the measurement taken at each tick; returns (t, y)
    including the sample at t = 0 before the step.
    """
    if which not in ('v', 'omega'):
        raise ValueError(f"which must be 'v' or 'omega', got {which!r}")
    controller = controller or VelocityPIController()
    motor = FirstOrderMotor(tau, gain)
    dt = 1.0 / rate
    steps = int(round(duration * rate))
    times = np.arange(steps + 1) * dt
    speeds = np.empty(steps + 1)
    speeds[0] = motor.speed
    for k in range(steps):
        if which == 'v':
            command, _ = controller.update(target, 0.0, motor.speed, 0.0, dt)
        else:
            _, command = controller.update(0.0, target, 0.0, motor.speed, dt)
        speeds[k + 1] = motor.step(command, dt)
    return times, speeds
