# motor_driver node (follower_drivers): wheel/command in, wheel/encoders (raw ticks) out.
# max_wheel_speed, encoder_counter_bits and ticks_per_revolution come from
# follower_bringup/config/robot.yaml (pass that file too). The wiring below is a Raspberry Pi
# 4's with an L298N (follower_bringup/config/boards/rpi4.yaml); the hardware rows exist only
# with backend gpio or fake.
/**/motor_driver:      # any namespace (a plain key only matches /motor_driver)
  ros__parameters:
    backend: gpio             # gpio (PWM sysfs + gpiod) | fake (fake devices) | sim (sim_world)
    command_timeout: 0.5      # s, 0.01..10: stop the wheels when commands stop (live)
    encoder_rate: 50.0        # Hz, 1..1000
    left_joint_name: left_wheel_joint  # JointState name of the left wheel
    right_joint_name: right_wheel_joint  # JointState name of the right wheel
    bridge: l298n             # l298n (IN1/IN2 + ENA) | two_pwm (DRV8833, TB6612 with PWMx high)
    pwm_sysfs_root: /sys/class/pwm   # PWM sysfs folder
    pwm_frequency: 20000.0    # Hz, 50..100000
    left_pwm: pwmchip0:0      # l298n ENA (two_pwm: AIN1), pwmchipN:CHANNEL
    right_pwm: pwmchip0:1     # l298n ENB (two_pwm: BIN1)
    left_pwm_reverse: ''      # two_pwm only: AIN2
    right_pwm_reverse: ''     # two_pwm only: BIN2
    left_in1: gpiochip0:5     # l298n IN1 (left forward), CHIP:LINE
    left_in2: gpiochip0:6     # l298n IN2 (left reverse)
    right_in1: gpiochip0:16   # l298n IN3 (right forward)
    right_in2: gpiochip0:20   # l298n IN4 (right reverse)
    standby_pin: ''           # TB6612 STBY (high while running); empty: none
    left_inverted: false      # left motor wired the other way round (live)
    right_inverted: false     # right motor wired the other way round (live)
    dead_band: 0.5            # rad/s: slower commands stop the motor (live)
    min_duty: 0.0             # duty at the dead band, 0..1 (live)
    max_duty: 1.0             # duty at max_wheel_speed and the duty limit, 0.01..1 (live)
    stop_mode: brake          # brake | coast on a zero command (live); shutdown: all zero
    encoder_type: quadrature  # quadrature (x4) | single (A, x1; direction from B or the command) | eqep
    left_encoder_a: gpiochip0:17
    left_encoder_b: gpiochip0:27
    right_encoder_a: gpiochip0:22
    right_encoder_b: gpiochip0:26
    left_encoder_inverted: false
    right_encoder_inverted: false
    left_eqep_path: /sys/bus/counter/devices/counter0/count0/count
    right_eqep_path: /sys/bus/counter/devices/counter1/count0/count
