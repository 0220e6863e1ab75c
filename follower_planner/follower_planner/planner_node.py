"""planner: the two networks of section 3.3 (Fig. 8) turn ball and sonar readings into /cmd_vel.

Every ``time_step`` (the paper's 0.5 s, section 5.6) the node assembles [left cm, right cm,
x_angle px, close] with follower_core.planner_inputs (REP 117 ranges, the last x_angle while
the ball is lost, section 3.3) and runs the model file's planner on it: the paper's MLPs
(follower_core.planner_model, ``kind: "mlp"``) or the recurrent planner of its future work
(section 6, follower_core.recurrent, ``kind: "lstm"``), whose state is reset whenever the
inputs go stale or the model fails, since its memory would describe a world that is gone. The
thin adapter adds the safety rules of ARCHITECTURE.md: stale sonar or detector data, or any
model error, publishes a zero twist and warns once per cause; a zero twist is published on
shutdown; a missing or corrupt model file is a clear error and exit status 1.

    ros2 run follower_planner planner --ros-args --params-file config/planner.yaml
"""
from __future__ import annotations

import math
import signal
import sys
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PointStamped, Twist
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from follower_core.planner_inputs import PlannerInputs, StaleInputs
from follower_core.planner_model import FEATURE_NAMES, KIND_MLP, ModelFormatError
from follower_core.planners import KINDS, MLPPlanner, load_planner, rest_when_close

PACKAGE = 'follower_planner'
DEFAULT_MODEL = 'models/default_planner.json'
BACKENDS = ('numpy', 'torch')
PLANNER_KINDS = ('auto',) + KINDS


class PlannerStartupError(RuntimeError):
    """The planner cannot start (no model, bad parameter); main() logs it and exits with 1."""


def _float_param(node: Node, name: str, default: float, description: str, low: float,
                 high: float) -> float:
    node.declare_parameter(name, default, ParameterDescriptor(
        description=f'{description} ({low}..{high})',
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high)]))
    return float(node.get_parameter(name).value)


def default_model_path() -> Path:
    """share/follower_planner/models/default_planner.json of the installed package."""
    from ament_index_python.packages import (PackageNotFoundError,
                                             get_package_share_directory)
    try:
        return Path(get_package_share_directory(PACKAGE)) / DEFAULT_MODEL
    except PackageNotFoundError as error:
        raise PlannerStartupError(f'package {PACKAGE} is not installed, so there is no default '
                                  'model; set the model_path parameter') from error


def load_backend(model_path: Path, backend: str, planner_kind: str = 'auto'):
    """The model and the stepping planner that runs it (follower_core.planners interface).

    MLP files run on numpy, or on torch when asked for; LSTM files (section 6) on numpy only.
    """
    try:
        planner = load_planner(model_path, planner_kind)
    except ModelFormatError as error:
        raise PlannerStartupError(f'cannot use the planner model: {error}') from error
    if backend == 'numpy':
        return planner.model, planner
    if planner.kind != KIND_MLP:
        raise PlannerStartupError(f'backend "{backend}" is for MLP models only; the '
                                  f'{planner.kind} model {model_path} runs on "numpy"')
    try:
        from follower_core.learning import TorchPlanner   # imports torch: only on request
    except ImportError as error:
        raise PlannerStartupError(f'backend "torch" needs torch, which is not importable: '
                                  f'{error}') from error
    return planner.model, MLPPlanner(planner.model, TorchPlanner(planner.model))


class PlannerNode(Node):
    """Runs the planner networks every time step and publishes the desired twist."""

    def __init__(self) -> None:
        super().__init__('planner')
        self.declare_parameter('model_path', '', ParameterDescriptor(
            description='planner model JSON file; empty: the installed '
                        'share/follower_planner/models/default_planner.json'))
        self.declare_parameter('backend', 'numpy', ParameterDescriptor(
            description='inference backend: "numpy" (default, no torch import) or "torch" '
                        '(MLP models only)'))
        self.declare_parameter('planner_kind', 'auto', ParameterDescriptor(
            description='expected model kind: "auto" (whatever the file holds), "mlp" '
                        '(Tables 1/2) or "lstm" (section 6 recurrent planner); a file of '
                        'another kind is refused'))
        self.declare_parameter('rest_when_close', True, ParameterDescriptor(
            description='section 3.2 rule: zero twist while the ball is close (red circle), '
                        'whatever the network says; false: the network alone decides'))
        self.rest_when_close = bool(self.get_parameter('rest_when_close').value)
        self.time_step = _float_param(self, 'time_step', 0.5,
                                      'planning period, s (the paper: 0.5)', 0.01, 10.0)
        sensor_timeout = _float_param(
            self, 'sensor_timeout', 1.0, 'sonar or detector silent for longer than this, s, '
            '-> zero twist', 0.05, 60.0)
        initial_x_angle = _float_param(
            self, 'initial_x_angle', 160.0, 'x_angle used before the ball was ever seen, px',
            0.0, 320.0)
        self.max_linear_speed = _float_param(
            self, 'max_linear_speed', 1.0, '|v| limit of the published twist, m/s (section '
            '5.4: 1)', 0.0, 10.0)
        self.max_angular_speed = _float_param(
            self, 'max_angular_speed', 4.0, '|omega| limit of the published twist, rad/s',
            0.0, 50.0)

        backend = str(self.get_parameter('backend').value)
        if backend not in BACKENDS:
            raise PlannerStartupError(f'backend must be one of {BACKENDS}, got {backend!r}')
        planner_kind = str(self.get_parameter('planner_kind').value)
        if planner_kind not in PLANNER_KINDS:
            raise PlannerStartupError(f'planner_kind must be one of {PLANNER_KINDS}, got '
                                      f'{planner_kind!r}')
        path_text = str(self.get_parameter('model_path').value)
        model_path = Path(path_text).expanduser() if path_text else default_model_path()
        self.model, self.planner = load_backend(model_path, backend, planner_kind)
        trained_step = getattr(self.model, 'time_step', None)
        if trained_step is not None and abs(trained_step - self.time_step) > 1e-9:
            self.get_logger().warn(
                f'the {self.planner.kind} model was trained at a time step of {trained_step} s '
                f'but time_step is {self.time_step} s: its memory will run at the wrong pace')

        self.inputs = PlannerInputs(sensor_timeout=sensor_timeout,
                                    initial_x_angle=initial_x_angle)
        self._stop_cause: str | None = None
        self.publisher = self.create_publisher(Twist, '/cmd_vel', 10)
        sensor = qos_profile_sensor_data
        self.create_subscription(Range, '/range/left', lambda m: self.on_range('left', m), sensor)
        self.create_subscription(Range, '/range/right', lambda m: self.on_range('right', m),
                                 sensor)
        # Best effort subscriptions match both reliable and best-effort detector publishers.
        self.create_subscription(PointStamped, '/ball/detection', self.on_detection, sensor)
        self.create_subscription(Bool, '/ball/close', self.on_close, sensor)
        self.timer = self.create_timer(self.time_step, self.step)
        self.get_logger().info(
            f'planner: {self.planner.kind} model {model_path} ({backend} backend, trained on '
            f'{self.model.training.get("dataset", "unknown data")!s:.80}), every '
            f'{self.time_step} s')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # -- inputs -------------------------------------------------------------------------------
    def on_range(self, side: str, message: Range) -> None:
        """REP 117 range in metres; +-inf and NaN are handled by PlannerInputs."""
        self.inputs.update_range(side, float(message.range), self.now())

    def on_detection(self, message: PointStamped) -> None:
        if math.isfinite(message.point.x):
            self.inputs.update_ball(float(message.point.x), self.now())
        else:
            self.get_logger().warn(f'ignoring a detection with non-finite x_angle '
                                   f'{message.point.x}', throttle_duration_sec=10.0)

    def on_close(self, message: Bool) -> None:
        self.inputs.update_close(bool(message.data), self.now())

    # -- planning step ------------------------------------------------------------------------
    def step(self) -> None:
        """One time step of Fig. 8: inputs -> networks -> clipped twist (or a logged stop)."""
        try:
            features = self.inputs.features(self.now())
        except StaleInputs as reason:
            self.stop(f'stale inputs: {reason}')
            return
        try:
            v, omega = self.planner.step(features)
        except (ValueError, FloatingPointError) as error:
            self.stop(f'model error: {error}')
            return
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.stop(f'model output is not finite (v={v}, omega={omega})')
            return
        if self.rest_when_close:
            v, omega = rest_when_close(features, (v, omega))
        v = float(np.clip(v, -self.max_linear_speed, self.max_linear_speed))
        omega = float(np.clip(omega, -self.max_angular_speed, self.max_angular_speed))
        if self._stop_cause is not None:
            self.get_logger().info('inputs valid again: planning resumes')
            self._stop_cause = None
        self.get_logger().debug(
            'inputs ' + ', '.join(f'{n}={x:.1f}' for n, x in zip(FEATURE_NAMES, features))
            + f' -> v={v:.3f} m/s, omega={omega:.3f} rad/s')
        self.publish(v, omega)

    def stop(self, cause: str) -> None:
        """Publish a zero twist and warn once per cause (the robot must not drive blind)."""
        self._warn_once(cause, f'{cause}; publishing a zero twist')
        self._stop_cause = cause
        self.planner.reset()     # a recurrent planner starts afresh when inputs resume
        self.publish(0.0, 0.0)

    def _warn_once(self, cause: str, text: str) -> None:
        if cause != self._stop_cause:
            self.get_logger().warn(text)
        else:
            self.get_logger().warn(text, throttle_duration_sec=10.0)

    def publish(self, v: float, omega: float) -> None:
        message = Twist()
        message.linear.x = v
        message.angular.z = omega
        self.publisher.publish(message)

    def destroy_node(self) -> None:
        """Publish a final zero twist so that nothing downstream keeps driving."""
        try:
            self.timer.cancel()
            self.publish(0.0, 0.0)
            # Give the reliable writer a moment to deliver it before the process goes away.
            self.publisher.wait_for_all_acked(Duration(seconds=1.0))
        except Exception as error:  # noqa: BLE001 - shutting down; report and carry on
            self.get_logger().error(f'could not publish the final zero twist: {error}')
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the planner (Jazzy shape); exit status 1 when the model cannot be used."""
    # rclpy's signal handler would shut the context down before destroy_node() could publish
    # the final zero twist, so Ctrl-C (and SIGTERM) arrive as a plain KeyboardInterrupt.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    node = None
    status = 0
    try:
        node = PlannerNode()
        # Spin with a wall-clock timeout: on sim time with /clock gone, rclpy.spin() would
        # block in the wait set for ever and the Python Ctrl-C handler would never run.
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.2)
    except PlannerStartupError as error:
        rclpy.logging.get_logger('planner').fatal(str(error))
        status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
