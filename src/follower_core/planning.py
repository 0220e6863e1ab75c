"""What the planner node does on each event, without ROS: the one planning loop.

The planner node and the closed-loop runner (follower_core.closed_loop) both drive a
:class:`PlanningLoop`, so the robot in the benchmark and the robot on the ROS graph take the
same decisions:

* readings go into :attr:`PlanningLoop.inputs` (follower_core.planner_inputs: REP 117, the
  Range's own limits, detections outside the frame dropped);
* :meth:`PlanningLoop.plan` every ``time_step`` (the paper's 0.5 s, Fig. 8): features ->
  network -> bounded lost-ball search (follower_core.search) -> safety layer
  (follower_core.safety); stale inputs or a failing network give a zero twist;
* :meth:`PlanningLoop.recheck` on every sonar reading, every close flag and every
  ``WATCHDOG_PERIOD``: a silent source or a sonar in the stop or slow-down zone lowers the
  command in force at once instead of at the next planning step.

Times are seconds of the caller's clock, passed in.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from follower_core.planner_config import GUARDED, LoopSettings
from follower_core.planner_inputs import PlannerInputs, StaleInputs
from follower_core.safety import SafetyLayer, sonar_view
from follower_core.search import BallSearch
from follower_core.sim.sonar import SonarConfig

Policy = Callable[[np.ndarray], tuple[float, float]]
STOP = (0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class Decision:
    """A command to publish and why it is what it is."""

    command: tuple[float, float]     # (v m/s, omega rad/s)
    stop_cause: str | None = None    # stale inputs, a model error ... (None: planning)
    limited: str = ''                # what the safety layer changed ('' nothing)
    phase: str = 'track'             # the lost-ball search phase
    features: np.ndarray | None = None
    wanted: tuple[float, float] = STOP   # what the policy asked for


class PlanningLoop:
    """Inputs, search and safety layer around a policy (module docstring)."""

    def __init__(self, policy: Policy, settings: LoopSettings = GUARDED,
                 reset: Callable[[], None] | None = None,
                 sonar: SonarConfig | None = None) -> None:
        self.policy = policy
        self._reset_policy = reset
        self.inputs = PlannerInputs(sensor_timeout=settings.sensor_timeout,
                                    initial_x_angle=settings.initial_x_angle,
                                    frame_width=settings.frame_width)
        self.search = BallSearch(settings.search, settings.frame_width)
        self.safety = SafetyLayer(settings.safety, sonar)
        self.settings = settings
        self.command = STOP               # the command in force
        self.stop_cause: str | None = None
        self._last_plan: float | None = None
        self._last_event: float | None = None

    def _advance(self, now: float) -> None:
        """Dead-reckon the echo memory over the command in force up to ``now``."""
        if self._last_event is not None and now > self._last_event:
            self.safety.memory.advance(self.command, now - self._last_event)
            self.search.advance(self.command, now - self._last_event)   # what was published
        if self._last_event is None or now > self._last_event:
            self._last_event = now
        self.safety.memory.forget(now, self.safety.params.memory_time)

    def on_range(self, side: str, range_m: float, stamp: float,
                 min_range: float | None = None, max_range: float | None = None) -> bool:
        """A sonar reading (PlannerInputs.update_range) also remembered for the side zones;
        False if it was dropped. Call :meth:`recheck` after it."""
        if not self.inputs.update_range(side, range_m, stamp, min_range, max_range):
            return False
        self._advance(stamp)
        if min_range is None or not range_m < min_range:
            self.safety.memory.add(side, float(range_m), stamp,
                                   self.safety.params.memory_range)
        return True

    def configure(self, settings: LoopSettings) -> None:
        """New parameter values, in force from the next event (state is kept)."""
        self.inputs.sensor_timeout = settings.sensor_timeout
        self.inputs.frame_width = settings.frame_width
        if not math.isfinite(self.inputs.ball_seen_stamp):
            self.inputs.x_angle = settings.initial_x_angle
        self.search.params = settings.search
        self.search.frame_width = settings.frame_width
        self.safety.params = settings.safety
        self.settings = settings

    def set_policy(self, policy: Policy, reset: Callable[[], None] | None = None) -> None:
        """Another model (a reloaded file): its first step starts from scratch."""
        self.policy, self._reset_policy = policy, reset

    def _stop(self, cause: str, features: np.ndarray | None = None) -> Decision:
        self.stop_cause = cause
        self.command = STOP
        self.safety.reset()
        self.search.halt()
        if self._reset_policy is not None:
            self._reset_policy()      # a recurrent planner starts afresh when inputs resume
        return Decision(STOP, stop_cause=cause, phase=self.search.phase, features=features)

    def plan(self, now: float) -> Decision:
        """One planning step of Fig. 8 at ``now``."""
        dt = self.settings.time_step if self._last_plan is None \
            else max(0.0, now - self._last_plan)
        self._last_plan = now
        self._advance(now)
        try:
            features = self.inputs.features(now)
        except StaleInputs as reason:
            return self._stop(f'stale inputs: {reason}')
        try:
            wanted = tuple(float(value) for value in self.policy(features))
        except (ValueError, FloatingPointError) as error:
            return self._stop(f'model error: {error}', features)
        if not all(math.isfinite(value) for value in wanted):
            return self._stop(f'model output is not finite (v={wanted[0]}, '
                              f'omega={wanted[1]})', features)
        command = self.search.step(wanted, self.inputs.ball_seen_stamp, self.inputs.x_angle,
                                   now, dt)
        command = self.safety.filter(command, sonar_view(self.inputs, now), dt)
        self.command = command
        self.stop_cause = None
        return Decision(command, limited=self.safety.reason, phase=self.search.phase,
                        features=features, wanted=wanted)

    def recheck(self, now: float) -> Decision | None:
        """Between planning steps: a lower command to publish at once, or None."""
        self._advance(now)
        stale = self.inputs.stale_sources(now)
        if stale:
            cause = (f'stale inputs: no recent data from {", ".join(stale)} '
                     f'(timeout {self.inputs.sensor_timeout} s)')
            if self.command == STOP and self.stop_cause is not None:
                return None               # already stopped
            return self._stop(cause)
        if self.stop_cause is not None or self.command == STOP:
            return None
        limited = self.safety.zone_limit(self.command, sonar_view(self.inputs, now))
        if limited == self.command:
            return None
        self.command = limited
        self.safety.last = limited
        return Decision(limited, limited=self.safety.reason, phase=self.search.phase)
