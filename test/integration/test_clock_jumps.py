"""Simulated time going backwards (a restarted sim_world, a replayed bag): the motion nodes'
watchdogs must still stop the wheels when their inputs go silent, not count the silence from
an input stamp that now lies in the future."""
from __future__ import annotations

from geometry_msgs.msg import Twist
from rclpy.parameter import Parameter
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config
from follower_drivers.backends import MotorBackend
from follower_drivers.motor_driver_node import MotorDriverNode


class SimClock:
    """/clock from the probe: advances 10 ms every 10 ms of wall time; ``jump_to`` moves it."""

    def __init__(self, ros: RosHarness, start: float) -> None:
        self.now = start
        self.publisher = ros.publisher('/clock', Clock)
        ros.node.create_timer(0.01, self._tick)

    def jump_to(self, seconds: float) -> None:
        self.now = seconds

    def _tick(self) -> None:
        self.now += 0.01
        message = Clock()
        message.clock.sec = int(self.now)
        message.clock.nanosec = int((self.now - int(self.now)) * 1e9)
        self.publisher.publish(message)


def _twist(v: float) -> Twist:
    message = Twist()
    message.linear.x = v
    return message


def _wheels(message: JointState) -> tuple[float, float]:
    return tuple(message.velocity)


def test_pi_controller_stops_the_wheels_when_odom_stops_after_time_went_back(
        ros: RosHarness) -> None:
    clock = SimClock(ros, 100.0)
    process = ros.start('follower_control', 'pi_controller', with_robot_yaml=True,
                        param_files=(package_config('follower_control', 'pi_controller.yaml'),),
                        params={'use_sim_time': True})
    commands = ros.subscribe('/wheel/command', JointState)
    cmd_pub = ros.publisher('/cmd_vel', Twist)
    odom_pub = ros.publisher('/odom', Odometry)
    ros.wait_for_subscribers(cmd_pub)
    ros.wait_for_subscribers(odom_pub)
    odom_on = {'on': True}
    ros.node.create_timer(0.05, lambda: cmd_pub.publish(_twist(0.4)))
    ros.node.create_timer(0.05, lambda: odom_on['on'] and odom_pub.publish(Odometry()))
    assert ros.spin_until(lambda: commands and min(_wheels(commands[-1])) > 1.0, 15.0), \
        ros.process_outputs()

    # The clock goes back 90 s (sim_world restarted) and odometry stops at the same moment.
    odom_on['on'] = False
    clock.jump_to(10.0)
    ros.spin_for(2.0)        # four odom timeouts (0.5 s) of simulated time
    assert commands and _wheels(commands[-1]) == (0.0, 0.0), \
        f'wheels {_wheels(commands[-1])} 2 s after odom stopped\n{ros.process_outputs()}'
    assert 'the clock went back since the last odom' in process.output()

    # Odometry on the new clock: control resumes.
    odom_on['on'] = True
    assert ros.spin_until(lambda: min(_wheels(commands[-1])) > 1.0, 15.0), \
        ros.process_outputs()


class Motors(MotorBackend):
    """Remembers the last set-point."""

    def __init__(self) -> None:
        self.last = (0.0, 0.0)

    def set_wheel_velocity(self, left: float, right: float) -> None:
        self.last = (left, right)

    def read_ticks(self) -> tuple[int, int]:
        return (0, 0)


def test_motor_driver_stops_when_commands_stop_after_time_went_back(ros: RosHarness) -> None:
    clock = SimClock(ros, 100.0)
    motors = Motors()
    node = MotorDriverNode(backend=motors, context=ros.context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('command_timeout', value=0.3)])
    ros.executor.add_node(node)
    try:
        command = ros.publisher('/wheel/command', JointState)
        ros.wait_for_subscribers(command)
        assert ros.spin_until(lambda: node.get_clock().now().nanoseconds > 100e9, 10.0)
        command.publish(JointState(name=['left_wheel_joint', 'right_wheel_joint'],
                                   velocity=[6.0, 6.0]))
        assert ros.spin_until(lambda: motors.last == (6.0, 6.0), 5.0)
        clock.jump_to(10.0)            # and no command follows
        ros.spin_for(1.5)              # five command timeouts of simulated time
        assert motors.last == (0.0, 0.0), 'the last command kept the wheels running'
    finally:
        ros.executor.remove_node(node)
        node.destroy_node()


def test_odometry_goes_on_after_time_went_back(ros: RosHarness) -> None:
    """Encoders stamped with the simulated clock; the clock goes back 90 s. Before, every
    later reading was 'not after the last one' and odom stayed silent for 90 s."""
    from builtin_interfaces.msg import Time as TimeMsg
    from rclpy.qos import qos_profile_sensor_data
    clock = SimClock(ros, 100.0)
    process = ros.start('follower_drivers', 'odometry', with_robot_yaml=True,
                        param_files=(package_config('follower_drivers', 'odometry.yaml'),),
                        params={'use_sim_time': True})
    odom = ros.subscribe('/odom', Odometry)
    encoders = ros.publisher('/wheel/encoders', JointState, qos_profile_sensor_data)
    ros.wait_for_subscribers(encoders)

    def publish() -> None:
        now = clock.now
        encoders.publish(JointState(
            header=Header(stamp=TimeMsg(sec=int(now), nanosec=int((now % 1.0) * 1e9))),
            name=['left_wheel_joint', 'right_wheel_joint'], position=[0.0, 0.0]))
    ros.node.create_timer(0.02, publish)
    stamp = lambda message: message.header.stamp.sec + message.header.stamp.nanosec * 1e-9  # noqa
    assert ros.spin_until(lambda: odom and stamp(odom[-1]) > 100.0, 15.0), ros.process_outputs()
    clock.jump_to(10.0)
    assert ros.spin_until(lambda: stamp(odom[-1]) < 20.0, 5.0), ros.process_outputs()
    assert 'the clock went back' in process.output()
