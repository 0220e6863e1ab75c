"""``motor_driver`` node: wheel commands in, raw encoder counters out (paper section 4).

Subscribes ``wheel/command`` (JointState velocity, rad/s, eq. 14) and publishes
``wheel/encoders`` (JointState position = raw tick counters, wrapping at
2**encoder_counter_bits). Backends: ``gpio`` (H-bridge on PWM sysfs + gpiod lines, encoders
from gpiod edges or eQEP; follower_drivers.hw.motor), ``fake`` (the same code on fake devices),
``sim`` (inside sim_world).

Safety: the wheels are stopped before the first command, on a bad command (missing joint,
NaN), when commands stop for ``command_timeout``, and on shutdown (all outputs zero); a write
error turns every output off and ends the node with status 1.

The state goes to ``diagnostics`` (status ``motor_driver``, hardware_id the bridge and its PWM
outputs; follower_core.device_health.MotorHealth decides): OK while it drives on live
commands (or has had none yet), WARN with the cause while its watchdog holds the wheels
stopped (commands stopped or were bad: the safe fallback works, nothing drives the robot),
ERROR after a write error (sent before the node exits), when the encoders cannot be read, or
when the PWM guard process ended. Published on change, else once a second.
"""
from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState

from follower_core.device_health import MotorHealth
from follower_core.freshness import is_stale
from follower_core.hardware_params import (HARDWARE_BACKENDS, MOTOR_HARDWARE_TABLE,
                                           MOTOR_TABLE, duty_check)
from follower_core.kinematics import limit_wheel_speeds
from follower_core.parameters import merge, select
from follower_core.robot import ROBOT_TABLE
from follower_drivers.backends import BackendUnavailable, MotorBackend, make_motor_backend
from follower_drivers.joint_state import wheel_values
from follower_ros.diagnostics import StatusReporter
from follower_ros.params import declare_table
from follower_ros.qos import COMMAND_QOS, SENSOR_QOS
from follower_ros.runner import StartupError, main_for


class MotorDriverNode(Node):
    """Applies wheel commands with a watchdog and publishes the encoder counters."""

    def __init__(self, backend: MotorBackend | None = None, **node_kwargs: Any) -> None:
        super().__init__('motor_driver', **node_kwargs)
        self.hardware = None
        self.values = declare_table(
            self, merge(MOTOR_TABLE, select(ROBOT_TABLE, ['max_wheel_speed'])),
            apply=self._apply,
            check=lambda v: None if self.hardware is None
            else duty_check({**self.hardware, **v}))
        backend_name = self.values['backend']
        try:
            if backend is None and backend_name in HARDWARE_BACKENDS:
                self.hardware = declare_table(
                    self, merge(MOTOR_HARDWARE_TABLE, select(ROBOT_TABLE,
                                                             ['encoder_counter_bits',
                                                              'ticks_per_revolution'])),
                    apply=self._apply_hardware,
                    check=lambda v: duty_check({**self.values, **v}))
                from follower_drivers.hw.factory import make_motors
                backend = make_motors(backend_name, {**self.values, **self.hardware})
            elif backend is None:
                backend = make_motor_backend(backend_name)
        except BackendUnavailable as exc:
            raise StartupError(str(exc)) from exc
        self.backend = backend
        self.health = MotorHealth()
        self.status = StatusReporter(self, hardware_id=backend.device)
        self.ticks: tuple[int, int] | None = None
        self.backend.stop()
        self.command = (0.0, 0.0)
        self.last_command_time: Time | None = None
        self._timed_out = False
        self.command_subscription = self.create_subscription(
            JointState, 'wheel/command', self._on_command, COMMAND_QOS)
        self.encoder_publisher = self.create_publisher(JointState, 'wheel/encoders', SENSOR_QOS)
        self.encoder_timer = self.create_timer(1.0 / self.values['encoder_rate'],
                                               self._publish_encoders)
        self.watchdog_timer = self.create_timer(self._watchdog_period(self.values),
                                                self._check_timeout)
        detail = ''
        if self.hardware is not None:
            hw = self.hardware
            detail = (f', {hw["bridge"]} bridge at {hw["pwm_frequency"]:g} Hz PWM, '
                      f'{hw["encoder_type"]} encoders, stop: {hw["stop_mode"]}')
        self.get_logger().info(
            f'motor_driver: {backend_name} backend, |wheel| <= '
            f'{self.values["max_wheel_speed"]:g} rad/s, timeout '
            f'{self.values["command_timeout"]:g} s, encoders at '
            f'{self.values["encoder_rate"]:g} Hz{detail}')

    @staticmethod
    def _watchdog_period(values: dict[str, Any]) -> float:
        return min(0.05, values['command_timeout'] / 5.0)

    def _apply(self, values: dict[str, Any], changed: set[str]) -> None:
        if 'command_timeout' in changed:
            self.destroy_timer(self.watchdog_timer)
            self.watchdog_timer = self.create_timer(self._watchdog_period(values),
                                                    self._check_timeout)
        if 'max_wheel_speed' in changed and self.hardware is not None:
            self._rebuild_duty_map({**self.hardware, **values})

    def _apply_hardware(self, values: dict[str, Any], changed: set[str]) -> None:
        self._rebuild_duty_map({**self.values, **values})
        self.backend.stop_mode = values['stop_mode']
        self.backend.inverted = (values['left_inverted'], values['right_inverted'])
        self._apply_wheels(*self.command)

    def _rebuild_duty_map(self, values: dict[str, Any]) -> None:
        from follower_drivers.hw.factory import duty_map
        self.backend.duty_map = duty_map(values)

    def _apply_wheels(self, left: float, right: float) -> None:
        self.command = (left, right)
        try:
            self.backend.set_wheel_velocity(left, right)
        except OSError as exc:
            self.health.write_failed(str(exc))
            self._report()                   # before the node ends (runner: exit 1)
            raise

    def _seconds(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _report(self) -> None:
        """The health on diagnostics (on change, else once a second)."""
        guard = self.backend.guard_status()
        if guard:
            self.health.guard_exited(guard)
        values = [('command left (rad/s)', f'{self.command[0]:.3f}'),
                  ('command right (rad/s)', f'{self.command[1]:.3f}'),
                  ('command_timeout (s)', f'{self.values["command_timeout"]:g}')]
        drives = getattr(self.backend, 'drives', None)
        if drives is not None:
            values += [(f'duty {side}', f'{direction * duty:+.3f}')
                       for side, (direction, duty) in zip(('left', 'right'), drives)]
        if self.ticks is not None:
            values += [('encoder left (ticks)', str(self.ticks[0])),
                       ('encoder right (ticks)', str(self.ticks[1]))]
        decode_errors = getattr(getattr(self.backend, 'encoders', None), 'decode_errors', None)
        if decode_errors is not None:      # quadrature steps that skipped a state
            values.append(('encoder decode errors', str(decode_errors)))
        seconds = self._seconds()
        self.status.report_health(self.health.status(seconds), seconds, values)

    def stop(self) -> None:
        """Stop both wheels now."""
        self._apply_wheels(0.0, 0.0)

    def _on_command(self, message: JointState) -> None:
        try:
            left, right = wheel_values(message.name, message.velocity,
                                       self.values['left_joint_name'],
                                       self.values['right_joint_name'], 'velocity')
        except (TypeError, ValueError) as exc:
            self.stop()
            self.last_command_time = None
            self.get_logger().warning(f'bad wheel command, wheels stopped: {exc}',
                                      throttle_duration_sec=2.0)
            self.health.stopped(f'bad wheel command ({exc}): check what publishes '
                                'wheel/command')
            self._report()
            return
        limit = self.values['max_wheel_speed']
        limited = limit_wheel_speeds(left, right, limit)
        if limited != (left, right):
            self.get_logger().warning(
                f'wheel command ({left:.2f}, {right:.2f}) rad/s exceeds max_wheel_speed '
                f'{limit:g}: scaled down', throttle_duration_sec=5.0)
        self.last_command_time = self.get_clock().now()
        if self._timed_out:
            self.get_logger().info('wheel commands are back')
            self._timed_out = False
        self._apply_wheels(*limited)
        self.health.command()
        self._report()

    def _check_timeout(self) -> None:
        if self.last_command_time is None:
            return
        age = (self.get_clock().now() - self.last_command_time).nanoseconds * 1e-9
        timeout = self.values['command_timeout']
        if is_stale(age, timeout):
            self.stop()
            self.last_command_time = None
            if not self._timed_out:
                self.get_logger().warning(
                    f'no wheel command for {age:.2f} s (> command_timeout {timeout:g} s): '
                    'wheels stopped' if age >= 0.0 else
                    f'the clock went back {-age:.2f} s since the last wheel command: wheels '
                    'stopped until the next one')
                self._timed_out = True
            self.health.stopped(
                f'no wheel command for command_timeout {timeout:g} s: is the pi_controller '
                'running?' if age >= 0.0 else
                'the clock went back since the last wheel command (until the next one)')
            self._report()

    def _publish_encoders(self) -> None:
        try:
            left, right = self.backend.read_ticks()
        except (OSError, RuntimeError, ValueError) as exc:
            self.get_logger().warning(f'encoder read failed: {exc}', throttle_duration_sec=5.0)
            self.health.encoder_read(self._seconds(), str(exc))
            self._report()
            return
        self.health.encoder_read(self._seconds())
        self.ticks = (int(left), int(right))
        self._report()
        message = JointState()
        message.header.stamp = self.get_clock().now().to_msg()
        message.name = [self.values['left_joint_name'], self.values['right_joint_name']]
        message.position = [float(left), float(right)]
        self.encoder_publisher.publish(message)

    def destroy_node(self) -> None:
        """Stop the wheels (every output zero) before the node goes away."""
        try:
            self.backend.close()
        finally:
            super().destroy_node()


def motor_driver() -> MotorDriverNode:
    """The node with its hardware backend (the runner's log lines name it)."""
    return MotorDriverNode()


main = main_for(motor_driver, 'motor_driver')


if __name__ == '__main__':
    main()
