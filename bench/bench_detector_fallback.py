"""A fallback search in a wider band when the strict search outputs nothing (issue 9).

The verifier study (``bench_detector_verifier.py``, ``oracle``) showed that 4 of the 6 tennis
dev misses and the RoboCup dev misses have no ball candidate at all: the calibrated band
leaves too little of the ball. Idea measured here: when ``detect()`` of the whole frame (not a
region-of-interest search of the tracker) finds nothing, search the frame once more with a
wider band, and accept a circle only with stronger evidence than usual. Each variant is a
subclass of the library's ``BallDetector`` defined here (the library untouched):

* **band**: ``grow`` = the detector's growth band (hue +-``grow_hue_margin``, ``s_min`` x
  ``grow_s_factor``, ``v_min`` x ``grow_v_factor``); ``half`` = half-way to it (hue
  +-``grow_hue_margin`` / 2, ``s_min`` and ``v_min`` x (1 + factor) / 2).
* **regrow**: whether the fallback's blobs may grow further (its own growth band, derived from
  the wider band by the same rule) or are judged as the wider band's mask gives them.
* **gates** on a fallback circle, besides ``min_score`` / ``min_outline`` / ``min_chroma``
  (inherited): a clean disc (fill >= ``min_fill``, outline >= ``CLEAN_OUTLINE`` 0.9), at most
  ``max_surround`` of the surround test's 96 points (1.5 and 2 radii) in the wider band before
  the opening, and a radius of at least ``min_r`` px (``_r4``); or, instead of the clean
  disc, a score (fill x outline) of at least 0.5 / 0.6 (``_score0.5`` / ``_score0.6``);
  ``_ungated``: no extra gate.
* **cost bounds** of the fallback's own search: ``_minr4`` (its ``min_radius`` 4: smaller blobs
  are not examined at all), ``_c2`` (``max_candidates`` 2), ``_h1`` / ``_h0`` (``max_hough``
  1 / 0).
* ``_photos_only``: not in the tracker's searches (which pass ``outline_fit=True``): only a
  single ``detect()`` of a still photo searches again.

The fallback reuses the strict search's HSV image. Measured on the **calibration and dev**
splits of the three sources of ``../shared/reference/real_stills`` only (the held photos are
not even read: ``load_stills(..., splits=...)`` skips them), with the protocol of
``bench_detector_real.py`` (limits from the calibration split): hits, outputs on photos
without a ball, and the time per letterboxed 320x240 frame on one OpenCV thread next to the
bare Fig. 2 pipeline (dev, interleaved, fastest of ``--repeats``); and the four clips of
``real_video/`` tracked as ``calibrate_color`` evaluates them (the fallback then runs in the
tracker's whole-frame searches only). ``time_floors_met_in_runs``: in how many of the timing
runs the floors (median <= 1.2x bare, p90 <= bare p90, max < 10 ms) held per source.

Usage: python bench/bench_detector_fallback.py [--repeats 4] [--timing-runs 1] [--no-clips]
       [--only VARIANT ...] [--time VARIANT ...]
       python bench/bench_detector_fallback.py --sim-tests base VARIANT ...   (adds the failures
       of the simulator tests, test/core/test_detection*.py, test_tracking.py and
       test_closed_loop.py, run with each variant in place of the library's detector)
Saves bench/results/detector_fallback.json.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))
sys.path.insert(0, str(ROOT / 'follower_perception'))
sys.path.insert(0, str(ROOT / 'bench'))

import bench_calibration_video as video  # noqa: E402
import bench_detector_real as real  # noqa: E402
from bench_detector_dropped import clip_figures  # noqa: E402
from follower_core import detection as det  # noqa: E402
from follower_core.detection import BallDetector, DetectorParams  # noqa: E402
from follower_core.detection_baseline import BareFig2  # noqa: E402
from follower_core.tracking import BallTracker  # noqa: E402


class _Wide(BallDetector):
    """The fallback's search: the detector in the wider band, its circles gated harder."""

    max_surround = 1.0
    min_r = 0.0
    clean = True
    min_fallback_score = 0.0
    _raw: np.ndarray | None = None

    _given_hsv: np.ndarray | None = None

    def search(self, frame: np.ndarray, hsv: np.ndarray | None):  # type: ignore[no-untyped-def]
        """The fallback search of a frame, reusing the strict search's HSV image if given."""
        self._given_hsv = hsv
        try:
            return self.detect(frame)
        finally:
            self._given_hsv = None

    def _to_hsv(self, frame):  # type: ignore[no-untyped-def]
        return super()._to_hsv(frame) if self._given_hsv is None else self._given_hsv

    def _blobs(self, frame):  # type: ignore[no-untyped-def]
        found = super()._blobs(frame)
        self._raw = None if found is None else found[1]   # for the surround gate
        return found

    def _examine(self, hsv, mask, contour, box, borders):  # type: ignore[no-untyped-def]
        p = self.params
        out = []
        for c in super()._examine(hsv, mask, contour, box, borders):
            if self.clean and (c.fill < p.min_fill or c.outline < det.CLEAN_OUTLINE):
                continue
            if c.radius < self.min_r or c.score < self.min_fallback_score:
                continue
            if self.max_surround < 1.0 and self._raw is not None \
                    and det._surround(self._raw, c) > self.max_surround:
                continue
            out.append(c)
        return out


def wide_params(p: DetectorParams, band: str, regrow: bool,
                overrides: dict | None = None) -> DetectorParams:
    """The fallback's parameters: the wider band (``grow`` or ``half``), growth on or off."""
    if band == 'grow':
        margin, s_f, v_f = p.grow_hue_margin, p.grow_s_factor, p.grow_v_factor
    else:
        margin = p.grow_hue_margin // 2
        s_f, v_f = (1.0 + p.grow_s_factor) / 2, (1.0 + p.grow_v_factor) / 2
    if p.h_min <= p.h_max and p.h_max - p.h_min + 2 * margin >= 179:
        h_min, h_max = 0, 179
    else:
        h_min, h_max = (p.h_min - margin) % 180, (p.h_max + margin) % 180
    extra: dict[str, Any] = {} if regrow else dict(grow_hue_margin=0, grow_s_factor=1.0,
                                                   grow_v_factor=1.0)
    extra.update(overrides or {})
    return dataclasses.replace(p, h_min=h_min, h_max=h_max, s_min=int(p.s_min * s_f),
                               v_min=int(p.v_min * v_f), **extra)


def make_variant(name: str, band: str, regrow: bool, max_surround: float,
                 min_r: float, clean: bool = True, min_score: float = 0.0,
                 overrides: dict | None = None, in_tracker: bool = True) -> type:
    """A BallDetector subclass with a whole-frame fallback search of these settings."""

    wide_class = type(f'_Wide_{name}', (_Wide,), {
        'max_surround': max_surround, 'min_r': min_r, 'clean': clean,
        'min_fallback_score': min_score})

    class Fallback(BallDetector):
        def __init__(self, params: DetectorParams | None = None) -> None:
            super().__init__(params)
            self._wide = wide_class(wide_params(self.params, band, regrow, overrides))
            self.fallbacks = 0

        def detect(self, frame_bgr, roi=None, *, outline_fit=False):  # type: ignore
            self._hsv = None
            ball = super().detect(frame_bgr, roi, outline_fit=outline_fit)
            if ball is not None or roi is not None or (outline_fit and not in_tracker):
                return ball  # (the tracker's searches pass outline_fit=True)
            self.fallbacks += 1
            frame = det._to_frame_size(frame_bgr, self.params)
            return self._wide.search(frame, self._hsv)

        def _blobs(self, frame):  # type: ignore[no-untyped-def]
            found = super()._blobs(frame)
            if found is not None:
                self._hsv = found[0]
            return found

    Fallback.__name__ = Fallback.__qualname__ = f'Fallback_{name}'
    return Fallback


VARIANTS: dict[str, Any] = {'base': BallDetector}
for _band in ('grow', 'half'):
    for _regrow in (False, True):
        for _sur in (1.0, 0.1, 0.05):
            for _r in (0.0, 4.0):
                _name = (f'{_band}{"_regrow" if _regrow else ""}'
                         f'{"" if _sur >= 1.0 else f"_sur{_sur:g}"}{f"_r{_r:g}" if _r else ""}')
                VARIANTS[_name] = make_variant(_name, _band, _regrow, _sur, _r)
    for _regrow in (False, True):  # no extra gate: what the wider band alone would add
        _name = f'{_band}{"_regrow" if _regrow else ""}_ungated'
        VARIANTS[_name] = make_variant(_name, _band, _regrow, 1.0, 0.0, clean=False)
        for _score in (0.5, 0.6):  # a score gate instead of the clean disc
            for _sur in (1.0, 0.1):
                _name = (f'{_band}{"_regrow" if _regrow else ""}_score{_score:g}'
                         f'{"" if _sur >= 1.0 else f"_sur{_sur:g}"}_r4')
                VARIANTS[_name] = make_variant(_name, _band, _regrow, _sur, 4.0, clean=False,
                                               min_score=_score)
# Cheaper fallbacks (fewer blobs, no Hough pass), and the fallback in still photos only (not in
# the tracker's searches).
for _score in (0.5, 0.6):
    for _suffix, _over in (('_h0', dict(max_hough=0)), ('_c2', dict(max_candidates=2)),
                           ('_c2_h1', dict(max_candidates=2, max_hough=1))):
        _name = f'grow_score{_score:g}_r4{_suffix}'
        VARIANTS[_name] = make_variant(_name, 'grow', False, 1.0, 4.0, clean=False,
                                       min_score=_score, overrides=_over)
    for _suffix, _over in (('', {}), ('_c2_h1', dict(max_candidates=2, max_hough=1)),
                           ('_c2', dict(max_candidates=2)), ('_h1', dict(max_hough=1))):
        # min_radius 4 in the fallback's own parameters: smaller blobs are not examined
        _name = f'grow_score{_score:g}_minr4{_suffix}'
        VARIANTS[_name] = make_variant(_name, 'grow', False, 1.0, 4.0, clean=False,
                                       min_score=_score, overrides={'min_radius': 4, **_over})
    _name = f'grow_score{_score:g}_r4_photos_only'
    VARIANTS[_name] = make_variant(_name, 'grow', False, 1.0, 4.0, clean=False,
                                   min_score=_score, in_tracker=False)


def photo_figures(photos: list[real.Photo], limits: dict, detector_class: type) -> dict:
    out: dict[str, Any] = {}
    for source in sorted(limits):
        for split in ('calibration', 'dev'):
            results, fallbacks = [], 0
            for photo in photos:
                if photo.source != source or photo.split != split:
                    continue
                h, w = photo.image.shape[:2]
                params = DetectorParams(**limits[source], frame_width=w, frame_height=h)
                detector = detector_class(params)
                results.append(real.evaluate(photo, detector.detect(photo.image),
                                             params.close_radius_px))
                fallbacks += getattr(detector, 'fallbacks', 0)
            s = real.summarise(results)
            positives = [r for r in results if r['n_boxes']]
            plain = [r for r in positives if r['tags'] == ['plain']]
            out[f'{source}/{split}'] = {
                'hits': sum(r['hit'] for r in positives), 'balls': len(positives),
                'untagged': f"{sum(r['hit'] for r in plain)}/{len(plain)}",
                'false_outputs_on_ball_photos': sum(r['false_positive'] for r in positives),
                'on_negatives': s['detections_on_negatives'],
                'negatives': s['images_without_ball'],
                'median_centre_error_px': s['median_centre_error_px'],
                'photos_searched_again': fallbacks,
                'outputs': {r['file']: r['output'] for r in results}}
    return out


def timing(photos: list[real.Photo], limits: dict, detector_class: type,
           repeats: int) -> dict:
    """Dev photos letterboxed, the variant and the bare pipeline interleaved (the protocol of
    bench_detector_real.time_detectors)."""
    saved = dict(real.DETECTORS)
    real.DETECTORS.clear()
    real.DETECTORS.update({'ours': detector_class, 'bare': BareFig2})
    try:
        out = {}
        for source in sorted(limits):
            subset = [p for p in photos if p.source == source and p.split == 'dev']
            t = real.time_detectors(subset, limits, repeats)
            t['ratio_median'] = round(t['ours']['median_ms'] / t['bare']['median_ms'], 3)
            t['p90_ok'] = t['ours']['p90_ms'] <= t['bare']['p90_ms']
            out[source] = t
        return out
    finally:
        real.DETECTORS.clear()
        real.DETECTORS.update(saved)


def changes(base: dict, variant: dict) -> list[str]:
    """Photos whose output changed, per source/split."""
    out = []
    for key, entry in variant.items():
        for file, output in entry['outputs'].items():
            if output != base[key]['outputs'][file]:
                out.append(f'{key}/{file}: {base[key]["outputs"][file]} -> {output}')
    return out


SIM_TESTS = ['test/core/test_detection.py', 'test/core/test_detection_real.py',
             'test/core/test_tracking.py', 'test/core/test_closed_loop.py']


def sim_tests(names: list[str]) -> None:
    """The simulator and committed-photo tests with each variant in place of the library's
    detector (``bench/fallback_plugin.py``; ``base``: the library's own), the failed test ids
    added to the JSON of the last full run (its other figures untouched)."""
    import os
    import subprocess
    import xml.etree.ElementTree as ElementTree
    path = ROOT / 'bench' / 'results' / 'detector_fallback.json'
    report = json.loads(path.read_text())
    for name in names:
        xml = Path(tempfile.mkdtemp(prefix='fallback_sim_')) / 'junit.xml'
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [str(ROOT / 'bench'), os.environ.get('PYTHONPATH', '')]))
        command = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                   f'--junitxml={xml}', *SIM_TESTS]
        if name != 'base':
            env['FALLBACK_VARIANT'] = name
            command[3:3] = ['-p', 'fallback_plugin']
        subprocess.run(command, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, check=False)
        cases = ElementTree.parse(xml).getroot().iter('testcase')
        failed, total = [], 0
        for case in cases:
            total += 1
            if case.find('failure') is not None or case.find('error') is not None:
                failed.append(f"{case.get('classname')}::{case.get('name')}")
        report['variants'][name]['simulator_tests'] = {'tests': SIM_TESTS, 'run': total,
                                                       'failed': failed}
        print(f'{name:24s} simulator tests: {total - len(failed)}/{total} passed '
              f'{failed}', flush=True)
    path.write_text(json.dumps(report, indent=1) + '\n')
    print(f'saved {path}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=4)
    parser.add_argument('--timing-runs', type=int, default=1,
                        help='timing passes over the dev photos per timed variant')
    parser.add_argument('--no-clips', dest='clips', action='store_false')
    parser.add_argument('--only', nargs='*', help='variants to run (default: all)')
    parser.add_argument('--time', nargs='*', default=None,
                        help='variants to time (default: base and the variants with no new '
                        'output on a photo without a ball)')
    parser.add_argument('--sim-tests', nargs='+', metavar='VARIANT',
                        help='only run the simulator tests with these variants and add the '
                        'failures to the saved JSON')
    args = parser.parse_args()
    if args.sim_tests:
        sim_tests(args.sim_tests)
        return
    cv2.setNumThreads(1)
    photos = real.load_stills(real.STILLS, splits=('calibration', 'dev'))  # held never read
    limits = {s: real.calibrate_source([p for p in photos if p.source == s
                                        and p.split == 'calibration'])
              for s in sorted({p.source for p in photos})}
    names = args.only or list(VARIANTS)
    if 'base' not in names:
        names = ['base'] + names
    results: dict[str, Any] = {}
    for name in names:
        figures = photo_figures(photos, limits, VARIANTS[name])
        results[name] = {'photos': figures}
        if name != 'base':
            results[name]['changed'] = changes(results['base']['photos'], figures)
        summary = ' | '.join(f'{k.split("_")[0][:6]}/{k.split("/")[1][:3]} '
                             f'{v["hits"]}/{v["balls"]} neg {v["on_negatives"]}/'
                             f'{v["negatives"]} fo {v["false_outputs_on_ball_photos"]}'
                             for k, v in figures.items())
        results[name]['summary'] = summary
        print(f'{name:24s} {summary}', flush=True)
    base = results['base']['photos']
    for name in names:
        if name == 'base':
            continue
        f = results[name]['photos']
        results[name]['gain_hits'] = {k: f[k]['hits'] - base[k]['hits'] for k in f}
        results[name]['new_negative_outputs'] = {k: f[k]['on_negatives'] - base[k]['on_negatives']
                                                 for k in f}
        results[name]['no_new_negative_output'] = all(
            v <= 0 for v in results[name]['new_negative_outputs'].values())
    to_time = args.time if args.time is not None else ['base'] + [
        n for n in names if n != 'base' and results[n]['no_new_negative_output']
        and sum(results[n]['gain_hits'].values()) > 0]
    for run in range(args.timing_runs):  # runs in turn, so load bursts hit every variant
        for name in to_time:
            t_run = timing(photos, limits, VARIANTS[name], args.repeats)
            results[name].setdefault('timing_dev_runs', []).append(t_run)
            print(f'{name:24s} time {run} ' + ' | '.join(
                f'{s[:6]} {t["ours"]["median_ms"]}/{t["ours"]["p90_ms"]}/{t["ours"]["max_ms"]} '
                f'bare {t["bare"]["median_ms"]}/{t["bare"]["p90_ms"]} x{t["ratio_median"]}'
                for s, t in t_run.items()), flush=True)
    for name in to_time:
        runs = results[name]['timing_dev_runs']
        results[name]['time_floors_met_in_runs'] = {
            source: sum(r[source]['ratio_median'] <= 1.2 and r[source]['p90_ok']
                        and r[source]['ours']['max_ms'] < 10.0 for r in runs)
            for source in limits}
    if args.clips:
        tmp = Path(tempfile.mkdtemp(prefix='fallback_clips_'))
        for name in to_time:
            clips = clip_figures(list(video.VISIBILITY), VARIANTS[name], BallTracker, tmp)
            results[name]['clips'] = {c: v['1.0'] for c, v in clips.items()}
            print(f'{name:24s} clips ' + ' | '.join(
                f'{c[:14]} {v["1.0"]["found_visible"]}/{v["1.0"]["visible"]} hidden '
                f'{v["1.0"]["found_hidden"]}' for c, v in clips.items()), flush=True)
    for name in names:  # per-photo outputs are kept for base; the variants list changes
        if name != 'base':
            for entry in results[name]['photos'].values():
                entry.pop('outputs')
    report = {'machine': f'{platform.machine()}, Python {platform.python_version()}, '
                         f'OpenCV {cv2.__version__}',
              'protocol': 'see the docstring of bench/bench_detector_fallback.py; held split '
                          'not loaded', 'hsv_limits': limits, 'repeats': args.repeats,
              'timing_runs': args.timing_runs, 'timed': to_time,
              'variants': results}
    path = ROOT / 'bench' / 'results' / 'detector_fallback.json'
    path.write_text(json.dumps(report, indent=1) + '\n')
    print(f'saved {path}')


if __name__ == '__main__':
    main()
