"""Top-down picture of the simulated world, for users, videos and the bench figures.

Drawn with OpenCV on a white floor: a 0.5 m grid, walls, obstacles (glass translucent, sudden
ones only once they exist), the ball's planned path and its position, the robot's trail,
footprint and heading, the camera's field of view and both sonar cones with their last reading.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from follower_core.sim.geometry import rect_corners

if TYPE_CHECKING:
    from follower_core.sim.world import World

_FLOOR = (250, 250, 250)
_GRID = (225, 225, 225)
_WALL = (90, 90, 90)
_TRAIL = (200, 80, 0)
_BALL_PATH = (0, 170, 220)
_ROBOT = (60, 60, 60)
_SONAR = (0, 140, 0)
_SONAR_HIT = (0, 0, 220)
_CAMERA = (200, 120, 200)


def render_topdown(world: 'World', size_px: int = 600) -> np.ndarray:
    """Render ``world`` as a BGR image whose longer side is ``size_px`` pixels."""
    if not 64 <= int(size_px) <= 8192:
        raise ValueError(f'render_topdown: size_px must be 64..8192, got {size_px!r}')
    arena = world.scenario.arena
    margin = 0.15
    x0, x1 = arena.x_min - margin, arena.x_max + margin
    y0, y1 = arena.y_min - margin, arena.y_max + margin
    scale = size_px / max(x1 - x0, y1 - y0)                     # px per m
    width, height = int(round((x1 - x0) * scale)), int(round((y1 - y0) * scale))
    # image u grows with world x, v grows with -y (y left is up in the picture)
    image = np.full((height, width, 3), _FLOOR, np.uint8)

    def px(points: np.ndarray) -> np.ndarray:
        points = np.atleast_2d(points)
        return np.stack([(points[:, 0] - x0) * scale, (y1 - points[:, 1]) * scale],
                        axis=1) * 16.0

    def ipx(points: np.ndarray) -> np.ndarray:
        return np.round(px(points)).astype(np.int32)

    shift = 4
    for gx in np.arange(math.ceil(x0 / 0.5) * 0.5, x1, 0.5):
        cv2.line(image, *[tuple(p) for p in ipx(np.array([[gx, y0], [gx, y1]]))], _GRID, 1,
                 cv2.LINE_AA, shift)
    for gy in np.arange(math.ceil(y0 / 0.5) * 0.5, y1, 0.5):
        cv2.line(image, *[tuple(p) for p in ipx(np.array([[x0, gy], [x1, gy]]))], _GRID, 1,
                 cv2.LINE_AA, shift)
    origin = ipx(np.zeros(2))[0]
    cv2.circle(image, tuple(origin), 3 * 16, (160, 160, 160), 1, cv2.LINE_AA, shift)
    for rect in world._wall_rects:
        cv2.fillPoly(image, [ipx(rect_corners(*rect))], _WALL, cv2.LINE_AA, shift)

    overlay = image.copy()
    glass_drawn = False
    for obstacle, rect in world.active_obstacles():
        corners = ipx(rect_corners(*rect))
        if obstacle.glass:
            cv2.fillPoly(overlay, [corners], (230, 190, 120), cv2.LINE_AA, shift)
            glass_drawn = True
        else:
            cv2.fillPoly(image, [corners], obstacle.colour, cv2.LINE_AA, shift)
            cv2.polylines(image, [corners], True, (40, 40, 40), 1, cv2.LINE_AA, shift)
    if glass_drawn:
        cv2.addWeighted(overlay, 0.45, image, 0.55, 0.0, dst=image)
        for obstacle, rect in world.active_obstacles():
            if obstacle.glass:
                cv2.polylines(image, [ipx(rect_corners(*rect))], True, (200, 130, 40), 1,
                              cv2.LINE_AA, shift)

    for d in world.scenario.distractors:
        colour = tuple(int(c) for c in d.colour)
        if d.kind == 'ball':
            cv2.circle(image, tuple(ipx(np.array(d.position[:2]))[0]),
                       int(max(3.0, d.radius * scale) * 16), colour, -1, cv2.LINE_AA, shift)
        else:
            corners = rect_corners(d.position[0], d.position[1], d.size[0], d.size[1], d.yaw)
            cv2.polylines(image, [ipx(corners)], True, colour, 2, cv2.LINE_AA, shift)

    ball = world.scenario.ball
    if ball is not None:
        path = ipx(np.array(ball.path.waypoints))
        cv2.polylines(image, [path], False, _BALL_PATH, 1, cv2.LINE_AA, shift)

    if len(world.trail) > 1:
        cv2.polylines(image, [ipx(np.array(world.trail))], False, _TRAIL, 2, cv2.LINE_AA, shift)

    # camera field of view
    cx, cy, _, yaw = world.camera_pose()
    half = 0.5 * world.scenario.camera.horizontal_fov
    for side in (-1.0, 1.0):
        end = np.array([cx + 0.8 * math.cos(yaw + side * half),
                        cy + 0.8 * math.sin(yaw + side * half)])
        cv2.line(image, tuple(ipx(np.array([cx, cy]))[0]), tuple(ipx(end)[0]), _CAMERA, 1,
                 cv2.LINE_AA, shift)

    # sonar cones with the last reading
    sonar_cfg = world.scenario.sonar
    readings = world.last_sonar_ranges or (None, None)
    for pose, reading in zip(world.sonar_poses(), readings):
        sx, sy, syaw = pose
        finite = reading is not None and math.isfinite(reading) and reading > 0
        reach = reading if finite else min(sonar_cfg.max_range, 1.0)
        angles = np.linspace(syaw - sonar_cfg.field_of_view / 2,
                             syaw + sonar_cfg.field_of_view / 2, 9)
        arc = np.stack([sx + reach * np.cos(angles), sy + reach * np.sin(angles)], axis=1)
        cone = np.vstack([[sx, sy], arc])
        overlay = image.copy()
        cv2.fillPoly(overlay, [ipx(cone)], _SONAR_HIT if finite else _SONAR, cv2.LINE_AA,
                     shift)
        cv2.addWeighted(overlay, 0.25, image, 0.75, 0.0, dst=image)
        cv2.polylines(image, [ipx(arc)], False, _SONAR_HIT if finite else _SONAR, 1,
                      cv2.LINE_AA, shift)
        if reading is not None:
            label = f'{reading:.2f}' if math.isfinite(reading) else str(reading)
            tip = ipx(np.array([sx + (reach + 0.08) * math.cos(syaw),
                                sy + (reach + 0.08) * math.sin(syaw)]))[0] // 16
            cv2.putText(image, label, (int(tip[0]) - 14, int(tip[1]) + 4),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1, cv2.LINE_AA)

    # robot footprint and heading
    x, y, theta = world.robot_pose
    footprint = ipx(world.model.footprint(x, y, theta))
    colour = (0, 0, 255) if world.collision else _ROBOT
    cv2.fillPoly(image, [footprint], (200, 200, 200), cv2.LINE_AA, shift)
    cv2.polylines(image, [footprint], True, colour, 2, cv2.LINE_AA, shift)
    nose = np.array([x + 0.12 * math.cos(theta), y + 0.12 * math.sin(theta)])
    cv2.arrowedLine(image, tuple(ipx(np.array([x, y]))[0]), tuple(ipx(nose)[0]), colour, 2,
                    cv2.LINE_AA, shift, 0.3)

    if ball is not None:
        bx, by, _ = world.ball_position()
        visible = world.project_ball().visible
        centre = tuple(ipx(np.array([bx, by]))[0])
        radius = int(max(4.0, ball.radius * scale) * 16)
        cv2.circle(image, centre, radius, tuple(int(c) for c in ball.colour), -1, cv2.LINE_AA,
                   shift)
        cv2.circle(image, centre, radius, (0, 0, 0) if visible else (0, 0, 255), 1,
                   cv2.LINE_AA, shift)

    text = f'{world.scenario.name}  t={world.time:5.2f} s  collisions={world.collision_count}'
    cv2.rectangle(image, (4, 4), (12 + 7 * len(text), 24), (255, 255, 255), -1)
    cv2.putText(image, text, (8, 19), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 0, 200) if world.collision_count else (0, 0, 0), 1, cv2.LINE_AA)
    return image
