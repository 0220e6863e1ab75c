"""The default sonar mounting leaves nothing dead ahead unseen (no blind wedge)."""
from __future__ import annotations

import math

import pytest

from follower_core.sim import World
from sim_helpers import quiet_scenario


@pytest.mark.parametrize('distance', [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
def test_a_narrow_obstacle_on_the_centre_line_is_seen_by_at_least_one_sonar(distance):
    # A 10 cm wide, 2 cm deep post whose near face is `distance` m ahead of the axle, in a
    # room large enough that the walls are out of range of the cones.
    scenario = quiet_scenario(
        world={'x_min': -6.0, 'x_max': 6.0, 'y_min': -6.0, 'y_max': 6.0, 'walls': False},
        obstacles=[{'centre': [distance + 0.01, 0.0], 'size': [0.02, 0.10]}])
    left, right = World(scenario).sonar_ranges()
    seen = [r for r in (left, right) if math.isfinite(r) and r < distance + 0.1]
    assert seen, (distance, left, right)
