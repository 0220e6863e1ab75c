"""``sim_world``: hosts the simulated world and, in the same process, the mock drivers.

The node owns a :class:`follower_core.sim.World`, steps its physics at ``physics_rate`` Hz of
simulated time, paced by the steady wall clock at ``real_time_factor`` times real time, and
publishes /clock after every step. The driver nodes ``camera``, ``ultrasonic`` and
``motor_driver`` run in the same process with their ``sim`` backends on the same World (one
lock guards every world access) and with use_sim_time, so their rates are in simulated time and
the rest of the graph sees exactly the topics of the real robot. Ground truth for tests and
evaluation goes to /sim/...; when the scenario's duration is reached the node logs a summary,
optionally writes it as JSON, and (``exit_at_end``) ends the process with status 0.
"""
from __future__ import annotations

import json
import math
import sys
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import rclpy
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64

from follower_core.imaging import array_to_image_fields
from follower_core.robot import RobotParams
from follower_core.sim import World, load_scenario
from follower_drivers.backends import SimCamera, SimMotor, SimSonar
from follower_drivers.camera_node import CameraNode
from follower_drivers.motor_driver_node import MotorDriverNode
from follower_drivers.parameters import ROBOT_PARAMETERS, declare, declare_robot_parameters
from follower_drivers.ultrasonic_node import UltrasonicNode

# /clock: reliable and transient-local with depth 1, so a late joiner gets the current time at
# once. rclpy's TimeSource subscribes best-effort/volatile depth 1, which matches this offer.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Ground truth: reliable, so both reliable and best-effort subscribers match.
TRUTH_QOS = QoSProfile(depth=10)
# Lag (in steps) behind the wall clock after which the pacing gives up catching up.
MAX_LAG_STEPS = 20


def sim_stamp(seconds: float):
    """builtin_interfaces/Time of a simulated time in seconds."""
    return Time(nanoseconds=int(round(seconds * 1e9))).to_msg()


def yaw_quaternion(theta: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by theta about +z (REP 103: CCW positive)."""
    return 0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0)


class SimWorldNode(Node):
    """Steps the World, publishes /clock and the ground truth, ends the run at its duration."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('sim_world', **node_kwargs)
        scenario_name = declare(self, 'scenario', 'env1',
                                'a shipped scenario name (env1, ...) or a path to a scenario '
                                'YAML file')
        seed = declare(self, 'seed', -1, 'random seed of the world; -1 = the scenario\'s own '
                       'seed (-1..2147483647)', (-1, 2_147_483_647))
        self.duration = declare(self, 'duration', -1.0,
                                'run length in simulated s; -1 = the scenario\'s duration '
                                '(-1.0..86400.0)', (-1.0, 86400.0))
        robot_values = declare_robot_parameters(self, list(ROBOT_PARAMETERS))
        self.physics_rate = declare(self, 'physics_rate', 100.0,
                                    'physics steps per simulated second, Hz (10.0..1000.0)',
                                    (10.0, 1000.0))
        self.real_time_factor = declare(self, 'real_time_factor', 1.0,
                                        'simulated seconds per wall-clock second (0.1..50.0); '
                                        'the run is slower when the CPU cannot keep up',
                                        (0.1, 50.0))
        self.exit_at_end = declare(self, 'exit_at_end', True,
                                   'end the process (status 0) when the scenario duration is '
                                   'reached; false: freeze the world and keep running')
        self.ground_truth_rate = declare(self, 'ground_truth_rate', 50.0,
                                         'rate of the /sim/... ground-truth topics in simulated '
                                         'Hz (1.0..1000.0, at most physics_rate)', (1.0, 1000.0))
        self.topdown_rate = declare(self, 'topdown_rate', 5.0,
                                    'rate of /sim/topdown while subscribed, simulated Hz '
                                    '(0.1..30.0)', (0.1, 30.0))
        self.topdown_size = declare(self, 'topdown_size', 600,
                                    'size of the top-down view in px (100..2000)', (100, 2000))
        self.record_video = declare(self, 'record_video', '',
                                    'path of an .avi (MJPG) of the top-down view; empty: none')
        self.video_rate = declare(self, 'video_rate', 10.0,
                                  'frames per simulated second of record_video (1.0..60.0)',
                                  (1.0, 60.0))
        self.summary_file = declare(self, 'summary_file', '',
                                    'path of a JSON summary written at the end; empty: none')
        self.reach_distance = declare(self, 'reach_distance', 0.55,
                                      'robot-ball centre distance in m that counts as "ball '
                                      'reached" in the summary (0.05..5.0)', (0.05, 5.0))

        self.scenario = load_scenario(scenario_name)
        self.robot = RobotParams(**robot_values)
        self.world = World(self.scenario, robot=self.robot, seed=None if seed < 0 else seed)
        self.lock = threading.Lock()
        if self.duration <= 0.0:
            self.duration = float(self.scenario.duration)
        self.dt = 1.0 / self.physics_rate
        self.done: Future = Future()

        self.clock_publisher = self.create_publisher(ClockMessage, '/clock', CLOCK_QOS)
        self.odom_publisher = self.create_publisher(Odometry, '/sim/ground_truth/odom', TRUTH_QOS)
        self.ball_publisher = self.create_publisher(PointStamped, '/sim/ground_truth/ball',
                                                    TRUTH_QOS)
        self.collision_publisher = self.create_publisher(Bool, '/sim/collision', TRUTH_QOS)
        self.clearance_publisher = self.create_publisher(Float64, '/sim/min_clearance',
                                                         TRUTH_QOS)
        self.topdown_publisher = self.create_publisher(Image, '/sim/topdown', QoSProfile(depth=2))

        self.steps = 0
        self.path_length = 0.0
        self.collision_time = 0.0
        self._in_collision = False
        self._last_pose = tuple(self.world.robot_pose)
        self._truth_every = max(1, round(self.physics_rate / self.ground_truth_rate))
        self._next_topdown = 0.0
        self._next_video = 0.0
        self._video: cv2.VideoWriter | None = None
        if self.record_video:
            Path(self.record_video).parent.mkdir(parents=True, exist_ok=True)

        # Pacing: a steady-clock timer (never the ROS clock, which this node itself drives).
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        wall_step = self.dt / self.real_time_factor
        self._wall_start: float | None = None     # set by the first timer callback
        self._wall_origin = 0.0
        self._steps_at_start = 0
        self._behind_warned = False
        self.timer = self.create_timer(wall_step, self._on_timer, clock=self._steady)
        self._publish_clock()
        self._publish_truth()
        self.get_logger().info(
            f'sim_world: scenario {self.scenario.name!r}, '
            f'duration {self.duration:g} s, physics {self.physics_rate:g} Hz, '
            f'real_time_factor {self.real_time_factor:g}')

    @property
    def finished(self) -> bool:
        """The run's duration is reached (half a step of tolerance for float sums)."""
        return self.world.time >= self.duration - 0.5 * self.dt

    # -- stepping ---------------------------------------------------------------------------
    def _on_timer(self) -> None:
        """One physics step when the wall clock says one is due.

        One step per callback, never a burst: between two steps the executor runs the mock
        drivers' clock updates and timers, so their sample times stay on the physics grid. When
        the CPU cannot keep up the run gets slower than real_time_factor (warned once); it never
        jumps the clock.
        """
        if self.done.done() or self.finished:
            return
        now = time.monotonic()
        if self._wall_start is None:
            self._wall_start = self._wall_origin = now
        due = self._steps_at_start + int((now - self._wall_start) * self.real_time_factor
                                         * self.physics_rate)
        if due <= self.steps:
            return
        if due - self.steps > MAX_LAG_STEPS:
            # Start-up (first renders, discovery) is slow: only a later lag is worth a warning.
            if not self._behind_warned and now - self._wall_origin > 2.0:
                self.get_logger().warning(
                    f'physics cannot keep up with real_time_factor {self.real_time_factor:g}: '
                    'the simulation runs slower than asked')
                self._behind_warned = True
            self._wall_start = now
            self._steps_at_start = self.steps
        self._step()
        if self.finished:
            self._finish()

    def _step(self) -> None:
        with self.lock:
            self.world.step(self.dt)
            pose = tuple(self.world.robot_pose)
        self.steps += 1
        self.path_length += math.hypot(pose[0] - self._last_pose[0], pose[1] - self._last_pose[1])
        self._last_pose = pose
        self._publish_clock()
        if self.steps % self._truth_every == 0:
            self._publish_truth()
        now = self.world.time
        if now + 1e-9 >= self._next_topdown:
            self._next_topdown = now + 1.0 / self.topdown_rate
            if self.topdown_publisher.get_subscription_count() > 0:
                self._publish_topdown()
        if self.record_video and now + 1e-9 >= self._next_video:
            self._next_video = now + 1.0 / self.video_rate
            self._record_frame()

    def _publish_clock(self) -> None:
        self.clock_publisher.publish(ClockMessage(clock=sim_stamp(self.world.time)))

    def _publish_truth(self) -> None:
        with self.lock:
            truth = self.world.ground_truth()
        stamp = sim_stamp(truth.time)
        collision = bool(truth.collision)
        if collision and not self._in_collision:
            self.get_logger().warning(f'collision at t={truth.time:.2f} s')
        if collision:
            self.collision_time += self._truth_every * self.dt
        self._in_collision = collision
        self.last_truth = truth

        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = 'world'
        odom.child_frame_id = 'base_link'
        x, y, theta = truth.robot_pose
        odom.pose.pose.position.x = float(x)
        odom.pose.pose.position.y = float(y)
        q = yaw_quaternion(float(theta))
        (odom.pose.pose.orientation.x, odom.pose.pose.orientation.y,
         odom.pose.pose.orientation.z, odom.pose.pose.orientation.w) = q
        v, omega = truth.robot_twist[0], truth.robot_twist[-1]
        odom.twist.twist.linear.x = float(v)
        odom.twist.twist.angular.z = float(omega)
        self.odom_publisher.publish(odom)

        if truth.ball_xyz is not None:          # a scenario may have no ball
            ball = PointStamped()
            ball.header.stamp = stamp
            ball.header.frame_id = 'world'
            ball.point.x, ball.point.y, ball.point.z = (float(c) for c in truth.ball_xyz)
            self.ball_publisher.publish(ball)
        self.collision_publisher.publish(Bool(data=collision))
        self.clearance_publisher.publish(Float64(data=float(truth.min_clearance)))

    def _topdown(self):
        with self.lock:
            return self.world.render_topdown(size_px=self.topdown_size)

    def _publish_topdown(self) -> None:
        message = Image(**array_to_image_fields(self._topdown()))
        message.header.stamp = sim_stamp(self.world.time)
        message.header.frame_id = 'world'
        self.topdown_publisher.publish(message)

    def _record_frame(self) -> None:
        frame = self._topdown()
        if self._video is None:
            height, width = frame.shape[:2]
            self._video = cv2.VideoWriter(self.record_video, cv2.VideoWriter_fourcc(*'MJPG'),
                                          self.video_rate, (width, height))
            if not self._video.isOpened():
                self.get_logger().error(f'cannot write video {self.record_video!r}: '
                                        'recording disabled')
                self.record_video = ''
                self._video = None
                return
        self._video.write(frame)

    # -- the end ----------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """What a run achieved: the numbers of the final log line and of summary_file."""
        with self.lock:
            truth = self.world.ground_truth()
        ball_distance = float(truth.ball_distance) if truth.ball_xyz is not None else math.nan
        return {
            'scenario': str(self.scenario.name),
            'duration': round(float(truth.time), 6),
            'collisions': int(truth.collision_count),
            'collision_time': round(self.collision_time, 6),
            'min_clearance': float(truth.min_clearance),
            'final_ball_distance': ball_distance,       # m, base_link to ball centre
            'path_length': self.path_length,
            'ball_reached': bool(ball_distance <= self.reach_distance),   # nan -> False
        }

    def _finish(self) -> None:
        self._publish_truth()
        summary = self.summary()
        if self.summary_file:
            path = Path(self.summary_file)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(summary, indent=2) + '\n', encoding='utf-8')
        self.close_video()
        self.get_logger().info('scenario finished: ' + ', '.join(
            f'{key}={value:.3f}' if isinstance(value, float) else f'{key}={value}'
            for key, value in summary.items()))
        self.timer.cancel()
        if self.exit_at_end:
            self.done.set_result(summary)
        else:
            self.get_logger().info('exit_at_end is false: the world stays frozen')

    def close_video(self) -> None:
        """Finish the recording (also on Ctrl-C, so the file stays playable)."""
        if self._video is not None:
            self._video.release()
            self._video = None

    def destroy_node(self) -> None:
        self.close_video()
        super().destroy_node()


def make_mock_drivers(world_node: SimWorldNode, **node_kwargs) -> list[Node]:
    """The camera, ultrasonic and motor_driver nodes on the sim backends of world_node's World.

    They read their own parameters (a node-name keyed --params-file works for all of them),
    except ``backend`` and ``use_sim_time``, which are forced here.
    """
    overrides = [Parameter('backend', value='sim'), Parameter('use_sim_time', value=True)]
    world, lock = world_node.world, world_node.lock
    motor_overrides = overrides + [Parameter('max_wheel_speed',
                                             value=world_node.robot.max_wheel_speed)]
    return [
        CameraNode(backend=SimCamera(world, lock), parameter_overrides=overrides, **node_kwargs),
        UltrasonicNode(backend=SimSonar(world, lock, getattr(world_node.scenario, 'sonar', None)),
                       parameter_overrides=overrides,
                       **node_kwargs),
        MotorDriverNode(backend=SimMotor(world, lock), parameter_overrides=motor_overrides,
                        **node_kwargs),
    ]


def main(args: list[str] | None = None) -> None:
    """Run the world and the mock drivers in one executor; status 0 at the scenario's end."""
    rclpy.init(args=args)
    nodes: list[Node] = []
    status = 0
    executor = SingleThreadedExecutor()
    try:
        world_node = SimWorldNode()
        nodes.append(world_node)
        nodes.extend(make_mock_drivers(world_node))
        for node in nodes:
            executor.add_node(node)
        executor.spin_until_future_complete(world_node.done)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (FileNotFoundError, ParameterException, ValueError, KeyError) as exc:
        rclpy.logging.get_logger('sim_world').fatal(f'sim_world cannot start: {exc}')
        status = 1
    finally:
        for node in reversed(nodes):     # motor_driver first: it stops the wheels
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    if status:
        sys.exit(status)


if __name__ == '__main__':
    main()
