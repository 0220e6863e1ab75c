"""Is a scenario solvable? Clearances, a free corridor to the ball, the ball in view at start.

Used by the random generator (:mod:`follower_core.sim.scenario_generator`) to keep only layouts
a follower can succeed in, and by the tests.
"""
from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from follower_core.sim.geometry import point_in_rects, point_segment_distance, rect_corners
from follower_core.sim.scenario_model import Scenario


def ball_path_clearance(scenario: Scenario, samples_per_metre: int = 50) -> float:
    """Smallest distance (m) between the ball's path and any obstacle at its final place."""
    if scenario.ball is None or not scenario.obstacles:
        return math.inf
    points = np.array(scenario.ball.path.waypoints)
    if len(points) > 1:
        dense = [points[0]]
        for a, b in zip(points[:-1], points[1:]):
            count = max(2, int(math.dist(a, b) * samples_per_metre))
            dense.extend(a + (b - a) * s for s in np.linspace(0.0, 1.0, count)[1:])
        points = np.array(dense)
    best = math.inf
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        a, b = corners, np.roll(corners, -1, axis=0)
        d = point_segment_distance(points[:, None, :], a[None], b[None]).min()
        best = min(best, float(d))
    return best


def robot_start_clearance(scenario: Scenario) -> float:
    """Distance (m) from the robot's start position to the nearest obstacle (all appeared)."""
    x, y, _ = scenario.robot_start
    best = math.inf
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        d = point_segment_distance(np.array([x, y]), corners, np.roll(corners, -1, axis=0))
        best = min(best, float(d.min()))
    return best


def free_corridor(scenario: Scenario, robot_radius: float = 0.1, cell: float = 0.02) -> bool:
    """True if a disc of ``robot_radius`` can travel from the start to the ball's last
    waypoint between all (appeared) obstacles and the walls: connected free cells of a grid
    whose distance to the nearest occupied cell exceeds the radius (OpenCV distance transform)."""
    if scenario.ball is None:
        return True
    arena = scenario.arena
    shape = (int(math.ceil((arena.x_max - arena.x_min) / cell)),
             int(math.ceil((arena.y_max - arena.y_min) / cell)))
    # occupancy raster, indexed [i (x), j (y)]; OpenCV points are (col = j, row = i)
    occupied = np.zeros(shape, np.uint8)
    for obstacle in scenario.obstacles:
        corners = rect_corners(*obstacle.rect_at(1e9))
        ij = (corners - [arena.x_min, arena.y_min]) / cell - 0.5
        cv2.fillPoly(occupied, [np.round(ij[:, ::-1] * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
    if arena.walls:
        padded = np.ones((shape[0] + 2, shape[1] + 2), np.uint8)
        padded[1:-1, 1:-1] = occupied
    else:
        padded = np.pad(occupied, 1)
    distance = cv2.distanceTransform((padded == 0).astype(np.uint8), cv2.DIST_L2,
                                     cv2.DIST_MASK_PRECISE)[1:-1, 1:-1] * cell
    grid = distance > robot_radius

    def index(x: float, y: float) -> tuple[int, int]:
        return (int(np.clip((x - arena.x_min) // cell, 0, grid.shape[0] - 1)),
                int(np.clip((y - arena.y_min) // cell, 0, grid.shape[1] - 1)))

    start = index(*scenario.robot_start[:2])
    goal = index(*scenario.ball.path.waypoints[-1])
    if not grid[start] or not grid[goal]:
        return False
    _, labels = cv2.connectedComponents(grid.astype(np.uint8), connectivity=4)
    return bool(labels[start] == labels[goal])


def ball_in_view_at_start(scenario: Scenario, camera_x: float = 0.07,
                          samples: int = 60) -> bool:
    """True if no opaque obstacle present at t = 0 stands on the line of sight from the camera
    at the robot's start to the centre of the ball at its first waypoint (a half-hidden ball is
    still detected, so the line is not widened by the ball's radius).

    A follower that never saw the ball has nothing to follow: section 3.3 only keeps the last
    x_angle, and before the first detection that is the image centre.
    """
    if scenario.ball is None:
        return True
    x, y, theta = scenario.robot_start
    eye = np.array([x + camera_x * math.cos(theta), y + camera_x * math.sin(theta)])
    ball = np.array(scenario.ball.path.waypoints[0])
    rects = np.array([obstacle.rect_at(0.0) for obstacle in scenario.obstacles
                      if not obstacle.glass and obstacle.appear_at <= 0.0], dtype=np.float64)
    if rects.size == 0:
        return True
    for fraction in np.linspace(0.0, 1.0, samples):
        if np.any(point_in_rects(eye + fraction * (ball - eye), rects)):
            return False
    return True


def outside_world(scenario: Scenario) -> str | None:
    """What lies outside the world's x/y bounds ('field: reason', one line), or None.

    The robot's start and every ball waypoint must lie inside; an obstacle's rectangle must lie
    inside where it starts and at each of its waypoints, so it never stands in or beyond a wall
    (one moving at a constant ``velocity`` may leave the world later, like a person walking
    out of the room); a distractor's centre must lie inside.
    """
    arena = scenario.arena
    tolerance = 1e-9

    def outside(points: Any) -> bool:
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        return bool(np.any((xy[:, 0] < arena.x_min - tolerance)
                           | (xy[:, 0] > arena.x_max + tolerance)
                           | (xy[:, 1] < arena.y_min - tolerance)
                           | (xy[:, 1] > arena.y_max + tolerance)))

    bounds = (f'the world x {arena.x_min:g}..{arena.x_max:g} m, '
              f'y {arena.y_min:g}..{arena.y_max:g} m')
    x, y, _ = scenario.robot_start
    if outside((x, y)):
        return f'robot.start: ({x:g}, {y:g}) is outside {bounds}'
    if scenario.ball is not None:
        for i, point in enumerate(scenario.ball.path.waypoints):
            if outside(point):
                return (f'ball.path.waypoints[{i}]: ({point[0]:g}, {point[1]:g}) is '
                        f'outside {bounds}')
    for i, obstacle in enumerate(scenario.obstacles):
        for place in (obstacle.centre, *obstacle.waypoints):
            corners = rect_corners(place[0], place[1], obstacle.size[0], obstacle.size[1],
                                   obstacle.yaw)
            if outside(corners):
                return (f'obstacles[{i}]: the {obstacle.size[0]:g} x {obstacle.size[1]:g} m '
                        f'obstacle at ({place[0]:g}, {place[1]:g}) reaches outside {bounds}')
    for i, distractor in enumerate(scenario.distractors):
        if outside(distractor.position[:2]):
            return (f'distractors[{i}].position: ({distractor.position[0]:g}, '
                    f'{distractor.position[1]:g}) is outside {bounds}')
    return None
