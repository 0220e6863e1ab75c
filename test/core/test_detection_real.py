"""The detector on real photos (test/data/real_stills, a labelled subset of three public sets).

HSV limits per source are those the real-photo benchmark calibrated from the first 30 % of each
full set (test/data/real_stills/hsv_limits.json); the photos here tagged ``test`` come from the
measured part, never from the calibration part. Floors are set below what the detector reaches
here, above what the paper's bare Fig. 2 pipeline reaches, so that a regression breaks them.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from follower_core.color_calibration import Circle, calibrate, read_label_circles
from follower_core.detection import BallDetector, DetectorParams
from follower_core.detection_baseline import BareFig2

DATA = Path(__file__).resolve().parents[1] / 'data' / 'real_stills'
LIMITS = json.loads((DATA / 'hsv_limits.json').read_text())['limits']
SOURCES = sorted(LIMITS)


def photos(split: str) -> list[dict]:
    with open(DATA / 'images.csv', newline='') as handle:
        rows = [r for r in csv.DictReader(handle) if r['split'] == split]
    boxes: dict[tuple[str, str], list[tuple[int, int, int, int]]] = {}
    with open(DATA / 'labels.csv', newline='') as handle:
        for r in csv.DictReader(handle):
            boxes.setdefault((r['source'], r['file']), [])
            if r['x_min']:
                boxes[(r['source'], r['file'])].append(
                    tuple(int(r[k]) for k in ('x_min', 'y_min', 'x_max', 'y_max')))
    for row in rows:
        row['image'] = cv2.imread(str(DATA / row['source'] / row['file']), cv2.IMREAD_COLOR)
        assert row['image'] is not None, row['file']
        row['boxes'] = boxes[(row['source'], row['file'])]
    return rows


TEST = photos('test')


def outcomes(make, source: str) -> tuple[int, int, int, int, list[float]]:
    """(images with a ball, hits, negatives, detections on negatives, centre errors)."""
    positives = hits = negatives = false = 0
    errors = []
    for photo in (p for p in TEST if p['source'] == source):
        height, width = photo['image'].shape[:2]
        params = DetectorParams(**LIMITS[source], frame_width=width, frame_height=height)
        ball = make(params).detect(photo['image'])
        if not photo['boxes']:
            negatives += 1
            false += ball is not None
            continue
        positives += 1
        # Boxes are inclusive pixel ranges; the detector reports OpenCV pixel coordinates
        # (pixel i's centre at i), so a box spans x0 - 0.5 .. x1 + 0.5, centre (x0 + x1) / 2.
        inside = [b for b in photo['boxes'] if ball is not None
                  and b[0] - 0.5 <= ball.x <= b[2] + 0.5 and b[1] - 0.5 <= ball.y <= b[3] + 0.5]
        if inside:
            hits += 1
            x0, y0, x1, y1 = inside[0]
            if x0 > 0 and y0 > 0 and x1 < width - 1 and y1 < height - 1:
                errors.append(float(np.hypot(ball.x - (x0 + x1) / 2, ball.y - (y0 + y1) / 2)))
    return positives, hits, negatives, false, errors


# Floors on the 8 photos with a ball per source (and 2 without, where the source has any):
# ours reaches 5, 7 and 7 hits here; the bare Fig. 2 pipeline 3, 7 and 7 (with the limits of
# the current calibration; with the stale limits committed before 2026-12-16, bare found 2 and
# 6). On the whole tennis dev split both find 45 of 51 balls (the bench's table), so there ours
# must only not be worse; the tennis tests below check where it is better (the centre).
FLOORS = {'andrepool_robocup_ml': 5, 'ioliva0_solid-disco': 7, 'raphacnas_LimelightAI': 7}
# How many more correct outputs (hits minus detections on photos without a ball) ours needs.
MARGIN = {'andrepool_robocup_ml': 2, 'ioliva0_solid-disco': 0, 'raphacnas_LimelightAI': 0}


@pytest.mark.parametrize('source', SOURCES)
def test_real_photos_detection_rate_floor(source: str) -> None:
    positives, hits, _, _, _ = outcomes(BallDetector, source)
    assert positives == 8
    assert hits >= FLOORS[source], f'{source}: {hits}/{positives} balls found'


@pytest.mark.parametrize('source', SOURCES)
def test_real_photos_beat_the_bare_fig2_pipeline(source: str) -> None:
    _, ours, _, ours_false, _ = outcomes(BallDetector, source)
    _, bare, _, bare_false, _ = outcomes(BareFig2, source)
    assert ours - ours_false >= bare - bare_false + MARGIN[source]


def test_real_photos_without_a_ball_teal_set_stays_empty() -> None:
    _, _, negatives, false, _ = outcomes(BallDetector, 'raphacnas_LimelightAI')
    assert negatives == 2 and false == 0


# Median centre error ours reaches here (px): 1.23 (RoboCup, 4 boxes) and 1.58 (tennis, 7);
# the bare Fig. 2 pipeline 1.0 (3 boxes) and 1.80 (7). The bounds leave ~0.2 px of margin.
MAX_MEDIAN_ERROR = {'andrepool_robocup_ml': 1.45, 'ioliva0_solid-disco': 1.75}


@pytest.mark.parametrize('source', sorted(MAX_MEDIAN_ERROR))
def test_real_photos_centre_error_is_small(source: str) -> None:
    """Median distance of the output centre to the box centre, boxes not cut by the border."""
    *_, errors = outcomes(BallDetector, source)
    assert len(errors) >= 3
    assert float(np.median(errors)) <= MAX_MEDIAN_ERROR[source]


def test_real_photos_tennis_centre_beats_the_bare_fig2_pipeline() -> None:
    """On the hand-held tennis balls the refined centre is closer to the labelled centre than
    the bare pipeline's Hough centre (1.58 against 1.80 px here)."""
    *_, ours = outcomes(BallDetector, 'ioliva0_solid-disco')
    *_, bare = outcomes(BareFig2, 'ioliva0_solid-disco')
    assert float(np.median(ours)) < float(np.median(bare))


def test_real_photos_without_a_ball_robocup_set_no_worse_than_bare() -> None:
    """The RoboCup negatives hold yellow shirts and banners: ours reports a ball on at most as
    many of them as the bare pipeline (1 of 2 each here)."""
    *_, ours_false, _ = outcomes(BallDetector, 'andrepool_robocup_ml')
    *_, bare_false, _ = outcomes(BareFig2, 'andrepool_robocup_ml')
    assert ours_false <= bare_false <= 2


ROBOCUP = [p for p in photos('calibration') + TEST if p['source'] == 'andrepool_robocup_ml']


def robocup_outputs(**overrides: float) -> tuple[int, int]:
    """(hits, outputs in no labelled box) of ours on the 18 committed RoboCup photos."""
    hits = wrong = 0
    for photo in ROBOCUP:
        height, width = photo['image'].shape[:2]
        values = {**LIMITS['andrepool_robocup_ml'], **overrides}
        ball = BallDetector(DetectorParams(**values, frame_width=width, frame_height=height)
                            ).detect(photo['image'])
        if ball is None:
            continue
        if any(b[0] - 0.5 <= ball.x <= b[2] + 0.5 and b[1] - 0.5 <= ball.y <= b[3] + 0.5
               for b in photo['boxes']):
            hits += 1
        else:
            wrong += 1
    return hits, wrong


def test_real_photos_robocup_dark_and_tinted_clutter_is_not_taken_for_the_ball() -> None:
    """The RoboCup calibration band (S >= 70, V >= 34) admits dark noise and faintly tinted
    walls, lights and robots. With the calibrated CIELAB chroma gate (min_chroma 17.6, 0.6 of
    the labelled balls' median chroma) ours gives 8 hits and 4 wrong outputs on these 18
    photos; without it (min_chroma 0, the detector before) 8 and 6: the gate removes false
    balls without losing one."""
    assert LIMITS['andrepool_robocup_ml']['min_chroma'] > 0
    assert len(ROBOCUP) == 18
    hits, wrong = robocup_outputs()
    assert hits >= 7 and wrong <= 4
    ungated_hits, ungated_wrong = robocup_outputs(min_chroma=0.0)
    assert ungated_wrong >= wrong + 2 and hits >= ungated_hits


def test_calibration_rule_on_the_committed_calibration_photos_brackets_the_ball_colour() -> None:
    """The rule on the committed calibration photos of the teal set: the band holds the
    labelled balls' hue (teal, ~83) and rejects the yellow and tennis balls' hue."""
    circles = read_label_circles(DATA / 'labels.csv')
    examples = []
    for photo in photos('calibration'):
        if photo['source'] == 'raphacnas_LimelightAI':
            examples += [(photo['image'], c) for c in circles[photo['file']]]
    limits = calibrate(examples)
    assert limits['h_min'] <= 83 <= limits['h_max']
    assert limits['h_min'] > 45 and limits['h_max'] < 100
    assert limits['s_max'] == limits['v_max'] == 255
    # min_chroma: 0.6 of the balls' median chroma (teal, ~35), with margin to the dullest.
    assert 12.0 <= limits['min_chroma'] <= 25.0


def test_calibration_rule_handles_the_red_hue_wrap() -> None:
    frame = np.zeros((60, 60, 3), np.uint8)
    frame[:, :30] = cv2.cvtColor(np.uint8([[[176, 200, 200]]]), cv2.COLOR_HSV2BGR)
    frame[:, 30:] = cv2.cvtColor(np.uint8([[[3, 200, 200]]]), cv2.COLOR_HSV2BGR)
    limits = calibrate([(frame, Circle(30, 30, 28))])
    assert limits['h_min'] > limits['h_max']  # wraps around 180
    assert limits['h_min'] >= 170 and limits['h_max'] <= 8


def test_real_photo_ball_found_where_the_surround_test_sets_clutter_back() -> None:
    """A RoboCup dev photo (split ``surround`` of the committed subset: picked because the
    surround test changes its outcome, so it backs that test rather than a rate floor): a
    blurred ball at the field's edge, and in the upper corner a dim yellowish patch of the wall,
    a larger circle inside a larger region of the band. With surround_power 0 the patch
    outranks the ball; with the default the patch's rank is halved and the ball is found."""
    (photo,) = photos('surround')
    height, width = photo['image'].shape[:2]
    values = dict(LIMITS['andrepool_robocup_ml'], frame_width=width, frame_height=height)
    (x0, y0, x1, y1), = photo['boxes']

    def found(ball) -> bool:
        return ball is not None and x0 - 0.5 <= ball.x <= x1 + 0.5 \
            and y0 - 0.5 <= ball.y <= y1 + 0.5

    assert found(BallDetector(DetectorParams(**values)).detect(photo['image']))
    without = BallDetector(DetectorParams(**values, surround_power=0.0)).detect(photo['image'])
    assert without is not None and not found(without)


def test_real_photo_ball_found_when_only_part_of_it_is_in_the_strict_band() -> None:
    """A teal ball lit from above, partly hidden (a calibration photo of the subset; the
    behaviour, not a rate, is tested): only the shaded part of the ball is in the calibrated
    band (S >= 164; the lit side is at S 110-140), the rest is in the wider band blobs grow
    into. The ordinary growth reaches its limit (the blob's enclosing circle + 10 %) and the
    blob yields no circle; the wide growth (2.6 enclosing radii) closes into a clean disc,
    which is the ball: centre and size right. (With ``_grow_wide`` stubbed out to give nothing,
    this photo gives no ball: checked by hand on 2026-12-16, not asserted here, since the wide
    growth has no switch.)"""
    photo, = [p for p in photos('calibration')
              if p['file'] == 'WIN_20250110_19_47_52_Pro_fd7df9.jpg']
    height, width = photo['image'].shape[:2]
    params = DetectorParams(**LIMITS['raphacnas_LimelightAI'], frame_width=width,
                            frame_height=height)
    (x0, y0, x1, y1), = photo['boxes']
    ball = BallDetector(params).detect(photo['image'])
    assert ball is not None
    assert np.hypot(ball.x - (x0 + x1) / 2, ball.y - (y0 + y1) / 2) < 3.0
    assert abs(2.0 * ball.radius - min(x1 - x0, y1 - y0)) < 0.2 * min(x1 - x0, y1 - y0)
    # The strict band alone holds well under half of the ball's disc.
    strict = cv2.inRange(cv2.cvtColor(photo['image'], cv2.COLOR_BGR2HSV),
                         params.hsv_lower, params.hsv_upper)[y0:y1 + 1, x0:x1 + 1]
    assert cv2.countNonZero(strict) < 0.5 * np.pi * ((x1 - x0) / 2) ** 2
