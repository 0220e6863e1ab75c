"""The simulated camera: pinhole geometry of the ball, occlusion, glass, lighting (sim)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from follower_core.sim import World
from sim_helpers import FOCAL_PX, quiet_scenario, static_ball, yellow_mask

CAMERA_X, CAMERA_Z, TILT = 0.07, 0.10, 0.10   # the documented default mounting


def expected_pixel(x: float, y: float, z: float, radius: float) -> tuple[float, float]:
    """Pinhole model written out here: u = cu - f * left / depth, r = f * R / depth."""
    forward, left, up = x - CAMERA_X, y, z - CAMERA_Z
    depth = forward * math.cos(TILT) + up * math.sin(TILT)
    return 159.5 - FOCAL_PX * left / depth, FOCAL_PX * radius / depth


@pytest.mark.parametrize('x, y, z', [(0.6, 0.0, 0.2), (1.0, 0.25, 0.2), (0.45, -0.1, 0.15),
                                     (2.0, -0.5, 0.3)])
def test_rendered_ball_matches_pinhole_model(x, y, z):
    world = World(quiet_scenario(ball=static_ball(x, y, z)))
    mask = yellow_mask(world.render_camera())
    rows, cols = np.nonzero(mask)
    measured_u = cols.mean()
    measured_r = math.sqrt(mask.sum() / math.pi)
    u, r = expected_pixel(x, y, z, 0.035)
    assert measured_u == pytest.approx(u, abs=1.0)
    assert measured_r == pytest.approx(r, abs=1.0)
    projection = world.project_ball()
    assert projection.visible
    assert projection.x_px == pytest.approx(u, abs=1e-6)
    assert projection.r_px == pytest.approx(r, abs=1e-6)
    assert rows.mean() == pytest.approx(projection.y_px, abs=1.0)


def pane_world(material: str) -> World:
    scenario = quiet_scenario(
        ball=static_ball(1.0, 0.0, 0.2),
        sonar={'noise_std': 0.01},
        obstacles=[{'centre': [0.6, 0.0], 'size': [0.04, 1.0], 'material': material}])
    return World(scenario)


def test_glass_lets_the_camera_see_the_ball_while_the_sonars_see_the_glass():
    world = pane_world('glass')
    ball_pixels = yellow_mask(world.render_camera()).sum()
    _, r = expected_pixel(1.0, 0.0, 0.2, 0.035)
    assert ball_pixels > 0.8 * math.pi * r * r
    assert world.ground_truth().ball_visible
    # each sonar sits at x = 0.06 m, the pane's face is at x = 0.58 m; a cone aimed 0.1 rad
    # outwards with a 0.13 rad half angle contains the perpendicular to the pane
    expected = 0.58 - 0.06
    for _ in range(5):
        left, right = world.sonar_ranges()
        assert left == pytest.approx(expected, abs=0.03)
        assert right == pytest.approx(expected, abs=0.03)


def test_an_opaque_obstacle_hides_the_ball():
    world = pane_world('opaque')
    assert yellow_mask(world.render_camera()).sum() == 0
    truth = world.ground_truth()
    assert truth.ball_in_view and not truth.ball_visible


def test_a_ball_in_front_of_a_wide_box_is_drawn_over_it():
    # The box stands behind the ball (its face at x = 0.85 m, the ball at 0.8 m), but its
    # corner nearest to the camera is nearer than the ball's centre: a painter's sort by that
    # distance hid the whole ball (the legs of the person carrying it, seen at an angle).
    scenario = quiet_scenario(ball=static_ball(0.8, 0.3, 0.2), obstacles=[
        {'centre': [0.95, 0.05], 'size': [0.2, 1.1], 'height': 0.9, 'colour': 'blue'}])
    world = World(scenario)
    frame = world.render_camera()
    projection = world.project_ball()
    assert projection.visible
    assert yellow_mask(frame).sum() > 0.9 * math.pi * projection.r_px ** 2
    # ... and the box is drawn too, around the ball
    u, v = int(round(projection.x_px)), int(round(projection.y_px + 2 * projection.r_px))
    blue, green, red = (int(c) for c in frame[v, u])
    assert blue > 2 * red and blue > green


def test_a_box_in_front_of_part_of_the_ball_still_covers_that_part():
    # A post whose edge crosses the line of sight to the ball's left half, not its centre.
    _, r = expected_pixel(1.0, 0.0, 0.2, 0.035)
    scenario = quiet_scenario(ball=static_ball(1.0, 0.0, 0.2), obstacles=[
        {'centre': [0.6, 0.03], 'size': [0.04, 0.04], 'height': 0.9}])
    world = World(scenario)
    drawn = yellow_mask(world.render_camera()).sum()
    assert world.ground_truth().ball_visible
    assert 0.1 * math.pi * r * r < drawn < 0.9 * math.pi * r * r


def test_ball_outside_the_field_of_view_is_not_drawn_nor_visible():
    world = World(quiet_scenario(ball=static_ball(0.5, 1.0, 0.2)))   # 63 deg to the left
    assert yellow_mask(world.render_camera()).sum() == 0
    assert not world.ground_truth().ball_visible


def test_sudden_obstacle_is_absent_before_its_time_and_present_after():
    scenario = quiet_scenario(obstacles=[{'centre': [0.9, 0.0], 'size': [0.08, 0.6],
                                          'appear_at': 1.0, 'colour': 'brown'}])
    world = World(scenario)
    before = world.render_camera().astype(int)
    left_before, right_before = world.sonar_ranges()
    world.step(1.01)
    after = world.render_camera().astype(int)
    left_after, right_after = world.sonar_ranges()
    changed = np.abs(after - before).sum(axis=2) > 30
    assert changed[:, 100:220].mean() > 0.3       # the box fills the middle of the view
    assert left_before > 2.0 and right_before > 2.0   # only the far walls
    expected = 0.86 - 0.06      # both cones contain the perpendicular to the box face
    assert left_after == pytest.approx(expected, abs=0.005)
    assert right_after == pytest.approx(expected, abs=0.005)


def test_lighting_darkens_the_frame_and_the_shadow_band_only_its_columns():
    bright = World(quiet_scenario()).render_camera().astype(float)
    dim = World(quiet_scenario(lighting={'brightness': 0.5})).render_camera().astype(float)
    assert dim.mean() == pytest.approx(0.5 * bright.mean(), rel=0.02)
    shaded = World(quiet_scenario(lighting={'shadow': {'columns': [100, 150], 'factor': 0.5}})
                   ).render_camera().astype(float)
    assert shaded[:, 100:150].mean() == pytest.approx(0.5 * bright[:, 100:150].mean(), rel=0.02)
    assert np.array_equal(shaded[:, :100], bright[:, :100])


def test_distractor_balls_are_drawn_in_their_own_colour():
    scenario = quiet_scenario(ball=static_ball(1.0, 0.2),
                              distractors=[{'kind': 'ball', 'position': [1.0, -0.2, 0.2],
                                            'colour': 'red'}])
    frame = World(scenario).render_camera()
    cols = np.nonzero(yellow_mask(frame))[1]
    assert cols.max() < 159.5             # only the left ball is yellow
    red = (frame[:, :, 2] > 150) & (frame[:, :, 1] < 80) & (frame[:, :, 0] < 80)
    assert np.nonzero(red)[1].min() > 159.5
