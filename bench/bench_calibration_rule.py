"""Variants of the HSV calibration rule's percentiles, on the dev split of the real photos.

Question (issue 9: "a hue band that also takes the highlight and shadow of the ball"): does a
wider band from the same calibration pixels find more balls? Each variant (hue band
``p``..``100 - p`` percentile of the offsets, ``s_min`` and ``v_min`` percentiles) calibrates
every source from its calibration split exactly like ``bench_detector_real.py`` and is given
unchanged to ours and to the bare Fig. 2 baseline; measured on the dev split only (the held
split is not touched). Saves bench/results/calibration_rule_variants.json.

Usage: python bench/bench_calibration_rule.py
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))
sys.path.insert(0, str(ROOT / 'bench'))

import bench_detector_real as real  # noqa: E402
from follower_core.color_calibration import Circle, ball_pixels  # noqa: E402
from follower_core.detection import DetectorParams  # noqa: E402

# (hue percentile p: band p..100-p, s_min percentile, v_min percentile); the first is the rule.
VARIANTS = [(5, 10, 5), (5, 5, 2), (2, 5, 2), (5, 10, 2), (5, 5, 5)]


def limits(pixels: np.ndarray, hue_p: float, s_p: float, v_p: float) -> dict[str, int]:
    """The rule of follower_core.color_calibration.hsv_limits with other percentiles."""
    hue = pixels[:, 0].astype(np.float64)
    angle = hue * (2 * np.pi / 180)
    centre = (np.degrees(np.arctan2(np.sin(angle).mean(), np.cos(angle).mean())) / 2) % 180
    offset = (hue - centre + 90) % 180 - 90
    low = int(np.floor(centre + np.percentile(offset, hue_p))) % 180
    high = int(np.ceil(centre + np.percentile(offset, 100 - hue_p))) % 180
    return {'h_min': low, 'h_max': high, 's_min': int(np.percentile(pixels[:, 1], s_p)),
            's_max': 255, 'v_min': int(np.percentile(pixels[:, 2], v_p)), 'v_max': 255}


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()
    cv2.setNumThreads(1)
    photos = real.load_stills(real.STILLS)
    sources = sorted({p.source for p in photos})
    pixels = {}
    for source in sources:
        rng = np.random.default_rng(0)  # as follower_core.color_calibration.calibrate
        pixels[source] = np.vstack([
            ball_pixels(p.image, Circle((b[0] + b[2]) / 2, (b[1] + b[3]) / 2,
                                        min(b[2] - b[0], b[3] - b[1]) / 2), rng=rng)
            for p in photos if p.source == source and p.split == 'calibration' for b in p.boxes])
    results = []
    for variant in VARIANTS:
        row = {'hue_percentile': variant[0], 's_min_percentile': variant[1],
               'v_min_percentile': variant[2], 'sources': {}}
        for source in sources:
            lim = limits(pixels[source], *variant)
            entry = {'hsv_limits': lim}
            for name, make in real.DETECTORS.items():
                outcome = []
                for photo in photos:
                    if photo.source != source or photo.split != 'dev':
                        continue
                    h, w = photo.image.shape[:2]
                    params = DetectorParams(**lim, frame_width=w, frame_height=h)
                    outcome.append(real.evaluate(photo, make(params).detect(photo.image),
                                                 params.close_radius_px))
                summary = real.summarise(outcome)
                entry[name] = {k: summary[k] for k in (
                    'images_with_ball', 'detection_rate', 'images_without_ball',
                    'detections_on_negatives')}
            row['sources'][source] = entry
            print(f'{variant} {source}: ' + ', '.join(
                f'{n} {entry[n]["detection_rate"]} (neg {entry[n]["detections_on_negatives"]}/'
                f'{entry[n]["images_without_ball"]})' for n in real.DETECTORS), flush=True)
        results.append(row)
    out = ROOT / 'bench' / 'results' / 'calibration_rule_variants.json'
    out.write_text(json.dumps({'split': 'dev', 'variants': results}, indent=1) + '\n')
    print(f'saved {out}')


if __name__ == '__main__':
    main()
