"""odometry node: a published tick sequence (straight line, then a turn) -> the right odom;
implausible tick steps and stamps going backwards never reach odom; parameters are live."""
from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config

R, L, N = 0.0325, 0.099, 192      # follower_bringup/config/robot.yaml
TICK = 2 * math.pi * R / N        # m per tick (eqs. 16-17)
WRAP = 1 << 16


def _encoders(t: float, left: float, right: float, order: int = 1) -> JointState:
    message = JointState()
    message.header.stamp = TimeMsg(sec=int(t), nanosec=int(round((t % 1.0) * 1e9)))
    names = ['left_wheel_joint', 'right_wheel_joint']
    positions = [float(left), float(right)]
    message.name = names[::order]          # joints in either order (ARCHITECTURE.md)
    message.position = positions[::order]
    return message


def _latch(ros: RosHarness, encoders, odom: list, t: float, left: int,
           right: int | None = None) -> None:
    """Repeat the first sample (best effort) until odom shows the counters are latched.

    Each repeat is a microsecond later: a stamp that is not after the last one is dropped.
    """
    repeats = []

    def latched() -> bool:
        encoders.publish(_encoders(t + 1e-6 * len(repeats), left,
                                   left if right is None else right))
        repeats.append(1)
        return bool(odom)
    assert ros.spin_until(latched, 10.0), ros.process_outputs()


def _plan() -> list[tuple[float, int, int]]:
    """(t, left, right) counters: 0.5 m straight at 0.25 m/s, then +90 deg on the spot."""
    samples = []
    straight = round(0.5 / TICK)                 # 470 ticks
    turn = round(math.pi / 2 * L / 2 / TICK)     # 73 ticks per wheel, opposite ways
    start = WRAP - 200                           # the counters cross 2**16 on the way
    steps = 100
    for k in range(steps + 1):
        ticks = start + straight * k // steps
        samples.append((0.02 * k, ticks % WRAP, ticks % WRAP))
    for k in range(1, 51):
        d = turn * k // 50
        samples.append((0.02 * (steps + k), (start + straight - d) % WRAP,
                        (start + straight + d) % WRAP))
    return samples


@pytest.mark.parametrize('window', [None, 5])
def test_tick_sequence_of_a_line_and_a_turn_gives_the_pose(ros: RosHarness,
                                                           window: int | None) -> None:
    """window None: the shipped odometry.yaml (per-message twist); 5: a rolling window."""
    process = ros.start('follower_drivers', 'odometry', with_robot_yaml=True,
                        param_files=(package_config('follower_drivers', 'odometry.yaml'),),
                        params={} if window is None else
                        {'velocity_rolling_window_size': window})
    window_time = 0.02 * (window or 1)
    odom = ros.subscribe('/odom', Odometry)
    encoders = ros.publisher('/wheel/encoders', JointState, qos_profile_sensor_data)
    ros.wait_for_subscribers(encoders)
    ros.wait_for_publishers('/odom')

    samples = _plan()
    # The first message the node receives only latches the counters (and best-effort messages
    # sent before both ends matched are lost): hold the start until /odom shows it is latched.
    t0, left0, right0 = samples[0]
    _latch(ros, encoders, odom, t0, left0, right0)
    for index, (t, left, right) in enumerate(samples):
        encoders.publish(_encoders(t, left, right, order=1 if index % 2 else -1))
        if index == 60:                                  # a malformed message is skipped
            bad = _encoders(t + 0.01, math.nan, right)
            encoders.publish(bad)
            missing = _encoders(t + 0.01, left, right)
            missing.name = ['left_wheel_joint', 'caster']
            encoders.publish(missing)
        ros.spin_for(0.005)
    # Sensor-data QoS is best effort: repeat the last sample (robot at rest) until it is seen.
    t_end, left, right = samples[-1]

    def final_seen() -> bool:
        encoders.publish(_encoders(t_end + 0.02, left, right))
        return bool(odom) and odom[-1].header.stamp.sec * 1.0 + \
            odom[-1].header.stamp.nanosec * 1e-9 >= t_end + 0.019

    assert ros.spin_until(final_seen, 10.0), ros.process_outputs()
    last = odom[-1]
    assert last.header.frame_id == 'odom'
    assert last.child_frame_id == 'base_link'
    pose = last.pose.pose
    assert pose.position.x == pytest.approx(0.5, abs=2 * TICK)
    assert pose.position.y == pytest.approx(0.0, abs=2 * TICK)
    theta = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
    assert theta == pytest.approx(math.pi / 2, abs=2 * TICK / L)
    assert last.twist.twist.linear.x == 0.0              # at rest after the turn
    assert last.pose.covariance[0] > 0.0 and last.twist.covariance[35] > 0.0
    # While driving straight, the measured speed is the commanded 0.25 m/s, to within one tick
    # per velocity window; the twist variance says so.
    moving = [m for m in odom if m.header.stamp.sec == 1 and m.header.stamp.nanosec < 9e8]
    assert moving, 'no /odom during the straight segment'
    assert all(abs(m.twist.twist.linear.x - 0.25) <= TICK / window_time + 1e-9 for m in moving)
    assert moving[-1].twist.covariance[0] == pytest.approx(TICK ** 2 / (24 * window_time ** 2))
    assert 'bad wheel/encoders message skipped' in process.output()


def _start(ros: RosHarness, **params):
    process = ros.start('follower_drivers', 'odometry', with_robot_yaml=True,
                        param_files=(package_config('follower_drivers', 'odometry.yaml'),),
                        params=params or None)
    odom = ros.subscribe('/odom', Odometry)
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    encoders = ros.publisher('/wheel/encoders', JointState, qos_profile_sensor_data)
    ros.wait_for_subscribers(encoders)
    ros.wait_for_publishers('/odom')
    ros.wait_for_publishers('/diagnostics')     # a status is sent once on change, then 1 Hz
    return process, odom, diagnostics, encoders


def _send(ros: RosHarness, encoders, t: float, left: int, right: int) -> None:
    encoders.publish(_encoders(t, left, right))
    ros.spin_for(0.01)


def _seconds(message) -> float:
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def _levels(diagnostics: list) -> list[bytes]:
    return [status.level for array in diagnostics for status in array.status]


def _repeat_until(ros: RosHarness, encoders, t: float, ticks: int, done) -> float:
    """Repeat the sample (t, ticks) at later stamps, 0.02 s apart, until done(); return the
    last stamp sent."""
    stamp = {'t': t}

    def repeated() -> bool:
        stamp['t'] += 0.02
        encoders.publish(_encoders(stamp['t'], ticks, ticks))
        return done()
    assert ros.spin_until(repeated, 10.0), ros.process_outputs()
    return stamp['t']


def _drive_to_end(ros: RosHarness, encoders, odom: list, t: float, ticks: int) -> Odometry:
    """Repeat the last sample at later stamps until odom shows it; return that odom."""
    _repeat_until(ros, encoders, t, ticks, lambda: bool(odom) and _seconds(odom[-1]) >= t)
    return odom[-1]


def test_a_30000_tick_jump_is_not_integrated_and_is_reported(ros: RosHarness) -> None:
    process, odom, diagnostics, encoders = _start(ros)
    base = 1000
    _latch(ros, encoders, odom, 1.0, base)
    t = 1.0
    for _ in range(5):                                    # standing still
        t += 0.02
        _send(ros, encoders, t, base, base)
    t += 0.02
    _send(ros, encoders, t, base + 30000, base)          # one corrupted reading: 1595 m/s
    assert ros.spin_until(lambda: DiagnosticStatus.ERROR in _levels(diagnostics), 10.0), \
        f'no ERROR diagnostic for a +30000 tick step\n{ros.process_outputs()}'
    error = next(s for a in diagnostics for s in a.status if s.level == DiagnosticStatus.ERROR)
    assert 'implausible encoder step' in error.message and error.name.startswith('odometry')
    # Then the robot drives on at 0.25 m/s for 0.4 s (94 ticks): only that is integrated.
    step = round(0.25 * 0.02 / TICK)
    ticks = base
    for _ in range(20):
        t += 0.02
        ticks += step
        _send(ros, encoders, t, ticks, ticks)
    last = _drive_to_end(ros, encoders, odom, t, ticks)
    assert last.pose.pose.position.x == pytest.approx(20 * step * TICK, abs=2 * step * TICK)
    assert abs(last.pose.pose.position.y) < 1e-9 and last.pose.pose.orientation.z == 0.0
    assert max(abs(m.twist.twist.linear.x) for m in odom) < 0.3, 'the jump reached odom'
    assert max(abs(m.pose.pose.position.x) for m in odom) < 0.2
    assert _levels(diagnostics)[-1] == DiagnosticStatus.OK       # readings plausible again
    # The corrupted reading and the return from it are one episode: one log line.
    assert process.output().count('implausible encoder step') == 1, process.output()
    assert 'odometry resumes' in process.output()


def test_stamps_going_backwards_are_dropped_not_republished(ros: RosHarness) -> None:
    process, odom, _, encoders = _start(ros)
    base = 500
    _latch(ros, encoders, odom, 2.0, base)
    step = round(0.25 * 0.02 / TICK)
    t, ticks = 2.0, base
    for k in range(30):
        t += 0.02
        ticks += step
        # every tenth message carries a stamp from the past (a reordered or replayed one)
        _send(ros, encoders, t - 1.0 if k % 10 == 5 else t, ticks, ticks)
    last = _drive_to_end(ros, encoders, odom, t, ticks)
    stamps = [_seconds(m) for m in odom]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), f'odom stamps went back: {stamps}'
    assert min(stamps) >= 2.0
    # Nothing is lost by dropping: the next reading carries the ticks of the dropped one.
    assert last.pose.pose.position.x == pytest.approx(30 * step * TICK, abs=1e-9)
    assert 'is not after the last one' in process.output()


def test_a_stamp_from_the_future_is_dropped_and_odometry_goes_on(ros: RosHarness) -> None:
    """One reading stamped 1000 s ahead of the clock, with a +30000 tick jump: before, the
    long dt let the jump through (the pose leapt 31.9 m) and every later reading was dropped as
    'not after the last one', so odom fell silent. Now it is dropped and odom goes on."""
    process, odom, _, encoders = _start(ros)
    base = 1000
    _latch(ros, encoders, odom, 1.0, base)
    step = round(0.25 * 0.02 / TICK)
    t, ticks = 1.0, base
    for k in range(20):
        t += 0.02
        ticks += step
        if k == 5:
            future = ros.node.get_clock().now().nanoseconds * 1e-9 + 1000.0
            _send(ros, encoders, future, ticks + 30000, ticks + 30000)
        _send(ros, encoders, t, ticks, ticks)
    last = _drive_to_end(ros, encoders, odom, t, ticks)
    assert max(abs(m.pose.pose.position.x) for m in odom) < 0.2, 'the jump reached odom'
    assert last.pose.pose.position.x == pytest.approx(20 * step * TICK, abs=2 * step * TICK)
    assert 'ahead of the clock' in process.output()


def test_parameters_set_at_run_time_take_effect_or_are_refused(ros: RosHarness) -> None:
    _, odom, diagnostics, encoders = _start(ros)
    _latch(ros, encoders, odom, 1.0, 0)
    (result,) = ros.set_parameters('/odometry', {'odom_frame_id': 'odom_b'})
    assert result.successful, result.reason
    step = round(0.25 * 0.02 / TICK)              # 0.25 m/s = 7.7 rad/s at the wheels
    last = _drive_to_end(ros, encoders, odom, 1.02, step)
    assert last.header.frame_id == 'odom_b'
    # Plausible readings are reported. A status goes out on change, then once a second of
    # stamp time, and a publisher may match the probe after the probe matched it (CI lost the
    # first OK so): readings go on until a status arrives.
    t = _repeat_until(ros, encoders, _seconds(last), step, lambda: bool(diagnostics))
    assert DiagnosticStatus.ERROR not in _levels(diagnostics)
    assert DiagnosticStatus.OK in _levels(diagnostics)

    # A motor limit of 2 rad/s makes the same 7.7 rad/s implausible: rejected at once.
    (result,) = ros.set_parameters('/odometry', {'max_wheel_speed': 2.0})
    assert result.successful, result.reason
    ticks = step
    for _ in range(5):
        t += 0.02
        ticks += step
        _send(ros, encoders, t, ticks, ticks)
    assert ros.spin_until(lambda: DiagnosticStatus.ERROR in _levels(diagnostics), 10.0), \
        ros.process_outputs()

    (read_only,) = ros.set_parameters('/odometry', {'ticks_per_revolution': 100})
    assert not read_only.successful and 'read-only' in read_only.reason.lower()
    (bad,) = ros.set_parameters('/odometry', {'pose_covariance_diagonal': [1.0, 2.0]})
    assert not bad.successful and '6 entries' in bad.reason


def _command(left: float, right: float) -> JointState:
    message = JointState()
    message.name = ['left_wheel_joint', 'right_wheel_joint']
    message.velocity = [float(left), float(right)]
    return message


def test_with_wheel_commands_the_twist_is_the_observers_and_the_choice_is_live(
        ros: RosHarness) -> None:
    """A wheel at 3.05 rad/s moves 1.86 ticks per 20 ms: tick differences jump between 1 and
    2 ticks (0.053 and 0.106 m/s), the default observer (fed with wheel/command) stays near
    the true 0.099 m/s; set to ticks, the quantised twist is back at once."""
    _, odom, _, encoders = _start(ros)
    commands = ros.publisher('/wheel/command', JointState)
    ros.wait_for_subscribers(commands)
    wheel = 3.05                                   # rad/s, both wheels
    true_v = wheel * R
    angle, t = 0.0, 1.0
    _latch(ros, encoders, odom, t, 0)
    odom.clear()

    def drive(seconds: float) -> list[Odometry]:
        nonlocal angle, t
        start = len(odom)
        for _ in range(int(round(seconds / 0.02))):
            commands.publish(_command(wheel, wheel))
            ros.spin_for(0.002)
            t += 0.02
            angle += wheel * 0.02
            ticks = math.floor(angle * N / (2 * math.pi))
            _send(ros, encoders, t, ticks, ticks)
        return odom[start:]

    drive(1.0)                                     # the observer settles
    observed = [m.twist.twist.linear.x for m in drive(1.0)]
    assert len(observed) > 20, ros.process_outputs()
    assert max(abs(v - true_v) for v in observed) < 0.01   # a fifth of one tick's 0.053 m/s
    (result,) = ros.set_parameters('/odometry', {'speed_estimate': 'ticks'})
    assert result.successful, result.reason
    ticked = [m.twist.twist.linear.x for m in drive(1.0)]
    assert len(ticked) > 20, ros.process_outputs()
    assert max(abs(v - true_v) for v in ticked) > 0.04     # one tick per interval off
    assert all(abs(v / (TICK / 0.02) - round(v / (TICK / 0.02))) < 1e-6 for v in ticked)
    (bad,) = ros.set_parameters('/odometry', {'speed_estimate': 'kalman'})
    assert not bad.successful and 'observer' in bad.reason


def test_an_encoder_that_never_ticks_while_its_wheel_is_commanded_stops_odom(
        ros: RosHarness) -> None:
    """An unplugged left encoder, both wheels commanded at 8 rad/s: after stall_timeout (1 s of
    encoder stamps) no more odom (so pi_controller stops the wheels) and an ERROR naming the
    wheel; once the wheels are stopped the odom comes back, standing still (a fault held until
    a tick would keep a robot whose wheels a box blocks stopped for good). (The wall-clock
    command timeout is long here, so a stall of a loaded machine cannot age the command.)"""
    process, odom, diagnostics, encoders = _start(ros, wheel_command_timeout=5.0)
    commands = ros.publisher('/wheel/command', JointState)
    ros.wait_for_subscribers(commands)
    t, right = 1.0, 0
    _latch(ros, encoders, odom, t, 0)
    for _ in range(75):                                   # 1.5 s of readings
        commands.publish(_command(8.0, 8.0))
        t += 0.02
        right += 5                                        # 8 rad/s: 4.9 ticks per 20 ms
        _send(ros, encoders, t, 0, right)
    assert ros.spin_until(lambda: DiagnosticStatus.ERROR in _levels(diagnostics), 10.0), \
        ros.process_outputs()
    error = next(s for a in diagnostics for s in a.status if s.level == DiagnosticStatus.ERROR)
    assert 'left wheel encoder: no tick' in error.message, error.message
    last = max(_seconds(m) for m in odom)
    assert 1.9 < last < 2.1, last                         # odom ended after 1 s of no ticks
    stamp = {'t': t}

    def resumed() -> bool:                                # the controller stopped the wheels
        commands.publish(_command(0.0, 0.0))
        stamp['t'] += 0.02
        encoders.publish(_encoders(stamp['t'], 0, right))
        return max(_seconds(m) for m in odom) > t
    assert ros.spin_until(resumed, 10.0), ros.process_outputs()
    assert ros.spin_until(lambda: _levels(diagnostics)[-1] == DiagnosticStatus.OK, 10.0)

    def at_rest() -> bool:                                # the speed estimate settles at 0
        resumed()
        return abs(max(odom, key=_seconds).twist.twist.linear.x) < 0.01
    assert ros.spin_until(at_rest, 10.0), max(odom, key=_seconds)
    assert process.output().count('no tick') == 1, process.output()
