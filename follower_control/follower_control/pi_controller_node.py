"""``pi_controller`` node: desired twist + measured twist -> wheel speed commands.

Subscribes cmd_vel (desired v, omega) and odom (measured v, omega); a timer at
``control_rate``, and every new cmd_vel at once (no wait for the next tick), runs the PI law of
eqs. 5-9 (follower_core.pi_controller) with dt from the node clock (simulated time works),
converts (v_c, omega_c) to wheel speeds by eq. 14
(follower_core.kinematics) and publishes wheel/command and cmd_vel_controlled. Topic names are
relative, so the node runs under a namespace (``--ros-args -r __ns:=/robot1``).

Parameters come from one table (follower_core.pi_controller.PI_TABLE plus the robot rows of
follower_core.robot.ROBOT_TABLE) and are live: a new gain or limit retunes the controller (the
integral terms carry over), a new control_rate recreates the timer, the timeouts, speed limits
and the plausibility margin are read where they are used; the geometry is read-only.

Safety (ARCHITECTURE.md): no cmd_vel for ``cmd_vel_timeout`` -> desired zero and integrators
reset; no odom for ``odom_timeout`` -> zero wheel command (never drive blind); odometry outside
the physical limits (|v| > margin x max_linear_speed, |omega| > margin x max_angular_speed, or
non-finite) is a fault -> zero wheel command, logged once per episode, control resumes with the
first plausible odom; a measurement that does not respond to the commands (the correction
above follower_core.pi_controller.RESPONSE_* for RESPONSE_TIME: stalled wheels, a dead encoder,
frozen odometry) is a fault -> zero wheel command until the robot is asked to rest and odom
says it rests (ResponseWatch); non-finite cmd_vel -> a stop; a zero wheel command is delivered on
shutdown (follower_ros.shutdown.publish_final). The state goes to ``diagnostics`` (status
``pi_controller``: OK while it controls on live cmd_vel and odom, WARN or ERROR with the cause),
on every change and once a second.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_core import pi_controller as pi
from follower_core.freshness import is_stale
from follower_core.kinematics import DiffDriveKinematics, limit_wheel_speeds
from follower_core.parameters import merge, select
from follower_core.robot import ROBOT_TABLE
from follower_ros.diagnostics import ERROR, OK, WARN, StatusReporter
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS, SENSOR_QOS
from follower_ros.runner import main_for
from follower_ros.shutdown import publish_final

ROBOT_ROWS = ('wheel_radius', 'wheel_separation', 'max_wheel_speed', 'max_linear_speed',
              'max_angular_speed')
TABLE = merge(pi.PI_TABLE, select(ROBOT_TABLE, ROBOT_ROWS))
# Rows a change of which rebuilds the VelocityPIController.
CONTROLLER_ROWS = frozenset({'kp_v', 'ki_v', 'kp_omega', 'ki_omega', 'max_correction_v',
                             'max_correction_omega', 'max_integral_v', 'max_integral_omega',
                             'reference_time_constant', 'max_linear_speed',
                             'max_angular_speed'})
LEFT_JOINT, RIGHT_JOINT = 'left_wheel_joint', 'right_wheel_joint'
ODOM_FAULT = 'implausible odometry'
CLOCK_BACK = ('the clock went back since the last odom: wheels stopped until odom '
              'arrives again, not driving blind')
RESPONSE_FAULT = 'the wheels do not respond to the commands'
CMD_STALE = 'no cmd_vel for more than cmd_vel_timeout: desired twist zero'


def build_controller(values: Mapping[str, Any]) -> pi.VelocityPIController:
    """The PI controller of eqs. 5-9 for the given parameter values."""
    return pi.VelocityPIController(
        values['kp_v'], values['ki_v'], values['kp_omega'], values['ki_omega'],
        values['max_linear_speed'], values['max_angular_speed'], values['max_correction_v'],
        values['max_correction_omega'], values['max_integral_v'], values['max_integral_omega'],
        values['reference_time_constant'])


def _finite(*values: float) -> bool:
    return all(math.isfinite(value) for value in values)


class PiControllerNode(Node):
    """Eqs. 5-9 and 14 between cmd_vel, odom and wheel/command, with stale/bad-input stops."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__('pi_controller', **node_kwargs)
        self.params = declare_table(self, TABLE, apply=self._apply)
        p = self.params
        self.controller = build_controller(p)
        self.kinematics = DiffDriveKinematics(p['wheel_radius'], p['wheel_separation'])
        self.desired = (0.0, 0.0)
        self.measured = (0.0, 0.0)
        self.last_cmd_time: Time | None = None
        self.last_odom_time: Time | None = None
        self.last_tick_time: Time | None = None
        self._stop_cause: str | None = None      # log each cause of a stop once
        self._odom_fault: str | None = None      # set while odometry is implausible
        self._cmd_stale = True
        self.response = pi.ResponseWatch()       # wheels that do not follow -> stop
        self.cmd_subscription = self.create_subscription(
            Twist, 'cmd_vel', self._on_cmd_vel, COMMAND_QOS)
        # Best effort accepts both reliable and best-effort odom publishers.
        self.odom_subscription = self.create_subscription(
            Odometry, 'odom', self._on_odom, SENSOR_QOS)
        self.wheel_publisher = self.create_publisher(JointState, 'wheel/command', COMMAND_QOS)
        self.twist_publisher = self.create_publisher(Twist, 'cmd_vel_controlled', COMMAND_QOS)
        self.status = StatusReporter(self)
        self.timer = self.create_timer(1.0 / p['control_rate'], self._on_timer)
        self.get_logger().info(
            f"pi_controller: kp_v {p['kp_v']:g}, ki_v {p['ki_v']:g}, kp_omega "
            f"{p['kp_omega']:g}, ki_omega {p['ki_omega']:g} at {p['control_rate']:g} Hz")

    # -- live parameters ------------------------------------------------------------------
    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        """Make a parameter change take effect now (a ValueError refuses it)."""
        if changed & CONTROLLER_ROWS:
            controller = build_controller(values)
            controller.carry_integrals_from(self.controller)
            self.controller = controller
        if 'control_rate' in changed:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / values['control_rate'], self._on_timer)
            self.last_tick_time = None

    # -- inputs ---------------------------------------------------------------------------
    def _on_cmd_vel(self, message: Twist) -> None:
        v, omega = message.linear.x, message.angular.z
        if not _finite(v, omega):
            self.get_logger().warning(f'non-finite cmd_vel (v={v}, omega={omega}): '
                                      'treated as stop', throttle_duration_sec=2.0)
            v, omega = 0.0, 0.0
            self.controller.reset()
        self.desired = (v, omega)
        self.last_cmd_time = self.get_clock().now()
        # React at once, not at the next tick: up to one control period (20 ms) less latency
        # from the planner's decision to the wheels.
        self._on_timer(event=True)

    def _on_odom(self, message: Odometry) -> None:
        v, omega = message.twist.twist.linear.x, message.twist.twist.angular.z
        p = self.params
        reason = pi.implausible_twist(v, omega, p['max_linear_speed'], p['max_angular_speed'],
                                      p['odom_plausibility_margin'])
        if reason is not None:
            if self._odom_fault is None:
                self.get_logger().error(f'{reason}: a sensor fault, wheels stopped until '
                                        'plausible odometry returns')
            self._odom_fault = reason
            self.controller.reset()
            return
        if self._odom_fault is not None:
            self.get_logger().info('plausible odometry again')
            self._odom_fault = None
        self.measured = (v, omega)
        self.last_odom_time = self.get_clock().now()

    # -- control loop ---------------------------------------------------------------------
    def _age(self, stamp: Time | None, now: Time) -> float:
        return math.inf if stamp is None else (now - stamp).nanoseconds * 1e-9

    def _on_timer(self, event: bool = False) -> None:
        """One control step: every control period, and at once on a new cmd_vel (``event``;
        then dt may be 0 when no time passed since the last step: no integration)."""
        p = self.params
        now = self.get_clock().now()
        if self.last_tick_time is None:
            dt = 0.0 if event else 1.0 / p['control_rate']
        else:
            dt = (now - self.last_tick_time).nanoseconds * 1e-9
        if dt < 0.0 or (dt == 0.0 and not event):
            # Simulated time has not advanced (or jumped back): nothing to integrate over.
            if dt < 0.0:
                self.last_tick_time = now
            return
        self.last_tick_time = now
        seconds = now.nanoseconds * 1e-9
        if self._odom_fault is not None:
            self._stop(ODOM_FAULT, log=False)    # logged once by _on_odom
            self.status.report(ERROR, ODOM_FAULT, seconds)
            return
        odom_age = self._age(self.last_odom_time, now)
        if is_stale(odom_age, p['odom_timeout']):
            if odom_age < 0.0:
                # Received before the clock went back: forgotten until odom arrives again.
                self.last_odom_time = None
                self._stop(CLOCK_BACK)
            else:
                self._stop(f"no odom for more than odom_timeout ({p['odom_timeout']:g} s): "
                           'wheels stopped, not driving blind')
            self.status.report(WARN, self._stop_cause, seconds)
            return
        desired = self.desired
        if is_stale(self._age(self.last_cmd_time, now), p['cmd_vel_timeout']):
            self.last_cmd_time = None      # one from before the clock went back is forgotten
            if not self._cmd_stale:
                self.get_logger().info(f'{CMD_STALE}, integrators reset')
                self._cmd_stale = True
            desired = (0.0, 0.0)
        else:
            self._cmd_stale = False
        held = self.response.fault is not None
        command = pi.watched_update(self.controller, self.response, desired, self.measured,
                                    dt)                                      # eqs. 5-9
        if self._cmd_stale:
            # Held in reset while there is no command: braking towards zero must not wind up
            # the integrators and bias the first command that arrives.
            self.controller.reset()
        if command is None:
            # Stopped until asked to rest while resting (follower_core ResponseWatch).
            if not held:
                self.get_logger().error(f'{self.response.fault}: wheels stopped until the '
                                        'robot is asked to rest and odometry says it rests')
            self._stop(RESPONSE_FAULT, log=False)
            self.status.report(ERROR, self.response.fault, seconds)
            return
        level, text = ((WARN, CMD_STALE) if self._cmd_stale
                       else (OK, 'controlling on live cmd_vel and odom'))
        self.status.report(level, text, seconds)
        if self._stop_cause is not None:
            self.get_logger().info(f'inputs are back, control resumes ({self._stop_cause})')
            self._stop_cause = None
        v_c, omega_c = command
        left, right = self.kinematics.wheel_speeds(v_c, omega_c)             # eq. 14
        left, right = limit_wheel_speeds(left, right, p['max_wheel_speed'])
        self._publish(left, right, v_c, omega_c, now)

    def _stop(self, cause: str, log: bool = True) -> None:
        if self._stop_cause != cause:
            if log:
                self.get_logger().warning(cause)
            self._stop_cause = cause
        self.controller.reset()
        self._publish(0.0, 0.0, 0.0, 0.0, self.get_clock().now())

    def _wheel_message(self, left: float, right: float, now: Time) -> JointState:
        command = JointState()
        command.header.stamp = now.to_msg()
        command.name = [LEFT_JOINT, RIGHT_JOINT]
        command.velocity = [float(left), float(right)]
        return command

    def _publish(self, left: float, right: float, v_c: float, omega_c: float,
                 now: Time) -> None:
        self.wheel_publisher.publish(self._wheel_message(left, right, now))
        twist = Twist()
        twist.linear.x = float(v_c)
        twist.angular.z = float(omega_c)
        self.twist_publisher.publish(twist)

    def destroy_node(self) -> None:
        """Deliver a zero wheel command, then go away (the motors must not keep running)."""
        try:
            self.timer.cancel()
            self.twist_publisher.publish(Twist())
            publish_final(self.wheel_publisher,
                          self._wheel_message(0.0, 0.0, self.get_clock().now()))
        except Exception as exc:  # noqa: BLE001 - shutting down: report, never mask destroy
            self.get_logger().error(f'could not publish the final zero wheel command: {exc}')
        super().destroy_node()


main = main_for(PiControllerNode, 'pi_controller')


if __name__ == '__main__':
    main()
