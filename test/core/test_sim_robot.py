"""The simulated robot: motors, encoders, exact motion and collisions."""
from __future__ import annotations

import math

import numpy as np
import pytest

from follower_core.robot import RobotParams
from follower_core.sim import World
from sim_helpers import quiet_scenario

R, L, N = 0.0325, 0.099, 192
IDEAL = {'motor_time_constant': 0.0, 'max_wheel_acceleration': 1e4}


def ideal_world(bits: int = 16, **robot) -> World:
    scenario = quiet_scenario(robot={**IDEAL, **robot})
    return World(scenario, robot=RobotParams(encoder_counter_bits=bits))


def drive(world: World, left: float, right: float, duration: float, dt: float) -> None:
    world.set_wheel_command(left, right)
    for _ in range(round(duration / dt)):
        world.step(dt)


@pytest.mark.parametrize('dt', [0.01, 0.25])
def test_straight_line_ticks_and_pose_match_the_closed_form(dt):
    world = ideal_world()
    drive(world, 10.0, 10.0, 2.0, dt)
    ticks = math.floor(20.0 * N / (2 * math.pi))
    assert world.encoder_ticks() == (ticks, ticks)
    x, y, theta = world.robot_pose
    assert (x, y, theta) == pytest.approx((R * 20.0, 0.0, 0.0), abs=1e-9)


@pytest.mark.parametrize('dt', [0.01, 0.5])
def test_circle_ticks_and_pose_match_the_closed_form(dt):
    world = ideal_world()
    drive(world, 5.0, 10.0, 3.0, dt)
    v, omega = R * 7.5, R * 5.0 / L
    expected = (v / omega * math.sin(omega * 3.0), v / omega * (1 - math.cos(omega * 3.0)),
                omega * 3.0)
    assert world.robot_pose == pytest.approx(expected, abs=1e-9)
    assert world.encoder_ticks() == (math.floor(15.0 * N / (2 * math.pi)),
                                     math.floor(30.0 * N / (2 * math.pi)))
    truth = world.ground_truth()
    assert truth.robot_twist == pytest.approx((v, omega))


def test_encoder_counter_wraps_forwards_and_backwards():
    world = ideal_world(bits=8)
    drive(world, 10.0, -10.0, 2.0, 0.02)   # spin in place: 611 ticks each way
    ticks = math.floor(20.0 * N / (2 * math.pi))
    assert ticks > 256
    assert world.encoder_ticks() == (ticks % 256, (-ticks - 1) % 256)


def test_wheel_speed_is_limited():
    world = ideal_world()
    drive(world, 100.0, 100.0, 1.0, 0.01)
    assert world.ground_truth().wheel_speeds == pytest.approx((32.0, 32.0))


def test_motor_step_reaches_63_percent_at_the_time_constant():
    world = World(quiet_scenario())       # default: 0.06 s lag
    world.set_wheel_command(10.0, 10.0)
    t = 0.0
    while world.ground_truth().wheel_speeds[0] < 6.32:
        world.step(0.001)
        t += 0.001
    assert t == pytest.approx(0.06, abs=0.003)


def test_acceleration_limit_bounds_the_speed_change():
    world = World(quiet_scenario(robot={'max_wheel_acceleration': 50.0}))
    world.set_wheel_command(30.0, 30.0)
    world.step(0.1)
    assert world.ground_truth().wheel_speeds[0] == pytest.approx(5.0, abs=1e-6)


def test_driving_into_a_wall_stops_at_contact_and_records_a_collision():
    world = World(quiet_scenario(world={'x_max': 1.0}, robot=IDEAL))
    drive(world, 20.0, 20.0, 4.0, 0.05)
    truth = world.ground_truth()
    assert truth.robot_pose[0] == pytest.approx(1.0 - 0.075, abs=1e-3)
    assert truth.collision and truth.collision_count == 1
    assert truth.min_clearance < 1e-3
    ticks = world.encoder_ticks()
    drive(world, 20.0, 20.0, 1.0, 0.05)   # pushing on does not move it nor turn the wheels
    assert world.robot_pose[0] == pytest.approx(truth.robot_pose[0], abs=1e-6)
    assert world.encoder_ticks()[0] - ticks[0] <= 1
    drive(world, -10.0, -10.0, 1.0, 0.05)  # backing away ends the contact
    assert not world.ground_truth().collision
    assert world.ground_truth().collision_count == 1


def test_no_tunnelling_through_a_thin_obstacle_at_full_speed_and_large_steps():
    board = {'centre': [0.5, 0.0], 'size': [0.005, 0.5]}
    world = World(quiet_scenario(obstacles=[board], robot=IDEAL))
    drive(world, 32.0, 32.0, 3.0, 1.0)
    assert world.robot_pose[0] < 0.5 - 0.0025 - 0.075 + 1e-3
    assert world.collision_count == 1


def test_clearance_is_tracked():
    world = World(quiet_scenario(obstacles=[{'centre': [1.0, 0.3], 'size': [0.2, 0.2]}],
                                 robot=IDEAL))
    drive(world, 10.0, 10.0, 3.0, 0.02)    # passes the box at y = 0 -> gap 0.2 - 0.06
    truth = world.ground_truth()
    assert truth.min_clearance == pytest.approx(0.3 - 0.1 - 0.06, abs=1e-6)
    assert truth.collision_count == 0


def test_slip_makes_the_robot_travel_less_than_the_encoders_say():
    world = World(quiet_scenario(robot={**IDEAL, 'slip_std': 0.05}))
    drive(world, 10.0, 10.0, 2.0, 0.01)
    assert world.robot_pose[0] < 0.98 * R * 20.0
    assert world.encoder_ticks()[0] == math.floor(20.0 * N / (2 * math.pi))


def test_bad_inputs_raise_clear_errors():
    world = World(quiet_scenario())
    with pytest.raises(ValueError, match='left'):
        world.set_wheel_command(float('nan'), 0.0)
    with pytest.raises(ValueError, match='dt'):
        world.step(-0.1)
    with pytest.raises(ValueError, match='overlaps'):
        World(quiet_scenario(obstacles=[{'centre': [0.0, 0.0], 'size': [0.1, 0.1]}]))
    assert np.isfinite(world.robot_pose).all()


def test_moving_obstacles_follow_their_velocity_or_waypoints_and_can_hit_a_parked_robot():
    cart = {'centre': [1.0, 0.0], 'size': [0.1, 0.1], 'velocity': [-0.2, 0.0]}
    shuttle = {'centre': [2.0, 1.0], 'size': [0.1, 0.1], 'waypoints': [[3.0, 1.0]],
               'speed': 0.5, 'loop': True}
    world = World(quiet_scenario(obstacles=[cart, shuttle]))
    world.step(1.0)
    (_, cart_rect), (_, shuttle_rect) = world.active_obstacles()
    assert cart_rect[:2] == pytest.approx((0.8, 0.0))
    assert shuttle_rect[:2] == pytest.approx((2.5, 1.0))
    world.step(2.0)
    assert world.active_obstacles()[1][1][:2] == pytest.approx((2.5, 1.0))  # there and back
    assert not world.collision                  # the cart (now at x = 0.4) is still coming
    world.step(2.0)                             # it reaches the robot's front at t = 4.375 s
    assert world.collision and world.collision_count == 1
