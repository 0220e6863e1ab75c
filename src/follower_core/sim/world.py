"""The simulated world the follower runs in: robot, sonars, camera, ball, obstacles, truth.

Deterministic: one numpy Generator, seeded from the seed, is used in a fixed order (camera
noise bank at construction; then per call: wheel slip per physics sub-step when enabled,
encoder jitter per step when enabled, one normal + one uniform per sonar reading, two integers
per camera frame). Time only advances through :meth:`World.step`; no clock is ever read.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.robot import RobotParams
from follower_core.sim import sonar as sonar_model
from follower_core.sim.camera import BallProjection, Box, Camera, Sphere
from follower_core.sim.geometry import (ConvexSet, convex_distance, convex_overlap,
                                        rect_corners, segment_rect_entry)
from follower_core.sim.robot_model import DiffDriveModel, arc_pose
from follower_core.sim.scenario import Scenario, load_scenario
from follower_core.sim.scenario_model import stopping_distance

WALL_THICKNESS = 0.1          # m
CONTACT_TOLERANCE = 1e-3      # m: closer than this counts as touching
_BISECTION_STEPS = 14
_TRAIL_SPACING = 0.005        # m between stored trail points
_TRAIL_LIMIT = 50000


@dataclasses.dataclass(frozen=True)
class GroundTruth:
    """What really happened, for tests and evaluation (world frame, SI units)."""

    time: float                                  # s
    robot_pose: tuple[float, float, float]       # x, y (m), theta (rad)
    robot_twist: tuple[float, float]             # v (m/s), omega (rad/s), no-slip wheel twist
    wheel_speeds: tuple[float, float]            # left, right (rad/s)
    ball_xyz: tuple[float, float, float] | None  # ball centre (m), None without a ball
    ball_visible: bool                           # in the camera's view and not occluded
    ball_in_view: bool                           # in the view, ignoring occlusion
    ball_pixel: tuple[float, float, float] | None  # pinhole (x_px, y_px, r_px) if in view
    ball_distance: float                         # m, base_link to ball centre, horizontal
    collision: bool                              # footprint touches an obstacle or wall now
    collision_count: int                         # number of contacts begun so far
    clearance: float                             # m, footprint to nearest obstacle/wall now
    min_clearance: float                         # m, smallest clearance so far
    # s at which each obstacle of the scenario appeared (in scenario order), None = not yet
    obstacle_appearances: tuple[float | None, ...] = ()


class World:
    """A scenario brought to life; see docs/ARCHITECTURE.md for the API contract."""

    def __init__(self, scenario: Scenario | str, robot: RobotParams | None = None,
                 seed: int | None = None) -> None:
        if isinstance(scenario, str):
            scenario = load_scenario(scenario)
        self.scenario = scenario
        self.robot = robot if robot is not None else RobotParams()
        self.seed = int(scenario.seed if seed is None else seed)
        self.rng = np.random.default_rng(self.seed)
        self.model = DiffDriveModel(self.robot, scenario.robot_model)
        self.camera = Camera(scenario.camera, scenario.lighting, self.rng)
        self.time = 0.0
        self._pose = tuple(float(v) for v in scenario.robot_start)
        self._wall_rects = self._make_walls()
        self._wall_corners = np.array([rect_corners(*r) for r in self._wall_rects]).reshape(-1,
                                                                                            4, 2)
        self._wall_boxes = [Box(c, scenario.arena.wall_height, scenario.arena.wall_colour)
                            for c in self._wall_corners]
        self._static = not any(o.moving for o in scenario.obstacles)
        # The obstacles as they are in this run: an obstacle with appear_rule 'stoppable' waits
        # (appear_at = inf) until the robot could stop short of it (:meth:`_release`).
        self._pending = {i: o for i, o in enumerate(scenario.obstacles)
                         if o.appear_rule == 'stoppable' and o.appear_at > 0.0}
        self.obstacles = tuple(dataclasses.replace(o, appear_at=math.inf)
                               if i in self._pending else o
                               for i, o in enumerate(scenario.obstacles))
        self._cache_key: tuple | None = None
        self._cache: np.ndarray | None = None
        self._checked_corners: np.ndarray | None = None
        self._overlapping = False
        self._clearance_of: ConvexSet | None = None      # the solids self._clearance is to
        self._solid_sets: tuple[np.ndarray, ConvexSet] | None = None
        self._solid_source: np.ndarray | None = None
        self._solid: np.ndarray | None = None
        self.collision_count = 0
        self._in_contact = False
        self.last_sonar_ranges: tuple[float, float] | None = None
        self.trail: list[tuple[float, float]] = [self._pose[:2]]
        corners = self._solid_corners(0.0)
        footprint = self.model.footprint(*self._pose)
        if np.any(convex_overlap(footprint, corners)):
            raise ValueError(f'scenario {scenario.name!r}: the robot start pose '
                             f'{self._pose} overlaps an obstacle or wall')
        self._clearance = self._footprint_clearance(footprint, corners)
        self.min_clearance = self._clearance
        self._in_contact = self._clearance < CONTACT_TOLERANCE

    # ----------------------------------------------------------------------------- state
    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """True pose (x, y, theta) in the world frame (REP 103); theta is not wrapped."""
        return self._pose

    @property
    def finished(self) -> bool:
        """True once the scenario's duration has elapsed."""
        return self.time >= self.scenario.duration - 1e-9

    @property
    def collision(self) -> bool:
        """True while the footprint touches an obstacle or a wall."""
        return self._in_contact

    def set_wheel_command(self, left_rad_s: float, right_rad_s: float) -> None:
        """Motor set-points in rad/s (eq. 14 output); clipped to max_wheel_speed.

        Raises ValueError on NaN or infinite input (the caller must stop the robot instead).
        """
        self.model.set_command(float(left_rad_s), float(right_rad_s))

    def encoder_ticks(self) -> tuple[int, int]:
        """Raw (left, right) encoder counters, wrapping at 2**encoder_counter_bits."""
        return self.model.encoder_ticks()

    # ----------------------------------------------------------------------------- physics
    def step(self, dt: float) -> None:
        """Advance the world by ``dt`` seconds, in sub-steps of at most max_substep."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f'World.step: dt must be a finite number >= 0 s, got {dt!r}')
        if dt == 0.0:
            return
        count = max(1, math.ceil(dt / self.scenario.robot_model.max_substep - 1e-9))
        h = dt / count
        config = self.scenario.robot_model
        radius, separation = self.model.true_wheel_radius, self.model.true_wheel_separation
        for _ in range(count):
            rotation = self.model.advance_wheels(h)
            traction = np.ones(2)
            if config.slip_std > 0.0:
                traction = 1.0 - np.minimum(np.abs(self.rng.normal(0.0, config.slip_std, 2)),
                                            1.0)
            ground = rotation * radius * traction
            t_next = self.time + h
            if self._pending:
                self._release(t_next)
            corners = self._solid_corners(t_next)
            if not np.any(ground) and corners is self._checked_corners:
                self.model.add_rotation(rotation)    # standing still in an unchanged world
                self.time = t_next
                continue
            solids = self._solid_set(corners)
            if corners is not self._checked_corners:   # the world changed under the robot
                self._overlapping = bool(np.any(solids.overlap(self.model.footprint(
                    *self._pose))))
            self._checked_corners = corners
            new_pose = arc_pose(*self._pose, ground[0], ground[1], separation)
            # No point of the footprint moves further than the sweep: with more clearance than
            # that (measured against these same solids) the new pose cannot overlap anything.
            sweep = math.hypot(new_pose[0] - self._pose[0], new_pose[1] - self._pose[1]) + \
                abs(new_pose[2] - self._pose[2]) * self.model.footprint_reach
            disjoint = not self._overlapping and solids is self._clearance_of and \
                self._clearance > 2.0 * sweep + 1e-6
            distances, overlaps = solids.distance(self.model.footprint(*new_pose),
                                                  disjoint=disjoint)
            contact = False
            if np.any(overlaps) and not self._overlapping:
                low, high = 0.0, 1.0
                tiny = 0.5 ** _BISECTION_STEPS
                first = arc_pose(*self._pose, tiny * ground[0], tiny * ground[1], separation)
                pushing = bool(np.any(solids.overlap(self.model.footprint(*first))))
                for _ in range(0 if pushing else _BISECTION_STEPS):   # already at contact
                    mid = 0.5 * (low + high)
                    trial = arc_pose(*self._pose, mid * ground[0], mid * ground[1], separation)
                    if np.any(solids.overlap(self.model.footprint(*trial))):
                        high = mid
                    else:
                        low = mid
                new_pose = arc_pose(*self._pose, low * ground[0], low * ground[1], separation)
                rotation = rotation * low
                self.model.stall()
                contact = True
                distances, overlaps = solids.distance(self.model.footprint(*new_pose))
            self.model.add_rotation(rotation)
            self._pose = new_pose
            self.time = t_next
            self._overlapping = bool(np.any(overlaps))
            self._clearance = float(distances.min()) if len(distances) else math.inf
            self._clearance_of = solids
            self.min_clearance = min(self.min_clearance, self._clearance)
            contact = contact or self._clearance < CONTACT_TOLERANCE
            if contact and not self._in_contact:
                self.collision_count += 1
            self._in_contact = contact
        if config.encoder_noise_std > 0.0:
            self.model.set_encoder_jitter(self.rng.normal(0.0, config.encoder_noise_std, 2))
        last = self.trail[-1]
        if math.hypot(self._pose[0] - last[0], self._pose[1] - last[1]) >= _TRAIL_SPACING:
            self.trail.append(self._pose[:2])
            if len(self.trail) > _TRAIL_LIMIT:
                del self.trail[1:len(self.trail) // 2:2]

    def _release(self, t: float) -> None:
        """Let every waiting 'stoppable' obstacle whose time has come appear at ``t`` if the
        robot's footprint is at least stopping_distance(v) from it."""
        footprint = self.model.footprint(*self._pose)
        speed = self.model.body_twist()[0]
        released = False
        for index, original in list(self._pending.items()):
            if t < original.appear_at - 1e-12:
                continue
            corners = rect_corners(*original.rect_at(original.appear_at))[None]
            if float(convex_distance(footprint, corners).min()) < stopping_distance(speed):
                continue
            del self._pending[index]
            obstacles = list(self.obstacles)
            obstacles[index] = dataclasses.replace(original, appear_at=t)
            self.obstacles = tuple(obstacles)
            released = True
        if released:
            self._cache_key = None

    @property
    def obstacle_appearances(self) -> tuple[float | None, ...]:
        """Time (s) each obstacle appeared, in scenario order; None if it has not yet."""
        return tuple(None if not o.active(self.time) else o.appear_at for o in self.obstacles)

    # ----------------------------------------------------------------------------- sensors
    def sonar_poses(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """World poses (x, y, yaw) of the left and right sonar."""
        cfg = self.scenario.sonar
        return (sonar_model.sonar_pose(self._pose, cfg.left_mount),
                sonar_model.sonar_pose(self._pose, cfg.right_mount))

    def true_sonar_ranges(self) -> tuple[float, float]:
        """Noise-free distances (m) to the nearest echoing surface in each cone (inf if none)."""
        corners = self._solid_corners(self.time)
        seg_a = corners.reshape(-1, 2)
        seg_b = np.roll(corners, -1, axis=1).reshape(-1, 2)
        cfg = self.scenario.sonar
        left, right = self.sonar_poses()
        if cfg.filters_echoes:
            heights = np.repeat([o.height for o, _ in self.active_obstacles()]
                                + [self.scenario.arena.wall_height] * len(self._wall_rects), 4)
            return (sonar_model.filtered_range(left, seg_a, seg_b, heights, cfg),
                    sonar_model.filtered_range(right, seg_a, seg_b, heights, cfg))
        fov = cfg.field_of_view
        return (sonar_model.true_range(left, seg_a, seg_b, fov),
                sonar_model.true_range(right, seg_a, seg_b, fov))

    def sonar_ranges(self) -> tuple[float, float]:
        """One reading of both sonars (m), REP 117: +inf no echo, -inf too close, NaN missed."""
        cfg = self.scenario.sonar
        left, right = self.true_sonar_ranges()
        if cfg.crosstalk_probability > 0.0:
            heard = self.rng.uniform(size=2) < cfg.crosstalk_probability
            nearer = min(left, right)
            left, right = (nearer if heard[0] else left), (nearer if heard[1] else right)
        readings = (sonar_model.measure(left, cfg, self.rng),
                    sonar_model.measure(right, cfg, self.rng))
        self.last_sonar_ranges = readings
        return readings

    def camera_pose(self) -> tuple[float, float, float, float]:
        """Camera position (x, y, z) and yaw in the world frame."""
        cfg = self.scenario.camera
        x, y, theta = self._pose
        c, s = math.cos(theta), math.sin(theta)
        return (x + c * cfg.mount_x - s * cfg.mount_y, y + s * cfg.mount_x + c * cfg.mount_y,
                cfg.mount_z, theta)

    def ball_position(self, t: float | None = None) -> tuple[float, float, float] | None:
        """Ball centre (x, y, z) at time t (default now), None in a scenario without a ball."""
        if self.scenario.ball is None:
            return None
        return self.scenario.ball.path.position(self.time if t is None else t)

    def project_ball(self) -> BallProjection | None:
        """Pinhole projection (x_px, y_px, r_px, visible) of the ball; None without a ball."""
        ball = self.scenario.ball
        if ball is None:
            return None
        pose = self.camera_pose()
        centre = ball.path.position(self.time)
        projection = self.camera.project_sphere(centre, ball.radius, pose)
        if not projection.in_view:
            return projection
        occluders, _ = self._line_of_sight(pose, centre)
        return dataclasses.replace(projection, visible=not occluders)

    def render_camera(self) -> np.ndarray:
        """A 240x320x3 uint8 BGR frame from the robot's camera."""
        pose = self.camera_pose()
        boxes = self._boxes(self.time)
        spheres, behind = [], []
        ball = self.scenario.ball
        if ball is not None:
            centre = ball.path.position(self.time)
            spheres.append(Sphere(centre, ball.radius, ball.colour))
            behind.append(self._boxes_in_front(pose, centre, ball.radius, boxes))
        for distractor in self.scenario.distractors:
            if distractor.kind == 'ball':
                spheres.append(Sphere(distractor.position, distractor.radius, distractor.colour))
                behind.append(self._boxes_in_front(pose, distractor.position,
                                                   distractor.radius, boxes))
        return self.camera.render(pose, self._wall_boxes, boxes, spheres, self.rng, behind)

    def ground_truth(self) -> GroundTruth:
        """The true state now (does not draw random numbers)."""
        v, omega = self.model.body_twist()
        ball_xyz = self.ball_position()
        projection = self.project_ball()
        distance = math.inf
        if ball_xyz is not None:
            distance = math.hypot(ball_xyz[0] - self._pose[0], ball_xyz[1] - self._pose[1])
        pixel = None
        if projection is not None and projection.in_view:
            pixel = (projection.x_px, projection.y_px, projection.r_px)
        return GroundTruth(
            time=self.time, robot_pose=self._pose, robot_twist=(v, omega),
            wheel_speeds=tuple(float(w) for w in self.model.wheel_speed),
            ball_xyz=ball_xyz, ball_visible=bool(projection is not None and projection.visible),
            ball_in_view=bool(projection is not None and projection.in_view),
            ball_pixel=pixel, ball_distance=distance, collision=self._in_contact,
            collision_count=self.collision_count, clearance=self._clearance,
            min_clearance=self.min_clearance, obstacle_appearances=self.obstacle_appearances)

    def render_topdown(self, size_px: int = 600) -> np.ndarray:
        """A BGR top-down picture: obstacles, robot, sonar cones, camera FOV, ball, trails."""
        from follower_core.sim.topdown import render_topdown
        return render_topdown(self, size_px)

    # ----------------------------------------------------------------------------- internals
    def active_obstacles(self, t: float | None = None) -> list[tuple[object, tuple]]:
        """(obstacle, rect) for every obstacle that exists at time t (default now)."""
        t = self.time if t is None else t
        return [(o, o.rect_at(t)) for o in self.obstacles if o.active(t)]

    def _make_walls(self) -> list[tuple[float, float, float, float, float]]:
        arena = self.scenario.arena
        if not arena.walls:
            return []
        th = WALL_THICKNESS
        cx, cy = 0.5 * (arena.x_min + arena.x_max), 0.5 * (arena.y_min + arena.y_max)
        lx, ly = arena.x_max - arena.x_min + 2 * th, arena.y_max - arena.y_min + 2 * th
        return [(arena.x_max + th / 2, cy, th, ly, 0.0), (cx, arena.y_max + th / 2, lx, th, 0.0),
                (arena.x_min - th / 2, cy, th, ly, 0.0), (cx, arena.y_min - th / 2, lx, th, 0.0)]

    def _obstacle_corners(self, t: float) -> np.ndarray:
        appeared = tuple(o.active(t) for o in self.obstacles)
        key = appeared if self._static else (t,)
        if key != self._cache_key:
            rects = [o.rect_at(t) for o, a in zip(self.obstacles, appeared) if a]
            self._cache = np.array([rect_corners(*r) for r in rects]).reshape(-1, 4, 2)
            self._cache_key = key
        return self._cache

    def _solid_corners(self, t: float) -> np.ndarray:
        """Corners (n, 4, 2) of every obstacle present at t and of the walls; the same array
        object as long as nothing moved or appeared."""
        obstacles = self._obstacle_corners(t)
        if self._solid_source is not obstacles:
            self._solid_source = obstacles
            self._solid = np.concatenate([obstacles, self._wall_corners], axis=0)
        return self._solid

    def _solid_set(self, corners: np.ndarray) -> ConvexSet:
        """:class:`ConvexSet` of ``corners``, built once per change of the solid world."""
        if self._solid_sets is None or self._solid_sets[0] is not corners:
            self._solid_sets = (corners, ConvexSet(corners))
        return self._solid_sets[1]

    @staticmethod
    def _footprint_clearance(footprint: np.ndarray, corners: np.ndarray) -> float:
        if corners.shape[0] == 0:
            return math.inf
        return float(convex_distance(footprint, corners).min())

    def _boxes(self, t: float) -> list[Box]:
        boxes = [Box(rect_corners(*rect), o.height, o.colour, o.glass)
                 for o, rect in self.active_obstacles(t)]
        for d in self.scenario.distractors:
            if d.kind == 'box':
                corners = rect_corners(d.position[0], d.position[1], d.size[0], d.size[1], d.yaw)
                boxes.append(Box(corners, d.position[2] + d.size[2], d.colour, False,
                                 d.position[2]))
        return boxes

    def _line_of_sight(self, pose: tuple, centre: tuple,
                       boxes: list[Box] | None = None) -> tuple[bool, list[int]]:
        """(hidden by an opaque box, indices of all boxes crossing the camera->centre line)."""
        boxes = self._boxes(self.time) if boxes is None else boxes
        if not boxes:
            return False, []
        rects = np.array([_box_rect(b) for b in boxes])
        entry = segment_rect_entry(np.array(pose[:2]), np.array(centre[:2]), rects)
        hidden, crossing = False, []
        for index, (t, box) in enumerate(zip(entry, boxes)):
            if not t < 1.0:
                continue
            exit_t = min(1.0, t + 1e-9)
            z_entry = pose[2] + t * (centre[2] - pose[2])
            z_exit = pose[2] + exit_t * (centre[2] - pose[2])
            if min(z_entry, z_exit) <= box.top and max(z_entry, z_exit) >= box.base:
                crossing.append(index)
                hidden = hidden or not box.glass
        return hidden, crossing

    def _boxes_in_front(self, pose: tuple, centre: tuple, radius: float,
                        boxes: list[Box]) -> list[int]:
        """Indices of the boxes in front of any part of a sphere's outline as the camera sees
        it: the boxes crossing the line of sight to its centre or to one of eight points of
        its silhouette (the rim, across and along the line of sight's vertical plane). The
        camera paints the sphere after every other box: a box behind the ball whose nearest
        corner is nearer to the camera than the ball's centre (the legs of the person
        carrying it, seen at an angle) must not be painted over the ball."""
        if not boxes:
            return []
        dx, dy = centre[0] - pose[0], centre[1] - pose[1]
        norm = math.hypot(dx, dy)
        if norm < 1e-9:
            return self._line_of_sight(pose, centre, boxes)[1]
        across = (-dy / norm, dx / norm)
        front: set[int] = set()
        for angle in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False):
            side, up = radius * math.cos(angle), radius * math.sin(angle)
            point = (centre[0] + side * across[0], centre[1] + side * across[1],
                     centre[2] + up)
            front.update(self._line_of_sight(pose, point, boxes)[1])
        front.update(self._line_of_sight(pose, centre, boxes)[1])
        return sorted(front)


def _box_rect(box: Box) -> tuple[float, float, float, float, float]:
    """Recover (cx, cy, length, width, yaw) from a box's CCW corners."""
    c = box.corners
    centre = c.mean(axis=0)
    edge_x, edge_y = c[1] - c[0], c[2] - c[1]
    return (float(centre[0]), float(centre[1]), float(np.hypot(*edge_y)),
            float(np.hypot(*edge_x)), float(math.atan2(edge_y[1], edge_y[0])))
