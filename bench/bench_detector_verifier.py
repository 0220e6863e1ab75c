"""A learned candidate verifier for the ball detector, measured across sources (issue 9).

The detector (``follower_core.detection.BallDetector``) examines up to ``max_candidates``
mask blobs per frame and ranks the circles they yield (score x visible fraction x size
discount x surround factor, chroma gate). This bench asks whether a small learned model that
re-scores those candidates from cheap features clears the floors the hand-made gates could not
(RoboCup photos without a ball, tennis rank losses), *without changing the library*: the
candidates are collected by a subclass defined here (``Collector``: the loop of
``BallDetector.detect`` without its exact pruning, so that every examined blob's circles are
seen), each candidate gets features the detector has at hand or gets from a few masked means
(all sets together ~0.13-0.17 ms per candidate in Python, saved as
``feature_us_per_candidate_median``), and a candidate is labelled positive when its centre
lies in a labelled box of its photo (centres clipped onto the frame, as ``detect`` does).

Features (per candidate; none depends on ``min_chroma``, so a caller that gives HSV limits only
gets the same verifier). ``cheap`` (18): score, fill, outline, visible fraction, log radius,
Hough flag, the surround share (96 points at 1.5 and 2 radii, band before the opening) and the
blob's box surround share, the mean H / S / V of the ball-coloured pixels of the inscribed
square relative to the calibrated band (hue position in the band, (S - s_min) / (255 - s_min),
the same for V), the CIELAB chroma and lightness of their mean colour, shading (relative V
difference of the upper and lower halves of the inscribed square), the blob's aspect and
compactness, its place in the examination order, the log of the frame's blob count.
``texture`` adds 5: the spread of H, S and V inside, the CIELAB difference between the inside's
mean colour and the surround points' mean colour, and centre-minus-mean V (a sphere's
highlight). ``patch`` adds a 6x6 grey patch of the square of 1.5 radii around the centre
(zero mean, unit spread; 36 values): the "tiny patch CNN" in its smallest form, a linear or
one-hidden-layer model on the pixels.

Synthetic training photos (``_erased`` variants): every calibration photo of a training source
with its labelled balls inpainted (``cv2.inpaint``), i.e. photos without a ball from the
calibration split's backgrounds (the calibration split has none of its own).

Models: L2-regularised logistic regression (Newton steps, numpy, standardised features) or a
one-hidden-layer MLP (8 tanh units, full-batch Adam, seed ``SEED``); each training source's
candidates weigh the same in total, positives and negatives the same within a source.
Choice (``choose``): ``veto`` keeps the detector's choice and drops it below the threshold;
``rerank`` reports the candidate with the highest probability; ``rank_x_p`` the highest rank x
probability; the candidate must pass the threshold. Threshold rules (``choose_threshold``, on
out-of-fold probabilities of the training photos only, 5 folds): ``utility`` maximises, summed
over the training sources, (hits - false outputs) / photos; ``no_loss`` is the highest that
finds as many training balls as the detector; ``none`` is 0 (re-ranking only).

Protocols (the held split is never loaded):

* **LOSO** (leave one source out): train on the calibration + dev photos of two sources,
  measure the third source's dev split; all three reported.
* **in-source**: train on the calibration photos of all three sources, measure every dev split.

HSV limits are always each source's own calibration rule (``bench_detector_real``). Both with
the calibrated ``min_chroma`` (``calibrated_chroma``, as the real-photo bench runs) and with HSV
limits only (``hsv_only``: ``min_chroma`` 0, how external judges call the detector). Also per
configuration: ``oracle`` (what a perfect verifier could reach: a ball wherever a collected
candidate lies in a box), ``no_loss_and_fewer_negatives`` (the variants that lose no dev ball
in either protocol and leave fewer photos without a ball with an output in both), the fewest
negatives each protocol reached and at what cost, and the feature time per candidate.

Usage: python bench/bench_detector_verifier.py [--stills DIR] [--output JSON]  (6 min, one core)
Saves bench/results/detector_verifier.json.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src'))
sys.path.insert(0, str(ROOT / 'bench'))

import bench_detector_real as real  # noqa: E402
from follower_core import detection as det  # noqa: E402
from follower_core.detection import BallDetector, DetectorParams  # noqa: E402

RESULTS = ROOT / 'bench' / 'results'
SEED = 9
# (model, how the verifier chooses, threshold rule): see choose() and choose_threshold().
VARIANTS = [(kind, mode, rule) for kind in ('logreg', 'mlp')
            for mode, rule in (('veto', 'utility'), ('veto', 'no_loss'), ('rerank', 'none'),
                               ('rerank', 'utility'), ('rerank', 'no_loss'),
                               ('rank_x_p', 'utility'))]
FEATURES = ('score', 'fill', 'outline', 'visible', 'log_radius', 'hough', 'surround',
            'box_surround', 'hue_pos', 'sat_rel', 'val_rel', 'chroma', 'lightness', 'shading',
            'aspect', 'compact', 'order', 'log_blobs')
TEXTURE = ('h_std', 's_std', 'v_std', 'ring_de', 'radial')
PATCH = tuple(f'p{i}' for i in range(36))
FEATURE_SETS = {'cheap': FEATURES, 'texture': FEATURES + TEXTURE,
                'patch': FEATURES + TEXTURE + PATCH}
ALL_FEATURES = FEATURES + TEXTURE + PATCH
FEATURE_TIMES: list[float] = []  # s per candidate, all feature sets at once


class Collector(BallDetector):
    """The detector's candidate loop, every examined blob's circles kept with features."""

    def candidates(self, frame_bgr: np.ndarray) -> tuple[list[dict], int | None]:
        """(candidates, index of the one ``detect`` reports or None)."""
        params = self.params
        self._outline_fit = False
        frame = det._to_frame_size(frame_bgr, params)
        blobs = self._blobs(frame)
        if blobs is None:
            return [], None
        hsv, raw, mask, contours, boxes, order = blobs
        height, width = frame.shape[:2]
        # The blob's own surround share (a feature), as _blobs measured it for the order.
        box_sur = ({i: det._box_surround(raw, boxes[i]) for i in order}
                   if params.surround_power > 0.0 and len(order) > 1 else {})
        borders = (True, True, True, True)
        self._hough_budget = params.max_hough
        self._extent = (width, height)
        found: list[dict] = []
        best, best_rank = None, -1.0
        for place, index in enumerate(order):
            x, y, w, h = boxes[index]
            area = cv2.contourArea(contours[index]) + 0.5 * len(contours[index])
            # detect() skips a blob none of whose circles can outrank the best so far (exact
            # pruning). Examined here all the same, on a Hough budget given back afterwards,
            # so the detector's own choice, and its budget, stay exactly as in detect().
            pruned = best is not None and det._rank_bound(boxes[index]) <= best_rank
            budget = self._hough_budget
            examined = self._examine(hsv, mask, contours[index], boxes[index], borders)
            if pruned:
                self._hough_budget = budget
            for c in examined:
                if c.score < params.min_score:
                    continue
                sur = det._surround(raw, c)
                rank = det._rank(c) * (det._surround_factor(sur, params.surround_power)
                                       if params.surround_power > 0.0 else 1.0)
                chroma_ok = params.min_chroma <= 0.0 or \
                    det._chroma(frame, mask, c) >= params.min_chroma
                start = time.perf_counter()
                f = features(frame, hsv, mask, c, params)
                FEATURE_TIMES.append(time.perf_counter() - start)
                f.update(surround=sur, box_surround=box_sur.get(index, 0.0),
                         aspect=min(w, h) / max(w, h),
                         compact=min(1.0, area / (0.25 * np.pi * max(w, h) ** 2)),
                         order=place / max(params.max_candidates - 1, 1),
                         log_blobs=math.log1p(len(contours)))
                found.append({'x': float(np.clip(c.x, 0.0, width - 1)),  # as detect() does
                              'y': float(np.clip(c.y, 0.0, height - 1)),
                              'radius': c.radius, 'rank': rank,
                              'chroma_ok': chroma_ok, 'pruned': pruned,
                              'all': [f[k] for k in ALL_FEATURES]})
                if chroma_ok and rank > best_rank and not pruned:
                    best, best_rank = len(found) - 1, rank
        return found, best


def features(frame: np.ndarray, hsv: np.ndarray, mask: np.ndarray, c, params) -> dict:
    """The per-candidate colour features: masked means and deviations, a one-pixel Lab
    conversion; ``texture`` and ``patch`` (feature sets beyond ``cheap``) a few more."""
    height, width = mask.shape
    half = max(0.7 * c.radius, 1.0)
    x0, x1 = max(int(c.x - half + 0.5), 0), min(int(c.x + half + 0.5) + 1, width)
    y0, y1 = max(int(c.y - half + 0.5), 0), min(int(c.y + half + 0.5) + 1, height)
    out = {'score': c.score, 'fill': c.fill, 'outline': c.outline, 'visible': c.visible,
           'log_radius': math.log(max(c.radius, 1.0)), 'hough': float(c.hough)}
    # A 6x6 grey patch of the square of 1.5 radii around the centre, zero mean, unit spread.
    side = max(3.0 * c.radius, 3.0)
    grey = cv2.cvtColor(cv2.getRectSubPix(frame, (max(int(side), 3),) * 2, (c.x, c.y)),
                        cv2.COLOR_BGR2GRAY)
    patch = cv2.resize(grey, (6, 6), interpolation=cv2.INTER_AREA).astype(float).ravel()
    patch = (patch - patch.mean()) / (patch.std() + 4.0)
    out.update({f'p{i}': float(v) for i, v in enumerate(patch)})
    inside = mask[y0:y1, x0:x1] if x1 > x0 and y1 > y0 else None
    if inside is None or not cv2.countNonZero(inside):
        out.update(hue_pos=0.5, sat_rel=0.0, val_rel=0.0, chroma=0.0, lightness=0.5,
                   shading=0.0, h_std=0.0, s_std=0.0, v_std=0.0, ring_de=0.0, radial=0.0)
        return out
    mean, std = cv2.meanStdDev(hsv[y0:y1, x0:x1], mask=inside)
    h, s, v = mean.ravel()
    b, g, r, _ = cv2.mean(frame[y0:y1, x0:x1], mask=inside)
    lab = cv2.cvtColor(np.array([[[b + 0.5, g + 0.5, r + 0.5]]], np.uint8),
                       cv2.COLOR_BGR2LAB)[0, 0].astype(float)
    span = (params.h_max - params.h_min) % 180 or 1
    hue_pos = ((h - params.h_min) % 180) / span
    if hue_pos > 1.5:  # below h_min (wrapped)
        hue_pos -= 180.0 / span
    mid = (y0 + y1) // 2
    top = cv2.mean(hsv[y0:mid, x0:x1, 2])[0] if mid > y0 else v
    bottom = cv2.mean(hsv[mid:y1, x0:x1, 2])[0] if y1 > mid else v
    # Colour difference to the surroundings (the surround test's 96 points, in the frame).
    pts = np.floor(det._SURROUND_UNITS * c.radius + (c.x + 0.5, c.y + 0.5)).astype(np.intp)
    ok = (pts[:, 0] >= 0) & (pts[:, 0] < width) & (pts[:, 1] >= 0) & (pts[:, 1] < height)
    if ok.any():
        ring = frame[pts[ok, 1], pts[ok, 0]].mean(0)
        ring_lab = cv2.cvtColor(np.array([[ring + 0.5]], np.uint8),
                                cv2.COLOR_BGR2LAB)[0, 0].astype(float)
        ring_de = float(np.linalg.norm(lab - ring_lab)) / 100.0
    else:
        ring_de = 0.0
    q = max(int(0.35 * c.radius + 0.5), 0)
    cx, cy = int(c.x + 0.5), int(c.y + 0.5)
    core = hsv[max(cy - q, 0):cy + q + 1, max(cx - q, 0):cx + q + 1, 2]
    radial = (float(core.mean()) - v) / 255.0 if core.size else 0.0
    out.update(hue_pos=hue_pos, sat_rel=(s - params.s_min) / max(255 - params.s_min, 1),
               val_rel=(v - params.v_min) / max(255 - params.v_min, 1),
               chroma=math.hypot(lab[1] - 128, lab[2] - 128) / 100.0,
               lightness=lab[0] / 255.0,
               shading=(top - bottom) / max(top + bottom, 1.0),
               h_std=float(std[0, 0]) / span, s_std=float(std[1, 0]) / 255.0,
               v_std=float(std[2, 0]) / 255.0, ring_de=ring_de, radial=radial)
    return out


# -- data ------------------------------------------------------------------------------------
def erased(photo: real.Photo) -> real.Photo:
    """A synthetic photo without a ball: the calibration photo with every labelled box (grown
    by a quarter and 2 px) inpainted from its surroundings (cv2.inpaint, Telea)."""
    hole = np.zeros(photo.image.shape[:2], np.uint8)
    for x0, y0, x1, y1 in photo.boxes:
        gx, gy = 0.25 * (x1 - x0) + 2, 0.25 * (y1 - y0) + 2
        corner = (int(np.ceil(x1 + gx)), int(np.ceil(y1 + gy)))
        cv2.rectangle(hole, (int(x0 - gx), int(y0 - gy)), corner, 255, -1)
    out = real.Photo(photo.source, photo.file, ['erased'], [],
                     cv2.inpaint(photo.image, hole, 3, cv2.INPAINT_TELEA), photo.split)
    out.synthetic = True  # type: ignore[attr-defined]
    return out


def collect(photos: list[real.Photo], limits: dict, hsv_only: bool) -> list[dict]:
    """Per photo: its candidates (features, label) and the detector's own choice."""
    rows = []
    for photo in photos:
        h, w = photo.image.shape[:2]
        lim = dict(limits[photo.source])
        if hsv_only:
            lim.pop('min_chroma', None)
        params = DetectorParams(**lim, frame_width=w, frame_height=h)
        found, best = Collector(params).candidates(photo.image)
        ball = BallDetector(params).detect(photo.image)
        for c in found:
            c['label'] = any(real.in_box(c['x'], c['y'], b) for b in photo.boxes)
        rows.append({'source': photo.source, 'file': photo.file, 'split': photo.split,
                     'tags': photo.tags, 'n_boxes': len(photo.boxes), 'cands': found,
                     'synthetic': getattr(photo, 'synthetic', False),
                     'best': best, 'detect': None if ball is None else (ball.x, ball.y),
                     'detect_hit': ball is not None and any(real.in_box(ball.x, ball.y, b)
                                                            for b in photo.boxes)})
    return rows


# -- models ----------------------------------------------------------------------------------
class LogReg:
    """L2 logistic regression on standardised features, Newton steps (deterministic)."""

    def __init__(self, l2: float = 1.0) -> None:
        self.l2 = l2

    def fit(self, x: np.ndarray, y: np.ndarray, weight: np.ndarray) -> 'LogReg':
        self.mean, self.std = x.mean(0), x.std(0) + 1e-6
        z = np.column_stack([(x - self.mean) / self.std, np.ones(len(x))])
        w = np.zeros(z.shape[1])
        reg = self.l2 * np.eye(z.shape[1])
        reg[-1, -1] = 0.0
        for _ in range(50):
            p = 1.0 / (1.0 + np.exp(-z @ w))
            grad = z.T @ (weight * (p - y)) + reg @ w
            hess = (z * (weight * p * (1 - p))[:, None]).T @ z + reg
            step = np.linalg.solve(hess, grad)
            w -= step
            if np.abs(step).max() < 1e-8:
                break
        self.w = w
        return self

    def prob(self, x: np.ndarray) -> np.ndarray:
        z = np.column_stack([(x - self.mean) / self.std, np.ones(len(x))])
        return 1.0 / (1.0 + np.exp(-z @ self.w))


class MLP:
    """One hidden layer of tanh units, full-batch Adam on the weighted log loss."""

    def __init__(self, hidden: int = 8, l2: float = 1e-3, steps: int = 3000) -> None:
        self.hidden, self.l2, self.steps = hidden, l2, steps

    def fit(self, x: np.ndarray, y: np.ndarray, weight: np.ndarray) -> 'MLP':
        rng = np.random.default_rng(SEED)
        self.mean, self.std = x.mean(0), x.std(0) + 1e-6
        z = (x - self.mean) / self.std
        n, d = z.shape
        params = [rng.normal(0, 1 / math.sqrt(d), (d, self.hidden)), np.zeros(self.hidden),
                  rng.normal(0, 1 / math.sqrt(self.hidden), self.hidden), np.zeros(1)]
        m = [np.zeros_like(p) for p in params]
        v = [np.zeros_like(p) for p in params]
        wsum = weight.sum()
        for t in range(1, self.steps + 1):
            a = np.tanh(z @ params[0] + params[1])
            p = 1.0 / (1.0 + np.exp(-(a @ params[2] + params[3])))
            g_out = weight * (p - y) / wsum
            grads = [None, None, a.T @ g_out + self.l2 * params[2], np.array([g_out.sum()])]
            g_a = np.outer(g_out, params[2]) * (1 - a * a)
            grads[0] = z.T @ g_a + self.l2 * params[0]
            grads[1] = g_a.sum(0)
            for i, g in enumerate(grads):
                m[i] = 0.9 * m[i] + 0.1 * g
                v[i] = 0.999 * v[i] + 0.001 * g * g
                step = np.sqrt(v[i] / (1 - 0.999 ** t)) + 1e-8
                params[i] -= 0.01 * (m[i] / (1 - 0.9 ** t)) / step
        self.params = params
        return self

    def prob(self, x: np.ndarray) -> np.ndarray:
        a = np.tanh((x - self.mean) / self.std @ self.params[0] + self.params[1])
        return 1.0 / (1.0 + np.exp(-(a @ self.params[2] + self.params[3])))


def use_features(rows: list[dict], name: str) -> None:
    """Set every candidate's model input ``f`` to the columns of one feature set."""
    columns = [ALL_FEATURES.index(k) for k in FEATURE_SETS[name]]
    for row in rows:
        for c in row['cands']:
            c['f'] = [c['all'][i] for i in columns]


def train(rows: list[dict], kind: str):
    """A model on the candidates of these photos; each source's candidates weigh the same in
    total, and within a source positives and negatives weigh the same."""
    xs, ys, ws = [], [], []
    by_source = defaultdict(list)
    for row in rows:
        for c in row['cands']:
            by_source[row['source']].append(c)
    for cands in by_source.values():
        labels = np.array([c['label'] for c in cands], float)
        n_pos, n_neg = labels.sum(), len(labels) - labels.sum()
        weight = np.where(labels > 0, 0.5 / max(n_pos, 1), 0.5 / max(n_neg, 1))
        xs.append(np.array([c['f'] for c in cands]))
        ys.append(labels)
        ws.append(weight * 100.0)
    model = LogReg() if kind == 'logreg' else MLP()
    return model.fit(np.concatenate(xs), np.concatenate(ys), np.concatenate(ws))


# -- choice and evaluation -------------------------------------------------------------------
def choose(row: dict, probs: np.ndarray, mode: str, threshold: float) -> int | None:
    """Which candidate the verified detector reports (index) or None."""
    usable = [i for i, c in enumerate(row['cands']) if c['chroma_ok']]
    if not usable:
        return None
    if mode == 'veto':
        best = row['best']
        return best if best is not None and probs[best] >= threshold else None
    if mode == 'rerank':
        i = max(usable, key=lambda k: probs[k])
    else:  # 'rank_x_p': the detector's rank times the probability
        i = max(usable, key=lambda k: row['cands'][k]['rank'] * probs[k])
    return i if probs[i] >= threshold else None


def outcome(row: dict, index: int | None) -> str:
    if index is None:
        return 'none'
    return 'hit' if row['cands'][index]['label'] else 'false'


def figures(rows: list[dict], picks: list[int | None]) -> dict:
    pos = [(r, p) for r, p in zip(rows, picks) if r['n_boxes']]
    neg = [(r, p) for r, p in zip(rows, picks) if not r['n_boxes']]
    plain = [(r, p) for r, p in pos if 'plain' in r['tags']]
    outputs = [(r, p) for r, p in zip(rows, picks) if p is not None]
    return {
        'balls': len(pos), 'hits': sum(outcome(r, p) == 'hit' for r, p in pos),
        'rate': round(sum(outcome(r, p) == 'hit' for r, p in pos) / len(pos), 3),
        'untagged': f"{sum(outcome(r, p) == 'hit' for r, p in plain)}/{len(plain)}",
        'negatives_detected': f'{sum(p is not None for _, p in neg)}/{len(neg)}',
        'false_per_output': round(sum(outcome(r, p) == 'false' for r, p in outputs)
                                  / max(len(outputs), 1), 3)}


def probs_of(model, row: dict) -> np.ndarray:
    if not row['cands']:
        return np.zeros(0)
    return model.prob(np.array([c['f'] for c in row['cands']]))


def utility(rows: list[dict], probs: list[np.ndarray], mode: str, t: float) -> float:
    """Summed over sources: (hits - false outputs) / photos, the false outputs on photos with
    and without a ball alike (a wrong ball costs what a found ball gains)."""
    total = 0.0
    for s in sorted({r['source'] for r in rows}):
        sub = [(r, p) for r, p in zip(rows, probs) if r['source'] == s]
        outs = [outcome(r, choose(r, p, mode, t)) for r, p in sub]
        total += (outs.count('hit') - outs.count('false')) / len(sub)
    return total


def oof_probs(rows: list[dict], kind: str, folds: int = 5) -> list[np.ndarray]:
    """Out-of-fold probabilities of the training photos (photo i in fold i % folds; a
    synthetic photo in its original's fold), so the threshold is not chosen on fitted data."""
    fold = {}
    for i, r in enumerate(r for r in rows if not r.get('synthetic')):
        fold[(r['source'], r['file'])] = i % folds
    key = [fold.get((r['source'], r['file']), 0) for r in rows]
    out: list[np.ndarray] = [np.zeros(0)] * len(rows)
    for k in range(folds):
        model = train([r for r, f in zip(rows, key) if f != k], kind)
        for i, (r, f) in enumerate(zip(rows, key)):
            if f == k:
                out[i] = probs_of(model, r)
    return out


def choose_threshold(rows: list[dict], kind: str, mode: str, rule: str) -> float:
    """On the training photos only (out-of-fold probabilities). ``utility``: the threshold with
    the best ``utility`` (ties: the lowest, which loses the fewest balls); ``no_loss``: the
    highest that finds as many training balls as the detector's own choice; ``none``: 0 (the
    verifier only re-ranks, or in ``veto`` mode changes nothing)."""
    if rule == 'none':
        return 0.0
    probs = oof_probs(rows, kind)
    every = np.concatenate([p for p in probs if len(p)] + [np.zeros(1)])
    grid = np.unique(np.quantile(every, np.linspace(0.0, 1.0, 201)))
    thresholds = np.concatenate([[0.0], (grid[:-1] + grid[1:]) / 2])
    if rule == 'no_loss':
        own = sum(outcome(r, r['best']) == 'hit' for r in rows)
        best_t = 0.0
        for t in thresholds:
            if sum(outcome(r, choose(r, p, mode, t)) == 'hit' for r, p in zip(rows, probs)) \
                    >= own:
                best_t = max(best_t, float(t))
        return best_t
    best_t, best_u = 0.0, -np.inf
    for t in thresholds:
        u = utility(rows, probs, mode, t)
        if u > best_u + 1e-9:
            best_t, best_u = float(t), u
    return best_t


def run_protocol(train_rows: list[dict], tests: dict[str, list[dict]], kind: str,
                 mode: str, rule: str) -> dict:
    """Train on ``train_rows``, choose the threshold on them, measure each test group."""
    model = train(train_rows, kind)
    threshold = choose_threshold(train_rows, kind, mode, rule)
    out = {}
    for name, test_rows in tests.items():
        picks = [choose(r, probs_of(model, r), mode, threshold) for r in test_rows]
        base = [r['best'] for r in test_rows]
        changed = [{'file': r['file'], 'tags': r['tags'], 'detector': outcome(r, b),
                    'verified': outcome(r, p)}
                   for r, p, b in zip(test_rows, picks, base) if outcome(r, p) != outcome(r, b)]
        out[name] = {'threshold': round(threshold, 4), 'detector': figures(test_rows, base),
                     'verified': figures(test_rows, picks), 'changed_photos': changed,
                     'train_photos': len(train_rows),
                     'train_candidates': sum(len(r['cands']) for r in train_rows)}
    return out


def separation(rows: list[dict]) -> dict:
    """Per source: feature medians of positive and negative candidates (what the model sees)."""
    out = {}
    use_features(rows, 'texture')
    names = FEATURE_SETS['texture']
    for s in sorted({r['source'] for r in rows}):
        cands = [c for r in rows if r['source'] == s for c in r['cands']]
        pos = np.array([c['f'] for c in cands if c['label']])
        neg = np.array([c['f'] for c in cands if not c['label']])
        out[s] = {'positives': len(pos), 'negatives': len(neg),
                  'median_pos': (dict(zip(names, np.round(np.median(pos, 0), 3).tolist()))
                                 if len(pos) else None),
                  'median_neg': (dict(zip(names, np.round(np.median(neg, 0), 3).tolist()))
                                 if len(neg) else None)}
    return out


def oracle(rows: list[dict]) -> dict:
    """What a perfect verifier could reach on the dev split: a ball found wherever one of the
    collected candidates lies in a box, no output where none does."""
    out = {}
    for s in sorted({r['source'] for r in rows}):
        dev = [r for r in rows if r['source'] == s and r['split'] == 'dev' and r['n_boxes']]
        out[s] = {'balls': len(dev),
                  'detector_hits': sum(outcome(r, r['best']) == 'hit' for r in dev),
                  'oracle_hits': sum(any(c['label'] for c in r['cands']) for r in dev),
                  'misses_without_any_candidate': [r['file'] for r in dev if not r['cands']],
                  'misses_without_a_ball_candidate': [
                      r['file'] for r in dev if r['cands']
                      and not any(c['label'] for c in r['cands'])]}
    return out


def trade_offs(results: dict, sources: list[str]) -> dict:
    """Which variants help without a cost, and the fewest negatives reached at what cost."""
    def totals(entry: dict, proto: str) -> tuple[int, int, int]:
        lost = sum(entry[proto][s]['detector']['hits'] - entry[proto][s]['verified']['hits']
                   for s in sources)
        negs = [int(entry[proto][s][k]['negatives_detected'].split('/')[0])
                for s in sources for k in ('detector', 'verified')]
        return lost, sum(negs[0::2]), sum(negs[1::2])

    clean = []
    fewest = {}
    for name, entry in results.items():
        t = {proto: totals(entry, proto) for proto in ('loso', 'in_source')}
        if all(lost <= 0 and after < before for lost, before, after in t.values()):
            clean.append(name)
        for proto, (lost, before, after) in t.items():
            if proto not in fewest or (after, lost) < (fewest[proto]['negatives_detected'],
                                                       fewest[proto]['balls_lost']):
                fewest[proto] = {'variant': name, 'negatives_detected': after,
                                 'negatives_detected_by_detector': before, 'balls_lost': lost,
                                 'summary': entry['summary']}
    return {'no_loss_and_fewer_negatives': clean, 'fewest_negatives': fewest}


def summary_line(entry: dict, sources: list[str]) -> str:
    """One line: per protocol and source, hits and detections on photos without a ball,
    detector -> verified."""
    parts = []
    for proto in ('loso', 'in_source'):
        cells = []
        for s in sources:
            e = entry[proto][s]
            d, v = e['detector'], e['verified']
            cells.append(f"{s[:5]} {d['hits']}->{v['hits']}/{v['balls']} "
                         f"u{d['untagged']}->{v['untagged']} "
                         f"neg{d['negatives_detected']}->{v['negatives_detected']}")
        parts.append(f'{proto}: ' + '; '.join(cells))
    return ' | '.join(parts)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--stills', type=Path, default=real.STILLS)
    parser.add_argument('--output', type=Path, default=RESULTS / 'detector_verifier.json')
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    photos = real.load_stills(args.stills, splits=('calibration', 'dev'))  # held never read
    sources = sorted({p.source for p in photos})
    limits = {s: real.calibrate_source([p for p in photos if p.source == s
                                        and p.split == 'calibration']) for s in sources}
    report = {'protocol': 'see the docstring of bench/bench_detector_verifier.py; held split '
                          'never loaded', 'feature_sets': FEATURE_SETS, 'limits': limits,
              'runs': {}}
    for hsv_only in (False, True):
        FEATURE_TIMES.clear()
        start = time.perf_counter()
        rows = collect(photos + [erased(p) for p in photos if p.split == 'calibration'],
                       limits, hsv_only)
        agree = sum((r['best'] is None) == (r['detect'] is None) and (
            r['best'] is None or math.hypot(r['cands'][r['best']]['x'] - r['detect'][0],
                                            r['cands'][r['best']]['y'] - r['detect'][1]) < 0.01)
            for r in rows if not r['synthetic'])
        key = 'hsv_only' if hsv_only else 'calibrated_chroma'
        report['runs'][key] = run = {
            'collect_s': round(time.perf_counter() - start, 1),
            'feature_us_per_candidate_median': round(1e6 * float(np.median(FEATURE_TIMES)), 1),
            'candidates_per_photo_mean': round(float(np.mean(
                [len(r['cands']) for r in rows if not r['synthetic']])), 2),
            'detector_choice_reproduced': f'{agree}/{len(photos)}',
            'separation': separation([r for r in rows if not r['synthetic']]),
            'erased_photos_detected': sum(r['best'] is not None for r in rows
                                          if r['synthetic']),
            'results': {}}
        run['oracle'] = oracle(rows)
        for feature_set in FEATURE_SETS:
            use_features(rows, feature_set)
            for synthetic in (False, True):
                pool = rows if synthetic else [r for r in rows if not r['synthetic']]
                real_rows = [r for r in rows if not r['synthetic']]
                for kind, mode, rule in VARIANTS:
                    name = f'{feature_set}_{kind}_{mode}_{rule}' + ('_erased' if synthetic else '')
                    entry = run['results'][name] = {'loso': {}}
                    for s in sources:
                        entry['loso'].update(run_protocol(
                            [r for r in pool if r['source'] != s],
                            {s: [r for r in real_rows if r['source'] == s
                                 and r['split'] == 'dev']}, kind, mode, rule))
                    entry['in_source'] = run_protocol(
                        [r for r in pool if r['split'] == 'calibration'],
                        {s: [r for r in real_rows if r['source'] == s and r['split'] == 'dev']
                         for s in sources}, kind, mode, rule)
                    entry['summary'] = summary_line(entry, sources)
                    print(f'{key:17s} {name:42s} {entry["summary"]}', flush=True)
        run.update(trade_offs(run['results'], sources))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(report, indent=1) + '\n')
    print(f'saved {args.output}')
    return report


if __name__ == '__main__':
    main()
