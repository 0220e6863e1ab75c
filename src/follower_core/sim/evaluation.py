"""What counts as success in the simulated world, and the summary of a run (ROS-free).

One criterion for everybody: the ``sim_world`` node's end-of-run summary, the closed-loop
runner's ``evaluate()``, the tests and the benchmarks all ask :func:`ball_reached`. The robot
has reached the ball when its centre (base_link) is within :data:`REACH_DISTANCE` of the ball
centre, horizontally; the detector's close flag (24 px radius) fires at about 0.45 m, so a
robot resting at the red circle (section 5.6) is inside it.
"""
from __future__ import annotations

import math
from typing import Any

REACH_DISTANCE = 0.6   # m, base_link to ball centre: "ball reached"
REST_SPEED = 0.03      # m/s, |true forward speed| below this counts as at rest
REST_TURN_RATE = 0.1   # rad/s, |true yaw rate| below this counts as at rest
END_AT_REST = 3.0      # s at rest at the stopped ball that end a follow run early (tests, benches)


def ball_reached(distance: float) -> bool:
    """True when a robot-ball distance (m) counts as reached; NaN/inf (no ball) never does."""
    return bool(math.isfinite(distance) and distance < REACH_DISTANCE)


class RunTracker:
    """Accumulates what the ground truth alone does not keep: path length, time in contact.

    Call :meth:`step` after every physics step with the step's ``dt``, the new true pose and
    whether the footprint touches something now.
    """

    def __init__(self, start_pose: tuple[float, float, float]) -> None:
        self.path_length = 0.0      # m, length of the true path
        self.collision_time = 0.0   # s spent touching an obstacle or wall
        self.rest_time = 0.0        # s the robot has been at rest without a break, up to now
        self.steps = 0
        self._last_xy = (float(start_pose[0]), float(start_pose[1]))
        self._last_theta = float(start_pose[2])

    def step(self, dt: float, pose: tuple[float, float, float], collision: bool) -> None:
        """Account for one physics step of ``dt`` s that ended at ``pose``."""
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        moved = math.hypot(x - self._last_xy[0], y - self._last_xy[1])
        self.path_length += moved
        resting = moved <= REST_SPEED * dt and abs(theta - self._last_theta) <= REST_TURN_RATE * dt
        self.rest_time = self.rest_time + dt if resting else 0.0
        self._last_xy, self._last_theta = (x, y), theta
        if collision:
            self.collision_time += dt
        self.steps += 1


def ended_at_rest(truth: Any, tracker: RunTracker, ball_end_time: float | None,
                  hold: float) -> bool:
    """True when a run can end early: the ball has stopped (its path is over), the robot has
    reached it and has been at rest for ``hold`` s. ``hold`` <= 0 never ends a run early."""
    if hold <= 0.0 or ball_end_time is None or truth.ball_xyz is None:
        return False
    return bool(truth.time >= ball_end_time and tracker.rest_time >= hold - 1e-9
                and ball_reached(float(truth.ball_distance)))


def run_summary(scenario_name: str, truth: Any, tracker: RunTracker,
                end: str = 'duration') -> dict[str, Any]:
    """The end-of-run summary (the sim_world log line and its summary_file JSON).

    ``truth`` is a :class:`follower_core.sim.GroundTruth`; a world without a ball reports a
    NaN final distance and ``ball_reached`` false. ``end`` says why the run ended: its
    ``duration``, or ``at_rest`` (:func:`ended_at_rest`).
    """
    distance = float(truth.ball_distance) if truth.ball_xyz is not None else math.nan
    return {
        'scenario': str(scenario_name),
        'duration': round(float(truth.time), 6),
        'collisions': int(truth.collision_count),
        'collision_time': round(tracker.collision_time, 6),
        'min_clearance': float(truth.min_clearance),
        'final_ball_distance': distance,          # m, base_link to ball centre
        'path_length': tracker.path_length,
        'ball_reached': ball_reached(distance),
        # s at which each obstacle appeared (scenario order; None: never)
        'obstacle_appearances': list(getattr(truth, 'obstacle_appearances', ())),
        'end': end,
    }


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as one log line: key=value, floats to 3 decimals."""
    return ', '.join(f'{key}={value:.3f}' if isinstance(value, float) else f'{key}={value}'
                     for key, value in summary.items())
