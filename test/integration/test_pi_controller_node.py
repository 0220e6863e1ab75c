"""pi_controller node: cmd_vel + odom -> wheel/command by eqs. 5-9 and 14, with safe stops,
live parameters (set through the SetParameters service, as ``ros2 param set`` does) and
implausible odometry treated as a fault."""
from __future__ import annotations

import math
import statistics

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config

R, L = 0.0325, 0.099        # follower_bringup/config/robot.yaml


def _start(ros: RosHarness, params: dict | None = None):
    process = ros.start('follower_control', 'pi_controller', with_robot_yaml=True,
                        param_files=(package_config('follower_control', 'pi_controller.yaml'),),
                        params=params)
    commands = ros.subscribe('/wheel/command', JointState)
    controlled = ros.subscribe('/cmd_vel_controlled', Twist)
    cmd_pub = ros.publisher('/cmd_vel', Twist)
    odom_pub = ros.publisher('/odom', Odometry)
    ros.wait_for_subscribers(cmd_pub)
    ros.wait_for_subscribers(odom_pub)
    ros.wait_for_publishers('/wheel/command')
    ros.wait_for_publishers('/cmd_vel_controlled')
    return process, commands, controlled, cmd_pub, odom_pub


def _twist(v: float, omega: float) -> Twist:
    message = Twist()
    message.linear.x = v
    message.angular.z = omega
    return message


def _odom(v: float, omega: float) -> Odometry:
    message = Odometry()
    message.header.frame_id = 'odom'
    message.child_frame_id = 'base_link'
    message.twist.twist.linear.x = v
    message.twist.twist.angular.z = omega
    return message


def _wheels(message: JointState) -> dict[str, float]:
    return dict(zip(message.name, message.velocity))


def _feed(ros: RosHarness, publishers: list) -> None:
    """Publish (publisher, message-factory) pairs at 20 Hz from the probe's executor."""
    ros.node.create_timer(0.05, lambda: [pub.publish(make()) for pub, make in publishers])


def test_wheel_command_follows_eq_14_and_stops_on_shutdown(ros: RosHarness) -> None:
    v, omega = 0.4, 1.0
    process, commands, controlled, cmd_pub, odom_pub = _start(ros)
    # Odometry reports exactly the desired twist: zero error, so v_c = v_actual (eqs. 8-9).
    _feed(ros, [(cmd_pub, lambda: _twist(v, omega)), (odom_pub, lambda: _odom(v, omega))])
    assert ros.spin_until(lambda: commands and _wheels(commands[-1])['left_wheel_joint'] != 0.0,
                          15.0), ros.process_outputs()
    ros.spin_for(0.5)
    expected_left = (2 * v - omega * L) / (2 * R)      # eq. 12: 10.785 rad/s
    expected_right = (2 * v + omega * L) / (2 * R)     # eq. 13: 13.831 rad/s
    for message in commands[-10:]:
        wheels = _wheels(message)
        assert wheels['left_wheel_joint'] == pytest.approx(expected_left, rel=1e-6)
        assert wheels['right_wheel_joint'] == pytest.approx(expected_right, rel=1e-6)
        assert message.header.stamp.sec + message.header.stamp.nanosec > 0
    assert controlled[-1].linear.x == pytest.approx(v)
    assert controlled[-1].angular.z == pytest.approx(omega)

    count = len(commands)
    assert process.interrupt() == 0
    assert 'Traceback' not in process.log_path.read_text(encoding='utf-8')
    assert ros.spin_until(lambda: len(commands) > count and
                          set(_wheels(commands[-1]).values()) == {0.0}, 5.0), \
        f'no final zero wheel command after Ctrl-C\n{ros.process_outputs()}'


def _controller_status(diagnostics: list) -> list:
    return [status for array in diagnostics for status in array.status
            if status.name == 'pi_controller']


def test_no_odometry_means_zero_wheels_and_nan_cmd_vel_means_stop(ros: RosHarness) -> None:
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    process, commands, _, cmd_pub, odom_pub = _start(ros)
    state = {'odom': False, 'v': 0.5}
    _feed(ros, [(cmd_pub, lambda: _twist(state['v'], 0.0))])
    ros.node.create_timer(0.05, lambda: state['odom'] and odom_pub.publish(_odom(0.0, 0.0)))
    ros.wait_for_messages(commands, 20)
    ros.spin_for(0.5)             # /cmd_vel has been arriving for a while: still no odometry
    assert all(set(_wheels(m).values()) == {0.0} for m in commands)
    assert 'not driving blind' in process.output()
    assert ros.spin_until(lambda: _controller_status(diagnostics), 10.0)
    status = _controller_status(diagnostics)[-1]
    assert status.level == DiagnosticStatus.WARN and 'no odom' in status.message, status

    state['odom'] = True           # now the loop has a measurement and drives forward
    assert ros.spin_until(lambda: _wheels(commands[-1])['left_wheel_joint'] > 1.0, 10.0), \
        ros.process_outputs()
    assert ros.spin_until(
        lambda: _controller_status(diagnostics)[-1].level == DiagnosticStatus.OK, 10.0)

    state['v'] = math.nan          # a broken planner output is a stop request
    count = len(commands)
    ros.spin_for(0.5)
    assert _wheels(commands[-1]) == {'left_wheel_joint': 0.0, 'right_wheel_joint': 0.0}
    assert len(commands) > count
    assert 'non-finite cmd_vel' in process.output()


def _stamp(message: JointState) -> float:
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def _settled(ros: RosHarness, commands: list, predicate, timeout: float = 10.0) -> bool:
    """Spin until the last five wheel commands all satisfy predicate(left, right)."""
    def check() -> bool:
        return len(commands) >= 5 and all(
            predicate(_wheels(m)['left_wheel_joint'], _wheels(m)['right_wheel_joint'])
            for m in commands[-5:])
    return ros.spin_until(check, timeout)


def test_gains_and_speed_limits_set_at_run_time_change_the_command(ros: RosHarness) -> None:
    # No integral action, so the command is exactly v_c = kp_v * (v_d - 0) (eqs. 5, 8).
    process, commands, controlled, cmd_pub, odom_pub = _start(ros, {'ki_v': 0.0,
                                                                    'ki_omega': 0.0})
    _feed(ros, [(cmd_pub, lambda: _twist(0.4, 0.0)), (odom_pub, lambda: _odom(0.0, 0.0))])
    near = (lambda target: lambda left, right: abs(left - target) < 1e-6 and
            abs(right - target) < 1e-6)
    assert _settled(ros, commands, near(1.5 * 0.4 / R)), ros.process_outputs()

    (result,) = ros.set_parameters('/pi_controller', {'kp_v': 0.5})
    assert result.successful, result.reason
    assert _settled(ros, commands, near(0.5 * 0.4 / R)), \
        f'kp_v 0.5 did not change the command\n{ros.process_outputs()}'
    assert controlled[-1].linear.x == pytest.approx(0.2)

    (result,) = ros.set_parameters('/pi_controller', {'max_linear_speed': 0.1})
    assert result.successful, result.reason
    # The desired 0.4 m/s is clamped to the new 0.1 m/s limit first: v_c = 0.5 * 0.1.
    assert _settled(ros, commands, near(0.5 * 0.1 / R)), \
        f'max_linear_speed 0.1 did not limit the wheels\n{ros.process_outputs()}'

    (result,) = ros.set_parameters('/pi_controller', {'max_wheel_speed': 1.0})
    assert result.successful, result.reason
    assert _settled(ros, commands, near(1.0)), ros.process_outputs()

    # Bad values are refused with a reason, the geometry is read-only: nothing changes.
    (bad,) = ros.set_parameters('/pi_controller', {'kp_v': -1.0})
    assert not bad.successful
    (read_only,) = ros.set_parameters('/pi_controller', {'wheel_radius': 0.05})
    assert not read_only.successful and 'read-only' in read_only.reason.lower()
    assert _settled(ros, commands, near(1.0)), ros.process_outputs()
    assert process.returncode is None


def test_control_rate_set_at_run_time_changes_the_publish_rate(ros: RosHarness) -> None:
    _, commands, _, cmd_pub, odom_pub = _start(ros)
    # Odometry only: a new cmd_vel is answered at once, besides the timer (tested below).
    _feed(ros, [(odom_pub, lambda: _odom(0.0, 0.0))])
    ros.wait_for_messages(commands, 30)

    def period(messages: list) -> float:
        stamps = [_stamp(m) for m in messages]
        return statistics.median(b - a for a, b in zip(stamps, stamps[1:]))

    assert period(commands[-20:]) == pytest.approx(0.02, rel=0.25)   # 50 Hz (the yaml)
    (result,) = ros.set_parameters('/pi_controller', {'control_rate': 10.0})
    assert result.successful, result.reason
    count = len(commands)
    ros.wait_for_messages(commands, count + 12, timeout=20.0)
    assert period(commands[count + 1:]) == pytest.approx(0.1, rel=0.25)   # the new timer


def test_odom_timeout_set_at_run_time_takes_effect(ros: RosHarness) -> None:
    process, commands, _, cmd_pub, odom_pub = _start(ros)
    (result,) = ros.set_parameters('/pi_controller', {'odom_timeout': 5.0})
    assert result.successful, result.reason
    odom_on = {'on': True}
    _feed(ros, [(cmd_pub, lambda: _twist(0.4, 0.0))])
    # Odometry that follows the command (a frozen one is a fault of its own, below).
    ros.node.create_timer(0.05, lambda: odom_on['on'] and odom_pub.publish(_odom(0.4, 0.0)))
    assert _settled(ros, commands, lambda left, right: left > 1.0), ros.process_outputs()
    stops = process.output().count('not driving blind')     # the start, before any odom
    odom_on['on'] = False
    ros.spin_for(1.5)        # three default timeouts without odom: 5 s is the one in force
    assert _wheels(commands[-1])['left_wheel_joint'] > 1.0, ros.process_outputs()
    assert process.output().count('not driving blind') == stops

    (result,) = ros.set_parameters('/pi_controller', {'odom_timeout': 0.5})
    assert result.successful, result.reason
    assert _settled(ros, commands, lambda left, right: left == right == 0.0, 5.0), \
        ros.process_outputs()
    assert process.output().count('not driving blind') == stops + 1


def test_implausible_odometry_stops_the_wheels_logged_once_per_episode(ros: RosHarness) -> None:
    process, commands, _, cmd_pub, odom_pub = _start(ros)
    state = {'cmd': 0.0, 'v': 0.0, 'omega': 0.0}
    _feed(ros, [(cmd_pub, lambda: _twist(state['cmd'], 0.0)),
                (odom_pub, lambda: _odom(state['v'], state['omega']))])
    ros.wait_for_messages(commands, 10)
    stopped = lambda left, right: left == right == 0.0   # noqa: E731

    # cmd_vel zero and a measured -5 m/s: eqs. 8-9 would command full reverse.
    for v, omega in ((-5.0, 0.0), (1e9, 0.0), (0.0, 1e9), (math.inf, 0.0)):
        state['v'], state['omega'] = v, omega
        count = len(commands)
        ros.wait_for_messages(commands, count + 25)      # half a second of control ticks
        assert all(stopped(*_wheels(m).values()) for m in commands[count:]), \
            f'odom v={v}, omega={omega} moved the wheels\n{ros.process_outputs()}'
    assert process.output().count('a sensor fault') == 1, process.output()

    # Plausible odometry returns: control resumes (the wheels follow cmd_vel again).
    state['v'], state['omega'], state['cmd'] = 0.0, 0.0, 0.4
    assert _settled(ros, commands, lambda left, right: left > 1.0 and right > 1.0), \
        ros.process_outputs()
    assert 'plausible odometry again' in process.output()

    # A second episode is logged again, once.
    state['v'] = 1.6               # just beyond 1.5 x max_linear_speed (1.0 m/s)
    assert _settled(ros, commands, stopped), ros.process_outputs()
    ros.spin_for(0.5)
    assert process.output().count('a sensor fault') == 2, process.output()

    # The margin is live: at 2 x max_linear_speed, 1.6 m/s is plausible and control resumes.
    (result,) = ros.set_parameters('/pi_controller', {'odom_plausibility_margin': 2.0})
    assert result.successful, result.reason
    assert _settled(ros, commands, lambda left, right: left != 0.0 and right != 0.0), \
        ros.process_outputs()


def test_a_new_cmd_vel_reaches_the_wheels_at_once_not_at_the_next_tick(
        ros: RosHarness) -> None:
    """On simulated time that stands still no control tick is due, yet a new cmd_vel is turned
    into a wheel command straight away (up to one control period less latency)."""
    from rosgraph_msgs.msg import Clock
    clock_pub = ros.publisher('/clock', Clock)
    process, commands, _, cmd_pub, odom_pub = _start(ros, params={'use_sim_time': True})
    ros.wait_for_subscribers(clock_pub)
    frozen = Clock()
    frozen.clock.sec = 100

    def odom_seen_at_frozen_time() -> bool:
        clock_pub.publish(frozen)
        odom_pub.publish(_odom(0.0, 0.0))
        return bool(commands) and commands[-1].header.stamp.sec == 100
    # Nothing drives yet: the first reaction to odom comes from cmd_vel below (desired zero).
    ros.spin_until(odom_seen_at_frozen_time, 5.0)
    odom_pub.publish(_odom(0.0, 0.0))
    ros.spin_for(0.2)
    count = len(commands)
    cmd_pub.publish(_twist(0.3, 0.0))
    assert ros.spin_until(lambda: any(_wheels(m)['left_wheel_joint'] > 0.0
                                      for m in commands[count:]), 5.0), ros.process_outputs()
    moving = next(m for m in commands[count:] if _wheels(m)['left_wheel_joint'] > 0.0)
    assert (moving.header.stamp.sec, moving.header.stamp.nanosec) == (100, 0)
    assert process.interrupt() == 0


def test_odometry_that_does_not_respond_stops_the_wheels_until_asked_to_rest(
        ros: RosHarness) -> None:
    """Plausible but frozen odometry (a dead encoder reads 0 while the robot drives): eqs. 8-9
    add the correction and the integral until the wheels run at full speed (1.0 m/s for a
    desired 0.4 m/s, before). Now the wheels stop after RESPONSE_TIME, ERROR on diagnostics,
    and stay stopped until a rest command while resting; then control resumes."""
    process, commands, _, cmd_pub, odom_pub = _start(ros)
    diagnostics = ros.subscribe('/diagnostics', DiagnosticArray)
    state = {'cmd': 0.4, 'v': 0.0}
    _feed(ros, [(cmd_pub, lambda: _twist(state['cmd'], 0.0)),
                (odom_pub, lambda: _odom(state['v'], 0.0))])
    stopped = lambda left, right: left == right == 0.0   # noqa: E731
    assert _settled(ros, commands, lambda left, right: left > 1.0), ros.process_outputs()
    start = len(commands)
    assert _settled(ros, commands, stopped), ros.process_outputs()
    peak = max(max(_wheels(m).values()) for m in commands[start:])
    assert peak * R < 0.8, f'the wheels reached {peak * R:.2f} m/s before stopping'
    ros.spin_for(1.0)                           # cmd_vel still 0.4: stays stopped
    assert stopped(*_wheels(commands[-1]).values()), ros.process_outputs()
    assert process.output().count('the wheels do not respond') == 1, process.output()
    assert any(s.level == DiagnosticStatus.ERROR for s in _controller_status(diagnostics))

    state['cmd'] = 0.0                          # asked to rest, and resting: cleared
    ros.spin_for(0.3)
    state['cmd'], state['v'] = 0.4, 0.4         # odometry that follows: control resumes
    assert _settled(ros, commands, lambda left, right: left > 1.0), ros.process_outputs()
    assert 'control resumes' in process.output()
