"""Differential-drive kinematics (eqs. 10-14) against hand-computed values and a round trip."""
import math

import numpy as np
import pytest

from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds

R, L = 0.0325, 0.099


def test_straight_line_turns_both_wheels_at_v_over_r():
    left, right = DiffDriveKinematics(R, L).wheel_speeds(0.5, 0.0)
    assert left == pytest.approx(0.5 / 0.0325)
    assert right == pytest.approx(15.384615, rel=1e-6)


def test_counter_clockwise_turn_on_the_spot_spins_right_wheel_forward():
    # Eqs. 12-13 by hand: w = +-omega L / (2 R) = 2 * 0.099 / 0.065 = 3.04615 rad/s.
    left, right = DiffDriveKinematics(R, L).wheel_speeds(0.0, 2.0)
    assert right == pytest.approx(3.046154, rel=1e-6)
    assert left == pytest.approx(-3.046154, rel=1e-6)


def test_body_twist_of_hand_computed_wheel_speeds():
    # R (10 + 20) / 2 = 0.4875 m/s, R (20 - 10) / L = 3.282828 rad/s.
    v, omega = DiffDriveKinematics(R, L).body_twist(10.0, 20.0)
    assert v == pytest.approx(0.4875)
    assert omega == pytest.approx(3.282828, rel=1e-6)


def test_round_trip_over_many_random_twists():
    rng = np.random.default_rng(7)
    kinematics = DiffDriveKinematics(R, L)
    for v, omega in zip(rng.uniform(-1.0, 1.0, 500), rng.uniform(-4.0, 4.0, 500)):
        back = kinematics.body_twist(*kinematics.wheel_speeds(v, omega))
        assert back == pytest.approx((v, omega), abs=1e-12)


@pytest.mark.parametrize('args', [(math.nan, 0.0), (0.0, math.inf)])
def test_non_finite_twist_is_rejected_with_a_clear_error(args):
    with pytest.raises(ValueError, match='finite'):
        DiffDriveKinematics(R, L).wheel_speeds(*args)


@pytest.mark.parametrize('radius, separation', [(0.0, L), (R, -1.0), (math.nan, L)])
def test_bad_geometry_is_rejected(radius, separation):
    with pytest.raises(ValueError, match='positive'):
        DiffDriveKinematics(radius, separation)


def test_wheel_saturation_keeps_the_curvature():
    kinematics = DiffDriveKinematics(R, L)
    left, right = kinematics.wheel_speeds(1.0, 4.0)          # right wheel about 36.9 rad/s
    limited = limit_wheel_speeds(left, right, 32.0)
    assert max(abs(w) for w in limited) == pytest.approx(32.0)
    v, omega = kinematics.body_twist(*limited)
    assert v / omega == pytest.approx(1.0 / 4.0)              # same turning radius
    assert v < 1.0


def test_wheel_speeds_within_limit_are_unchanged():
    assert limit_wheel_speeds(-5.0, 12.0, 32.0) == (-5.0, 12.0)
