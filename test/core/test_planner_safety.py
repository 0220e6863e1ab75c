"""The planner's input ranges, safety layer, lost-ball search, planning loop and parameter table
(follower_core.planner_inputs, .safety, .search, .planning, .planner_config), ROS-free."""
import dataclasses
import math
from pathlib import Path

import pytest

from follower_core.closed_loop import evaluate, model_policy, run_episode
from follower_core.detection import DetectorParams
from follower_core.parameters import defaults, validate
from follower_core.planner_config import (GUARDED, PLANNER_TABLE, UNGUARDED,
                                          check_planner_values, loop_settings)
from follower_core.planner_inputs import PlannerInputs
from follower_core.planning import PlanningLoop
from follower_core.robot import ROBOT_TABLE
from follower_core.planner_model import PlannerModel
from follower_core.safety import (BACKOFF_DISTANCE, BACKOFF_SPEED, BLOCKED_TIME, SafetyLayer,
                                  SafetyParams, SonarView)
from follower_core.search import BallSearch, SearchParams
from follower_core.sim import parse_scenario
from follower_core.sim.robot_model import RobotModelConfig


def view(left=4.0, right=4.0, too_close=(False, False), missed=(0.0, 0.0), close=False):
    return SonarView(range_m=(left, right), too_close=too_close, missed_for=missed,
                     close=close)


# -- input ranges ---------------------------------------------------------------------------
@pytest.mark.parametrize('x_angle', [-50.0, 1000.0, 1e9, math.nan, math.inf])
def test_detections_outside_the_frame_or_nan_are_dropped(x_angle):
    inputs = PlannerInputs(frame_width=320.0)
    assert inputs.update_ball(250.0, 0.0)
    assert not inputs.update_ball(x_angle, 0.1)
    assert inputs.x_angle == 250.0 and inputs.ball_seen_stamp == 0.0
    assert inputs.update_ball(320.0, 0.2) and inputs.update_ball(0.0, 0.3)   # edges are in


def test_sonar_limits_come_from_the_reading():
    inputs = PlannerInputs()
    inputs.update_range('left', 0.5, 0.0, min_range=0.05, max_range=0.4)    # beyond max
    inputs.update_range('right', -math.inf, 0.0, min_range=0.05, max_range=0.4)
    inputs.update_close(False, 0.0)
    assert list(inputs.features(0.1)[:2]) == pytest.approx([40.0, 5.0])
    assert inputs.too_close('right') and not inputs.too_close('left')
    inputs.update_range('left', math.inf, 0.2, min_range=0.05, max_range=0.4)
    assert inputs.range_m('left') == pytest.approx(0.4)
    # Limits that make no sense: the reading is dropped, the last one kept.
    for low, high in ((0.5, 0.1), (math.nan, 4.0), (-1.0, 4.0), (0.02, math.inf)):
        assert not inputs.update_range('left', 1.0, 0.3, min_range=low, max_range=high)
    assert inputs.range_m('left') == pytest.approx(0.4) and inputs.range_stamp('left') == 0.2


def test_missed_echoes_are_counted_from_the_first_nan():
    inputs = PlannerInputs()
    inputs.update_range('left', 1.0, 0.0)
    inputs.update_range('left', math.nan, 0.1)
    inputs.update_range('left', math.nan, 0.2)
    assert inputs.missed_echo_since('left') == 0.1 and inputs.range_m('left') == 1.0
    inputs.update_range('left', 0.9, 0.3)
    assert inputs.missed_echo_since('left') is None


# -- safety layer ---------------------------------------------------------------------------
def test_stop_zone_and_minus_inf_forbid_forward_motion_but_not_turning():
    layer = SafetyLayer()
    assert layer.zone_limit((0.3, -0.5), view(left=0.10)) == (0.0, -0.5)
    assert 'stop zone' in layer.reason
    assert layer.zone_limit((0.3, 0.5), view(too_close=(False, True)))[0] == 0.0
    assert layer.zone_limit((0.3, 0.5), view(left=None))[0] == 0.0       # no reading yet


def test_slow_zone_ramps_down_and_a_missing_echo_caps_the_speed():
    params = SafetyParams()
    layer = SafetyLayer(params)
    middle = 0.5 * (params.stop_distance + params.slow_distance)
    expected = params.slow_speed + 0.5 * (params.slow_zone_speed - params.slow_speed)
    assert layer.zone_limit((1.0, 0.0), view(right=middle))[0] == pytest.approx(expected)
    assert layer.zone_limit((0.2, 0.0), view(right=params.slow_distance + 0.01)) == (0.2, 0.0)
    held = layer.zone_limit((0.2, 0.0), view(missed=(params.missed_echo_hold / 2, 0.0)))
    assert held == (0.2, 0.0)
    capped = layer.zone_limit((0.2, 0.0), view(missed=(params.missed_echo_hold + 0.1, 0.0)))
    assert capped == (params.slow_speed, 0.0)


def test_speed_reverse_and_acceleration_limits_and_braking_is_immediate():
    layer = SafetyLayer(SafetyParams(max_linear_speed=0.5, max_linear_accel=0.2,
                                     max_angular_accel=1.0, max_reverse_speed=0.05))
    assert layer.filter((2.0, 3.0), view(), dt=0.5) == pytest.approx((0.1, 0.5))
    assert layer.filter((2.0, 3.0), view(), dt=0.5) == pytest.approx((0.2, 1.0))
    assert layer.filter((0.0, 0.0), view(), dt=0.5) == (0.0, 0.0)           # brake at once
    layer.filter((0.5, 0.0), view(), dt=10.0)
    assert layer.filter((-1.0, 0.0), view(), dt=10.0)[0] == pytest.approx(-0.05)


def test_no_network_output_gets_past_the_layer():
    layer = SafetyLayer()
    assert layer.filter((math.nan, 1.0), view(), dt=0.5) == (0.0, 0.0)
    assert layer.filter((1e9, -1e9), view(left=0.05), dt=0.5) == (0.0, -4.0)
    assert layer.filter((0.3, 0.4), view(close=True), dt=0.5) == (0.0, 0.0)     # rest
    off = SafetyLayer(SafetyParams(safety_enabled=False, rest_when_close=False))
    assert off.filter((1e9, 0.0), view(left=0.05), dt=0.5) == (1.0, 0.0)   # speed limit only


def test_a_remembered_echo_beside_the_robot_forbids_turning_towards_it():
    layer = SafetyLayer()
    layer.memory.add('right', 0.3, 0.0, max_range=0.8)    # an obstacle 0.36 m ahead, right
    assert layer.zone_limit((0.2, -0.5), view())[1] == -0.5        # still far ahead
    layer.memory.advance((0.2, 0.0), 1.0)                          # drive 0.2 m past the cone
    v, omega = layer.zone_limit((0.2, -0.5), view())
    assert v == 0.2 and omega >= 0.0 and 'remembered obstacle' in layer.reason
    assert layer.zone_limit((0.2, 0.5), view()) == (0.2, 0.5)     # turning away is fine
    layer.memory.forget(10.0, layer.params.memory_time)
    assert layer.zone_limit((0.2, -0.5), view()) == (0.2, -0.5)


# -- lost-ball search -----------------------------------------------------------------------
def run_search(search, seen_until, x_angle, steps, dt=0.5, command=(0.2, 0.3)):
    out = []
    for k in range(1, steps + 1):
        now = k * dt
        out.append((search.step(command, min(now, seen_until), x_angle, now, dt),
                    search.phase))
        search.advance(out[-1][0], dt)          # published as asked (no safety layer)
    return out


def test_search_keeps_then_turns_towards_the_last_side_at_most_once_then_waits():
    params = SearchParams(keep_time=1.0, turn_speed=1.0, max_turn=math.pi)
    out = run_search(BallSearch(params), seen_until=1.0, x_angle=300.0, steps=20)
    phases = [phase for _, phase in out]
    assert phases[:2] == ['track', 'track'] and 'keep' in phases
    turning = [command for command, phase in out if phase == 'turn']
    assert turning and all(v == 0.0 and omega < 0 for v, omega in turning)   # right: CW
    assert sum(abs(omega) * 0.5 for _, omega in turning) == pytest.approx(math.pi)
    assert out[-1] == ((0.0, 0.0), 'wait')
    left = run_search(BallSearch(params), seen_until=1.0, x_angle=10.0, steps=6)
    assert [c for c, p in left if p == 'turn'][0][1] > 0                  # left: CCW


def test_search_never_drives_more_than_the_blind_distance_and_resets_when_seen():
    search = BallSearch(SearchParams(keep_time=100.0, max_blind_distance=1.0))
    out = run_search(search, seen_until=0.5, x_angle=160.0, steps=40, command=(0.3, 0.0))
    assert sum(command[0] * 0.5 for command, _ in out) <= 1.0 + 1e-9
    assert out[-1][1] == 'wait'
    assert search.step((0.3, 0.0), 20.4, 160.0, 20.5, 0.5) == (0.3, 0.0)     # seen again
    assert search.phase == 'track' and search.blind_distance == 0.0


def test_search_counts_the_published_turn_and_turns_the_other_way_when_refused():
    # The safety layer refuses the clockwise turn in place (an echo remembered at t = 1 s
    # beside the front-right corner, forgotten at 5 s): the search must neither count the
    # refused turn nor end in 'wait' before a whole turn has really been published (it goes
    # the other way meanwhile). Counted from its requests it waited after 4.8 rad.
    loop = PlanningLoop(lambda f: (0.0, 0.0))
    loop.safety.memory.points = [(0.06, -0.08, 1.0, False)]
    feed(loop, 0.0, x_angle=300.0)                 # last seen right of the centre: CW first
    published, phases, wait_at, first_turn = {'cw': 0.0, 'ccw': 0.0}, [], None, None
    for tick in range(1, 1101):                    # 22 s in 20 ms ticks, like the node
        now = tick * 0.02
        if tick % 5 == 0:
            loop.on_range('left', 4.0, now, 0.02, 4.0)
            loop.on_range('right', 4.0, now, 0.02, 4.0)
            loop.inputs.update_close(False, now)
        if tick % 25 == 0:
            decision = loop.plan(now)
            phases.append(decision.phase)
            if decision.phase == 'wait' and wait_at is None:
                wait_at = dict(published)
        else:
            loop.recheck(now)
        omega = loop.command[1]
        published['ccw' if omega > 0 else 'cw'] += abs(omega) * 0.02
        if omega != 0.0 and first_turn is None:
            first_turn = omega
    assert 'turn' in phases and wait_at is not None
    assert first_turn > 0                          # the refused clockwise turn went CCW
    turned = wait_at['cw'] + wait_at['ccw']
    assert turned == pytest.approx(2.0 * math.pi, abs=0.1)     # one whole turn, then wait
    assert published['cw'] + published['ccw'] == pytest.approx(turned, abs=1e-9)


# -- planning loop --------------------------------------------------------------------------
def feed(loop, now, left=4.0, right=4.0, x_angle=160.0, close=False):
    loop.on_range('left', left, now, 0.02, 4.0)
    loop.on_range('right', right, now, 0.02, 4.0)
    loop.inputs.update_ball(x_angle, now)
    loop.inputs.update_close(close, now)


def test_watchdog_stops_within_the_timeout_of_the_last_reading():
    loop = PlanningLoop(lambda f: (0.2, 0.0))
    feed(loop, 0.0)
    assert loop.plan(0.5).command[0] > 0.0
    assert loop.recheck(0.5 + 0.49) is None             # last input 0.0 + timeout 1.0
    feed(loop, 0.0)                                     # (nothing new after t = 0)
    decision = loop.recheck(1.0 + 0.02)
    assert decision is not None and decision.command == (0.0, 0.0)
    assert 'stale inputs' in decision.stop_cause and loop.recheck(1.05) is None


def test_a_sonar_reading_in_the_stop_zone_stops_at_once():
    loop = PlanningLoop(lambda f: (0.2, 0.0))
    feed(loop, 0.0)
    assert loop.plan(0.5).command[0] > 0.0
    loop.on_range('left', -math.inf, 0.6, 0.02, 4.0)
    decision = loop.recheck(0.6)
    assert decision is not None and decision.command[0] == 0.0


def test_failing_model_is_a_stop_and_resets_the_policy():
    resets = []

    def broken(features):
        raise ValueError('weights are NaN')
    loop = PlanningLoop(broken, reset=lambda: resets.append(1))
    feed(loop, 0.0)
    decision = loop.plan(0.5)
    assert decision.command == (0.0, 0.0) and 'model error' in decision.stop_cause and resets


# -- closed loop with the guard -------------------------------------------------------------
def room(wall_x, duration):
    return parse_scenario({'name': 'wall', 'duration': duration, 'seed': 0,
                           'world': {'x_min': -0.5, 'x_max': wall_x, 'y_min': -1.0,
                                     'y_max': 1.0}}, 'test')


def test_guarded_loop_stops_short_of_a_wall_the_unguarded_one_hits():
    blind = evaluate(run_episode(room(0.6, 6.0), lambda f: (0.3, 0.0), guard=UNGUARDED))
    assert blind['collisions'] >= 1
    search_off = dataclasses.replace(GUARDED, search=SearchParams(search_enabled=False))
    safe = evaluate(run_episode(room(0.6, 6.0), lambda f: (0.3, 0.0), guard=search_off))
    assert safe['collisions'] == 0 and safe['min_clearance'] >= 0.05


def test_guarded_loop_without_a_ball_travels_at_most_one_metre():
    episode = run_episode(room(3.0, 12.0), lambda f: (0.3, 0.0))
    assert episode.max_blind_travel <= 1.0
    assert episode.steps['search_phase'][-1] == 3.0          # waiting
    free = run_episode(room(3.0, 12.0), lambda f: (0.3, 0.0), guard=UNGUARDED)
    assert free.max_blind_travel > 1.5


# -- parameter table ------------------------------------------------------------------------
def test_table_defaults_come_from_the_code_that_uses_them():
    values = defaults(PLANNER_TABLE)
    assert loop_settings(values) == dataclasses.replace(GUARDED)
    assert values['frame_width'] == DetectorParams().frame_width
    assert values['initial_x_angle'] == DetectorParams().frame_width / 2
    assert values['max_linear_speed'] == defaults(ROBOT_TABLE)['max_linear_speed']
    robot = RobotModelConfig()
    assert (values['footprint_length'], values['footprint_width']) == \
        (robot.footprint_length, robot.footprint_width)
    assert validate(PLANNER_TABLE, {'backend': 'cuda', 'planner_kind': 'banana'})
    assert check_planner_values({**values, 'stop_distance': 0.5}) is not None
    assert check_planner_values({**values, 'initial_x_angle': 400.0}) is not None


def test_a_remembered_point_in_the_straight_path_turns_the_robot_away():
    layer = SafetyLayer()
    layer.memory.points = [(0.2, -0.02, 0.0, False)]        # ahead, right of the centre line
    v, omega = layer.zone_limit((0.2, 0.0), view())
    assert v == 0.2 and omega >= 0.4 and 'in the path' in layer.reason
    # Facing something live (slow-down zone): the front zones decide, no steering.
    assert layer.zone_limit((0.2, 0.0), view(left=0.3, right=0.3))[1] == 0.0


def test_a_live_range_clears_remembered_points_its_cone_hears_through():
    loop = PlanningLoop(lambda f: (0.2, 0.0))
    # A cone-edge guess in the right cone, 0.24 m from the sonar, in the straight path: the
    # robot turns away from it.
    guess, outside = (0.3, -0.05, 0.0, True), (0.1, -0.2, 0.0, True)
    loop.safety.memory.points = [guess, outside]
    assert loop.safety.zone_limit((0.2, 0.0), view())[1] > 0.0
    loop.on_range('right', 0.27, 0.1, 0.02, 4.0)    # an echo just beyond it: kept
    assert guess in loop.safety.memory.points
    loop.on_range('right', math.nan, 0.2, 0.02, 4.0)          # a missed echo clears nothing
    assert guess in loop.safety.memory.points
    loop.on_range('right', 1.0, 0.3, 0.02, 4.0)     # hears through it: forgotten
    assert guess not in loop.safety.memory.points
    assert outside in loop.safety.memory.points              # outside the cone: kept
    assert loop.safety.zone_limit((0.2, 0.0), view()) == (0.2, 0.0)
    measured = (0.3, -0.05, 0.0, False)             # a measured (axis) echo is kept
    loop.safety.memory.points = [measured]
    loop.on_range('right', 1.0, 0.4, 0.02, 4.0)
    assert measured in loop.safety.memory.points


def test_turning_in_place_is_refused_only_towards_a_point_a_corner_can_reach():
    layer = SafetyLayer()
    layer.memory.points = [(0.06, -0.08, 0.0, False)]       # 2 cm beside the front-right corner
    assert layer.zone_limit((0.0, -1.0), view()) == (0.0, 0.0)     # CW swings into it
    assert layer.zone_limit((0.0, 1.0), view()) == (0.0, 1.0)
    layer.memory.points = [(0.05, -0.16, 0.0, False)]  # beside, beyond the corners' reach
    assert layer.zone_limit((0.0, -1.0), view()) == (0.0, -1.0)


# -- boxed in (step 7) ----------------------------------------------------------------------
BOXED_IN = [(0.09, 0.05, 0.0, False), (0.09, -0.05, 0.0, False)]   # 1.5 cm ahead of both
# front corners: a turn in place either way swings a corner nearer to one of them


def drive_layer(layer, request, steps, range_ahead=0.10, dt=0.5):
    """The layer's outputs over ``steps`` planning steps, its memory dead-reckoned over each
    (as PlanningLoop does), with both sonars reading ``range_ahead`` less the way backed."""
    outputs, backed = [], 0.0
    for _ in range(steps):
        command = layer.filter(request, view(range_ahead + backed, range_ahead + backed), dt)
        layer.memory.advance(command, dt)
        backed -= min(command[0], 0.0) * dt
        outputs.append(command)
    return outputs, backed


def test_a_robot_boxed_in_backs_off_then_gets_the_turn_it_asked_for():
    """The deadlock of audit world w4: forward barred, the turn refused both ways. Before, the
    layer returned (0, 0) for as long as the planner asked."""
    held = round(BLOCKED_TIME / 0.5)                            # planning steps
    for request in ((0.03, 1.9), (0.0, -1.9)):                  # creeping on, or in place
        layer = SafetyLayer()
        layer.memory.points = list(BOXED_IN)
        outputs, backed = drive_layer(layer, request, held + 8)
        assert outputs[:held] == [(0.0, 0.0)] * held           # held for BLOCKED_TIME first
        reverse = [(v, omega) for v, omega in outputs if v < 0.0]
        assert reverse and all(-BACKOFF_SPEED <= v and omega == 0.0 for v, omega in reverse)
        assert 0.0 < backed <= BACKOFF_DISTANCE + 1e-9           # straight back, a few cm
        assert outputs[-1][1] == pytest.approx(request[1])     # then the turn it asked for


def test_a_robot_boxed_in_with_something_remembered_behind_stays_still():
    layer = SafetyLayer()
    layer.memory.points = BOXED_IN + [(-0.12, 0.0, 0.0, False)]   # 4.5 cm behind the rear
    steps = round(BLOCKED_TIME / 0.5) + 4
    outputs, _ = drive_layer(layer, (0.03, 1.9), steps)
    assert outputs == [(0.0, 0.0)] * steps
    assert 'behind' in layer.reason


@pytest.mark.parametrize('request_, params', [
    ((0.3, 0.0), SafetyParams()),                       # no turn asked: waiting, not held
    ((0.03, 1.9), SafetyParams(max_reverse_speed=0.0)),  # reversing switched off
])
def test_no_back_off_without_a_refused_turn_or_with_reversing_off(request_, params):
    layer = SafetyLayer(params)
    layer.memory.points = list(BOXED_IN)
    outputs, backed = drive_layer(layer, request_, round(BLOCKED_TIME / 0.5) + 6)
    assert backed == 0.0 and all(v >= 0.0 for v, _ in outputs)


def test_the_robot_boxed_in_by_a_box_dropped_on_its_corner_backs_out_and_reaches_the_ball():
    """Audit world w4 through the ROS-free loop: before, the robot stood 1.7 cm short of the
    box, the turn it asked for refused both ways, for the last 22 s with the ball in view."""
    root = Path(__file__).resolve().parents[2]
    world = root / 'bench' / 'audit_worlds' / 'w4_thin_and_side.yaml'
    model = PlannerModel.load(root / 'follower_planner' / 'models' / 'default_planner.json')
    result = evaluate(run_episode(str(world), model_policy(model)))
    assert result['collisions'] == 0
    assert result['success'], result          # at rest at the ball, nothing touched
