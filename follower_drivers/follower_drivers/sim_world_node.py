"""``sim_world``: hosts the simulated world and, in the same process, the mock drivers.

The node owns a :class:`follower_core.sim.World`, steps its physics at ``physics_rate`` Hz of
simulated time, paced by the steady wall clock at ``real_time_factor`` times real time
(:class:`follower_core.sim.pacing.RealTimePacer`), and publishes /clock after every step. The
driver nodes ``camera``, ``ultrasonic`` and ``motor_driver`` run in the same process with their
``sim`` backends on the same World (one lock guards every world access) and with use_sim_time,
so their rates are in simulated time and the rest of the graph sees exactly the topics of the
real robot. Ground truth for tests and evaluation goes to sim/... (relative names, so a
namespace applies; /clock stays absolute as ROS requires); when the scenario's duration is
reached the node logs the summary of :mod:`follower_core.sim.evaluation`, optionally writes it
as JSON, and (``exit_at_end``) ends the process with status 0.

With ``start_when_ready`` the world holds still until the listed diagnostics statuses report OK
(the `sim` launcher lists the planner's and the controller's): the clock runs and the sensors
report the world as it is at its start, but no scenario time passes and the robot does not
move. Node start-up and DDS discovery between freshly started processes take seconds on a busy
machine, and a world that ran meanwhile started the scenario without the robot (seen: the
planner without ball detections for 3 s while the ball went behind a box). The clock is then
the hold plus the world's time: ground-truth stamps carry it, and the summary's
``start_time`` says how long the hold was (scenario times such as obstacle appearances are in
world time, stamps minus start_time).
"""
from __future__ import annotations

import json
import sys
import threading
import time
from pathlib import Path
from collections.abc import Callable
from typing import Any

import cv2
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64

from follower_core.imaging import array_to_image_fields
from follower_core.parameters import defaults
from follower_core.robot import ROBOT_TABLE, RobotParams
from follower_core.sim import World, load_scenario
from follower_core.sim.evaluation import RunTracker, ended_at_rest, format_summary, run_summary
from follower_core.sim.node_parameters import SIM_WORLD_PARAMETERS, check_sim_world
from follower_core.sim.pacing import RealTimePacer
from follower_drivers.backends import SimCamera, SimMotor, SimSonar
from follower_drivers.camera_node import CameraNode
from follower_drivers.motor_driver_node import MotorDriverNode
from follower_drivers.ultrasonic_node import UltrasonicNode
from follower_ros.geometry import yaw_to_quaternion
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS
from follower_ros.runner import run_nodes

# /clock: reliable and transient-local with depth 1, so a late joiner gets the current time at
# once. rclpy's TimeSource subscribes best-effort/volatile depth 1, which matches this offer.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Ground truth: reliable, so both reliable and best-effort subscribers match.
TRUTH_QOS = QoSProfile(depth=10)


def sim_stamp(seconds: float):
    """builtin_interfaces/Time of a simulated time in seconds."""
    return Time(nanoseconds=int(round(seconds * 1e9))).to_msg()


class SimWorldNode(Node):
    """Steps the World, publishes /clock and the ground truth, ends the run at its duration."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('sim_world', **node_kwargs)
        self.params = declare_table(self, SIM_WORLD_PARAMETERS, apply=self._apply,
                                    check=check_sim_world)
        p = self.params
        self.scenario = load_scenario(p['scenario'])
        self.robot = RobotParams(**{name: p[name] for name in defaults(ROBOT_TABLE)})
        self.world = World(self.scenario, robot=self.robot,
                           seed=None if p['seed'] < 0 else p['seed'])
        self.lock = threading.Lock()
        self.dt = 1.0 / p['physics_rate']
        self.ended = False                 # the run is over and exit_at_end asks to stop
        self.last_summary: dict[str, Any] | None = None

        self.clock_publisher = self.create_publisher(ClockMessage, '/clock', CLOCK_QOS)
        self.odom_publisher = self.create_publisher(Odometry, 'sim/ground_truth/odom', TRUTH_QOS)
        self.ball_publisher = self.create_publisher(PointStamped, 'sim/ground_truth/ball',
                                                    TRUTH_QOS)
        self.collision_publisher = self.create_publisher(Bool, 'sim/collision', TRUTH_QOS)
        self.clearance_publisher = self.create_publisher(Float64, 'sim/min_clearance', TRUTH_QOS)
        self.topdown_publisher = self.create_publisher(Image, 'sim/topdown', QoSProfile(depth=2))

        self.tracker = RunTracker(self.world.robot_pose)
        self._ball_end = None if self.scenario.ball is None else self.scenario.ball.path.end_time
        self._rested = False               # ended early by end_at_rest
        self._finished_logged = False
        self._in_collision = False
        self._next_topdown = 0.0
        self._next_video = 0.0
        self._record_video = p['record_video']
        self._video: cv2.VideoWriter | None = None
        if self._record_video:
            Path(self._record_video).parent.mkdir(parents=True, exist_ok=True)

        # Start gate: the statuses that must be OK before the world moves (hold meanwhile).
        self._wait_for = {name.strip() for name in p['start_when_ready'].split(',')
                          if name.strip()}
        self._ready: dict[str, bool] = {}
        self.held = 0.0                    # simulated s of holding before the world started
        if self._wait_for:
            self.create_subscription(DiagnosticArray, 'diagnostics', self._on_diagnostics,
                                     COMMAND_QOS)
        # Pacing: a steady-clock timer (never the ROS clock, which this node itself drives).
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.pacer = RealTimePacer(self.dt, p['real_time_factor'])
        self._last_wall: float | None = None      # set by the first timer callback
        self.timer = self.create_timer(self.pacer.wall_period, self._on_timer,
                                       clock=self._steady)
        self._publish_clock()
        self._publish_truth()
        self.get_logger().info(
            f'sim_world: scenario {self.scenario.name!r}, '
            f'duration {self.duration:g} s, physics {p["physics_rate"]:g} Hz, '
            f'real_time_factor {p["real_time_factor"]:g}')

    # -- parameters ---------------------------------------------------------------------------
    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Live changes: a new real_time_factor re-times the pacing timer at once."""
        if 'real_time_factor' in changed:
            self.pacer.real_time_factor = values['real_time_factor']
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(self.pacer.wall_period, self._on_timer,
                                           clock=self._steady)
        if 'duration' in changed and self._finished_logged and \
                self._duration_of(values) > self.world.time + 0.5 * self.dt:
            self._finished_logged = False       # a longer run: the world moves again
            self._rested = False
            self.tracker.rest_time = 0.0

    def _duration_of(self, values) -> float:
        return float(values['duration']) if values['duration'] > 0.0 \
            else float(self.scenario.duration)

    @property
    def duration(self) -> float:
        """Run length in simulated s (the parameter, or the scenario's own)."""
        return self._duration_of(self.params)

    @property
    def truth_every(self) -> int:
        """Physics steps per ground-truth sample."""
        return max(1, round(self.params['physics_rate'] / self.params['ground_truth_rate']))

    @property
    def finished(self) -> bool:
        """The run's duration is reached (half a step of tolerance for float sums), or the robot
        rests at the stopped ball (end_at_rest)."""
        return self._rested or self.world.time >= self.duration - 0.5 * self.dt

    # -- stepping ---------------------------------------------------------------------------
    def _on_timer(self) -> None:
        """One physics step when the pacer says one is due (never a burst, see pacing)."""
        if self.ended or self.finished:
            if not self._finished_logged:
                self._finish()
            elif self.params['exit_at_end']:
                self.ended = True          # exit_at_end set to true on a frozen world
            return
        now = time.monotonic()
        wall_dt = 0.0 if self._last_wall is None else now - self._last_wall
        self._last_wall = now
        lagging = self.pacer.lagging
        if not self.pacer.advance(wall_dt):
            return
        if self.pacer.lagging and not lagging:
            self.get_logger().warning(
                f'physics cannot keep up with real_time_factor {self.pacer.real_time_factor:g}'
                ': the simulation runs slower than asked')
        if self._wait_for:
            self._hold()
            return
        self._step()
        if self.finished:
            self._finish()

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name in self._wait_for:
                self._ready[status.name] = status.level == DiagnosticStatus.OK

    def _hold(self) -> None:
        """One step of holding: the clock advances, the world does not, until the statuses
        are OK (or ready_timeout is over); then the world starts at the next step."""
        self.held += self.dt
        self._publish_clock()
        if round(self.held / self.dt) % self.truth_every == 0:
            self._publish_truth()
        missing = sorted(name for name in self._wait_for if not self._ready.get(name))
        if missing and self.held < self.params['ready_timeout'] - 0.5 * self.dt:
            return
        if missing:
            self.get_logger().warning(
                f'starting the world after holding {self.held:.2f} s without an OK status '
                f'from {", ".join(missing)} (ready_timeout)')
        else:
            self.get_logger().info(f'graph ready after holding {self.held:.2f} s: the world '
                                   'starts')
        self._wait_for = set()

    def _step(self) -> None:
        with self.lock:
            self.world.step(self.dt)
            pose = tuple(self.world.robot_pose)
            collision = self.world.collision
        self.tracker.step(self.dt, pose, collision)
        hold = self.params['end_at_rest']
        if 0.0 < hold <= self.tracker.rest_time + 1e-9:
            with self.lock:
                truth = self.world.ground_truth()
            self._rested = ended_at_rest(truth, self.tracker, self._ball_end, hold)
        self._publish_clock()
        if self.tracker.steps % self.truth_every == 0:
            self._publish_truth()
        now = self.world.time
        if now + 1e-9 >= self._next_topdown:
            self._next_topdown = now + 1.0 / self.params['topdown_rate']
            if self.topdown_publisher.get_subscription_count() > 0:
                self._publish_topdown()
        if self._record_video and now + 1e-9 >= self._next_video:
            self._next_video = now + 1.0 / self.params['video_rate']
            self._record_frame()

    def _publish_clock(self) -> None:
        self.clock_publisher.publish(ClockMessage(clock=sim_stamp(self.held + self.world.time)))

    def _publish_truth(self) -> None:
        with self.lock:
            truth = self.world.ground_truth()
        stamp = sim_stamp(self.held + truth.time)
        collision = bool(truth.collision)
        if collision and not self._in_collision:
            self.get_logger().warning(f'collision at t={truth.time:.2f} s')
        self._in_collision = collision

        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = 'world'
        odom.child_frame_id = 'base_link'
        x, y, theta = truth.robot_pose
        odom.pose.pose.position.x = float(x)
        odom.pose.pose.position.y = float(y)
        odom.pose.pose.orientation = yaw_to_quaternion(float(theta))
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
            return self.world.render_topdown(size_px=self.params['topdown_size'])

    def _publish_topdown(self) -> None:
        message = Image(**array_to_image_fields(self._topdown()))
        message.header.stamp = sim_stamp(self.held + self.world.time)
        message.header.frame_id = 'world'
        self.topdown_publisher.publish(message)

    def _record_frame(self) -> None:
        frame = self._topdown()
        if self._video is None:
            height, width = frame.shape[:2]
            self._video = cv2.VideoWriter(self._record_video, cv2.VideoWriter_fourcc(*'MJPG'),
                                          self.params['video_rate'], (width, height))
            if not self._video.isOpened():
                self.get_logger().error(f'cannot write video {self._record_video!r}: '
                                        'recording disabled')
                self._record_video = ''
                self._video = None
                return
        self._video.write(frame)

    # -- the end ----------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """What a run achieved: the numbers of the final log line and of summary_file."""
        with self.lock:
            truth = self.world.ground_truth()
        summary = run_summary(self.scenario.name, truth, self.tracker,
                              end='at_rest' if self._rested else 'duration')
        summary['start_time'] = round(self.held, 6)    # clock time at which the world started
        return summary

    def _finish(self) -> None:
        self._finished_logged = True
        self._publish_truth()
        summary = self.last_summary = self.summary()
        if self.params['summary_file']:
            path = Path(self.params['summary_file'])
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(summary, indent=2) + '\n', encoding='utf-8')
        self.close_video()
        self.get_logger().info('scenario finished: ' + format_summary(summary))
        if self.params['exit_at_end']:
            self.ended = True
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


def run(args: list[str] | None = None) -> int:
    """The world and the mock drivers on one executor (follower_ros.runner); the exit status.

    The runner's conventions (SIGINT/SIGTERM -> 0, start-up errors one line -> 1, a callback
    bug -> 1 after the motors stopped), plus the end of the run: the loop stops when the world
    node says ``ended``. The runner spins with spin_once, never spin_until_future_complete,
    which adds a done-callback to its future on every internal spin and grows without bound.
    """
    built: dict[str, Any] = {}

    def world() -> Node:
        built['world'] = SimWorldNode()
        return built['world']

    def mock(index: int) -> Callable[[], Node]:
        def make() -> Node:
            if 'mocks' not in built:
                built['mocks'] = make_mock_drivers(built['world'])
            return built['mocks'][index]
        return make

    return run_nodes([world, mock(0), mock(1), mock(2)], args=args, name='sim_world',
                     name_by_factory=False,
                     until=lambda: 'world' in built and built['world'].ended)


def main(args: list[str] | None = None) -> None:
    """Run the world and the mock drivers; status 0 at the scenario's end or on a stop."""
    status = run(args)
    if status:
        sys.exit(status)


if __name__ == '__main__':
    main()
