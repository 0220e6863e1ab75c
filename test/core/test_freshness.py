"""follower_core.freshness: the watchdogs' staleness rule."""
import math

import pytest

from follower_core.freshness import is_stale
from follower_core.planner_inputs import PlannerInputs, StaleInputs


def test_fresh_only_between_zero_and_the_timeout() -> None:
    assert not is_stale(0.0, 0.5)
    assert not is_stale(0.5, 0.5)
    assert is_stale(0.51, 0.5)


def test_missing_or_from_the_future_is_stale() -> None:
    assert is_stale(math.inf, 0.5)         # never received
    assert is_stale(math.nan, 0.5)
    assert is_stale(-0.01, 0.5)            # the clock went back since it arrived
    assert is_stale(-90.0, 0.5)


def test_planner_inputs_heard_before_the_clock_went_back_stay_stale() -> None:
    """A source heard at 100 s is stale when the clock reads 10 s, and still stale when the
    clock has caught up again without a new reading: the planner stops, not drives on it."""
    inputs = PlannerInputs(sensor_timeout=1.0)
    for side in ('left', 'right'):
        inputs.update_range(side, 1.0, 100.0)
    inputs.update_close(False, 100.0)
    assert inputs.stale_sources(100.5) == []
    assert len(inputs.stale_sources(10.0)) == 3            # the clock went back 90 s
    assert len(inputs.stale_sources(100.5)) == 3           # caught up, nothing new heard
    with pytest.raises(StaleInputs):
        inputs.features(100.5)
    for side in ('left', 'right'):
        inputs.update_range(side, 1.0, 100.6)
    inputs.update_close(False, 100.6)
    assert inputs.features(100.7)[0] == pytest.approx(100.0)   # cm: heard again, fresh
