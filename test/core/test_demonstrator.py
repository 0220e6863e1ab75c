"""Behaviour of the hand-written expert that labels the planner's training data (section 5.2)."""
import numpy as np
import pytest

from follower_core.demonstrator import DemonstratorParams, demonstrate, demonstrate_batch

FAR = 400.0


def test_ball_left_turns_left_and_ball_right_turns_right():
    _, omega_left = demonstrate(FAR, FAR, 40.0, False)
    _, omega_right = demonstrate(FAR, FAR, 280.0, False)
    v_centre, omega_centre = demonstrate(FAR, FAR, 160.0, False)
    # REP 103: counter-clockwise towards a ball on the left. Bound 0.3 rad/s (was 0.5): the
    # steer gain was halved to 0.6 rad/s at the image edge after closed-loop tuning.
    assert omega_left > 0.3
    assert omega_right < -0.3
    assert omega_centre == pytest.approx(0.0)
    assert v_centre == pytest.approx(DemonstratorParams().cruise_speed)


def test_close_ball_stops_the_robot_wherever_it_is():
    for x_angle in (0.0, 160.0, 320.0):
        assert demonstrate(FAR, FAR, x_angle, True) == (0.0, 0.0)
        assert demonstrate(30.0, 10.0, x_angle, True) == (0.0, 0.0)


def test_obstacle_left_turns_right_and_slows_down():
    v_clear, _ = demonstrate(FAR, FAR, 160.0, False)
    v_near, omega = demonstrate(35.0, FAR, 160.0, False)
    assert omega < -0.5
    assert v_near < v_clear
    _, omega_mirror = demonstrate(FAR, 35.0, 160.0, False)
    assert omega_mirror == pytest.approx(-omega)


def test_avoidance_grows_as_the_obstacle_gets_closer():
    omegas = [demonstrate(d, FAR, 160.0, False)[1] for d in (70.0, 50.0, 30.0)]
    assert omegas[0] > omegas[1] > omegas[2]


def test_obstacle_overrides_a_ball_on_the_same_side():
    _, omega = demonstrate(22.0, FAR, 60.0, False)       # ball left, wall on the left
    assert omega < 0.0


def test_boxed_in_stops_forward_motion_and_turns_to_the_freer_side():
    v, omega = demonstrate(10.0, 18.0, 160.0, False)     # right side freer
    assert v == pytest.approx(0.0)
    assert omega < -0.1
    v, omega = demonstrate(18.0, 10.0, 160.0, False)     # left side freer
    assert v == pytest.approx(0.0)
    assert omega > 0.1
    v, omega = demonstrate(12.0, 12.0, 160.0, False)     # symmetric: still turns, not stuck
    assert v == pytest.approx(0.0)
    assert abs(omega) > 0.1


def test_obstacle_dead_ahead_with_the_ball_behind_it_gets_a_decisive_turn_not_a_creep():
    # A pane 35-40 cm ahead seen by both sonars, 5 cm nearer on the left, ball slightly
    # right: the expert turns right at a useful rate instead of creeping towards the pane
    # (the old 0.13 rad/s led to the glass-pane collision).
    v, omega = demonstrate(35.0, 40.0, 180.0, False)
    assert v < 0.05
    assert omega < -0.3


def test_ball_steering_turns_back_gently_when_the_path_is_clear():
    # Ball at the right image edge, nothing near: turn towards it, but slower than one
    # planner step (0.5 s) would need to centre it, so the robot does not swing into an
    # obstacle that just left the sonar cones.
    _, omega = demonstrate(FAR, FAR, 320.0, False)
    assert -0.6 < omega < -0.2


def test_speeds_stay_within_the_paper_limits_over_the_input_space():
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(0, 500, 2000), rng.uniform(0, 500, 2000),
                         rng.uniform(0, 320, 2000), rng.integers(0, 2, 2000)])
    out = demonstrate_batch(X)
    params = DemonstratorParams()
    assert np.all(out[:, 0] >= 0.0) and np.all(out[:, 0] <= params.cruise_speed)
    assert np.all(np.abs(out[:, 1]) <= params.max_angular_speed)


def test_small_input_changes_give_small_output_changes():
    rng = np.random.default_rng(2)
    X = np.column_stack([np.exp(rng.uniform(np.log(2), np.log(400), 3000)),
                         np.exp(rng.uniform(np.log(2), np.log(400), 3000)),
                         rng.uniform(0, 320, 3000), np.zeros(3000)])
    base = demonstrate_batch(X)
    for column, step in ((0, 0.5), (1, 0.5), (2, 1.0)):
        moved = X.copy()
        moved[:, column] += step
        jump = np.abs(demonstrate_batch(moved) - base).max(axis=0)
        # 0.5 cm or 1 px never changes v by more than 2 cm/s or omega by more than 0.1 rad/s
        # (the decisive escape turn: 1.2 rad/s over 10 cm; a jump would be ~1 rad/s).
        assert jump[0] < 0.02 and jump[1] < 0.1, (column, jump)


def test_non_finite_input_is_refused():
    with pytest.raises(ValueError, match='finite'):
        demonstrate(float('nan'), FAR, 160.0, False)
    with pytest.raises(ValueError, match='shape'):
        demonstrate_batch(np.zeros((3, 5)))


def test_inconsistent_parameters_are_refused():
    with pytest.raises(ValueError, match='stop_distance_cm'):
        DemonstratorParams(stop_distance_cm=90.0, avoid_distance_cm=80.0)
    with pytest.raises(ValueError, match='cruise_speed'):
        DemonstratorParams(cruise_speed=1.5)
