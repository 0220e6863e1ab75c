"""Benchmark of follower_core.detection: time per 320x240 frame and the real yellow-ball video.

The video is measured frame by frame (the detector alone, as on a still) and tracked as the node
runs it (``BallTracker`` with its default parameters).

Prints and saves bench/results/detector.json and a contact sheet of annotated video frames,
bench/results/detector_yellow_video.png (paper section 5.3, Fig. 12 style).

Usage: python bench/bench_detector.py [--video PATH] [--repeats N]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))

from follower_core.detection import BallDetector, DetectorParams, annotate  # noqa: E402
from follower_core.tracking import BallTracker, TrackerParams  # noqa: E402

RESULTS = ROOT / 'bench' / 'results'


def _find_video() -> Path:
    """../shared/reference/real_video/yellow_ball_rolling.avi next to the checkout (or next to
    a worktree folder's parent)."""
    for parent in ROOT.parents:
        candidate = parent / 'shared' / 'reference' / 'real_video' / 'yellow_ball_rolling.avi'
        if candidate.is_file():
            return candidate
    return ROOT.parent / 'shared' / 'reference' / 'real_video' / 'yellow_ball_rolling.avi'


VIDEO = _find_video()
# Frames of yellow_ball_rolling.avi in which the ball is hidden behind the white occluder
# (judged by eye from the contact sheet; the rest show at least part of the ball).
HIDDEN_FRAMES = range(23, 31)


def cpu_name() -> str:
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown CPU'


def letterbox(frame: np.ndarray, width: int = 320, height: int = 240) -> np.ndarray:
    """Scale to fit width x height keeping the aspect ratio (16:9 -> 320x180), pad black.

    A centre crop of 16:9 to 4:3 would cut off the ball near the left and right edges.
    """
    scale = min(width / frame.shape[1], height / frame.shape[0])
    size = (round(frame.shape[1] * scale), round(frame.shape[0] * scale))
    small = cv2.resize(frame, size, interpolation=cv2.INTER_AREA)
    out = np.zeros((height, width, 3), np.uint8)
    top, left = (height - size[1]) // 2, (width - size[0]) // 2
    out[top:top + size[1], left:left + size[0]] = small
    return out


def read_video(path: Path) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    if not frames:
        raise SystemExit(f'could not read any frame from {path}')
    return frames


def synthetic_frames(count: int, seed: int = 0) -> list[np.ndarray]:
    """Noisy textured 320x240 frames with a shaded yellow ball at random places and sizes."""
    rng = np.random.default_rng(seed)
    frames = []
    for _ in range(count):
        frame = rng.integers(60, 160, (240, 320, 3), dtype=np.uint8)
        frame = cv2.GaussianBlur(frame, (7, 7), 2)
        x, y, radius = rng.uniform(20, 300), rng.uniform(20, 220), rng.uniform(6, 50)
        cv2.circle(frame, (int(x), int(y)), int(radius), (0, 220, 240), -1, cv2.LINE_AA)
        frames.append(frame)
    return frames


def time_detector(detector: BallDetector, frames: list[np.ndarray], repeats: int) -> dict:
    times = []
    for _ in range(repeats):
        for frame in frames:
            start = time.perf_counter()
            detector.detect(frame)
            times.append(time.perf_counter() - start)
    ms = np.array(times) * 1e3
    return {'frames': len(ms), 'mean_ms': round(float(ms.mean()), 3),
            'p95_ms': round(float(np.percentile(ms, 95)), 3),
            'max_ms': round(float(ms.max()), 3)}


def contact_sheet(images: list[np.ndarray], labels: list[str], columns: int = 6) -> np.ndarray:
    tiles = []
    for image, label in zip(images, labels):
        tile = image.copy()
        cv2.putText(tile, label, (4, 234), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                    cv2.LINE_AA)
        tiles.append(tile)
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    return np.vstack(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--video', type=Path, default=VIDEO)
    parser.add_argument('--repeats', type=int, default=5)
    args = parser.parse_args()
    cv2.setNumThreads(1)  # the figure is per core; the node runs one detection at a time
    params = DetectorParams()
    detector = BallDetector(params)

    video = [letterbox(frame) for frame in read_video(args.video)]
    detections = [detector.detect(frame) for frame in video]
    visible = [i for i in range(len(video)) if i not in HIDDEN_FRAMES]
    hidden = [i for i in range(len(video)) if i in HIDDEN_FRAMES]
    found_visible = sum(detections[i] is not None for i in visible)
    found_hidden = sum(detections[i] is not None for i in hidden)
    # As the node runs it (track: true): the same frames through BallTracker, default params.
    tracker = BallTracker(BallDetector(params), TrackerParams())
    tracked = [tracker.update(frame) for frame in video]
    results = {
        'machine': f'{cpu_name()}, {os.cpu_count()} cores (shared), {platform.machine()}, '
                   f'Python {platform.python_version()}, OpenCV {cv2.__version__}',
        'opencv_threads': 1,
        'timing_synthetic_320x240': time_detector(detector, synthetic_frames(100), args.repeats),
        'timing_yellow_video_320x240': time_detector(detector, video, args.repeats),
        'yellow_video': {
            'file': args.video.name, 'frames': len(video),
            'preprocessing': 'letterbox 960x540 -> 320x180 in a black 320x240 frame',
            'frames_ball_visible': len(visible),
            'detected_when_visible': found_visible,
            'detection_rate_visible': round(found_visible / max(len(visible), 1), 3),
            'frames_ball_hidden': len(hidden),
            'detections_when_hidden': found_hidden,
            'tracked': {'params': TrackerParams().to_dict(),
                        'detected_when_visible': sum(tracked[i] is not None for i in visible),
                        'detections_when_hidden': sum(tracked[i] is not None for i in hidden),
                        'hidden_frames_reported': [i for i in hidden
                                                   if tracked[i] is not None]},
            'per_frame': [None if b is None else
                          {'x': round(b.x, 1), 'y': round(b.y, 1), 'r': round(b.radius, 1),
                           'close': b.close, 'score': round(b.score, 3)} for b in detections],
        },
        'params': params.to_dict(),
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'detector.json').write_text(json.dumps(results, indent=2) + '\n')
    sheet = contact_sheet([annotate(f, b, params) for f, b in zip(video, detections)],
                          [f'#{i}' + (' hidden' if i in HIDDEN_FRAMES else '')
                           for i in range(len(video))])
    cv2.imwrite(str(RESULTS / 'detector_yellow_video.png'), sheet)
    summary = {k: v for k, v in results['yellow_video'].items() if k != 'per_frame'}
    print(json.dumps({'machine': results['machine'],
                      'timing_synthetic_320x240': results['timing_synthetic_320x240'],
                      'timing_yellow_video_320x240': results['timing_yellow_video_320x240'],
                      'yellow_video': summary}, indent=2))
    print(f'saved {RESULTS / "detector.json"} and {RESULTS / "detector_yellow_video.png"}')


if __name__ == '__main__':
    main()
