"""Baseline controllers the benchmark compares the learned planner with.

The paper (section 2) criticises followers that chase the object without looking at obstacles.
:func:`follow_only_policy` is that controller, built from the hand-written demonstrator so that
the comparison isolates obstacle avoidance: it steers towards the ball and rests at the red
circle exactly as :mod:`follower_core.demonstrator` does, but it is handed sonar readings of an
empty room (both at the HC-SR04 maximum), so it never slows or turns for an obstacle.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from follower_core.demonstrator import DemonstratorParams, demonstrate

Policy = Callable[[np.ndarray], tuple[float, float]]


def follow_only(x_angle_px: float, close: float | bool,
                params: DemonstratorParams | None = None) -> tuple[float, float]:
    """(v, omega) that follows the ball and ignores obstacles (the sonars read the maximum)."""
    p = params or DemonstratorParams()
    return demonstrate(p.sonar_max_cm, p.sonar_max_cm, x_angle_px, close, params=p)


def follow_only_policy(params: DemonstratorParams | None = None) -> Policy:
    """:func:`follow_only` as a closed-loop Policy of the feature row [left, right, x, close]."""
    def policy(features: np.ndarray) -> tuple[float, float]:
        return follow_only(float(features[2]), float(features[3]), params)
    return policy
