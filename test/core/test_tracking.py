"""follower_core.tracking.BallTracker on generated frame sequences."""
from __future__ import annotations

import pytest

from follower_core.detection import BallDetector, DetectorParams
from follower_core.tracking import BallTracker, TrackerParams
from test_detection import background, draw_ball, scene


def test_a_moving_ball_is_followed_in_its_region_of_interest() -> None:
    tracker = BallTracker(BallDetector(DetectorParams()))
    for step in range(12):
        x = 60 + 15 * step
        ball = tracker.update(scene(x, 120, 16, seed=step))
        assert ball is not None and abs(ball.x - x) < 1.5
    # After the first frame every ball was found inside the region around the last one.
    assert tracker.full_searches == 1 and tracker.roi_searches == 11


def test_confirmation_rejects_a_blob_that_jumps_around() -> None:
    tracker = BallTracker(BallDetector(DetectorParams()), TrackerParams(confirm_frames=2))
    places = [(50, 60), (260, 190), (90, 200), (250, 50), (160, 120), (40, 180)]
    for index, (x, y) in enumerate(places):  # a yellow flash at a new place every frame
        assert tracker.update(draw_ball(background(index), x, y, 10)) is None
    # A ball that stays is reported from its second frame on.
    assert tracker.update(scene(150, 110, 14, seed=1)) is None
    ball = tracker.update(scene(152, 111, 14, seed=2))
    assert ball is not None and abs(ball.x - 152) < 1.5


def test_a_lost_ball_reports_none_and_the_track_is_dropped() -> None:
    tracker = BallTracker(BallDetector(DetectorParams()), TrackerParams(max_misses=2))
    assert tracker.update(scene(100, 100, 15)) is not None and tracker.tracking
    for seed in range(2):
        assert tracker.update(background(seed)) is None
        assert tracker.tracking  # still within max_misses
    assert tracker.update(background(5)) is None
    assert not tracker.tracking


def test_a_second_ball_elsewhere_is_found_when_the_first_leaves() -> None:
    tracker = BallTracker(BallDetector(DetectorParams()))
    assert tracker.update(scene(60, 60, 15)) is not None
    ball = tracker.update(scene(250, 180, 15, seed=3))  # outside the region: whole frame
    assert ball is not None and abs(ball.x - 250) < 1.5


@pytest.mark.parametrize('kwargs', [{'confirm_frames': 0}, {'roi_scale': 0.5},
                                    {'max_misses': -1}, {'gate_scale': float('nan')}])
def test_invalid_tracker_params_are_rejected(kwargs: dict) -> None:
    with pytest.raises(ValueError, match='invalid TrackerParams'):
        TrackerParams(**kwargs)
