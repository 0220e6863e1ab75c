"""Planar geometry of the simulated world: rectangles, clearances, ray and wedge queries.

Everything is vectorised with numpy over the obstacles, because the world asks these questions
at every physics sub-step and every sonar reading. Rectangles are given as ``(cx, cy, length,
width, yaw)``: centre in the world frame (m), length along the rectangle's own x axis, width along
its y axis (m), yaw CCW from the world x axis (rad, REP 103).
"""
from __future__ import annotations

import math

import numpy as np


def rect_corners(cx: float, cy: float, length: float, width: float, yaw: float) -> np.ndarray:
    """Return the 4 corners (4, 2) of a rotated rectangle in counter-clockwise order."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = 0.5 * length, 0.5 * width
    local = np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    rotation = np.array([[c, -s], [s, c]])
    return local @ rotation.T + np.array([cx, cy])


def polygon_edges(polygons: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split (n, k, 2) polygons into edge start and end points, each (n, k, 2)."""
    return polygons, np.roll(polygons, -1, axis=-2)


def point_segment_distance(points: np.ndarray, seg_a: np.ndarray,
                           seg_b: np.ndarray) -> np.ndarray:
    """Distance from points to segments a-b; all arguments broadcast over leading axes."""
    ab = seg_b - seg_a
    ap = points - seg_a
    denominator = np.maximum(np.sum(ab * ab, axis=-1), 1e-18)
    t = np.clip(np.sum(ap * ab, axis=-1) / denominator, 0.0, 1.0)
    closest = seg_a + t[..., None] * ab
    return np.linalg.norm(points - closest, axis=-1)


def convex_overlap(poly: np.ndarray, others: np.ndarray) -> np.ndarray:
    """True where the convex polygon (k, 2) overlaps each of ``others`` (n, m, 2) (SAT test).

    Touching (zero-area contact) counts as not overlapping, so a robot stopped at contact is
    free to drive away again.
    """
    if others.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    overlap = np.ones(others.shape[0], dtype=bool)
    own_axes = np.roll(poly, -1, axis=0) - poly                              # (k, 2)
    other_axes = np.roll(others, -1, axis=1) - others                        # (n, m, 2)
    axes = np.concatenate([np.broadcast_to(own_axes, (others.shape[0],) + own_axes.shape),
                           other_axes], axis=1)                              # (n, k+m, 2)
    normals = np.stack([-axes[..., 1], axes[..., 0]], axis=-1)
    proj_own = np.einsum('nad,kd->nak', normals, poly)                      # (n, a, k)
    proj_other = np.einsum('nad,nmd->nam', normals, others)                 # (n, a, m)
    scale = np.linalg.norm(normals, axis=-1) + 1e-18
    gap_a = (proj_other.min(axis=-1) - proj_own.max(axis=-1)) / scale
    gap_b = (proj_own.min(axis=-1) - proj_other.max(axis=-1)) / scale
    separated = np.any((gap_a >= -1e-9) | (gap_b >= -1e-9), axis=1)
    overlap &= ~separated
    return overlap


def convex_distance(poly: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Euclidean distance (n,) between a convex polygon (k, 2) and polygons (n, m, 2); 0 if they
    overlap."""
    if others.shape[0] == 0:
        return np.zeros(0)
    a0, a1 = polygon_edges(poly)                                              # (k, 2)
    b0, b1 = polygon_edges(others)                                            # (n, m, 2)
    # vertices of poly against edges of others: (n, k, m)
    d1 = point_segment_distance(poly[None, :, None, :], b0[:, None, :, :], b1[:, None, :, :])
    # vertices of others against edges of poly: (n, m, k)
    d2 = point_segment_distance(others[:, :, None, :], a0[None, None], a1[None, None])
    distance = np.minimum(d1.min(axis=(1, 2)), d2.min(axis=(1, 2)))
    distance[convex_overlap(poly, others)] = 0.0
    return distance


class ConvexSet:
    """Convex polygons (n, m, 2) with their edges and separating axes computed once, for the
    many overlap and distance queries of one moving polygon against them.

    The world asks, at every physics sub-step, whether the robot's footprint overlaps anything
    and how far it is from it, while the obstacles rarely move: :func:`convex_overlap` and
    :func:`convex_distance` redo the obstacles' half of the work each time. The answers are the
    same (a polygon touching another does not overlap it).
    """

    def __init__(self, polygons: np.ndarray) -> None:
        self.polygons = np.asarray(polygons, dtype=float).reshape(-1, polygons.shape[-2], 2)
        self.starts, self.ends = polygon_edges(self.polygons)                # (n, m, 2)
        self._edges = self.ends - self.starts
        self._edge_sq = np.maximum(np.sum(self._edges * self._edges, axis=-1), 1e-18)
        normals = np.stack([-self._edges[..., 1], self._edges[..., 0]], axis=-1)
        self._normals = normals / (np.linalg.norm(normals, axis=-1, keepdims=True) + 1e-18)
        projection = np.einsum('nad,nmd->nam', self._normals, self.polygons)
        self._own_min, self._own_max = projection.min(axis=-1), projection.max(axis=-1)

    def __len__(self) -> int:
        return self.polygons.shape[0]

    def overlap(self, poly: np.ndarray) -> np.ndarray:
        """True (n,) where the convex polygon (k, 2) overlaps each polygon (SAT test)."""
        if len(self) == 0:
            return np.zeros(0, dtype=bool)
        axes = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-axes[:, 1], axes[:, 0]], axis=-1)
        normals /= np.linalg.norm(normals, axis=-1, keepdims=True) + 1e-18    # (k, 2)
        poly_own = poly @ normals.T                                             # (k, k)
        others_on_poly = np.einsum('nmd,kd->nkm', self.polygons, normals)       # (n, k, m)
        separated = np.any((others_on_poly.min(axis=-1) - poly_own.max(axis=0) >= -1e-9)
                           | (poly_own.min(axis=0) - others_on_poly.max(axis=-1) >= -1e-9),
                           axis=1)
        poly_on_others = np.einsum('nad,kd->nak', self._normals, poly)         # (n, m, k)
        separated |= np.any((self._own_min - poly_on_others.max(axis=-1) >= -1e-9)
                            | (poly_on_others.min(axis=-1) - self._own_max >= -1e-9), axis=1)
        return ~separated

    def distance(self, poly: np.ndarray, *,
                 disjoint: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(distance (n,), overlap (n,)) between the convex polygon (k, 2) and each polygon;
        the distance is 0 where they overlap. ``disjoint``: the caller knows that nothing
        overlaps (e.g. it moved less than its last clearance), which skips the SAT test."""
        if len(self) == 0:
            return np.zeros(0), np.zeros(0, dtype=bool)
        # the polygon's vertices against the others' edges: (n, k, m)
        ap = poly[None, :, None, :] - self.starts[:, None, :, :]
        t = np.clip(np.sum(ap * self._edges[:, None], axis=-1) / self._edge_sq[:, None], 0.0,
                    1.0)
        d1 = np.linalg.norm(ap - t[..., None] * self._edges[:, None], axis=-1)
        # the others' vertices against the polygon's edges: (n, m, k)
        a0, a1 = polygon_edges(poly)
        d2 = point_segment_distance(self.polygons[:, :, None, :], a0[None, None], a1[None, None])
        distance = np.minimum(d1.min(axis=(1, 2)), d2.min(axis=(1, 2)))
        if disjoint:
            return distance, np.zeros(len(self), dtype=bool)
        overlap = self.overlap(poly)
        distance[overlap] = 0.0
        return distance, overlap


def wedge_nearest_distance(apex: np.ndarray, heading: float, half_angle: float,
                           seg_a: np.ndarray, seg_b: np.ndarray) -> float:
    """Distance from ``apex`` to the nearest point of the segments (n, 2) inside a wedge.

    The wedge is the set of points whose bearing from the apex lies within ``half_angle``
    (< pi/2) of ``heading``. Each segment is clipped to the wedge (two half-planes through the
    apex) and the distance to the clipped piece is exact, so this is the first-echo range of an
    ideal conical beam (a ray fan would over-estimate it between rays). Returns inf if no surface
    lies inside the wedge.
    """
    if seg_a.shape[0] == 0:
        return math.inf
    return float(wedge_segment_distances(apex, heading, half_angle, seg_a, seg_b).min())


def wedge_segment_distances(apex: np.ndarray, heading: float, half_angle: float,
                            seg_a: np.ndarray, seg_b: np.ndarray) -> np.ndarray:
    """Per segment (n,), the distance from ``apex`` to its part inside the wedge of
    :func:`wedge_nearest_distance` (inf for a segment wholly outside it)."""
    out = np.full(seg_a.shape[0], math.inf)
    if seg_a.shape[0] == 0:
        return out
    pa = seg_a - apex
    pb = seg_b - apex
    t_lo = np.zeros(seg_a.shape[0])
    t_hi = np.ones(seg_a.shape[0])
    for side in (+1.0, -1.0):
        # inward normal of the wedge boundary at heading + side * half_angle
        boundary = heading + side * half_angle
        normal = -side * np.array([-math.sin(boundary), math.cos(boundary)])
        fa = pa @ normal
        fb = pb @ normal
        delta = fb - fa
        # keep t where fa + t * delta >= 0
        with np.errstate(divide='ignore', invalid='ignore'):
            t_cross = -fa / delta
        rising = delta > 1e-15
        falling = delta < -1e-15
        t_lo = np.where(rising, np.maximum(t_lo, t_cross), t_lo)
        t_hi = np.where(falling, np.minimum(t_hi, t_cross), t_hi)
        flat_outside = (~rising) & (~falling) & (fa < 0.0)
        t_hi = np.where(flat_outside, -1.0, t_hi)
    valid = t_hi >= t_lo
    if not np.any(valid):
        return out
    d = pb - pa
    clip_a = pa[valid] + t_lo[valid, None] * d[valid]
    clip_b = pa[valid] + t_hi[valid, None] * d[valid]
    out[valid] = point_segment_distance(np.zeros(2), clip_a, clip_b)
    return out


def segment_rect_entry(p0: np.ndarray, p1: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Fraction t in [0, 1] along p0->p1 (2-D) where the segment enters each rectangle (n,).

    ``rects`` is (n, 5) of (cx, cy, length, width, yaw). Returns inf where the segment misses.
    Slab method in each rectangle's own frame.
    """
    if rects.shape[0] == 0:
        return np.zeros(0)
    c, s = np.cos(rects[:, 4]), np.sin(rects[:, 4])
    rel0 = p0[None, :] - rects[:, :2]
    d = p1 - p0
    local0 = np.stack([c * rel0[:, 0] + s * rel0[:, 1], -s * rel0[:, 0] + c * rel0[:, 1]], 1)
    local_d = np.stack([c * d[0] + s * d[1], -s * d[0] + c * d[1]], 1)
    half = 0.5 * rects[:, 2:4]
    t_enter = np.zeros(rects.shape[0])
    t_exit = np.ones(rects.shape[0])
    for axis in (0, 1):
        o, v, h = local0[:, axis], local_d[:, axis], half[:, axis]
        with np.errstate(divide='ignore', invalid='ignore'):
            ta = (-h - o) / v
            tb = (h - o) / v
        parallel = np.abs(v) < 1e-15
        lo = np.where(parallel, np.where(np.abs(o) <= h, -np.inf, np.inf), np.minimum(ta, tb))
        hi = np.where(parallel, np.where(np.abs(o) <= h, np.inf, -np.inf), np.maximum(ta, tb))
        t_enter = np.maximum(t_enter, lo)
        t_exit = np.minimum(t_exit, hi)
    return np.where(t_enter <= t_exit, t_enter, np.inf)


def point_in_rects(point: np.ndarray, rects: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """True where ``point`` lies inside each rectangle grown by ``margin`` (square corners)."""
    if rects.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    c, s = np.cos(rects[:, 4]), np.sin(rects[:, 4])
    rel = point[None, :] - rects[:, :2]
    lx = c * rel[:, 0] + s * rel[:, 1]
    ly = -s * rel[:, 0] + c * rel[:, 1]
    return (np.abs(lx) <= 0.5 * rects[:, 2] + margin) & (np.abs(ly) <= 0.5 * rects[:, 3] + margin)


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
