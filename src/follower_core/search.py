"""A bounded search for a lost ball, after the paper's "keep the last x_angle" (section 3.3).

Section 3.3 says that when the object is lost the planner keeps using the last x_angle. Left
alone that drives a fixed orbit for ever (a kept x_angle at the image edge is a constant
turn), or, with the ball lost straight ahead, a straight line: the robot then travels metres
without seeing what it follows. The search bounds it, in phases measured from the last
detection:

1. ``keep`` (``keep_time`` s): the network drives on the kept x_angle, as in the paper;
2. ``turn``: v = 0 and omega = ``turn_speed`` towards the side of the image where the ball
   was last seen (x_angle right of the centre -> clockwise, REP 103), until ``max_turn`` rad
   (at most one full turn) have been commanded;
3. ``wait``: zero twist until the ball is seen again.

Whatever the phase, the robot never travels more than ``max_blind_distance`` m on commanded
forward speed without a detection: once the next step would pass it, forward motion ends and
the turn starts. A detection at any time ends the search (phase ``track``).

Distances and angles are integrated from what was *published* (:meth:`BallSearch.advance`,
called by the owner with the command in force over each interval), not from what the search
asked for: the safety layer after it may refuse a turn in place (a remembered obstacle that a
corner would swing into). Counted from its own requests, a refused turn used up the whole
budget and the search ended in ``wait`` without having turned at all: the ball out of view
and the robot at rest for good (the whole-graph stalls of environments 2 and 3). A turn that
is refused for ``TURN_REFUSED`` s goes the other way instead (the budget, counted in either
direction, is still at most ``max_turn``).
"""
from __future__ import annotations

import dataclasses
import math

PHASES = ('track', 'keep', 'turn', 'wait')
# s without a detection that still count as tracking (the detector runs at 15 fps and may
# miss a frame or two); only names the phase, the keep_time bound runs from the detection.
TRACK_GRACE = 0.25
# s of a search turn refused by the safety layer after which the turn goes the other way.
TURN_REFUSED = 0.5


@dataclasses.dataclass(frozen=True)
class SearchParams:
    """The lost-ball search (module docstring)."""

    search_enabled: bool = True
    keep_time: float = 2.0               # s on the kept x_angle after the last detection
    turn_speed: float = 1.0              # rad/s of the search turn
    max_turn: float = 2.0 * math.pi      # rad, at most one turn
    max_blind_distance: float = 1.0      # m of forward travel without a detection

    def __post_init__(self) -> None:
        for name in ('keep_time', 'turn_speed', 'max_turn', 'max_blind_distance'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f'search parameter {name} must be a finite number >= 0, '
                                 f'got {value!r}')


class BallSearch:
    """The phases of the search; ``step`` once per planning step with the planner's command."""

    def __init__(self, params: SearchParams | None = None, frame_width: float = 320.0) -> None:
        self.params = params or SearchParams()
        self.frame_width = float(frame_width)
        self.reset()

    def reset(self) -> None:
        """Forget the search (the ball counts as just seen)."""
        self.phase = 'track'
        self.blind_distance = 0.0      # m commanded since the last detection
        self.turned = 0.0              # rad commanded in the turn phase
        self._seen_stamp: float | None = None
        self._last = (0.0, 0.0)        # what the search asked for last
        self._side = 0.0               # +1 CCW, -1 CW: the turn's direction (0: not chosen)
        self._refused = 0.0            # s of the turn refused since it started or flipped

    def advance(self, published: tuple[float, float], dt: float) -> None:
        """Count ``dt`` s of the command that was actually published (after the safety
        layer) towards the blind distance and, in the turn phase, the turn."""
        if dt <= 0:
            return
        v, omega = published
        self.blind_distance += abs(v) * dt
        if self.phase == 'turn':
            self.turned += abs(omega) * dt
            asked = self._last[1]
            if asked != 0.0 and omega * asked <= 0.1 * asked * asked:
                self._refused += dt

    def halt(self) -> None:
        """The robot was stopped (stale inputs, model error): nothing is being commanded."""
        self._last = (0.0, 0.0)

    def step(self, command: tuple[float, float], ball_seen_stamp: float, x_angle: float,
             now: float, dt: float) -> tuple[float, float]:
        """The command to drive for the next ``dt``-long step.

        ``ball_seen_stamp`` is the time of the last detection (-inf: never seen: the search
        runs from the first step), ``x_angle`` the last detection's position, ``now`` the
        current time and ``dt`` the time since the previous call (the commanded distance and
        turn are integrated over it).
        """
        params = self.params
        dt = max(0.0, float(dt))
        if self._seen_stamp is None:
            self._seen_stamp = ball_seen_stamp if math.isfinite(ball_seen_stamp) else now
        if ball_seen_stamp > self._seen_stamp:          # seen again since the last step
            self._seen_stamp = ball_seen_stamp
            self.phase, self.blind_distance, self.turned = 'track', 0.0, 0.0
            self._side, self._refused = 0.0, 0.0
        if not params.search_enabled:
            self._last = command
            return command
        lost_for = now - self._seen_stamp
        v, omega = command
        if self.phase in ('track', 'keep'):
            self.phase = 'track' if lost_for <= TRACK_GRACE else 'keep'
            if lost_for > params.keep_time or \
                    self.blind_distance + abs(v) * dt > params.max_blind_distance:
                self.phase = 'turn'
        if self.phase == 'turn' and self.turned >= params.max_turn:
            self.phase = 'wait'
        if self.phase == 'turn':
            if self._side == 0.0:
                # x_angle right of the centre: the ball left on the right -> clockwise.
                self._side = -1.0 if x_angle > 0.5 * self.frame_width else 1.0
            elif self._refused >= TURN_REFUSED:
                self._side, self._refused = -self._side, 0.0
            remaining = params.max_turn - self.turned
            speed = params.turn_speed if dt <= 0 else min(params.turn_speed, remaining / dt)
            out = (0.0, self._side * speed)
        elif self.phase == 'wait':
            out = (0.0, 0.0)
        else:
            out = (v, omega)
        self._last = out
        return out
