"""Parameter tables of the ``ultrasonic`` and ``motor_driver`` nodes (follower_core.parameters).

``*_TABLE`` rows are declared by every instance (also the simulator's mock drivers); the
``*_HARDWARE_TABLE`` rows only with a hardware backend (``gpio`` or ``fake``), since the
simulated sensors have no pins. Pins are ``CHIP:LINE`` (``gpiochip0:23``), PWM outputs
``pwmchipN:CHANNEL``; the board files in follower_bringup/config/boards/ set them. Hardware
wiring is read-only (it cannot change under a running robot); timeouts, temperature and the
duty map are live.
"""
from __future__ import annotations

from follower_core.hardware import HCSR04_MIN_CYCLE
from follower_core.parameters import Param, Table, table

SONAR_BACKENDS = ('gpio', 'fake', 'sim')
MOTOR_BACKENDS = ('gpio', 'fake', 'sim')
HARDWARE_BACKENDS = ('gpio', 'fake')
BRIDGES = ('l298n', 'two_pwm')
STOP_MODES = ('brake', 'coast')
ENCODER_TYPES = ('quadrature', 'single', 'eqep')

ULTRASONIC_TABLE: Table = table(
    Param('backend', 'gpio', 'sonar hardware: gpio (HC-SR04s on gpiod lines), fake (the same '
          'code on fake devices, docs/drivers.md), sim (inside sim_world)',
          choices=SONAR_BACKENDS, read_only=True),
    Param('rate', 10.0, 'publishing rate of /range/left and /range/right; the sensors are '
          'pinged in turn at least min_ping_interval apart', unit='Hz', low=0.1, high=50.0),
    Param('left_frame_id', 'sonar_left_link', 'header.frame_id of /range/left (sensor 1)'),
    Param('right_frame_id', 'sonar_right_link', 'header.frame_id of /range/right (sensor 2)'),
)

ULTRASONIC_HARDWARE_TABLE: Table = table(
    Param('left_trigger_pin', 'gpiochip0:23', 'TRIG of the left HC-SR04, CHIP:LINE',
          read_only=True),
    Param('left_echo_pin', 'gpiochip0:24', 'ECHO of the left HC-SR04 (through a 5 V -> 3.3 V '
          'divider), CHIP:LINE', read_only=True),
    Param('right_trigger_pin', 'gpiochip0:25', 'TRIG of the right HC-SR04, CHIP:LINE',
          read_only=True),
    Param('right_echo_pin', 'gpiochip0:8', 'ECHO of the right HC-SR04 (divided), CHIP:LINE',
          read_only=True),
    Param('temperature', 20.0, 'air temperature for the speed of sound (331.3 m/s x '
          'sqrt(1 + T/273.15))', unit='C', low=-40.0, high=60.0),
    Param('echo_timeout', 0.05, 'longest wait for the echo to start and to end; no echo -> '
          'NaN, no end -> NaN (stuck high)', unit='s', low=0.005, high=0.5),
    Param('min_ping_interval', HCSR04_MIN_CYCLE, 'least time between two pings of any '
          'sensor, so one does not hear the other (datasheet: 60 ms)', unit='s', low=0.06,
          high=1.0, read_only=True),
)

MOTOR_TABLE: Table = table(
    Param('backend', 'gpio', 'motor hardware: gpio (H-bridge on PWM sysfs + gpiod), fake (the '
          'same code on fake devices), sim (inside sim_world)', choices=MOTOR_BACKENDS,
          read_only=True),
    Param('command_timeout', 0.5, 'stop the wheels when no command arrived for this long',
          unit='s', low=0.01, high=10.0),
    Param('encoder_rate', 50.0, 'publishing rate of /wheel/encoders', unit='Hz', low=1.0,
          high=1000.0, read_only=True),
    Param('left_joint_name', 'left_wheel_joint', 'JointState name of the left wheel',
          read_only=True),
    Param('right_joint_name', 'right_wheel_joint', 'JointState name of the right wheel',
          read_only=True),
)

MOTOR_HARDWARE_TABLE: Table = table(
    Param('bridge', 'l298n', 'H-bridge: l298n (IN1/IN2 GPIO + ENA PWM per motor) or two_pwm '
          '(DRV8833, TB6612 with PWMx high: two PWM inputs per motor)', choices=BRIDGES,
          read_only=True),
    Param('pwm_sysfs_root', '/sys/class/pwm', 'the PWM sysfs folder (another path: a test '
          'tree)', read_only=True),
    Param('pwm_frequency', 20000.0, 'PWM frequency (20 kHz: above hearing)', unit='Hz',
          low=50.0, high=100000.0, read_only=True),
    Param('left_pwm', 'pwmchip0:0', 'left motor PWM (l298n: ENA; two_pwm: IN1), '
          'pwmchipN:CHANNEL', read_only=True),
    Param('right_pwm', 'pwmchip0:1', 'right motor PWM (l298n: ENB; two_pwm: IN3)',
          read_only=True),
    Param('left_pwm_reverse', '', 'two_pwm: left motor IN2 PWM', read_only=True),
    Param('right_pwm_reverse', '', 'two_pwm: right motor IN4 PWM', read_only=True),
    Param('left_in1', 'gpiochip0:5', 'l298n: IN1 (left forward), CHIP:LINE', read_only=True),
    Param('left_in2', 'gpiochip0:6', 'l298n: IN2 (left reverse), CHIP:LINE', read_only=True),
    Param('right_in1', 'gpiochip0:16', 'l298n: IN3 (right forward), CHIP:LINE',
          read_only=True),
    Param('right_in2', 'gpiochip0:20', 'l298n: IN4 (right reverse), CHIP:LINE',
          read_only=True),
    Param('standby_pin', '', 'TB6612 STBY, high while running; empty: none', read_only=True),
    Param('left_inverted', False, 'left motor wired the other way round'),
    Param('right_inverted', False, 'right motor wired the other way round'),
    Param('dead_band', 0.5, 'below this wheel speed the motor is stopped', unit='rad/s',
          low=0.0, high=100.0),
    Param('min_duty', 0.0, 'duty at the dead band (just overcomes static friction)', low=0.0,
          high=1.0),
    Param('max_duty', 1.0, 'duty at max_wheel_speed and the duty limit', low=0.01, high=1.0),
    Param('stop_mode', 'brake', 'a zero command brakes (bridge shorts the motor) or coasts',
          choices=STOP_MODES),
    Param('encoder_type', 'quadrature', 'quadrature (A and B, x4), single (A rising edges, '
          'x1; direction from B when wired, else the command) or eqep (BeagleBone counter, '
          'sysfs)', choices=ENCODER_TYPES, read_only=True),
    Param('left_encoder_a', 'gpiochip0:17', 'left encoder channel A, CHIP:LINE',
          read_only=True),
    Param('left_encoder_b', 'gpiochip0:27', 'left encoder channel B (empty in single mode: '
          'no B wired)',
          read_only=True),
    Param('right_encoder_a', 'gpiochip0:22', 'right encoder channel A', read_only=True),
    Param('right_encoder_b', 'gpiochip0:26', 'right encoder channel B (quadrature)',
          read_only=True),
    Param('left_encoder_inverted', False, 'left encoder counts down when driving forward',
          read_only=True),
    Param('right_encoder_inverted', False, 'right encoder counts down when driving forward',
          read_only=True),
    Param('left_eqep_path', '/sys/bus/counter/devices/counter0/count0/count',
          'eqep: the left wheel counter file', read_only=True),
    Param('right_eqep_path', '/sys/bus/counter/devices/counter1/count0/count',
          'eqep: the right wheel counter file', read_only=True),
)


def duty_check(values: dict) -> str | None:
    """The duty map's parameters must make a map (see follower_core.hardware.DutyMap)."""
    if 'min_duty' in values and values['min_duty'] > values['max_duty']:
        return 'min_duty must not exceed max_duty'
    if 'dead_band' in values and values['dead_band'] >= values['max_wheel_speed']:
        return 'dead_band must be below max_wheel_speed'
    return None
