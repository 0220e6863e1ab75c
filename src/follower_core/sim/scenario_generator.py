"""Random env-like scenarios that are always solvable (training data, robustness tests)."""
from __future__ import annotations

import dataclasses

import numpy as np

from follower_core.sim.geometry import convex_overlap, rect_corners
from follower_core.sim.scenario_checks import (ball_in_view_at_start, ball_path_clearance,
                                               free_corridor, outside_world,
                                               robot_start_clearance)
from follower_core.sim.scenario_model import (COLOURS, OBSTACLE_COLOURS, Arena, BallPath,
                                              BallSpec, Obstacle, Scenario)


def random_scenario(seed: int, n_obstacles: int = 3, ball_speed: float = 0.15,
                    length: float = 2.4, lateral_spread: float = 0.35, margin: float = 0.35,
                    glass_probability: float = 0.2, sudden_probability: float = 0.0,
                    max_tries: int = 500) -> Scenario:
    """A random env-like scenario that is always solvable.

    The ball starts 0.8-1.0 m ahead of the robot, in view (no opaque obstacle on the line of
    sight, :func:`ball_in_view_at_start`), and wanders forward to about ``length`` m;
    ``n_obstacles`` rectangles stand near the straight line, each at least ``margin`` m from the
    ball's path and 0.3 m from the robot's start, and a 0.1 m-radius robot can get from the start
    to the ball's end (grid search). Difficulty: more obstacles, faster ball, wider spread,
    glass or sudden obstacles. Raises ValueError if no layout is found in ``max_tries``.

    A sudden obstacle (``sudden_probability``) is something put down or stepping in while the
    robot drives: it never overlaps another obstacle, and it has ``appear_rule='stoppable'``,
    so the world shows it at its time only if the robot could still stop short of it
    (:func:`follower_core.sim.scenario_model.stopping_distance` of the robot's speed then),
    and otherwise as soon as it could: it never drops onto the robot.
    """
    if n_obstacles < 0 or not 0.01 <= ball_speed <= 1.0 or length < 1.2:
        raise ValueError('random_scenario needs n_obstacles >= 0, ball_speed in [0.01, 1] m/s '
                         f'and length >= 1.2 m; got {n_obstacles}, {ball_speed}, {length}')
    rng = np.random.default_rng(seed)
    start_x = float(rng.uniform(0.8, 1.0))
    count = int(rng.integers(3, 6))
    xs = np.linspace(start_x, length, count)
    ys = np.concatenate([[0.0], rng.uniform(-lateral_spread, lateral_spread, count - 1)])
    waypoints = tuple((float(x), float(y)) for x, y in zip(xs, ys))
    pauses = tuple([float(rng.uniform(1.0, 2.0))] + [float(p) for p in
                   rng.choice([0.0, 0.0, 1.0], count - 1)])
    ball = BallSpec(path=BallPath(waypoints=waypoints, speeds=(ball_speed,) * (count - 1),
                                  pauses=pauses, height=0.2, start_delay=0.0))
    arena = Arena(x_min=-0.5, x_max=length + 0.8, y_min=-1.2, y_max=1.2)
    base = Scenario(name=f'random_{seed}', duration=0.0, seed=int(seed), arena=arena, ball=ball)
    duration = ball.path.end_time + 8.0
    obstacles: list[Obstacle] = []
    tries = 0
    while len(obstacles) < n_obstacles:
        tries += 1
        if tries > max_tries:
            raise ValueError(f'random_scenario(seed={seed}): could not place {n_obstacles} '
                             f'obstacles with margin {margin} m in {max_tries} tries')
        glass = bool(rng.uniform() < glass_probability)
        sudden = bool(rng.uniform() < sudden_probability)
        candidate = Obstacle(
            centre=(float(rng.uniform(0.35, length)), float(rng.normal(0.0, 0.3))),
            size=(float(rng.uniform(0.06, 0.2)), float(rng.uniform(0.1, 0.35))),
            yaw=float(rng.uniform(-0.6, 0.6)),
            material='glass' if glass else 'opaque',
            colour=COLOURS['glass'] if glass else
            COLOURS[OBSTACLE_COLOURS[int(rng.integers(len(OBSTACLE_COLOURS)))]],
            appear_at=float(rng.uniform(2.0, 8.0)) if sudden else 0.0,
            appear_rule='stoppable' if sudden else 'time',
            name=f'obstacle{len(obstacles)}')
        trial = dataclasses.replace(base, obstacles=tuple(obstacles) + (candidate,))
        # nothing overlaps a sudden obstacle (a box cannot appear inside another)
        blocking = [o for o in obstacles if sudden or o.appear_at > 0]
        if ball_path_clearance(trial) < margin or robot_start_clearance(trial) < 0.3 or \
                outside_world(trial) is not None or not ball_in_view_at_start(trial) or \
                not free_corridor(trial) or _overlaps(candidate, blocking):
            continue
        obstacles.append(candidate)
    return dataclasses.replace(base, obstacles=tuple(obstacles), duration=float(duration),
                               description=f'random scenario (seed {seed}, {n_obstacles} '
                                           f'obstacles, ball {ball_speed} m/s)')


def _overlaps(candidate: Obstacle, others: list[Obstacle]) -> bool:
    """True if the candidate's rectangle overlaps one of ``others`` (at their final places)."""
    if not others:
        return False
    corners = np.array([rect_corners(*o.rect_at(1e9)) for o in others])
    return bool(np.any(convex_overlap(rect_corners(*candidate.rect_at(1e9)), corners)))
