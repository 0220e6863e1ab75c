"""Two simulated robots under two namespaces in one ROS domain, without crosstalk.

Each robot is odometry, pi_controller and recorder started with
``--ros-args -r __ns:=/robotN`` (their topic names are relative) and a mock motor in the test:
it turns each robot's wheel/command into encoder counters on that robot's wheel/encoders
(ideal motors), so the loop cmd_vel -> pi_controller -> wheel/command -> motor ->
wheel/encoders -> odometry -> odom -> pi_controller is closed per robot. Robot 1 is told to
drive forward, robot 2 to turn on the spot: each must do its own motion only, and every topic
of every node must stay inside its namespace.
"""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from conftest import RosHarness, package_config

N, WRAP = 192, 1 << 16          # follower_bringup/config/robot.yaml
ROBOTS = {'/robot1': (0.2, 0.0), '/robot2': (0.0, -1.0)}   # namespace: (v, omega) to command
NODES = (('follower_drivers', 'odometry', 'odometry.yaml'),
         ('follower_control', 'pi_controller', 'pi_controller.yaml'),
         ('follower_planner', 'recorder', 'recorder.yaml'))
GLOBAL_TOPICS = {'/rosout', '/parameter_events'}   # ROS's own, global by design


class MockMotors:
    """Ideal motors of one robot: the wheel angles integrate the commanded speeds."""

    def __init__(self, ros: RosHarness, namespace: str) -> None:
        self.ros = ros
        self.angles = [0.0, 0.0]
        self.speeds = [0.0, 0.0]
        self.commands: list[JointState] = []
        self.last = None
        self.encoders = ros.publisher(f'{namespace}/wheel/encoders', JointState,
                                      qos_profile_sensor_data)
        ros.node.create_subscription(JointState, f'{namespace}/wheel/command', self.on_command,
                                     10)

    def on_command(self, message: JointState) -> None:
        self.commands.append(message)
        wheels = dict(zip(message.name, message.velocity))
        self.speeds = [wheels['left_wheel_joint'], wheels['right_wheel_joint']]

    def tick(self) -> None:
        now = self.ros.node.get_clock().now()
        if self.last is not None:
            dt = (now - self.last).nanoseconds * 1e-9
            self.angles = [a + s * dt for a, s in zip(self.angles, self.speeds)]
        self.last = now
        message = JointState()
        message.header.stamp = TimeMsg(sec=now.seconds_nanoseconds()[0],
                                       nanosec=now.seconds_nanoseconds()[1])
        message.name = ['left_wheel_joint', 'right_wheel_joint']
        message.position = [float(math.floor(a * N / (2 * math.pi)) % WRAP)
                            for a in self.angles]
        self.encoders.publish(message)


def _twist(v: float, omega: float) -> Twist:
    message = Twist()
    message.linear.x, message.angular.z = v, omega
    return message


def _yaw(message: Odometry) -> float:
    q = message.pose.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


def test_two_robots_in_two_namespaces_do_not_hear_each_other(ros: RosHarness) -> None:
    for namespace in ROBOTS:
        # A /**/<node> key applies under any namespace (a plain node key would not).
        own = ros.tmp_path / f'{namespace[1:]}.yaml'
        own.write_text('/**/recorder:\n  ros__parameters:\n    output_path: '
                       f'{ros.tmp_path / namespace[1:]}.csv\n', encoding='utf-8')
        for package, executable, config in NODES:
            ros.start(package, executable, with_robot_yaml=True,
                      param_files=(package_config(package, config), own),
                      ros_args=('-r', f'__ns:={namespace}'))
    motors = {ns: MockMotors(ros, ns) for ns in ROBOTS}
    odom = {ns: ros.subscribe(f'{ns}/odom', Odometry) for ns in ROBOTS}
    commands = {ns: ros.publisher(f'{ns}/cmd_vel', Twist) for ns in ROBOTS}
    for ns in ROBOTS:
        ros.wait_for_subscribers(commands[ns])
        ros.wait_for_subscribers(motors[ns].encoders)
        ros.wait_for_publishers(f'{ns}/odom')

    def feed() -> None:
        for ns, (v, omega) in ROBOTS.items():
            commands[ns].publish(_twist(v, omega))
            motors[ns].tick()

    ros.node.create_timer(0.02, feed)

    def moved() -> bool:
        return (bool(odom['/robot1']) and odom['/robot1'][-1].pose.pose.position.x > 0.1
                and bool(odom['/robot2']) and _yaw(odom['/robot2'][-1]) < -0.5)

    assert ros.spin_until(moved, 30.0), ros.process_outputs()
    assert all((ros.tmp_path / f'{ns[1:]}.csv').exists() for ns in ROBOTS), \
        ros.process_outputs()
    one, two = odom['/robot1'][-1], odom['/robot2'][-1]
    # Robot 1 drove straight ahead and did not turn; robot 2 turned and did not drive.
    assert abs(_yaw(one)) < 0.05 and abs(one.pose.pose.position.y) < 0.01
    assert math.hypot(two.pose.pose.position.x, two.pose.pose.position.y) < 0.01
    # The measured twists (each over one encoder interval, quantised by the ticks, so single
    # ones can read zero): their mean over the last 20 messages, with the commanded sign.
    v_one = sum(m.twist.twist.linear.x for m in odom['/robot1'][-20:]) / 20
    omega_two = sum(m.twist.twist.angular.z for m in odom['/robot2'][-20:]) / 20
    assert len(odom['/robot1']) >= 20 and len(odom['/robot2']) >= 20
    assert v_one > 0.05 and omega_two < -0.1, (v_one, omega_two)
    for message in motors['/robot1'].commands[-10:]:
        left, right = message.velocity
        assert left > 0.0 and right > 0.0
    for message in motors['/robot2'].commands[-10:]:
        left, right = message.velocity
        assert left > 0.0 > right            # REP 103: a right (clockwise) turn

    # Every topic of every node resolves inside its namespace.
    topics = {name for name, _ in ros.node.get_topic_names_and_types()}
    for ns in ROBOTS:
        for _, executable, _ in NODES:
            # A node's name can reach this probe's graph cache after its topics: wait for it.
            assert ros.spin_until(lambda: (executable, ns) in set(
                ros.node.get_node_names_and_namespaces()), 15.0), f'{ns}/{executable} unknown'
            node_topics = [name for name, _ in
                           ros.node.get_publisher_names_and_types_by_node(executable, ns)
                           + ros.node.get_subscriber_names_and_types_by_node(executable, ns)]
            assert node_topics, f'{ns}/{executable} has no topics'
            outside = [t for t in node_topics
                       if not t.startswith(ns + '/') and t not in GLOBAL_TOPICS]
            assert not outside, f'{ns}/{executable} uses topics outside {ns}: {outside}'
    for name in ('/cmd_vel', '/odom', '/wheel/command', '/wheel/encoders', '/diagnostics',
                 '/cmd_vel_controlled', '/range/left', '/ball/close'):
        assert name not in topics, f'{name} exists outside the namespaces'
