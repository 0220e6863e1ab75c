"""The paper's bare Fig. 2 pipeline, kept as the reference baseline of the detector benchmarks.

HSV inRange -> open/close (5x5 ellipse) -> median 5 -> Gaussian 9/2 -> HoughCircles -> the
circle whose disc has the highest mask fraction; no other rejection, no fallback. This is what
section 3.2 describes, without the additions of :mod:`follower_core.detection`; the benchmarks
(bench/bench_detector_real.py) and the real-photo tests measure the detector against it.
"""
from __future__ import annotations

import cv2
import numpy as np

from follower_core.detection import Ball, DetectorParams


class BareFig2:
    """Bare Fig. 2: HSV inRange -> open/close (5x5 ellipse) -> median 5 -> Gaussian 9/2 ->
    HoughCircles -> the circle whose disc has the highest mask fraction. No other rejection,
    no fallback. Hough settings are the repository's former defaults (dp 1, min_dist 20,
    param1 100, param2 14, radius 5..130 px); the HSV limits come from the caller."""

    def __init__(self, params: DetectorParams) -> None:
        self.params = params
        self.kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))

    def detect(self, frame: np.ndarray) -> Ball | None:
        p = self.params
        if frame.shape[1] != p.frame_width or frame.shape[0] != p.frame_height:
            frame = cv2.resize(frame, p.frame_size, interpolation=cv2.INTER_AREA)
        hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
        if p.h_min <= p.h_max:
            mask = cv2.inRange(hsv, np.array(p.hsv_lower, np.uint8),
                               np.array(p.hsv_upper, np.uint8))
        else:
            mask = cv2.inRange(hsv, np.array((p.h_min, p.s_min, p.v_min), np.uint8),
                               np.array((179, p.s_max, p.v_max), np.uint8)) | cv2.inRange(
                hsv, np.array((0, p.s_min, p.v_min), np.uint8),
                np.array((p.h_max, p.s_max, p.v_max), np.uint8))
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self.kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self.kernel)
        mask = cv2.medianBlur(mask, 5)
        blurred = cv2.GaussianBlur(mask, (9, 9), 2.0)
        circles = cv2.HoughCircles(blurred, cv2.HOUGH_GRADIENT, 1.0, 20.0, param1=100.0,
                                   param2=14.0, minRadius=5, maxRadius=130)
        if circles is None:
            return None
        best, best_fill = None, -1.0
        height, width = mask.shape
        for x, y, r in circles.reshape(-1, 3):
            x0, x1 = max(int(x - r), 0), min(int(x + r) + 1, width)
            y0, y1 = max(int(y - r), 0), min(int(y + r) + 1, height)
            if x0 >= x1 or y0 >= y1:
                continue
            yy, xx = np.mgrid[y0:y1, x0:x1]
            disc = (xx - x) ** 2 + (yy - y) ** 2 <= r * r
            if not disc.any():
                continue
            fill = float((mask[y0:y1, x0:x1][disc] > 0).mean())
            if fill > best_fill:
                best, best_fill = (float(x), float(y), float(r)), fill
        if best is None:
            return None
        return Ball(best[0], best[1], best[2], best[2] > p.close_radius_px, best_fill)
