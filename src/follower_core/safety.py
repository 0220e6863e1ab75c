"""The safety layer between the planner networks and the motors (in the spirit of Nav2's
collision_monitor): no network output can drive past it.

Applied to every command after the network (and after the lost-ball search), in this order:

1. a command that is not a finite number is a stop;
2. rest: zero twist while the ball is close (section 3.2's red circle; ``rest_when_close``);
3. speed limit: |v| <= ``max_linear_speed``, |omega| <= ``max_angular_speed``; reverse (no
   sonar looks backwards) at most ``max_reverse_speed``;
4. acceleration limit: |v| and |omega| grow by at most ``max_linear_accel`` and
   ``max_angular_accel`` per second of ``dt`` (slowing down is never limited);
5. zones from the two sonars' ranges (REP 117): at or below ``stop_distance`` on either side,
   or a reading of -inf (closer than the sensor's minimum), no forward motion (turning in
   place stays allowed so the planner can turn away); between ``stop_distance`` and
   ``slow_distance`` the forward speed limit ramps linearly from ``slow_speed`` up to
   ``slow_zone_speed``; a side whose echo has been missing (NaN) for longer than
   ``missed_echo_hold`` s caps the forward speed at ``slow_speed`` (a missed echo may hide an
   obstacle) until a valid reading comes back or the input goes stale (then the caller stops
   the robot);
6. side zones from remembered echoes: the two 15-degree cones see only ahead, and a robot
   that has turned past an obstacle's end would swing its side into it once the end has left
   the cones (the 5-12 mm passes of environment 2 and the glass pane). Every echo nearer than
   ``memory_range`` is remembered for ``memory_time`` s as three points (the cone's axis and
   edges at that range) in a frame dead-reckoned from the commands (:class:`EchoMemory`);
   every later reading forgets the edge points (guesses: the echo may have come from
   anywhere across the cone) well inside its cone nearer than its range less
   ``CLEAR_MARGIN``, as a costmap clears along its rays: the sonar hears through them (the
   phantoms in the path that made the robot creep, and whose expiry let it turn into a box in
   environment 2 seed 3); a
   remembered point beside or just ahead of the footprint (within ``side_margin`` of its
   side, up to ``side_lookahead`` ahead of it) forbids turning towards its side (omega is
   cut to zero, forward motion stays allowed); points on both sides allow only the turn
   towards the side whose point is farther off. Points straight ahead of the footprint, and
   any point ahead of it while a live range is in the slow-down zone, are left to the front
   zones (turning in place away from a wall is what the robot must be able to do). Turning
   in place (|v| below 2 cm/s) is refused only in a direction that brings the footprint
   nearer to a remembered point that a corner could come within 5 cm of. A remembered point
   in the footprint's straight path (within ``side_lookahead``, the live sonars seeing
   nothing near: the blind wedge between the cones) makes the robot turn away from it at
   0.4 rad/s while it drives on (or, if that side is barred too, slow to ``slow_speed``);
7. boxed in: when steps 5-6 have held the robot for ``BLOCKED_TIME`` without a break (the
   turn the planner asks for refused while the robot at most creeps ahead at ``slow_speed``:
   forward barred by the stop zone and a turn in place refused both ways near a remembered
   point, the deadlock of the audit world ``bench/audit_worlds/w4_thin_and_side.yaml``), it
   backs straight off ``BACKOFF_DISTANCE`` at ``BACKOFF_SPEED`` (no faster than
   ``max_reverse_speed``, not through the acceleration limit: a jump of ``BACKOFF_SPEED``)
   along the way it came, unless a remembered point lies behind the footprint; as soon as
   the planner's own command is allowed again, that is what it gets.

:meth:`SafetyLayer.zone_limit` alone (step 5) is what a fresh sonar reading re-applies to the
command in force, so a stop does not wait for the next planning step. Pure computation: the
caller passes ``dt`` and the sonar view, nothing reads a clock.
"""
from __future__ import annotations

import dataclasses
import math

from follower_core.planner_inputs import SIDES, PlannerInputs
from follower_core.sim.sonar import SonarConfig
from follower_core.robot import RobotParams


@dataclasses.dataclass(frozen=True)
class SafetyParams:
    """Limits of the safety layer (module docstring); SI units, sonar ranges in metres."""

    safety_enabled: bool = True
    rest_when_close: bool = True
    max_linear_speed: float = RobotParams.max_linear_speed     # m/s (section 5.4)
    max_angular_speed: float = RobotParams.max_angular_speed   # rad/s (robot.yaml)
    max_reverse_speed: float = 0.1       # m/s, no sonar looks backwards
    max_linear_accel: float = 1.0        # m/s^2, growth of |v|
    max_angular_accel: float = 8.0       # rad/s^2, growth of |omega|
    stop_distance: float = 0.12          # m of sonar range: no forward motion at or below
    slow_distance: float = 0.35          # m: forward speed ramps down below this
    slow_speed: float = 0.05             # m/s allowed at the stop zone's edge
    slow_zone_speed: float = 0.2         # m/s allowed at slow_distance (top of the ramp)
    missed_echo_hold: float = 0.3        # s a NaN keeps the last range before the slow cap
    memory_time: float = 4.0             # s an echo is remembered for the side zones
    memory_range: float = 0.8            # m, only echoes nearer than this are remembered
    side_margin: float = 0.10            # m beside the footprint's side
    side_lookahead: float = 0.25         # m ahead of the footprint's front
    footprint_length: float = 0.15       # m along x, centred on the axle (the sim's robot)
    footprint_width: float = 0.12        # m along y

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.type == 'bool' or isinstance(value, bool):
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f'safety parameter {field.name} must be a finite number >= 0, '
                                 f'got {value!r}')
        error = check_zones(self.stop_distance, self.slow_distance)
        if error is not None:
            raise ValueError(error)


def check_zones(stop_distance: float, slow_distance: float) -> str | None:
    """The reason a stop/slow zone pair is invalid, or None."""
    if not stop_distance < slow_distance:
        return (f'stop_distance ({stop_distance} m) must be below slow_distance '
                f'({slow_distance} m)')
    return None


@dataclasses.dataclass(frozen=True)
class SonarView:
    """What the zones need from the two sonars at one moment."""

    range_m: tuple[float | None, float | None]     # last valid range (None: none yet)
    too_close: tuple[bool, bool]                   # -inf / at the minimum range
    missed_for: tuple[float, float]                # s of missed echoes (0: echo now)
    close: bool = False                            # the ball's red circle


def sonar_view(inputs: PlannerInputs, now: float) -> SonarView:
    """The view of :class:`PlannerInputs` at ``now``."""
    missed = []
    for side in SIDES:
        since = inputs.missed_echo_since(side)
        missed.append(0.0 if since is None else max(0.0, now - since))
    return SonarView(range_m=tuple(inputs.range_m(side) for side in SIDES),
                     too_close=tuple(inputs.too_close(side) for side in SIDES),
                     missed_for=tuple(missed), close=inputs.close)


ROTATION_SPEED = 0.02   # m/s: slower than this the robot turns in place (rotation rule)
ROTATION_PROBE = 0.05   # rad, the small turn whose effect on each remembered point is checked
ROTATION_MARGIN = 0.05  # m, clearance kept by a turn in place (the benchmark's 5 cm goal)
PATH_TURN = 0.4         # rad/s, turn away from a remembered point in the straight path
CLEAR_MARGIN = 0.05     # m short of a live range within which remembered points are kept
CLEAR_CONE = 0.8        # fraction of the cone's half angle in which a live range clears
# Boxed in (step 7): the layer holding the robot still while the planner asks it to move.
TURN_REQUEST = 0.1      # rad/s: a request to turn at least this fast asks the robot to move
BLOCKED_TIME = 5.0      # s held so before backing off: a recovery from a lasting deadlock, not
# a reaction to a box that slides away (audit world w1b: held 4 s, then free; backing off
# after 1 s there lost the ball in 3 of 3 graph runs), as Nav2 recovers only after its
# progress checker's time allowance
BACKOFF_DISTANCE = 0.08  # m straight back, then the planner's turn is free (ROTATION_MARGIN)
BACKOFF_SPEED = 0.05    # m/s, at most max_reverse_speed (0 there: never back off)


class EchoMemory:
    """Recent sonar echoes as points in a frame dead-reckoned from the commanded twist."""

    def __init__(self, sonar: SonarConfig | None = None) -> None:
        self.sonar = sonar or SonarConfig()
        self.pose = (0.0, 0.0, 0.0)          # x, y, theta of base_link in the memory frame
        # (x, y, stamp, edge): edge is True for a cone-edge guess, False for the axis echo
        self.points: list[tuple[float, float, float, bool]] = []

    def clear(self) -> None:
        """Forget every echo."""
        self.points = []

    def advance(self, command: tuple[float, float], dt: float) -> None:
        """Dead-reckon the pose over ``dt`` s of ``command`` (v, omega)."""
        v, omega = command
        x, y, theta = self.pose
        if dt <= 0:
            return
        heading = theta + 0.5 * omega * dt
        self.pose = (x + v * dt * math.cos(heading), y + v * dt * math.sin(heading),
                     theta + omega * dt)

    def add(self, side: str, range_m: float, stamp: float, max_range: float) -> None:
        """Remember an echo of ``side`` (axis and cone edges) if nearer than ``max_range``;
        first, any reading clears what its cone hears through (:meth:`clear_seen`)."""
        self.clear_seen(side, range_m, max_range)
        if not (math.isfinite(range_m) and range_m < max_range):
            return
        mount = self.sonar.left_mount if side == 'left' else self.sonar.right_mount
        x, y, theta = self.pose
        c, s = math.cos(theta), math.sin(theta)
        sx, sy = x + c * mount[0] - s * mount[1], y + s * mount[0] + c * mount[1]
        half = 0.5 * self.sonar.field_of_view
        for offset in (-half, 0.0, half):
            angle = theta + mount[2] + offset
            self.points.append((sx + range_m * math.cos(angle),
                                sy + range_m * math.sin(angle), stamp, offset != 0.0))

    def clear_seen(self, side: str, range_m: float, max_range: float) -> None:
        """A reading of ``side`` (no echo: +inf) clears what its cone hears through, as a
        costmap's obstacle layer clears along its rays; NaN and -inf clear nothing."""
        if math.isnan(range_m) or range_m == -math.inf:
            return
        mount = self.sonar.left_mount if side == 'left' else self.sonar.right_mount
        x, y, theta = self.pose
        c, s = math.cos(theta), math.sin(theta)
        sx, sy = x + c * mount[0] - s * mount[1], y + s * mount[0] + c * mount[1]
        self.clear_cone(sx, sy, theta + mount[2], min(range_m, max_range))

    def clear_cone(self, sx: float, sy: float, axis: float, reach: float) -> None:
        """Drop remembered cone-edge guesses well inside the cone at (sx, sy) along ``axis``
        and nearer than ``reach`` - CLEAR_MARGIN: the sonar now hears nothing there (the first
        echo would be theirs). Axis points, the measured echoes, are kept: one that drifted
        into the cone still stands for a real obstacle near it."""
        inner = 0.5 * self.sonar.field_of_view * CLEAR_CONE
        limit = reach - CLEAR_MARGIN
        if limit <= 0 or not self.points:
            return
        kept = []
        for point in self.points:
            dx, dy = point[0] - sx, point[1] - sy
            bearing = math.atan2(dy, dx) - axis
            off = math.atan2(math.sin(bearing), math.cos(bearing))
            if point[3] and abs(off) < inner and math.hypot(dx, dy) < limit:
                continue
            kept.append(point)
        self.points = kept

    def forget(self, now: float, memory_time: float) -> None:
        """Drop echoes older than ``memory_time``."""
        if self.points and now - self.points[0][2] > memory_time:
            self.points = [p for p in self.points if now - p[2] <= memory_time]

    def local(self) -> list[tuple[float, float]]:
        """The remembered points in base_link (x forward, y left)."""
        x, y, theta = self.pose
        c, s = math.cos(theta), math.sin(theta)
        return [(c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y))
                for px, py, _, _ in self.points]


def _towards(target: float, previous: float, step: float) -> float:
    """``target`` with its magnitude grown from ``previous`` by at most ``step``."""
    if target * previous < 0.0:
        previous = 0.0                  # reversing: brake at once, then accelerate
    if abs(target) <= abs(previous):
        return target                   # slowing down is never limited
    return math.copysign(min(abs(target), abs(previous) + step), target)


class SafetyLayer:
    """Filters commands; keeps the last output for the acceleration limit."""

    def __init__(self, params: SafetyParams | None = None,
                 sonar: SonarConfig | None = None) -> None:
        self.params = params or SafetyParams()
        self.last = (0.0, 0.0)
        self.memory = EchoMemory(sonar)
        self.reason = ''                # why the last command was changed ('' if it was not)
        self.blocked_for: float | None = None   # s held still while asked to move (step 7)
        self.backing = 0.0              # m of the current back-off still to go

    def reset(self) -> None:
        """The robot is at rest (after a stop): accelerate from zero, no back-off pending."""
        self.last = (0.0, 0.0)
        self.blocked_for, self.backing = None, 0.0

    def forward_limit(self, view: SonarView) -> tuple[float, str]:
        """The largest forward speed the zones allow, with the reason when it is limited."""
        params = self.params
        limit, reason = params.max_linear_speed, ''
        span = params.slow_distance - params.stop_distance
        for index, side in enumerate(SIDES):
            distance = view.range_m[index]
            if view.too_close[index] or distance is None or distance <= params.stop_distance:
                return 0.0, f'{side} sonar in the stop zone'
            if distance < params.slow_distance:
                top = max(params.slow_speed, params.slow_zone_speed)
                ramp = params.slow_speed + (top - params.slow_speed) \
                    * (distance - params.stop_distance) / span
                if ramp < limit:
                    limit, reason = ramp, f'{side} sonar in the slow-down zone'
            if view.missed_for[index] > params.missed_echo_hold and params.slow_speed < limit:
                limit, reason = params.slow_speed, f'{side} sonar echo missing'
        return limit, reason

    def zone_limit(self, command: tuple[float, float], view: SonarView) -> tuple[float, float]:
        """Step 5 alone (and the rest rule): re-applied to the command in force on every
        sonar reading."""
        v, omega = command
        params = self.params
        if params.rest_when_close and view.close:
            self.reason = 'ball close: rest'
            return 0.0, 0.0
        if not params.safety_enabled:
            return v, omega
        limit, reason = self.forward_limit(view)
        if v > limit:
            self.reason = reason
            v = limit
        allowed = self.turn_allowed(view) if abs(v) >= ROTATION_SPEED \
            else self.rotation_allowed()
        if omega > 0 and not allowed[0] or omega < 0 and not allowed[1]:
            self.reason = 'remembered obstacle beside the robot: no turn towards it'
            omega = 0.0
        if abs(v) >= ROTATION_SPEED:
            away = self.path_turn(view)
            if away and (allowed[0] if away > 0 else allowed[1]):
                if away * omega < PATH_TURN:
                    self.reason = 'remembered obstacle in the path: turning away'
                    omega = away * PATH_TURN
            elif away:
                self.reason = 'remembered obstacle in the path: slow'
                v = min(v, params.slow_speed)
        return v, omega

    def path_turn(self, view: SonarView) -> float:
        """+1 (turn left) or -1 (right) when a remembered point lies in the footprint's
        straight path within ``side_lookahead`` while the live sonars see nothing near (the
        blind wedge between the cones and beyond their edges); 0 otherwise."""
        params = self.params
        if not all(distance is not None and distance >= params.slow_distance
                   for distance in view.range_m):
            return 0.0
        half_length, half_width = 0.5 * params.footprint_length, 0.5 * params.footprint_width
        ahead = [(x, y) for x, y in self.memory.local()
                 if half_length < x <= half_length + params.side_lookahead
                 and abs(y) <= half_width]
        if not ahead:
            return 0.0
        _, y = min(ahead)
        return 1.0 if y <= 0.0 else -1.0

    def rotation_allowed(self) -> tuple[bool, bool]:
        """(CCW, CW): may the robot turn in place that way? Not if a remembered point within
        ROTATION_MARGIN of the corners' circle would come nearer (a corner swinging into it)."""
        params = self.params
        half_length, half_width = 0.5 * params.footprint_length, 0.5 * params.footprint_width

        def gap(x: float, y: float) -> float:
            return math.hypot(max(abs(x) - half_length, 0.0), max(abs(y) - half_width, 0.0))

        allowed = [True, True]
        c, s = math.cos(ROTATION_PROBE), math.sin(ROTATION_PROBE)
        reach = math.hypot(half_length, half_width) + ROTATION_MARGIN   # corners' circle
        for x, y in self.memory.local():
            if math.hypot(x, y) >= reach:
                continue                  # no corner can come within ROTATION_MARGIN of it
            now = gap(x, y)
            # Turning the robot by +probe moves the point by -probe in base_link.
            if gap(c * x + s * y, -s * x + c * y) < now:
                allowed[0] = False
            if gap(c * x - s * y, s * x + c * y) < now:
                allowed[1] = False
        return allowed[0], allowed[1]

    def turn_allowed(self, view: SonarView) -> tuple[bool, bool]:
        """(left, right): may the robot turn towards that side (step 6)?"""
        params = self.params
        half_length, half_width = 0.5 * params.footprint_length, 0.5 * params.footprint_width
        nearest = {1.0: math.inf, -1.0: math.inf}     # lateral offset of the nearest point
        # Facing something (a live range in the slow-down zone), points ahead of the footprint
        # are the front zones' (step 5): turning in place away from them is what is needed.
        front_clear = all(distance is not None and distance >= params.slow_distance
                          for distance in view.range_m)
        lookahead = params.side_lookahead if front_clear else 0.0
        for x, y in self.memory.local():
            ahead = x > half_length and abs(y) <= half_width   # straight ahead: front zones
            if -half_length <= x <= half_length + lookahead and not ahead \
                    and abs(y) <= half_width + params.side_margin:
                side = 1.0 if y >= 0 else -1.0
                nearest[side] = min(nearest[side], abs(y))
        left, right = math.isinf(nearest[1.0]), math.isinf(nearest[-1.0])
        if not left and not right:       # both sides: towards the farther one (ties: both)
            left, right = nearest[1.0] >= nearest[-1.0], nearest[-1.0] >= nearest[1.0]
        return left, right

    def filter(self, command: tuple[float, float], view: SonarView,
               dt: float) -> tuple[float, float]:
        """The safe version of ``command`` for the next ``dt`` s (steps 1-7)."""
        params = self.params
        self.reason = ''
        v, omega = (float(value) for value in command)
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.reason = f'command not finite (v={v}, omega={omega})'
            v, omega = 0.0, 0.0
        v = min(max(v, -params.max_linear_speed), params.max_linear_speed)
        omega = min(max(omega, -params.max_angular_speed), params.max_angular_speed)
        if params.safety_enabled:
            v = max(v, -params.max_reverse_speed)
            dt = max(0.0, float(dt))
            v = _towards(v, self.last[0], params.max_linear_accel * dt)
            omega = _towards(omega, self.last[1], params.max_angular_accel * dt)
        requested = (v, omega)
        v, omega = self._unless_boxed_in(requested, self.zone_limit((v, omega), view), view, dt)
        self.last = (v, omega)
        return v, omega

    def _unless_boxed_in(self, requested: tuple[float, float], command: tuple[float, float],
                         view: SonarView, dt: float) -> tuple[float, float]:
        """Step 7: ``command`` (steps 1-6), or a back-off when they have held the robot still
        for ``BLOCKED_TIME`` while ``requested`` asks it to move."""
        params = self.params
        speed = min(BACKOFF_SPEED, params.max_reverse_speed)
        # Held: the turn asked for refused while at most creeping ahead. A robot stopped in
        # front of something with no turn asked for is waiting (a person in the way), not held.
        held = abs(requested[1]) >= TURN_REQUEST and abs(command[1]) < TURN_REQUEST \
            and command[0] <= params.slow_speed
        resting = params.rest_when_close and view.close
        if not (params.safety_enabled and speed > 0.0 and held and not resting
                and self.reason and dt > 0.0):
            self.blocked_for, self.backing = None, 0.0
            return command
        if self.backing <= 0.0:
            self.blocked_for = 0.0 if self.blocked_for is None else self.blocked_for + dt
            if self.blocked_for < BLOCKED_TIME - 1e-9:
                return command
            self.backing = BACKOFF_DISTANCE
        if not self.rear_clear():
            self.reason = 'boxed in, a remembered obstacle behind: held'
            self.backing = 0.0
            return command
        v = min(speed, self.backing / dt)
        self.backing -= v * dt
        if self.backing <= 1e-9:
            self.blocked_for, self.backing = None, 0.0     # count afresh if still held
        self.reason = 'boxed in: backing off'
        return -v, 0.0

    def rear_clear(self) -> bool:
        """No remembered point behind the footprint within a back-off's reach (and
        ROTATION_MARGIN) across its width plus ``side_margin``."""
        params = self.params
        half_length, half_width = 0.5 * params.footprint_length, 0.5 * params.footprint_width
        reach = half_length + BACKOFF_DISTANCE + ROTATION_MARGIN
        return not any(-reach <= x < -half_length and abs(y) <= half_width + params.side_margin
                       for x, y in self.memory.local())
