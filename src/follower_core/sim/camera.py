"""Pinhole camera of the simulated robot: 320x240 BGR frames like the paper's (section 5.3).

The renderer is a painter's algorithm: a precomputed floor/background, then walls, then boxes
and balls from far to near, drawn as filled polygons and shaded discs with OpenCV. Glass is
blended faintly and does not hide what is behind it. Lighting (brightness, colour cast, a shadow
band) and sensor noise are applied last. The camera frame is x forward, y left, z up
(``camera_link`` in REP 103 terms); the image has u to the right and v down.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import cv2
import numpy as np

FLOOR_NEAR_BGR = (150, 152, 155)
FLOOR_FAR_BGR = (105, 108, 112)
BACKGROUND_BGR = (205, 200, 196)


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    """Intrinsics, mounting (base_link, m) and noise of the robot's camera."""

    width: int = 320
    height: int = 240
    horizontal_fov: float = math.radians(62.0)  # rad -> f = 160 / tan(31 deg) = 266 px
    mount_x: float = 0.07                       # m, at the robot's front
    mount_y: float = 0.0
    mount_z: float = 0.10                       # m above the floor
    tilt: float = 0.10                          # rad, optical axis above horizontal
    noise_std: float = 3.0                      # grey levels, Gaussian sensor noise
    near: float = 0.03                          # m, near clipping distance

    def __post_init__(self) -> None:
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError(f'camera size {self.width}x{self.height} must be 16..4096 px')
        if not 0.1 < self.horizontal_fov < math.radians(170.0):
            raise ValueError(f'camera horizontal_fov must be in (0.1, 2.97) rad, '
                             f'got {self.horizontal_fov!r}')
        if not (math.isfinite(self.mount_z) and self.mount_z > 0.0):
            raise ValueError(f'camera mount_z must be > 0 m, got {self.mount_z!r}')
        if not abs(self.tilt) < 1.2:
            raise ValueError(f'camera tilt must be within +/-1.2 rad, got {self.tilt!r}')
        if not 0.0 <= self.noise_std <= 50.0:
            raise ValueError(f'camera noise_std must be in [0, 50], got {self.noise_std!r}')

    @property
    def focal_px(self) -> float:
        """Focal length in pixels: f = (width / 2) / tan(hfov / 2)."""
        return 0.5 * self.width / math.tan(0.5 * self.horizontal_fov)

    @property
    def principal_point(self) -> tuple[float, float]:
        """Image centre (u, v) in OpenCV pixel coordinates (pixel centres at integers)."""
        return (self.width - 1) / 2.0, (self.height - 1) / 2.0


@dataclasses.dataclass(frozen=True)
class Lighting:
    """Scene lighting: a global brightness factor, a per-channel cast and a shadow band."""

    brightness: float = 1.0
    colour_cast: tuple[float, float, float] = (1.0, 1.0, 1.0)   # B, G, R gains
    shadow_columns: tuple[int, int] | None = None               # image columns [u0, u1)
    shadow_factor: float = 0.6                                  # brightness inside the band

    def __post_init__(self) -> None:
        if not 0.05 <= self.brightness <= 3.0:
            raise ValueError(f'lighting brightness must be in [0.05, 3], got {self.brightness!r}')
        if len(self.colour_cast) != 3 or not all(0.0 <= g <= 3.0 for g in self.colour_cast):
            raise ValueError(f'lighting colour_cast must be 3 gains in [0, 3], '
                             f'got {self.colour_cast!r}')
        if not 0.0 <= self.shadow_factor <= 1.0:
            raise ValueError(f'lighting shadow factor must be in [0, 1], '
                             f'got {self.shadow_factor!r}')


@dataclasses.dataclass(frozen=True)
class Box:
    """A vertical box to draw: footprint corners (4, 2) CCW in the world, z from base to top."""

    corners: np.ndarray
    top: float
    colour: tuple[int, int, int]
    glass: bool = False
    base: float = 0.0


@dataclasses.dataclass(frozen=True)
class Sphere:
    """A ball to draw: centre (x, y, z) in the world (m), radius (m), BGR colour."""

    centre: tuple[float, float, float]
    radius: float
    colour: tuple[int, int, int]


@dataclasses.dataclass(frozen=True)
class BallProjection:
    """Pinhole projection of a ball: centre (x_px, y_px), apparent radius r_px = f R / depth."""

    x_px: float
    y_px: float
    r_px: float
    depth: float        # m along the optical axis
    in_view: bool       # in front of the camera and its centre inside the image
    visible: bool       # in view and not hidden by an opaque obstacle (set by the world)


_LIGHT = np.array([-0.55, 0.83])   # horizontal direction the light comes from (faces shading)


class Camera:
    """Renders frames of the world from a camera pose (x, y, z, yaw) in the world frame."""

    def __init__(self, config: CameraConfig, lighting: Lighting,
                 rng: np.random.Generator) -> None:
        self.config = config
        self.lighting = lighting
        self.f = config.focal_px
        self.cu, self.cv = config.principal_point
        self._cos_tilt, self._sin_tilt = math.cos(config.tilt), math.sin(config.tilt)
        self._background = self._make_background()
        self._lut, self._shadow_lut = self._make_luts()
        self._noise_pad = 16
        if config.noise_std > 0.0:
            shape = (config.height + self._noise_pad, config.width + self._noise_pad, 3)
            bank = rng.normal(0.0, config.noise_std, shape)
            self._noise_up = np.clip(bank, 0, 255).astype(np.uint8)
            self._noise_down = np.clip(-bank, 0, 255).astype(np.uint8)
        else:
            self._noise_up = self._noise_down = None

    # ----------------------------------------------------------------------------- geometry
    def to_camera(self, points: np.ndarray, pose: Sequence[float]) -> np.ndarray:
        """World points (n, 3) -> camera coordinates (n, 3): depth, left, up (m)."""
        x, y, z, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        rx, ry, rz = points[:, 0] - x, points[:, 1] - y, points[:, 2] - z
        forward = c * rx + s * ry
        left = -s * rx + c * ry
        depth = forward * self._cos_tilt + rz * self._sin_tilt
        up = -forward * self._sin_tilt + rz * self._cos_tilt
        return np.stack([depth, left, up], axis=1)

    def to_pixels(self, cam: np.ndarray) -> np.ndarray:
        """Camera coordinates (n, 3) with depth > 0 -> pixel coordinates (n, 2) (u, v)."""
        return np.stack([self.cu - self.f * cam[:, 1] / cam[:, 0],
                         self.cv - self.f * cam[:, 2] / cam[:, 0]], axis=1)

    def project_sphere(self, centre: Sequence[float], radius: float,
                       pose: Sequence[float]) -> BallProjection:
        """Pinhole projection of a sphere; r_px = f * R / depth (section 3.2's closeness cue)."""
        cam = self.to_camera(np.array([centre], dtype=float), pose)[0]
        if cam[0] <= self.config.near:
            return BallProjection(math.nan, math.nan, math.nan, float(cam[0]), False, False)
        u, v = self.to_pixels(cam[None, :])[0]
        width, height = self.config.width, self.config.height
        in_view = bool(-0.5 <= u < width - 0.5 and -0.5 <= v < height - 0.5)
        return BallProjection(float(u), float(v), float(self.f * radius / cam[0]),
                              float(cam[0]), in_view, in_view)

    # ----------------------------------------------------------------------------- rendering
    def render(self, pose: Sequence[float], walls: Sequence[Box], boxes: Sequence[Box],
               spheres: Sequence[Sphere], rng: np.random.Generator,
               sphere_behind: Sequence[Sequence[int]] = ()) -> np.ndarray:
        """Draw one frame. ``sphere_behind[i]`` lists the boxes that stand in front of sphere i
        (the world's line-of-sight test), so the sphere is painted before them and after
        every other box (those are behind it or beside it in the image, whatever their
        nearest corner's distance)."""
        frame = self._background.copy()
        cam_xy = np.array(pose[:2])
        for wall in walls:
            self._draw_box(frame, wall, pose)
        items: list[tuple[float, int, object]] = []
        keys = []
        for box in boxes:
            key = _distance_to_polygon(cam_xy, box.corners)
            keys.append(key)
            items.append((key, 0, box))
        for index, sphere in enumerate(spheres):
            key = math.hypot(sphere.centre[0] - cam_xy[0], sphere.centre[1] - cam_xy[1])
            if index < len(sphere_behind):
                key = _sphere_key(key, keys, sphere_behind[index])
            items.append((key, 1, sphere))
        items.sort(key=lambda item: (-item[0], item[1]))
        for _, kind, item in items:
            if kind == 0:
                self._draw_box(frame, item, pose)
            else:
                self._draw_sphere(frame, item, pose)
        return self._finish(frame, rng)

    def _make_background(self) -> np.ndarray:
        """Floor with a distance gradient and a fixed speckle texture below the horizon."""
        cfg = self.config
        rows = np.arange(cfg.height, dtype=float)
        # elevation of each row's ray: camera ray (1, 0, (cv - v) / f), tilted up by `tilt`
        elevation = np.arctan2(self.cv - rows, self.f) + cfg.tilt
        below = elevation < -1e-3
        distance = np.where(below, cfg.mount_z / np.tan(np.where(below, -elevation, 1.0)), 1e3)
        mix = np.clip((distance - 0.2) / 3.0, 0.0, 1.0)[:, None]
        near, far = np.array(FLOOR_NEAR_BGR, float), np.array(FLOOR_FAR_BGR, float)
        floor_rows = near * (1.0 - mix) + far * mix
        colours = np.where(below[:, None], floor_rows, np.array(BACKGROUND_BGR, float))
        image = np.repeat(colours[:, None, :], cfg.width, axis=1)
        texture = np.random.default_rng(20240607).normal(0.0, 4.0, (cfg.height, cfg.width, 1))
        image = image + texture * below[:, None, None]
        return np.clip(image, 0, 255).astype(np.uint8)

    def _make_luts(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        light = self.lighting
        levels = np.arange(256, dtype=float)
        gains = light.brightness * np.array(light.colour_cast, dtype=float)
        lut = None
        if not np.allclose(gains, 1.0):
            lut = np.clip(levels[:, None] * gains[None, :], 0, 255).astype(np.uint8)[None]
        shadow = None
        if light.shadow_columns is not None:
            shadow = np.clip(levels * light.shadow_factor, 0, 255).astype(np.uint8)
        return lut, shadow

    def _finish(self, frame: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self._lut is not None:
            frame = cv2.LUT(frame, self._lut)
        if self._shadow_lut is not None:
            u0, u1 = self.lighting.shadow_columns
            u0, u1 = max(0, int(u0)), min(self.config.width, int(u1))
            if u1 > u0:
                frame[:, u0:u1] = cv2.LUT(np.ascontiguousarray(frame[:, u0:u1]),
                                          self._shadow_lut)
        if self._noise_up is not None:
            du, dv = (int(k) for k in rng.integers(0, self._noise_pad, size=2))
            h, w = self.config.height, self.config.width
            frame = cv2.add(frame, np.ascontiguousarray(self._noise_up[dv:dv + h, du:du + w]))
            frame = cv2.subtract(frame,
                                 np.ascontiguousarray(self._noise_down[dv:dv + h, du:du + w]))
        return frame

    def _draw_box(self, frame: np.ndarray, box: Box, pose: Sequence[float]) -> None:
        corners = box.corners
        bottom = np.column_stack([corners, np.full(4, box.base)])
        top = np.column_stack([corners, np.full(4, box.top)])
        cam_bottom = self.to_camera(bottom, pose)
        cam_top = self.to_camera(top, pose)
        cam_xy = np.array(pose[:2])
        faces = []
        for i in range(4):
            j = (i + 1) % 4
            edge = corners[j] - corners[i]
            normal = np.array([edge[1], -edge[0]])          # outward for CCW corners
            norm = float(np.hypot(*normal))
            if norm < 1e-12 or float((cam_xy - corners[i]) @ normal) <= 0.0:
                continue
            shade = 0.62 + 0.38 * max(0.0, float(normal @ _LIGHT) / norm)
            faces.append((np.array([cam_bottom[i], cam_bottom[j], cam_top[j], cam_top[i]]),
                          shade))
        if pose[2] > box.top:
            faces.append((cam_top, 1.05))
        elif pose[2] < box.base:
            faces.append((cam_bottom, 0.5))
        target = frame.copy() if box.glass else frame
        for polygon, shade in faces:
            clipped = _clip_near(polygon, self.config.near)
            if clipped is None:
                continue
            pixels = np.round(self.to_pixels(clipped) * 16.0).astype(np.int32)
            colour = tuple(int(min(255, c * shade)) for c in box.colour)
            cv2.fillPoly(target, [pixels], colour, lineType=cv2.LINE_8, shift=4)
            if box.glass:
                cv2.polylines(target, [pixels], True, (255, 255, 255), 1, cv2.LINE_8, 4)
        if box.glass:
            cv2.addWeighted(target, 0.15, frame, 0.85, 0.0, dst=frame)

    def _draw_sphere(self, frame: np.ndarray, sphere: Sphere, pose: Sequence[float]) -> None:
        projection = self.project_sphere(sphere.centre, sphere.radius, pose)
        if projection.depth <= self.config.near or not math.isfinite(projection.r_px):
            return
        draw_disc(frame, projection.x_px, projection.y_px, projection.r_px, sphere.colour)


def draw_disc(frame: np.ndarray, u: float, v: float, r: float,
              colour: Sequence[int]) -> None:
    """Draw an anti-aliased, shaded disc (a lit ball) centred at sub-pixel (u, v), radius r px."""
    height, width = frame.shape[:2]
    if r < 0.3:
        return
    u0, u1 = max(0, int(math.floor(u - r - 1))), min(width, int(math.ceil(u + r + 2)))
    v0, v1 = max(0, int(math.floor(v - r - 1))), min(height, int(math.ceil(v + r + 2)))
    if u1 <= u0 or v1 <= v0:
        return
    jj, ii = np.meshgrid(np.arange(u0, u1, dtype=np.float32),
                         np.arange(v0, v1, dtype=np.float32))
    dx, dy = jj - u, ii - v
    coverage = np.clip(r + 0.5 - np.sqrt(dx * dx + dy * dy), 0.0, 1.0)[..., None]
    # light from the upper left: bright highlight, darker rim (keeps hue and saturation)
    hx, hy = dx + 0.35 * r, dy + 0.35 * r
    shade = np.clip(1.12 - 0.45 * (hx * hx + hy * hy) / (r * r), 0.55, 1.12)[..., None]
    ball = np.clip(np.asarray(colour, np.float32) * shade, 0, 255)
    roi = frame[v0:v1, u0:u1].astype(np.float32)
    frame[v0:v1, u0:u1] = (roi * (1.0 - coverage) + ball * coverage + 0.5).astype(np.uint8)


def _sphere_key(distance: float, keys: Sequence[float], in_front: Sequence[int]) -> float:
    """The painting key (farthest first) of a sphere at ``distance`` from the camera: above
    the keys of the boxes ``in_front`` of it (painted after it) and below those of every
    other box (painted before it); when the two cannot both hold, the boxes in front win."""
    front = set(in_front)
    low = max((keys[i] for i in front), default=-math.inf)
    high = min((k for i, k in enumerate(keys) if i not in front), default=math.inf)
    if low >= high:
        return low + 1e-6
    gap = min(1e-6, 0.5 * (high - low)) if math.isfinite(high - low) else 1e-6
    return min(max(distance, low + gap), high - gap)


def _distance_to_polygon(point: np.ndarray, corners: np.ndarray) -> float:
    """Distance from a 2-D point to a convex polygon (0 inside)."""
    a, b = corners, np.roll(corners, -1, axis=0)
    edge = b - a
    cross = edge[:, 0] * (point[1] - a[:, 1]) - edge[:, 1] * (point[0] - a[:, 0])
    if np.all(cross >= 0.0):
        return 0.0
    ap = point - a
    t = np.clip(np.sum(ap * edge, axis=1) / np.maximum(np.sum(edge * edge, axis=1), 1e-18),
                0.0, 1.0)
    return float(np.min(np.linalg.norm(point - (a + t[:, None] * edge), axis=1)))


def _clip_near(polygon: np.ndarray, near: float) -> np.ndarray | None:
    """Clip a camera-frame polygon (k, 3) to depth >= near (Sutherland-Hodgman, one plane)."""
    depth = polygon[:, 0]
    if np.all(depth >= near):
        return polygon
    if np.all(depth < near):
        return None
    out = []
    count = len(polygon)
    for i in range(count):
        p, q = polygon[i], polygon[(i + 1) % count]
        p_in, q_in = p[0] >= near, q[0] >= near
        if p_in:
            out.append(p)
        if p_in != q_in:
            t = (near - p[0]) / (q[0] - p[0])
            out.append(p + t * (q - p))
    return np.array(out) if len(out) >= 3 else None
