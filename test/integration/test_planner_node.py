"""The planner node: sonar and ball inputs in, /cmd_vel out (section 3.3, Fig. 8)."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, Twist
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from conftest import RosHarness, package_config

TIME_STEP = 0.2
PARAMS = {'time_step': TIME_STEP, 'sensor_timeout': 1.0}


class Inputs:
    """Publishers for what the ultrasonic and ball_detector nodes would send."""

    def __init__(self, ros: RosHarness) -> None:
        self.ros = ros
        self.left = ros.publisher('/range/left', Range, qos_profile_sensor_data)
        self.right = ros.publisher('/range/right', Range, qos_profile_sensor_data)
        self.detection = ros.publisher('/ball/detection', PointStamped, qos_profile_sensor_data)
        self.close = ros.publisher('/ball/close', Bool, qos_profile_sensor_data)

    def wait_for_planner(self) -> None:
        for publisher in (self.left, self.right, self.detection, self.close):
            self.ros.wait_for_subscribers(publisher)

    def send(self, left_m: float = 4.0, right_m: float = 4.0, x_angle: float | None = None,
             close: bool = False, sonar: bool = True) -> None:
        if sonar:
            for publisher, value in ((self.left, left_m), (self.right, right_m)):
                publisher.publish(Range(radiation_type=Range.ULTRASOUND, field_of_view=0.26,
                                        min_range=0.02, max_range=4.0, range=value))
        if x_angle is not None:
            message = PointStamped()
            message.header.frame_id = 'camera_link'
            message.point.x, message.point.y, message.point.z = x_angle, 120.0, 20.0
            self.detection.publish(message)
        self.close.publish(Bool(data=close))

    def drive(self, seconds: float, **values) -> None:
        """Keep publishing the given readings at 20 Hz for a span of time."""
        steps = max(1, int(seconds / 0.05))
        for _ in range(steps):
            self.send(**values)
            self.ros.spin_for(0.05)

    def drive_until(self, predicate, timeout: float = 10.0, **values) -> bool:
        """Keep publishing the readings at 20 Hz until predicate() holds (or the timeout)."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                return False
            self.send(**values)
            self.ros.spin_for(0.05)
        return True


def start_planner(ros: RosHarness, **extra):
    return ros.start('follower_planner', 'planner',
                     param_files=(package_config('follower_planner', 'planner.yaml'),),
                     params={**PARAMS, **extra})


@pytest.mark.parametrize('backend', ['numpy', 'torch'])
def test_ball_on_the_right_turns_right_within_one_time_step(ros: RosHarness,
                                                            backend: str) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros, backend=backend)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: cmd and cmd[-1].angular.z < -0.3, x_angle=290.0), \
        ros.process_outputs()
    assert 0.0 < cmd[-1].linear.x <= 1.0
    count = len(cmd)
    inputs.drive(TIME_STEP + 0.1, x_angle=290.0)   # one step plus scheduling slack
    assert len(cmd) > count, 'no /cmd_vel within one time step\n' + ros.process_outputs()


def test_close_ball_stops_and_lost_ball_keeps_the_last_x_angle(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: len(cmd) >= 3, x_angle=160.0, close=True)
    assert abs(cmd[-1].linear.x) < 0.05 and abs(cmd[-1].angular.z) < 0.1
    assert inputs.drive_until(lambda: cmd[-1].angular.z < -0.3, x_angle=300.0)  # seen right
    count = len(cmd)
    inputs.drive(1.0, x_angle=None)               # ... then lost (close false, no detections)
    assert len(cmd) - count >= 3
    assert all(message.angular.z < -0.3 for message in cmd[count:])


def _planner_status(diagnostics: list) -> list:
    return [status for array in diagnostics for status in array.status
            if status.name == 'planner']


def test_no_sonar_data_gives_a_zero_twist(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    planner = start_planner(ros)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: len(cmd) >= 3, x_angle=300.0, sonar=False), \
        ros.process_outputs()
    assert all(m.linear.x == 0.0 and m.angular.z == 0.0 for m in cmd)
    # Its diagnostics status says why (what sim_world's start_when_ready waits on).
    assert inputs.drive_until(lambda: _planner_status(diagnostics), x_angle=300.0, sonar=False)
    status = _planner_status(diagnostics)[-1]
    assert status.level == DiagnosticStatus.WARN and 'sonar' in status.message, status
    # The sonars come up: it drives, and the status turns OK.
    assert inputs.drive_until(lambda: cmd[-1].angular.z < -0.3, x_angle=300.0)
    assert inputs.drive_until(
        lambda: _planner_status(diagnostics)[-1].level == DiagnosticStatus.OK, x_angle=300.0)
    # They go silent for longer than sensor_timeout: it stops again.
    assert inputs.drive_until(lambda: cmd[-1].linear.x == 0.0 and cmd[-1].angular.z == 0.0,
                              x_angle=300.0, sonar=False)
    assert 'stale inputs' in planner.output()


def test_obstacle_on_the_left_turns_right_and_rep117_inf_reads_as_far(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: cmd and cmd[-1].angular.z < -0.3, left_m=0.3,
                              right_m=float('inf'), x_angle=160.0), ros.process_outputs()
    assert inputs.drive_until(lambda: abs(cmd[-1].angular.z) < 0.2 and cmd[-1].linear.x > 0.15,
                              left_m=float('inf'), right_m=float('inf'), x_angle=160.0)


def test_shutdown_publishes_a_zero_twist(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    planner = start_planner(ros)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: cmd and cmd[-1].angular.z < -0.3, x_angle=300.0), \
        ros.process_outputs()
    count = len(cmd)
    assert planner.interrupt() == 0
    ros.spin_until(lambda: len(cmd) > count and cmd[-1].angular.z == 0.0, 5.0)
    assert cmd[-1].linear.x == 0.0 and cmd[-1].angular.z == 0.0


def test_corrupt_model_file_is_a_clear_error_and_exit_1(ros: RosHarness, tmp_path) -> None:
    path = tmp_path / 'broken.json'
    path.write_text(json.dumps({'format': 'follower_planner_model', 'version': 1}))
    planner = start_planner(ros, model_path=str(path))
    assert planner.wait(timeout=20) == 1
    assert "missing key 'kind'" in planner.output()
    missing = start_planner(ros, model_path=str(tmp_path / 'absent.json'))
    assert missing.wait(timeout=20) == 1
    assert 'cannot read the model file' in missing.output()


LSTM_MODEL = (Path(__file__).resolve().parents[2] / 'follower_planner' / 'models'
              / 'lstm_planner.json')


def test_lstm_model_steers_to_the_ball_stops_when_close_and_kind_is_checked(
        ros: RosHarness) -> None:
    """Section 6's recurrent planner, selected by its model file, drives like the MLPs."""
    cmd = ros.subscribe('/cmd_vel', Twist)
    # The LSTM's memory runs at the pace it was trained at: the paper's 0.5 s.
    planner = start_planner(ros, model_path=str(LSTM_MODEL), planner_kind='lstm',
                            time_step=0.5)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: len(cmd) >= 4 and cmd[-1].angular.z < -0.3,
                              x_angle=290.0), ros.process_outputs()
    assert 0.0 < cmd[-1].linear.x <= 1.0
    assert inputs.drive_until(lambda: len(cmd) >= 4 and cmd[-1].angular.z > 0.3,
                              x_angle=30.0), ros.process_outputs()
    # Close ball straight ahead, also seen by both sonars (as in every recorded close step;
    # a red circle with both sonars at 4 m never occurs in the demonstrations).
    assert inputs.drive_until(lambda: abs(cmd[-1].linear.x) < 0.05
                              and abs(cmd[-1].angular.z) < 0.1, left_m=1.2, right_m=1.2,
                              x_angle=160.0, close=True)
    assert 'lstm model' in planner.output()
    # Asking for an MLP but giving the LSTM file is refused with a clear message.
    wrong = start_planner(ros, model_path=str(LSTM_MODEL), planner_kind='mlp')
    assert wrong.wait(timeout=20) == 1
    assert "holds a 'lstm' model, but a 'mlp' model was asked for" in wrong.output()


# -- issue 8: parameters through SetParameters, input ranges, safety layer, search ----------
def _moving(cmd) -> bool:
    return bool(cmd) and cmd[-1].linear.x > 0.05


def test_speed_limit_time_step_and_bad_values_set_through_the_service(ros: RosHarness,
                                                                      tmp_path) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: _moving(cmd), x_angle=160.0), ros.process_outputs()
    (ok,) = ros.set_parameters('/planner', {'max_linear_speed': 0.05})
    assert ok.successful, ok.reason
    count = len(cmd)
    inputs.drive(1.0, x_angle=160.0)
    assert len(cmd) > count + 2 and all(abs(m.linear.x) <= 0.05 for m in cmd[count:])
    assert cmd[-1].linear.x > 0.0
    # time_step 0.2 s -> 1.0 s: the planning timer is recreated, the period changes.
    count = len(cmd)
    inputs.drive(2.0, x_angle=160.0)
    fast = len(cmd) - count
    (ok,) = ros.set_parameters('/planner', {'time_step': 1.0})
    assert ok.successful, ok.reason
    inputs.drive(0.5, x_angle=160.0)
    count = len(cmd)
    inputs.drive(2.0, x_angle=160.0)
    slow = len(cmd) - count
    assert fast >= 6 and slow <= 3, (fast, slow)
    # Bad values are refused with the reason, and the planner keeps running.
    (bad,) = ros.set_parameters('/planner', {'backend': 'cuda'})
    assert not bad.successful and 'one of numpy, torch' in bad.reason
    (bad,) = ros.set_parameters('/planner', {'planner_kind': 'banana'})
    assert not bad.successful and 'one of auto, mlp, lstm' in bad.reason
    (bad,) = ros.set_parameters('/planner', {'planner_kind': 'lstm'})
    assert not bad.successful and "holds a 'mlp' model" in bad.reason
    broken = tmp_path / 'broken.json'
    broken.write_text('{"format": "follower_planner_model"')
    (bad,) = ros.set_parameters('/planner', {'model_path': str(broken)})
    assert not bad.successful and 'cannot use the planner model' in bad.reason
    (bad,) = ros.set_parameters('/planner', {'stop_distance': 0.5})
    assert not bad.successful and 'slow_distance' in bad.reason
    # A good model file is loaded live: the LSTM, asked for by kind.
    results = ros.set_parameters('/planner', {'model_path': str(LSTM_MODEL),
                                              'planner_kind': 'lstm', 'time_step': 0.5})
    assert all(r.successful for r in results), [r.reason for r in results]
    count = len(cmd)
    assert inputs.drive_until(lambda: len(cmd) > count + 2 and cmd[-1].linear.x > 0.0,
                              x_angle=160.0), ros.process_outputs()


def test_detections_outside_the_frame_or_nan_are_dropped(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    planner = start_planner(ros, keep_time=30.0)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    for seen, bogus, sign in ((290.0, (-50.0, math.nan), -1.0),
                              (30.0, (1000.0, 1e9), 1.0)):
        assert inputs.drive_until(lambda: bool(cmd) and sign * cmd[-1].angular.z > 0.3,
                                  x_angle=seen), ros.process_outputs()
        count = len(cmd)
        for value in bogus:
            inputs.drive(0.6, x_angle=value)
        assert len(cmd) > count + 3
        # Used, -50 would turn left and 1000/1e9 right (1e9: at the 4 rad/s limit).
        assert all(sign * m.angular.z > 0.0 for m in cmd[count:]), \
            [m.angular.z for m in cmd[count:]]
    assert 'dropping a detection with x_angle' in planner.output()


def test_silent_sonars_stop_within_sensor_timeout_plus_50_ms_of_sim_time(
        ros: RosHarness) -> None:
    """Sim time (/clock from the test): the planning step is 1 s, the sonars stop 0.2 s after
    one; only a fast watchdog stops the robot 0.3 s (sensor_timeout) after the last range, long
    before the next planning step (0.8 s after it)."""
    from rosgraph_msgs.msg import Clock
    cmd = ros.subscribe('/cmd_vel', Twist)
    clock = ros.publisher('/clock', Clock)
    start_planner(ros, time_step=1.0, sensor_timeout=0.3, use_sim_time=True)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_subscribers(clock)
    ros.wait_for_publishers('/cmd_vel')
    now = [10.0]

    def tick(sonar: bool = True) -> None:
        now[0] = round(now[0] + 0.01, 3)
        message = Clock()
        message.clock.sec, frac = int(now[0]), now[0] - int(now[0])
        message.clock.nanosec = int(round(frac * 1e9))
        clock.publish(message)
        ros.spin_for(0.03)                  # let the planner take the clock in
        inputs.send(x_angle=160.0, sonar=sonar)
        ros.spin_for(0.03)

    end = time.monotonic() + 60.0
    while not _moving(cmd):
        assert time.monotonic() < end, ros.process_outputs()
        tick()
    for _ in range(20):                     # 0.2 s after the planning step
        tick()
    last_sonar = now[0]
    count = len(cmd)
    while not (len(cmd) > count and cmd[-1].linear.x == 0.0 and cmd[-1].angular.z == 0.0):
        assert now[0] - last_sonar < 0.75, 'no stop before the next planning step'
        tick(sonar=False)
    assert now[0] - last_sonar <= 0.3 + 0.05, now[0] - last_sonar


@pytest.mark.parametrize('left_m', [float('-inf'), 0.08])
def test_a_range_in_the_stop_zone_stops_forward_motion_at_once(ros: RosHarness,
                                                               left_m: float) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros, time_step=5.0)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: _moving(cmd), timeout=20.0, x_angle=160.0), \
        ros.process_outputs()
    count = len(cmd)                        # a planning step just happened: the next in 5 s
    inputs.drive_until(lambda: len(cmd) > count and cmd[-1].linear.x == 0.0, timeout=1.5,
                       left_m=left_m, x_angle=160.0)
    assert len(cmd) > count and cmd[count].linear.x == 0.0, \
        'the stop waited for the planning step'


def test_lost_ball_bounded_turn_towards_its_side_then_stop(ros: RosHarness) -> None:
    cmd = ros.subscribe('/cmd_vel', Twist)
    start_planner(ros, keep_time=0.6, turn_speed=1.0, max_turn=1.0)
    inputs = Inputs(ros)
    inputs.wait_for_planner()
    ros.wait_for_publishers('/cmd_vel')
    assert inputs.drive_until(lambda: bool(cmd) and cmd[-1].angular.z < -0.3, x_angle=300.0)
    count = len(cmd)
    inputs.drive(4.0, x_angle=None)        # lost off the right edge: close false, no detection
    lost = cmd[count:]
    turning = [m for m in lost if m.linear.x == 0.0 and m.angular.z < 0.0]
    assert turning, [(m.linear.x, m.angular.z) for m in lost]
    assert sum(-m.angular.z * TIME_STEP for m in turning) == pytest.approx(1.0, abs=0.05)
    assert all(m.linear.x == 0.0 and m.angular.z == 0.0 for m in lost[-5:])
    assert sum(m.linear.x * TIME_STEP for m in lost) <= 1.0
