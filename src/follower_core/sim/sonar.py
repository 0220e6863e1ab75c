"""HC-SR04-like ultrasonic range sensors (the paper's "sensor 1" and "sensor 2", section 3.1).

The reading is the first echo: the distance to the nearest obstacle or wall surface inside the
beam's cone. Glass reflects ultrasound, which is the paper's argument for sonars (section 2).
Readings follow REP 117: +inf = no echo within range, -inf = closer than the minimum range,
NaN = a missed echo (invalid measurement).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from follower_core.sim.geometry import wedge_nearest_distance, wedge_segment_distances

FIELD_OF_VIEW = 0.26    # rad, full cone angle (15 deg, HC-SR04 datasheet)
MIN_RANGE = 0.02        # m
MAX_RANGE = 4.0         # m


@dataclasses.dataclass(frozen=True)
class SonarConfig:
    """Mounting and noise of the two sonars; mounts are (x, y, yaw) in base_link (m, m, rad)."""

    # Angled 0.1 rad outwards: the two 15-degree cones then cover the robot's own corridor
    # from ~0.2 m on (an obstacle dead ahead is seen by both) while still telling left from
    # right. Angled further out (e.g. 0.35 rad) they leave a blind wedge straight ahead.
    left_mount: tuple[float, float, float] = (0.06, 0.04, 0.10)
    right_mount: tuple[float, float, float] = (0.06, -0.04, -0.10)
    field_of_view: float = FIELD_OF_VIEW
    min_range: float = MIN_RANGE
    max_range: float = MAX_RANGE
    noise_std: float = 0.01                 # m, Gaussian range noise
    missed_echo_probability: float = 0.01   # probability that a reading is NaN
    # Imperfections a real build has (robustness benchmark; the defaults switch them off):
    # a flat surface turned more than this from square-on to the beam's axis sends its echo
    # away (no echo from it; pi/2 = every surface echoes)
    max_incidence: float = math.pi / 2      # rad
    # probability that a sonar hears the other one's echo first (crosstalk): it then reads the
    # nearer of the two true ranges
    crosstalk_probability: float = 0.0
    # beam axis height above the floor: an obstacle lower than the cone's bottom edge at its
    # distance (mount_z - d tan(fov / 2)) is not seen; 0 = every obstacle is seen
    mount_z: float = 0.0                    # m

    def __post_init__(self) -> None:
        if not 0.0 < self.field_of_view < math.pi:
            raise ValueError(f'sonar field_of_view must be in (0, pi) rad, '
                             f'got {self.field_of_view!r}')
        if not 0.0 <= self.min_range < self.max_range:
            raise ValueError(f'sonar needs 0 <= min_range < max_range, got '
                             f'{self.min_range!r}, {self.max_range!r}')
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0.0):
            raise ValueError(f'sonar noise_std must be >= 0, got {self.noise_std!r}')
        if not 0.0 <= self.missed_echo_probability <= 1.0:
            raise ValueError('sonar missed_echo_probability must be in [0, 1], got '
                             f'{self.missed_echo_probability!r}')
        if not 0.0 < self.max_incidence <= math.pi / 2:
            raise ValueError(f'sonar max_incidence must be in (0, pi/2] rad, '
                             f'got {self.max_incidence!r}')
        if not 0.0 <= self.crosstalk_probability <= 1.0:
            raise ValueError('sonar crosstalk_probability must be in [0, 1], got '
                             f'{self.crosstalk_probability!r}')
        if not (math.isfinite(self.mount_z) and 0.0 <= self.mount_z <= 2.0):
            raise ValueError(f'sonar mount_z must be in [0, 2] m, got {self.mount_z!r}')

    @property
    def filters_echoes(self) -> bool:
        """True if some surfaces inside the cone give no echo (incidence or height)."""
        return self.max_incidence < math.pi / 2 or self.mount_z > 0.0


def sonar_pose(robot_pose: tuple[float, float, float],
               mount: tuple[float, float, float]) -> tuple[float, float, float]:
    """World pose (x, y, yaw) of a sonar mounted at ``mount`` on a robot at ``robot_pose``."""
    x, y, theta = robot_pose
    mx, my, myaw = mount
    c, s = math.cos(theta), math.sin(theta)
    return x + c * mx - s * my, y + s * mx + c * my, theta + myaw


def true_range(pose: tuple[float, float, float], seg_a: np.ndarray, seg_b: np.ndarray,
               field_of_view: float) -> float:
    """Noise-free distance from the sonar to the nearest surface segment inside its cone (m)."""
    apex = np.array(pose[:2])
    return wedge_nearest_distance(apex, pose[2], 0.5 * field_of_view, seg_a, seg_b)


def filtered_range(pose: tuple[float, float, float], seg_a: np.ndarray, seg_b: np.ndarray,
                   heights: np.ndarray, config: SonarConfig) -> float:
    """:func:`true_range` counting only the surfaces that echo: turned at most
    ``max_incidence`` from square-on to the axis, and tall enough to reach into the cone."""
    apex = np.array(pose[:2])
    half = 0.5 * config.field_of_view
    distance = wedge_segment_distances(apex, pose[2], half, seg_a, seg_b)
    keep = np.isfinite(distance)
    if config.mount_z > 0.0:
        keep &= heights >= config.mount_z - distance * math.tan(half)
    if config.max_incidence < math.pi / 2:
        edge = seg_b - seg_a
        length = np.maximum(np.linalg.norm(edge, axis=1), 1e-12)
        normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1) / length[:, None]
        axis = np.array([math.cos(pose[2]), math.sin(pose[2])])
        incidence = np.arccos(np.clip(np.abs(normal @ axis), 0.0, 1.0))
        keep &= incidence <= config.max_incidence
    return float(distance[keep].min()) if np.any(keep) else math.inf


def measure(distance: float, config: SonarConfig, rng: np.random.Generator) -> float:
    """Turn a true distance into an HC-SR04 reading (REP 117 conventions).

    Always draws one normal and one uniform sample, so the generator is used in a fixed order
    whatever the outcome.
    """
    noise = rng.normal(0.0, 1.0) * config.noise_std
    missed = rng.uniform() < config.missed_echo_probability
    if missed:
        return math.nan
    if distance > config.max_range:
        return math.inf
    if distance < config.min_range:
        return -math.inf
    return float(min(max(distance + noise, config.min_range), config.max_range))
