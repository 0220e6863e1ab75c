"""Real-photo benchmark of the ball detector against the paper's bare Fig. 2 pipeline.

Data: ``../shared/reference/real_stills`` (392 labelled photos from three public sources; see
its README and LICENSES.md), or any folder with the same ``images.csv`` / ``labels.csv`` layout
(``--stills``), e.g. the committed subset in ``test/data/real_stills``.

Protocol (the same for every detector):

* Every image is scaled to fit inside 320x240 with its aspect ratio kept (486x640 -> 182x240,
  640x360 -> 320x180, 416x312 -> 320x240) and the detector's ``frame_width``/``frame_height``
  are set to that size, so the image border stays the frame border (edge-cut balls).
* **Splits per source**, in ``images.csv`` order: the first 30 % is the *calibration* split
  (HSV limits only); the remaining 70 % is *measured*. The measured part is split again,
  alternately, into *dev* (looked at while the detector was developed) and *held* (only run
  for the final figures). ``--split`` picks which one the tables show (default: all measured).
* **HSV calibration rule** (``follower_core.color_calibration``, the one the calibrate_color
  tool uses, with tolerance 0 and hue margin 0): pixels of the disc of radius 0.6 x half the
  shorter box side around each labelled box centre in the calibration split, at most 400 per
  ball (so every ball weighs about the same); hue centre = circular mean; hue band = 5th..95th
  percentile of the hue offsets from the centre (wraps around 180 when needed); ``s_min`` =
  10th percentile of S, ``v_min`` = 5th percentile of V, ``s_max`` = ``v_max`` = 255;
  ``min_chroma`` = 0.6 x the median CIELAB chroma of the balls' mean inner-disc colours (the
  bare pipeline has no use for it). The limits are given to both detectors unchanged.
* **Baseline**: ``follower_core.detection_baseline.BareFig2``, the paper's bare Fig. 2 pipeline.
* A **hit** is an output centre inside a labelled box (any box of the image). Figures: detection
  rate (hits / images with a ball), false positives per output (outputs whose centre lies in no
  box, over all outputs, negatives included), detections on images without a ball, median
  centre error (px, output centre to the hit box's centre, hits on boxes not clipped by the
  image border only; both in OpenCV's pixel convention, pixel i's centre at i: a box of
  inclusive pixels x_min..x_max has its centre at (x_min + x_max) / 2), close-flag agreement
  on hits (label close when half the box's longer side exceeds ``close_radius_px``), the rate
  per hard-case tag, and time per frame.
* **Timing**: every image letterboxed into a black 320x240 frame, ``cv2.setNumThreads(1)``,
  each detector on each frame ``--repeats`` times, interleaved, which one goes first
  alternating (the first after a frame change pays for cold caches); a frame's time is the
  fastest of its repeats (the machine is shared: slower repeats measure other processes), then
  median / p90 / max over the frames (ms).

Output: ``bench/results/detector_real_<split>.json``, ``.md`` beside it (the printed Markdown
tables) and contact sheets ``bench/results/detector_real_<misses|false>_<split>_<source>.png``.

Usage: python bench/bench_detector_real.py [--stills DIR] [--split all|dev|held] [--repeats N]
       python bench/bench_detector_real.py --write-test-limits   (only the calibrated limits, into
       test/data/real_stills/hsv_limits.json: the limits the real-photo tests use)
"""
from __future__ import annotations

import argparse
import csv
import json
import platform
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))

from follower_core.color_calibration import Circle, calibrate  # noqa: E402
from follower_core.detection import Ball, BallDetector, DetectorParams  # noqa: E402
from follower_core.detection_baseline import BareFig2  # noqa: E402


def _find_shared() -> Path:
    """../shared/reference next to the checkout (or next to a worktree folder's parent)."""
    for parent in ROOT.parents:
        candidate = parent / 'shared' / 'reference'
        if candidate.is_dir():
            return candidate
    return ROOT.parent / 'shared' / 'reference'


STILLS = _find_shared() / 'real_stills'
RESULTS = ROOT / 'bench' / 'results'
TEST_LIMITS = ROOT / 'test' / 'data' / 'real_stills' / 'hsv_limits.json'
FRAME_W, FRAME_H = DetectorParams().frame_size   # the frame every detector is given
CALIBRATION_FRACTION = 0.3


# -- data ------------------------------------------------------------------------------------
@dataclass
class Photo:
    source: str
    file: str
    tags: list[str]
    boxes: list[tuple[float, float, float, float]] = field(default_factory=list)  # fitted px
    image: np.ndarray | None = None  # fitted BGR
    split: str = ''


def fit_size(width: int, height: int) -> tuple[float, tuple[int, int]]:
    """Scale and (w, h) that fit an image inside 320x240 keeping its aspect ratio."""
    scale = min(FRAME_W / width, FRAME_H / height)
    return scale, (max(round(width * scale), 16), max(round(height * scale), 16))


def load_stills(folder: Path, splits: tuple[str, ...] | None = None) -> list[Photo]:
    """The photos of a real_stills-layout folder, fitted inside 320x240, with split labels;
    with ``splits``, only the photos of those splits are read (the others never are)."""
    if not (folder / 'images.csv').is_file():
        raise SystemExit(f'no real_stills folder at {folder} (images.csv missing): the photos '
                         'are in ../shared/reference/real_stills; --stills '
                         'test/data/real_stills runs on the committed subset')
    with open(folder / 'images.csv', newline='') as handle:
        rows = list(csv.DictReader(handle))
    known = {(r['source'], r['file']) for r in rows}
    per_source = Counter(r['source'] for r in rows)
    seen: Counter[str] = Counter()
    photos: dict[tuple[str, str], Photo] = {}
    for row in rows:
        index = seen[row['source']]   # the row's place in its source
        seen[row['source']] += 1
        n_cal = int(np.ceil(CALIBRATION_FRACTION * per_source[row['source']]))
        # The folder may say (test/data/real_stills: calibration / test); else the rule.
        split = row.get('split') or ('calibration' if index < n_cal else
                                     'dev' if (index - n_cal) % 2 == 0 else 'held')
        if splits is not None and split not in splits:
            continue
        photo = Photo(row['source'], row['file'], row['hard_cases'].split(';'), split=split)
        image = cv2.imread(str(folder / row['source'] / row['file']), cv2.IMREAD_COLOR)
        if image is None:
            raise SystemExit(f'cannot read {folder / row["source"] / row["file"]}')
        scale, size = fit_size(image.shape[1], image.shape[0])
        photo.image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        photo.scale = scale  # type: ignore[attr-defined]
        photos[(row['source'], row['file'])] = photo
    with open(folder / 'labels.csv', newline='') as handle:
        for row in csv.DictReader(handle):
            if (row['source'], row['file']) not in known:
                raise SystemExit(f'labels.csv names {row["file"]}, which images.csv does not')
            photo = photos.get((row['source'], row['file']))
            if photo is None or not row['x_min']:
                continue  # a photo of a split not read, or one without a ball
            s = photo.scale  # type: ignore[attr-defined]
            # Inclusive pixel boxes -> continuous coordinates of the fitted frame, in OpenCV's
            # convention (the detector's): pixel i's centre is at i, so its area spans
            # i - 0.5 .. i + 0.5. Box edges scale as pixel edges, then shift by half a pixel.
            photo.boxes.append((int(row['x_min']) * s - 0.5, int(row['y_min']) * s - 0.5,
                                (int(row['x_max']) + 1) * s - 0.5,
                                (int(row['y_max']) + 1) * s - 0.5))
    return list(photos.values())


# -- the calibration rule: follower_core.color_calibration (one rule for tool and bench) -----
def calibrate_source(photos: list[Photo]) -> dict[str, int]:
    """HSV limits from the labelled balls of the calibration photos (tolerance 0, margin 0)."""
    return calibrate([(p.image, Circle((b[0] + b[2]) / 2, (b[1] + b[3]) / 2,
                                       min(b[2] - b[0], b[3] - b[1]) / 2))
                      for p in photos for b in p.boxes])


DETECTORS: dict[str, Callable[[DetectorParams], object]] = {
    'ours': BallDetector,
    'bare': BareFig2,
}


# -- evaluation ------------------------------------------------------------------------------
def in_box(x: float, y: float, box: tuple[float, float, float, float]) -> bool:
    return box[0] <= x <= box[2] and box[1] <= y <= box[3]


def evaluate(photo: Photo, ball: Ball | None, close_radius: float) -> dict:
    """One image's outcome: hit / miss / false positive, error and close-flag agreement."""
    output = None if ball is None else [
        round(ball.x, 2), round(ball.y, 2), round(ball.radius, 2), bool(ball.close),
        round(float(ball.score), 3)]
    result = {'file': photo.file, 'tags': photo.tags, 'n_boxes': len(photo.boxes),
              'output': output}
    hit_box = None
    if ball is not None:
        hits = [b for b in photo.boxes if in_box(ball.x, ball.y, b)]
        if hits:
            hit_box = min(hits, key=lambda b: np.hypot(ball.x - (b[0] + b[2]) / 2,
                                                       ball.y - (b[1] + b[3]) / 2))
    result['hit'] = hit_box is not None
    result['false_positive'] = ball is not None and hit_box is None
    height, width = photo.image.shape[:2]
    if hit_box is not None and hit_box[0] > 0.0 and hit_box[1] > 0.0 \
            and hit_box[2] < width - 1.0 and hit_box[3] < height - 1.0:
        # The box centre is the ball centre only when the box is not clipped by the border.
        result['centre_error'] = float(np.hypot(ball.x - (hit_box[0] + hit_box[2]) / 2,
                                                ball.y - (hit_box[1] + hit_box[3]) / 2))
    if hit_box is not None:
        label_close = max(hit_box[2] - hit_box[0], hit_box[3] - hit_box[1]) / 2 > close_radius
        result['close_agrees'] = bool(ball.close) == bool(label_close)
    return result


def summarise(results: list[dict]) -> dict:
    positives = [r for r in results if r['n_boxes'] > 0]
    negatives = [r for r in results if r['n_boxes'] == 0]
    outputs = [r for r in results if r['output'] is not None]
    hits = [r for r in positives if r['hit']]
    tags: dict[str, list[dict]] = defaultdict(list)
    for r in positives:
        for tag in r['tags']:
            tags[tag].append(r)
    return {
        'images_with_ball': len(positives),
        'detection_rate': round(len(hits) / len(positives), 3) if positives else None,
        'outputs': len(outputs),
        'false_positives_per_output': (round(sum(r['false_positive'] for r in outputs)
                                             / len(outputs), 3) if outputs else 0.0),
        'images_without_ball': len(negatives),
        'detections_on_negatives': sum(r['output'] is not None for r in negatives),
        'median_centre_error_px': (
            round(float(np.median([r['centre_error'] for r in hits if 'centre_error' in r])), 2)
            if any('centre_error' in r for r in hits) else None),
        'close_flag_agreement': (round(sum(r['close_agrees'] for r in hits) / len(hits), 3)
                                 if hits else None),
        'rate_by_tag': {tag: {'images': len(rs),
                              'rate': round(sum(r['hit'] for r in rs) / len(rs), 3)}
                        for tag, rs in sorted(tags.items())},
    }


def letterbox(image: np.ndarray) -> np.ndarray:
    out = np.zeros((FRAME_H, FRAME_W, 3), np.uint8)
    top, left = (FRAME_H - image.shape[0]) // 2, (FRAME_W - image.shape[1]) // 2
    out[top:top + image.shape[0], left:left + image.shape[1]] = image
    return out


def time_detectors(photos: list[Photo], limits: dict[str, dict[str, int]],
                   repeats: int) -> dict[str, dict[str, float]]:
    """Per-frame times (ms) on letterboxed 320x240 frames, detectors interleaved."""
    times: dict[str, list[float]] = {name: [] for name in DETECTORS}
    prepared = []
    for photo in photos:
        params = DetectorParams(**limits[photo.source])
        prepared.append((letterbox(photo.image),
                         {name: make(params) for name, make in DETECTORS.items()}))
    for frame, detectors in prepared:
        best = {name: np.inf for name in detectors}
        for repeat in range(repeats):  # interleaved: a burst of load hits every detector
            # Which detector goes first alternates: the first one after a frame change pays
            # for the cold caches (measured ~0.05-0.1 ms here).
            order = list(detectors.items())
            for name, detector in (order if repeat % 2 == 0 else order[::-1]):
                start = time.perf_counter()
                detector.detect(frame)
                best[name] = min(best[name], time.perf_counter() - start)
        for name in detectors:
            times[name].append(1000.0 * best[name])
    return {name: {'frames': len(t), 'repeats_per_frame': repeats,
                   'median_ms': round(float(np.median(t)), 3),
                   'p90_ms': round(float(np.percentile(t, 90)), 3),
                   'max_ms': round(float(np.max(t)), 3)} for name, t in times.items()}


# -- contact sheets --------------------------------------------------------------------------
def contact_sheet(items: list[tuple[Photo, Ball | None]], path: Path, title: str) -> None:
    """Thumbnails (labelled boxes yellow, output circle red/green) in a grid; empty -> no file."""
    if not items:
        if path.exists():
            path.unlink()
        return
    tiles = []
    for photo, ball in items[:48]:
        tile = letterbox(photo.image)
        off_x = (FRAME_W - photo.image.shape[1]) // 2
        off_y = (FRAME_H - photo.image.shape[0]) // 2
        for x0, y0, x1, y1 in photo.boxes:
            cv2.rectangle(tile, (int(x0) + off_x, int(y0) + off_y),
                          (int(x1) + off_x, int(y1) + off_y), (0, 255, 255), 1)
        if ball is not None:
            cv2.circle(tile, (int(ball.x) + off_x, int(ball.y) + off_y), max(int(ball.radius), 2),
                       (0, 0, 255) if ball.close else (0, 255, 0), 1)
        cv2.putText(tile, photo.file[:34], (2, 236), cv2.FONT_HERSHEY_SIMPLEX, 0.33,
                    (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    columns = 6
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    sheet = np.vstack(rows)
    header = np.zeros((24, sheet.shape[1], 3), np.uint8)
    cv2.putText(header, title, (4, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1,
                cv2.LINE_AA)
    cv2.imwrite(str(path), np.vstack([header, sheet]))


# -- main ------------------------------------------------------------------------------------
def markdown(report: dict) -> str:
    lines = [f'Real photos, split "{report["split"]}" (HSV limits from the first 30 % of each '
             'source; time per letterboxed 320x240 frame, one OpenCV thread)', '',
             '| source | detector | rate | rate, untagged | FP/output | on negatives '
             '| median err px | close agrees | time median / p90 / max ms |',
             '|---|---|---|---|---|---|---|---|---|']
    for source, entry in report['sources'].items():
        for name in DETECTORS:
            s = entry['detectors'][name]
            t = entry['timing'][name]
            plain = s['rate_by_tag'].get('plain', {}).get('rate')
            lines.append(
                f'| {source} | {name} | {s["detection_rate"]} | {plain} | '
                f'{s["false_positives_per_output"]} | {s["detections_on_negatives"]}/'
                f'{s["images_without_ball"]} | {s["median_centre_error_px"]} | '
                f'{s["close_flag_agreement"]} | {t["median_ms"]} / {t["p90_ms"]} / '
                f'{t["max_ms"]} |')
    tags = sorted({tag for e in report['sources'].values()
                   for tag in e['detectors']['ours']['rate_by_tag']})
    lines += ['', 'Detection rate by hard-case tag (ours / bare; images)', '',
              '| tag | ' + ' | '.join(report['sources']) + ' |',
              '|---|' + '---|' * len(report['sources'])]
    for tag in tags:
        cells = []
        for entry in report['sources'].values():
            ours = entry['detectors']['ours']['rate_by_tag'].get(tag)
            bare = entry['detectors']['bare']['rate_by_tag'].get(tag)
            cells.append('-' if ours is None else
                         f'{ours["rate"]:.2f} / {bare["rate"]:.2f} ({ours["images"]})')
        lines.append(f'| {tag} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def write_test_limits(limits: dict[str, dict[str, int]]) -> None:
    """Save the calibrated limits for test/core/test_detection_real.py (the photos it uses are a
    committed subset; their limits must be the ones calibrated on the whole calibration split)."""
    TEST_LIMITS.write_text(json.dumps({
        'note': 'HSV limits and min_chroma per source, written by python '
                'bench/bench_detector_real.py --write-test-limits: the calibration rule of '
                'follower_core.color_calibration (tolerance 0, hue margin 0) on the labelled '
                'balls of the first 30 % of each source of the 392-photo development set',
        'limits': limits}, indent=1) + '\n')
    print(f'saved {TEST_LIMITS}')


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--stills', type=Path, default=STILLS)
    parser.add_argument('--split', choices=('all', 'dev', 'held', 'test'), default='all',
                        help='measured images to report: dev, held or both (all)')
    parser.add_argument('--repeats', type=int, default=4,
                        help='timed runs per detector and frame (even: each goes first as often)')
    parser.add_argument('--sheets', action='store_true', default=True)
    parser.add_argument('--no-sheets', dest='sheets', action='store_false')
    parser.add_argument('--output', type=Path,
                        help='JSON to write (default bench/results/detector_real_<split>.json)')
    parser.add_argument('--write-test-limits', action='store_true',
                        help=f'write the calibrated limits to {TEST_LIMITS.relative_to(ROOT)} '
                             'and stop (no measurement)')
    args = parser.parse_args(argv)
    if args.output is None:
        args.output = RESULTS / f'detector_real_{args.split}.json'
    cv2.setNumThreads(1)
    photos = load_stills(args.stills)
    sources = sorted({p.source for p in photos})
    limits = {}
    for source in sources:
        limits[source] = calibrate_source([p for p in photos if p.source == source
                                           and p.split == 'calibration'])
    if args.write_test_limits:
        write_test_limits(limits)
        return {'hsv_limits': limits}
    measured = [p for p in photos if p.split != 'calibration'
                and (args.split == 'all' or p.split == args.split)]
    report = {'machine': f'{platform.machine()}, Python {platform.python_version()}, '
                         f'OpenCV {cv2.__version__}',
              'opencv_threads': cv2.getNumThreads(), 'split': args.split,
              'protocol': 'see the docstring of bench/bench_detector_real.py',
              'stills': str(args.stills), 'sources': {}}
    for source in sources:
        subset = [p for p in measured if p.source == source]
        entry = {'hsv_limits': limits[source], 'images': len(subset),
                 'calibration_images': sum(p.source == source and p.split == 'calibration'
                                           for p in photos),
                 'detectors': {}, 'per_image': {}}
        for name, make in DETECTORS.items():
            results, misses, false = [], [], []
            for photo in subset:
                h, w = photo.image.shape[:2]
                params = DetectorParams(**limits[source], frame_width=w, frame_height=h)
                ball = make(params).detect(photo.image)
                result = evaluate(photo, ball, params.close_radius_px)
                results.append(result)
                if photo.boxes and not result['hit']:
                    misses.append((photo, ball))
                if result['false_positive']:
                    false.append((photo, ball))
            entry['detectors'][name] = summarise(results)
            entry['per_image'][name] = results
            if args.sheets and name == 'ours':
                stem = f'{args.split}_{source}'
                contact_sheet(misses, RESULTS / f'detector_real_misses_{stem}.png',
                              f'{source} ({args.split}): misses of ours ({len(misses)}), '
                              'labelled boxes yellow')
                contact_sheet(false, RESULTS / f'detector_real_false_{stem}.png',
                              f'{source} ({args.split}): false positives of ours '
                              f'({len(false)})')
        entry['timing'] = time_detectors(subset, limits, args.repeats)
        report['sources'][source] = entry
    table = markdown(report)
    print(table)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(report, indent=1) + '\n')
    args.output.with_suffix('.md').write_text(table + '\n')
    print(f'\nsaved {args.output} and {args.output.with_suffix(".md")}')
    return report


if __name__ == '__main__':
    main()
