"""recorder: write the demonstration rows of section 5.2 to CSV, one per time step.

Listens to what the planner listens to (/range/left, /range/right, /ball/detection,
/ball/close) and to the /cmd_vel the person (teleop_keyboard) or any other driver chooses, and
every ``time_step`` appends [left cm, right cm, x_angle, close, v, omega] through
follower_core.recording. Each row is flushed as it is written: stopping the recorder at any
moment loses no row already taken.

    ros2 run follower_planner recorder --ros-args -p output_path:=demos/run1.csv
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import rclpy
from geometry_msgs.msg import PointStamped, Twist
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from follower_core.planner_inputs import PlannerInputs, StaleInputs
from follower_core.recording import DemonstrationWriter

ROBOT_PARAMS = ('wheel_radius', 'wheel_separation', 'ticks_per_revolution',
                'encoder_counter_bits', 'max_wheel_speed', 'max_linear_speed',
                'max_angular_speed')


class Recorder(Node):
    """Samples the planner's inputs and the commanded twist every time step."""

    def __init__(self) -> None:
        super().__init__('recorder')
        self.declare_parameter('output_path', 'demonstrations.csv', ParameterDescriptor(
            description='CSV file to write (a .meta.json sidecar is written beside it)'))
        self.declare_parameter('source', 'robot', ParameterDescriptor(
            description='what produced the data: robot name or scenario name (for the sidecar)'))
        self.declare_parameter('time_step', 0.5, ParameterDescriptor(
            description='sampling period, s (the paper: 0.5)',
            floating_point_range=[FloatingPointRange(from_value=0.01, to_value=10.0)]))
        self.declare_parameter('sensor_timeout', 1.0, ParameterDescriptor(
            description='skip rows while an input is older than this, s',
            floating_point_range=[FloatingPointRange(from_value=0.05, to_value=60.0)]))
        self.declare_parameter('cmd_vel_timeout', 1.0, ParameterDescriptor(
            description='skip rows while /cmd_vel is older than this, s',
            floating_point_range=[FloatingPointRange(from_value=0.05, to_value=60.0)]))
        for name in ROBOT_PARAMS:   # recorded in the sidecar; given by robot.yaml
            self.declare_parameter(name, 0.0 if 'bits' not in name and 'ticks' not in name
                                   else 0, ParameterDescriptor(
                                       description=f'robot description ({name}), for the '
                                                   'sidecar only; see robot.yaml'))
        get = self.get_parameter
        self.time_step = float(get('time_step').value)
        self.cmd_vel_timeout = float(get('cmd_vel_timeout').value)
        self.inputs = PlannerInputs(sensor_timeout=float(get('sensor_timeout').value))
        self.last_cmd: tuple[float, float] | None = None
        self.last_cmd_stamp = -math.inf
        path = Path(str(get('output_path').value)).expanduser()
        self.writer = DemonstrationWriter(path, {
            'source': str(get('source').value), 'time_step': self.time_step,
            'robot': {name: get(name).value for name in ROBOT_PARAMS},
            'recorded_by': 'follower_planner recorder'})
        sensor = qos_profile_sensor_data
        self.create_subscription(Range, '/range/left', lambda m: self.on_range('left', m), sensor)
        self.create_subscription(Range, '/range/right', lambda m: self.on_range('right', m),
                                 sensor)
        self.create_subscription(PointStamped, '/ball/detection', self.on_detection, 10)
        self.create_subscription(Bool, '/ball/close', self.on_close, 10)
        self.create_subscription(Twist, '/cmd_vel', self.on_cmd_vel, 10)
        self.create_timer(self.time_step, self.sample)
        self.get_logger().info(f'recording to {path} every {self.time_step} s')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_range(self, side: str, message: Range) -> None:
        self.inputs.update_range(side, message.range, self.now())

    def on_detection(self, message: PointStamped) -> None:
        if math.isfinite(message.point.x):
            self.inputs.update_ball(message.point.x, self.now())

    def on_close(self, message: Bool) -> None:
        self.inputs.update_close(message.data, self.now())

    def on_cmd_vel(self, message: Twist) -> None:
        if math.isfinite(message.linear.x) and math.isfinite(message.angular.z):
            self.last_cmd = (message.linear.x, message.angular.z)
            self.last_cmd_stamp = self.now()

    def sample(self) -> None:
        now = self.now()
        try:
            features = self.inputs.features(now)
        except StaleInputs as reason:
            self.get_logger().warn(f'row skipped: {reason}', throttle_duration_sec=5.0)
            return
        if self.last_cmd is None or now - self.last_cmd_stamp > self.cmd_vel_timeout:
            self.get_logger().warn('row skipped: no recent /cmd_vel', throttle_duration_sec=5.0)
            return
        self.writer.write(*features, *self.last_cmd)

    def destroy_node(self) -> None:
        self.writer.close()
        self.get_logger().info(f'{self.writer.rows} rows in {self.writer.path}')
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = Recorder()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
