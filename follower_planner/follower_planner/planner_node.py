"""planner: the two networks of section 3.3 (Fig. 8) turn ball and sonar readings into cmd_vel.

A thin adapter around follower_core.planning.PlanningLoop, the same loop the closed-loop
benchmark runs: every ``time_step`` (the paper's 0.5 s, section 5.6) the inputs [left cm,
right cm, x_angle px, close] (follower_core.planner_inputs: REP 117 with each Range's own
limits, detections outside the frame or NaN dropped) go through the model file's planner (the
MLPs of Tables 1/2 or the LSTM of section 6), the bounded lost-ball search
(follower_core.search) and the safety layer (follower_core.safety), which nothing the network
says can get past. Every sonar reading, every close flag and a 20 ms watchdog re-check the
command in force: a silent source stops the robot within ``sensor_timeout`` + 20 ms, a sonar
in the stop zone at once. Parameters come from follower_core.planner_config.PLANNER_TABLE and
are all live; a zero twist is the last thing published on shutdown. Its state goes to
``diagnostics`` (status ``planner``: OK while it plans on live inputs, WARN with the stop cause
otherwise; search phase and safety limit as values), on every change and once per step.

    ros2 run follower_planner planner --ros-args --params-file config/planner.yaml
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from geometry_msgs.msg import PointStamped, Twist
from rclpy.node import Node
from sensor_msgs.msg import Range
from std_msgs.msg import Bool

from follower_core.planner_config import (PLANNER_TABLE, WATCHDOG_PERIOD,
                                          check_planner_values, loop_settings)
from follower_core.planner_model import FEATURE_NAMES, KIND_MLP, ModelFormatError
from follower_core.planners import MLPPlanner, load_planner
from follower_core.planning import Decision, PlanningLoop
from follower_ros.diagnostics import OK, WARN, StatusReporter
from follower_ros.inputs import subscribe_planner_inputs
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS
from follower_ros.runner import StartupError, main_for
from follower_ros.shutdown import publish_final

PACKAGE = 'follower_planner'
DEFAULT_MODEL = 'models/default_planner.json'
MODEL_PARAMETERS = {'model_path', 'backend', 'planner_kind'}


class PlannerStartupError(StartupError):
    """The planner cannot use a model (missing, corrupt, wrong kind or backend)."""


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
    except (ModelFormatError, ValueError) as error:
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


def model_path_of(text: str) -> Path:
    """The model_path parameter as a path (empty: the installed default model)."""
    return Path(text).expanduser() if text else default_model_path()


class PlannerNode(Node):
    """Runs the planning loop on the node's topics and timers and publishes cmd_vel."""

    def __init__(self) -> None:
        super().__init__('planner')
        self._started = False
        self.params = declare_table(self, PLANNER_TABLE, apply=self._apply,
                                    check=check_planner_values)
        values = self.params.as_dict()
        self.model, self.planner = self._load(values)
        self.loop = PlanningLoop(self.planner.step, loop_settings(values),
                                 reset=self.planner.reset)
        self._logged: tuple[str | None, str, str] = (None, '', 'track')
        self.publisher = self.create_publisher(Twist, 'cmd_vel', COMMAND_QOS)
        self.status = StatusReporter(self, period=values['time_step'])
        subscribe_planner_inputs(self, self.on_range, self.on_detection, self.on_close)
        self.timer = self.create_timer(values['time_step'], self.step)
        self.watchdog = self.create_timer(WATCHDOG_PERIOD, self.check)
        self._started = True

    # -- parameters ---------------------------------------------------------------------------
    def _load(self, values: dict[str, Any]):
        path = model_path_of(values['model_path'])
        model, planner = load_backend(path, values['backend'], values['planner_kind'])
        trained_step = getattr(model, 'time_step', None)
        if trained_step is not None and abs(trained_step - values['time_step']) > 1e-9:
            self.get_logger().warning(
                f'the {planner.kind} model was trained at a time step of {trained_step} s '
                f'but time_step is {values["time_step"]} s: its memory will run at the wrong '
                'pace')
        self.get_logger().info(
            f'planner: {planner.kind} model {path} ({values["backend"]} backend, trained on '
            f'{model.training.get("dataset", "unknown data")!s:.80}), every '
            f'{values["time_step"]} s')
        return model, planner

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Make a parameter change take effect; ValueError (the reason) refuses it."""
        if not self._started:
            return
        if changed & MODEL_PARAMETERS:
            try:
                model, planner = self._load(values)
            except PlannerStartupError as error:
                raise ValueError(str(error)) from error
            self.model, self.planner = model, planner
            self.loop.set_policy(planner.step, planner.reset)
        self.loop.configure(loop_settings(values))
        if 'time_step' in changed:
            self.timer.cancel()
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(values['time_step'], self.step)
            self.status.period = values['time_step']

    # -- inputs -------------------------------------------------------------------------------
    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_range(self, side: str, message: Range) -> None:
        """REP 117 range in metres, read against the message's own min_range/max_range."""
        now = self.now()
        if not self.loop.on_range(side, float(message.range), now, float(message.min_range),
                                  float(message.max_range)):
            self.get_logger().warning(
                f'dropping a {side} Range with impossible limits min_range='
                f'{message.min_range}, max_range={message.max_range}',
                throttle_duration_sec=10.0)
        self._publish_recheck(now)

    def on_detection(self, message: PointStamped) -> None:
        if not self.loop.inputs.update_ball(message.point.x, self.now()):
            self.get_logger().warning(
                f'dropping a detection with x_angle {message.point.x} outside the frame '
                f'0..{self.loop.inputs.frame_width:g} px', throttle_duration_sec=10.0)

    def on_close(self, message: Bool) -> None:
        now = self.now()
        self.loop.inputs.update_close(bool(message.data), now)
        self._publish_recheck(now)

    def check(self) -> None:
        """The watchdog: staleness and zones between planning steps."""
        self._publish_recheck(self.now())

    def _publish_recheck(self, now: float) -> None:
        decision = self.loop.recheck(now)
        if decision is not None:
            self._report(decision)
            self.publish(*decision.command)

    # -- planning step ------------------------------------------------------------------------
    def step(self) -> None:
        """One time step of Fig. 8: inputs -> network -> search -> safety layer -> cmd_vel."""
        decision = self.loop.plan(self.now())
        self._report(decision)
        if decision.features is not None and decision.stop_cause is None:
            pairs = zip(FEATURE_NAMES, decision.features)
            self.get_logger().debug(
                'inputs ' + ', '.join(f'{n}={x:.1f}' for n, x in pairs)
                + f' -> v={decision.command[0]:.3f} m/s, omega={decision.command[1]:.3f} rad/s')
        self.publish(*decision.command)

    def _report(self, decision: Decision) -> None:
        """Log each change of stop cause, safety limit and search phase once."""
        cause, limited, phase = self._logged
        logger = self.get_logger()
        if decision.stop_cause != cause:
            if decision.stop_cause is not None:
                logger.warning(f'{decision.stop_cause}; publishing a zero twist')
            else:
                logger.info('inputs valid again: planning resumes')
        if decision.limited and decision.limited != limited:
            logger.info(f'safety layer: {decision.limited}')
        if decision.phase != phase:
            logger.info(f'lost-ball search: {phase} -> {decision.phase}')
        self._logged = (decision.stop_cause, decision.limited, decision.phase)
        self.status.report(OK if decision.stop_cause is None else WARN,
                           decision.stop_cause or 'planning on live inputs', self.now(),
                           values=(('search_phase', decision.phase),
                                   ('safety_limit', decision.limited or 'none')))

    def publish(self, v: float, omega: float) -> None:
        message = Twist()
        message.linear.x = float(v)
        message.angular.z = float(omega)
        self.publisher.publish(message)

    def destroy_node(self) -> None:
        """Publish a final zero twist, delivered, so that nothing downstream keeps driving."""
        try:
            if self._started:
                self.timer.cancel()
                self.watchdog.cancel()
                publish_final(self.publisher, Twist())
        except Exception as error:  # noqa: BLE001 - shutting down; report and carry on
            self.get_logger().error(f'could not publish the final zero twist: {error}')
        super().destroy_node()


main = main_for(PlannerNode, 'planner')


if __name__ == '__main__':
    main()
