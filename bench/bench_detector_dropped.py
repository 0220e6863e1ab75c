"""Variants of the detector and tracker tried for issue 9's last floors (one adopted).

Each variant is a subclass of ``BallDetector`` / ``BallTracker`` defined here, starting from
the detector and tracker of main at 5e78063 (``PreDetector``, ``VariantTracker``). Measured
on the **calibration and dev** photo splits of all three sources of
``../shared/reference/real_stills`` (the protocol of ``bench_detector_real.py``: limits from
the calibration split, no timing) and on the clips of ``real_video/`` tracked as the node runs
them (``calibrate_color``'s evaluation, ``bench_calibration_video.VISIBILITY``); the held split
is never loaded. Variants:

* ``fit``: for a blob whose own and Hough circles fail, a robust circle through its outline
  (start from the largest inscribed circle, keep the outline points near it, trimmed least
  squares) as one more candidate; ``fit_out70`` / ``fit_out80`` ask it an outline of 0.7 / 0.8.
* ``open``: such a blob opened with a disc of its inscribed radius (cuts a ball free of thinner
  attached clutter); the enclosing circle of the part holding the inscribed centre, judged on
  the blob.
* ``fit_roi``: ``fit`` only in the tracker's region-of-interest searches and for inscribed radii
  of at least 6 px (still photos are unchanged by construction).
* ``keep_roi``: the tracker keeps a sighting in the region of interest that is consistent with
  the track when the whole-frame search finds a higher-scoring one elsewhere (that one is
  confirmed as a new candidate instead of ending the track's frame).
* ``confirm_whole``: a ball being confirmed (not yet tracked) is searched in the whole frame
  only, not in a region of interest around its last sighting.
* ``roi_cut``: a blob cut by the edge of the region of interest is not examined there.
* ``fit6+keep_roi``: ``fit`` for inscribed radii >= 6 px in every search, with ``keep_roi``;
  ``shipped`` is the detector and tracker of this checkout: that, with the fit only in the
  tracker's searches (``outline_fit_radius``: a single ``detect`` is unchanged) and a fitted
  circle taken only when at most ``FIT_MAX_SURROUND`` of its surroundings is in the band.
* ``min_score_cal``: ``min_score`` calibrated per source, 0.8 x the 10th percentile of the
  detector's scores on the calibration photos' hits (at least 0.3); photos only.

With ``--contrast``: the colour contrast at the output circle (``boundary_contrast``) of the
detector's hits and false outputs, saved in bench/results/detector_dropped_contrast.json.

Also per variant: the yellow clip letterboxed with the default limits, as ``bench_detector.py``
shows it (``yellow_letterboxed_default``).

Usage: python bench/bench_detector_dropped.py [--clips yellow|all] [--contrast]
Saves bench/results/detector_dropped.json.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import sys
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))
sys.path.insert(0, str(ROOT / 'follower_perception'))
sys.path.insert(0, str(ROOT / 'bench'))

import bench_calibration_video as video  # noqa: E402
import bench_detector_real as real  # noqa: E402
import follower_perception.calibrate_color as tool  # noqa: E402
from follower_core.detection import BallDetector, DetectorParams  # noqa: E402
from follower_core.tracking import BallTracker  # noqa: E402


def robust_circle(points: np.ndarray, centre: tuple[float, float],
                  radius: float) -> tuple[float, float, float] | None:
    """Trimmed least-squares circle through outline points, started from a circle."""
    dist = np.hypot(points[:, 0] - centre[0], points[:, 1] - centre[1])
    keep = (dist > radius - 1.5) & (dist < 1.3 * radius + 1.5)
    cx = cy = r = 0.0
    for _ in range(4):
        if keep.sum() < 8:
            return None
        xs, ys = points[keep, 0], points[keep, 1]
        design = np.column_stack([xs, ys, np.ones_like(xs)])
        sol, *_ = np.linalg.lstsq(design, xs ** 2 + ys ** 2, rcond=None)
        cx, cy = sol[0] / 2, sol[1] / 2
        r_sq = sol[2] + cx * cx + cy * cy
        if r_sq <= 0:
            return None
        r = float(np.sqrt(r_sq))
        keep = np.abs(np.hypot(points[:, 0] - cx, points[:, 1] - cy) - r) < max(1.0, 0.1 * r)
    return float(cx), float(cy), r + 0.5


class PreDetector(BallDetector):
    """The detector as it was before these variants (main at 5e78063): no outline fit in any
    search (``outline_fit_radius`` 0), so every variant here starts from the same detector."""

    def __init__(self, params: DetectorParams | None = None) -> None:
        super().__init__(dataclasses.replace(params or DetectorParams(), outline_fit_radius=0.0))


class FitDetector(PreDetector):
    """``fit``: a robust outline circle for blobs whose own and Hough circles fail."""

    min_outline_fit = 0.0
    roi_only = False
    min_inscribed = 0.0

    def detect(self, frame_bgr, roi=None, **options):  # type: ignore[override]
        self._in_roi = roi is not None
        return super().detect(frame_bgr, roi, **options)

    def _extra(self, blob, x0, y0, borders):  # type: ignore[no-untyped-def]
        found, _ = cv2.findContours(blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not found:
            return None
        dist = cv2.distanceTransform(blob, cv2.DIST_L2, 3)
        _, r0, _, loc = cv2.minMaxLoc(dist)
        if r0 < max(self.params.min_radius, self.min_inscribed):
            return None
        circle = robust_circle(max(found, key=len).reshape(-1, 2).astype(np.float64), loc, r0)
        if circle is None:
            return None
        candidate = self._evaluate(blob, x0, y0, (circle[0] + x0, circle[1] + y0, circle[2]),
                                   borders, cv2.countNonZero(blob), refine=False)
        if candidate is None or candidate.outline < self.min_outline_fit:
            return None
        return candidate

    def _circles(self, blob, x0, y0, borders, width, height, hough=False,  # type: ignore
                 outline=None):
        found = super()._circles(blob, x0, y0, borders, width, height, hough, outline)
        if not hough or (found and max(c.score for c in found) >= self.params.min_score):
            return found
        if self.roi_only and not self._in_roi:
            return found
        extra = self._extra(blob, x0, y0, borders)
        return found + [extra] if extra is not None else found


class FitOut70(FitDetector):
    min_outline_fit = 0.7


class FitOut80(FitDetector):
    min_outline_fit = 0.8


class Fit6(FitDetector):
    """``fit`` for inscribed radii of at least 6 px in every search."""

    min_inscribed = 6.0


class FitRoi(FitDetector):
    roi_only = True
    min_inscribed = 6.0


class OpenDetector(FitDetector):
    """``open``: cut the blob with an opening scaled to its inscribed radius."""

    def _extra(self, blob, x0, y0, borders):  # type: ignore[no-untyped-def]
        dist = cv2.distanceTransform(blob, cv2.DIST_L2, 3)
        _, r0, _, loc = cv2.minMaxLoc(dist)
        side = 2 * int(round(r0 / 2)) + 1
        if r0 < 3 or side < 3:
            return None
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (side, side))
        _, labels = cv2.connectedComponents(cv2.morphologyEx(blob, cv2.MORPH_OPEN, kernel))
        label = int(labels[loc[1], loc[0]])
        if label == 0:
            return None
        part = cv2.compare(labels, label, cv2.CMP_EQ)
        if cv2.countNonZero(part) >= 0.97 * cv2.countNonZero(blob):
            return None
        found, _ = cv2.findContours(part, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        (cx, cy), r = cv2.minEnclosingCircle(max(found, key=len))
        return self._evaluate(blob, x0, y0, (cx + x0, cy + y0, r + 0.5), borders,
                              cv2.countNonZero(blob), refine=False)


class RoiCut(PreDetector):
    """``roi_cut``: in a region-of-interest search, a blob cut by the region's edge (not the
    frame's) is not examined: it reaches past the region and is left to the whole frame."""

    def _examine(self, hsv, mask, contour, box, borders):  # type: ignore[no-untyped-def]
        height, width = mask.shape
        x, y, w, h = box
        if (x == 0 and not borders[0]) or (y == 0 and not borders[1]) \
                or (x + w >= width and not borders[2]) or (y + h >= height and not borders[3]):
            return []
        return super()._examine(hsv, mask, contour, box, borders)


class VariantTracker(BallTracker):
    """Tracker variants (of the tracker before them, main at 5e78063: with both options off
    this is that tracker). ``keep``: a sighting in the region of interest that is consistent with
    the track is not displaced by a higher-scoring one elsewhere in the whole frame (that one
    is confirmed as a new candidate instead). ``confirm_whole``: a ball being confirmed is
    searched in the whole frame only (the region of interest serves a tracked ball)."""

    keep = False
    confirm_whole = False

    def _anchor(self):  # type: ignore[no-untyped-def]
        return None if self.confirm_whole and not self.tracking else super()._anchor()

    def _look(self, frame_bgr):  # type: ignore[no-untyped-def]
        ball, jump = super()._look(frame_bgr)
        if jump is not None and not self.keep:
            ball, jump = jump, None  # the better sighting elsewhere displaces the track's
        return ball, jump


class KeepRoiTracker(VariantTracker):
    keep = True


class ConfirmWholeTracker(VariantTracker):
    confirm_whole = True


class ConfirmWholeKeepTracker(VariantTracker):
    keep = True
    confirm_whole = True


VARIANTS = {  # name: (detector class, tracker class)
    'base': (PreDetector, VariantTracker),
    'fit': (FitDetector, VariantTracker),
    'fit_out70': (FitOut70, VariantTracker),
    'fit_out80': (FitOut80, VariantTracker),
    'open': (OpenDetector, VariantTracker),
    'fit_roi': (FitRoi, VariantTracker),
    'keep_roi': (PreDetector, KeepRoiTracker),
    'keep_roi+fit_roi': (FitRoi, KeepRoiTracker),
    'confirm_whole': (PreDetector, ConfirmWholeTracker),
    'confirm_whole+fit_roi': (FitRoi, ConfirmWholeTracker),
    'confirm_whole+keep_roi+fit_roi': (FitRoi, ConfirmWholeKeepTracker),
    'confirm_whole+keep_roi+fit': (FitDetector, ConfirmWholeKeepTracker),
    'roi_cut': (RoiCut, VariantTracker),
    'fit6+keep_roi': (Fit6, KeepRoiTracker),
    'shipped': (BallDetector, BallTracker),
}


def photo_figures(photos, detector_class, min_score_cal=False) -> dict:  # type: ignore
    """Calibration and dev figures per source (rate, untagged, negatives, FP/output)."""
    out = {}
    for source in sorted({p.source for p in photos}):
        calib = [p for p in photos if p.source == source and p.split == 'calibration']
        limits = real.calibrate_source(calib)
        extra = {}
        if min_score_cal:
            scores = []
            for photo in calib:
                h, w = photo.image.shape[:2]
                ball = PreDetector(DetectorParams(**limits, frame_width=w, frame_height=h)
                                   ).detect(photo.image)
                if real.evaluate(photo, ball, 24.0)['hit']:
                    scores.append(ball.score)
            extra['min_score'] = max(0.3, round(0.8 * float(np.percentile(scores, 10)), 3))
        for split in ('calibration', 'dev'):
            results = []
            for photo in photos:
                if photo.source != source or photo.split != split:
                    continue
                h, w = photo.image.shape[:2]
                params = DetectorParams(**limits, **extra, frame_width=w, frame_height=h)
                results.append(real.evaluate(photo, detector_class(params).detect(photo.image),
                                             params.close_radius_px))
            s = real.summarise(results)
            plain = [r for r in results if r['n_boxes'] and r['tags'] == ['plain']]
            out[f'{source}/{split}'] = {
                **extra, 'rate': s['detection_rate'],
                'hits': f"{sum(r['hit'] for r in results if r['n_boxes'])}/"
                        f"{s['images_with_ball']}",
                'untagged': f"{sum(r['hit'] for r in plain)}/{len(plain)}",
                'on_negatives': f"{s['detections_on_negatives']}/{s['images_without_ball']}",
                'false_positives_per_output': s['false_positives_per_output'],
                'median_centre_error_px': s['median_centre_error_px']}
    return out


@contextlib.contextmanager
def tool_classes(detector_class, tracker_class) -> Iterator[None]:  # type: ignore
    """calibrate_color's evaluation with a variant's classes (restored afterwards)."""
    saved = tool.BallDetector, tool.BallTracker
    tool.BallDetector, tool.BallTracker = detector_class, tracker_class
    try:
        yield
    finally:
        tool.BallDetector, tool.BallTracker = saved


def clip_figures(clips, detector_class, tracker_class, tmp: Path) -> dict:  # type: ignore
    """Tracked clip figures as calibrate_color reports them, plus the yellow clip's reports."""
    folder = video.find_video_dir()
    out = {}
    for clip in clips:
        frame, circle, visible, hidden = video.VISIBILITY[clip]
        args = tool.build_parser().parse_args([
            str(folder / clip), '--frame', str(frame), '--circle', *circle.split(),
            '--visible', visible, '--hidden', hidden, '--output', str(tmp / 'c.yaml'),
            '--preview', str(tmp / 'c.png')])
        with tool_classes(detector_class, tracker_class), \
                contextlib.redirect_stdout(open('/dev/null', 'w')):
            report = tool.run(args)
        entry = {k: v for k, v in report['rates'].items()}
        if clip.startswith('yellow'):
            size = tuple(report['frame_size'])
            capture = cv2.VideoCapture(str(folder / clip))
            frames = []
            while True:
                ok, image = capture.read()
                if not ok:
                    break
                frames.append(cv2.resize(image, size, interpolation=cv2.INTER_AREA))
            params = tool.with_limits(DetectorParams(frame_width=size[0], frame_height=size[1]),
                                      report['limits'])
            tracker = tracker_class(detector_class(params))
            entry['reports'] = [None if b is None else [round(b.x), round(b.y), round(b.radius)]
                                for b in (tracker.update(f) for f in frames)]
        out[clip] = entry
    return out


_DIRECTIONS = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
_UNIT = np.column_stack([np.cos(_DIRECTIONS), np.sin(_DIRECTIONS)])


def boundary_contrast(image: np.ndarray, ball) -> float | None:  # type: ignore[no-untyped-def]
    """Median over 48 directions of the CIELAB colour difference (L scaled to 0..100) between
    a point just inside the output circle and one just outside it: does the image change
    colour at the circle (a ball's rim) or is the mask edge a band threshold drawn across a
    gradual tint (a poster, a halo)?"""
    lab = cv2.cvtColor(image, cv2.COLOR_BGR2LAB).astype(np.float32) * (100 / 255, 1.0, 1.0)
    h, w = image.shape[:2]
    r = max(ball.radius, 1.0)
    inner = np.floor(_UNIT * max(0.6 * r, r - 1.5) + (ball.x + 0.5, ball.y + 0.5)).astype(int)
    outer = np.floor(_UNIT * (1.2 * r + 1.5) + (ball.x + 0.5, ball.y + 0.5)).astype(int)
    ok = ((inner >= 0) & (inner < (w, h))).all(1) & ((outer >= 0) & (outer < (w, h))).all(1)
    if not ok.any():
        return None
    diff = lab[inner[ok, 1], inner[ok, 0]] - lab[outer[ok, 1], outer[ok, 0]]
    return float(np.median(np.linalg.norm(diff, axis=1)))


def contrast_figures(photos) -> dict:  # type: ignore[no-untyped-def]
    """boundary_contrast of the detector's outputs on the calibration and dev photos: hits,
    false outputs on photos with a ball, outputs on photos without one (sorted values)."""
    out = {}
    for source in sorted({p.source for p in photos}):
        limits = real.calibrate_source(
            [p for p in photos if p.source == source and p.split == 'calibration'])
        groups: dict[str, list[float]] = {'hits': [], 'false_on_ball_photos': [],
                                          'on_negatives': []}
        for photo in photos:
            if photo.source != source:
                continue
            h, w = photo.image.shape[:2]
            ball = BallDetector(DetectorParams(**limits, frame_width=w, frame_height=h)
                                ).detect(photo.image)
            value = None if ball is None else boundary_contrast(photo.image, ball)
            if value is None:
                continue
            hit = real.evaluate(photo, ball, 24.0)['hit']
            key = 'hits' if hit else 'false_on_ball_photos' if photo.boxes else 'on_negatives'
            groups[key].append(round(value, 1))
        out[source] = {k: sorted(v) for k, v in groups.items()}
    return out


def letterboxed_default(detector_class, tracker_class) -> dict:  # type: ignore
    """The yellow clip as ``bench_detector.py`` shows it (letterboxed into 320x240: the foliage
    along the image's top is not cut by the frame edge) with the default limits, tracked."""
    import bench_detector
    frames = [bench_detector.letterbox(f) for f in bench_detector.read_video(
        video.find_video_dir() / 'yellow_ball_rolling.avi')]
    tracker = tracker_class(detector_class(DetectorParams()))
    reports = [tracker.update(f) for f in frames]
    hidden = bench_detector.HIDDEN_FRAMES
    return {'found_visible': sum(b is not None for i, b in enumerate(reports) if i not in hidden),
            'visible': sum(i not in hidden for i in range(len(frames))),
            'hidden_reported': [i for i in hidden if reports[i] is not None],
            'reports': [None if b is None else [round(b.x), round(b.y), round(b.radius)]
                        for b in reports]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--clips', choices=('yellow', 'all'), default='yellow')
    parser.add_argument('--contrast', action='store_true',
                        help='only the boundary-contrast figures '
                        '(bench/results/detector_dropped_contrast.json)')
    args = parser.parse_args()
    cv2.setNumThreads(1)
    photos = real.load_stills(real.STILLS, splits=('calibration', 'dev'))  # held never read
    if args.contrast:
        figures = contrast_figures(photos)
        for source, groups in figures.items():
            print(source, {k: v[:8] for k, v in groups.items()})
        path = ROOT / 'bench' / 'results' / 'detector_dropped_contrast.json'
        path.write_text(json.dumps(figures, indent=1) + '\n')
        print(f'saved {path}')
        return
    clips = [c for c in video.VISIBILITY if args.clips == 'all' or c.startswith('yellow')]
    tmp = Path('/tmp') / 'bench_detector_dropped'
    tmp.mkdir(exist_ok=True)
    results = {}
    for name, (detector_class, tracker_class) in VARIANTS.items():
        results[name] = {'photos': photo_figures(photos, detector_class),
                         'clips': clip_figures(clips, detector_class, tracker_class, tmp),
                         'yellow_letterboxed_default': letterboxed_default(detector_class,
                                                                           tracker_class)}
        yellow = results[name]['clips']['yellow_ball_rolling.avi']['1.0']
        boxed = results[name]['yellow_letterboxed_default']
        print(f'{name:17s} boxed {boxed["found_visible"]} {boxed["hidden_reported"]} '
              f'clip {yellow["found_visible"]}/{yellow["visible"]} visible, '
              f'{yellow["found_hidden"]}/{yellow["hidden"]} hidden | ' + ' | '.join(
                  f'{k.split("_")[0][:8]}/{k.split("/")[1][:3]} {v["hits"]} '
                  f'neg {v["on_negatives"]}' for k, v in results[name]['photos'].items()))
    results['min_score_cal'] = {'photos': photo_figures(photos, PreDetector, True)}
    print('min_score_cal     ' + ' | '.join(
        f'{k.split("_")[0][:8]}/{k.split("/")[1][:3]} {v["hits"]} neg {v["on_negatives"]} '
        f'(min_score {v["min_score"]})' for k, v in results['min_score_cal']['photos'].items()))
    path = ROOT / 'bench' / 'results' / 'detector_dropped.json'
    path.write_text(json.dumps({'clips': args.clips, 'variants': results}, indent=1) + '\n')
    print(f'saved {path}')


if __name__ == '__main__':
    main()
