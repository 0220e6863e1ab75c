"""recorder: write the demonstration rows of section 5.2 to CSV, one per time step.

Listens to what the planner listens to (range/left, range/right, ball/detection, ball/close)
and to the cmd_vel the person (teleop_keyboard) or any other driver chooses, and every
``time_step`` appends [left cm, right cm, x_angle, close, v, omega] through
follower_core.recording. Each row is flushed as it is written: stopping the recorder at any
moment loses no row already taken. Topic names are relative (the node runs under a namespace).

Parameters: follower_core.recording.RECORDER_TABLE plus the robot description (written to the
sidecar). The timeouts are live; what the sidecar states is read-only, so that it never
describes rows it did not produce.

    ros2 run follower_planner recorder --ros-args -p output_path:=demos/run1.csv
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from geometry_msgs.msg import PointStamped, Twist
from rclpy.node import Node
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from follower_core.parameters import merge
from follower_core.planner_inputs import PlannerInputs, StaleInputs
from follower_core.recording import RECORDER_TABLE, DemonstrationWriter
from follower_core.robot import ROBOT_TABLE
from follower_ros.inputs import subscribe_planner_inputs
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS
from follower_ros.runner import main_for

# The robot description goes into the sidecar once, at start: read-only here.
ROBOT_ROWS = tuple(dataclasses.replace(param, read_only=True) for param in ROBOT_TABLE)
TABLE = merge(RECORDER_TABLE, ROBOT_ROWS)


class Recorder(Node):
    """Samples the planner's inputs and the commanded twist every time step."""

    def __init__(self) -> None:
        super().__init__('recorder')
        self.params = declare_table(self, TABLE, apply=self._apply)
        p = self.params
        self.time_step = p['time_step']
        self.inputs = PlannerInputs(sensor_timeout=p['sensor_timeout'])
        self.last_cmd: tuple[float, float] | None = None
        self.last_cmd_stamp = -math.inf
        path = Path(p['output_path']).expanduser()
        self.writer = DemonstrationWriter(path, {
            'source': p['source'], 'time_step': self.time_step,
            'robot': {param.name: p[param.name] for param in ROBOT_ROWS},
            'recorded_by': 'follower_planner recorder'})
        subscribe_planner_inputs(self, self.on_range, self.on_detection, self.on_close)
        self.create_subscription(Twist, 'cmd_vel', self.on_cmd_vel, COMMAND_QOS)
        self.create_timer(self.time_step, self.sample)
        self.get_logger().info(f'recording to {path} every {self.time_step} s')

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """The timeouts are live (the rest is read-only: it is in the sidecar)."""
        self.inputs.sensor_timeout = values['sensor_timeout']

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
        if self.last_cmd is None or now - self.last_cmd_stamp > self.params['cmd_vel_timeout']:
            self.get_logger().warn('row skipped: no recent cmd_vel', throttle_duration_sec=5.0)
            return
        self.writer.write(*features, *self.last_cmd)

    def destroy_node(self) -> None:
        self.writer.close()
        self.get_logger().info(f'{self.writer.rows} rows in {self.writer.path}')
        super().destroy_node()


main = main_for(Recorder, 'recorder')


if __name__ == '__main__':
    main()
