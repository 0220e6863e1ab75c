# BeagleBone Black (AM335x, 1 GHz, 512 MB: the paper's board). Headers P8/P9; a pin
# GPIOn_m is line m of gpiochipn. Wiring: docs/hardware.md, "BeagleBone Black". Given after
# robot.yaml and the packages' own files (the robot launcher: --board beaglebone_black).
# Pins are CHIP:LINE (libgpiod); PWM outputs pwmchipN:CHANNEL (/sys/class/pwm; the chip
# numbers of the eHRPWMs depend on the kernel: `ls -l /sys/class/pwm` shows which is 48302200).
/**:
  ros__parameters:
    # Robot constants of this build (docs/hardware.md: measuring R, L and N).
    wheel_radius: 0.0325          # m, R: 65 mm wheels
    wheel_separation: 0.099       # m, L: contact point to contact point
    ticks_per_revolution: 192     # N: 48 CPR x4 (eQEP counts every edge of A and B)
    encoder_counter_bits: 16      # published counter width (the 32-bit eQEP count is wrapped)
    max_wheel_speed: 32.0         # rad/s: 300 rpm motors at 6 V
/**/camera:            # any namespace (a plain key only matches /camera)
  ros__parameters:
    backend: v4l2                 # a USB webcam (UVC) on the host USB port
    device: /dev/video0           # first V4L2 device
    frame_rate: 5.0               # Hz: the rate plan of docs/hardware.md for one 1 GHz core
/**/ultrasonic:        # any namespace (a plain key only matches /ultrasonic)
  ros__parameters:
    backend: gpio                 # HC-SR04s on P8
    rate: 5.0                     # Hz published: enough for a 0.5 s (here 1 s) planning step
    left_trigger_pin: gpiochip1:13   # P8_11 = GPIO1_13: left TRIG
    left_echo_pin: gpiochip1:12      # P8_12 = GPIO1_12: left ECHO via a 1k/2k divider (5 V -> 3.3 V)
    right_trigger_pin: gpiochip1:15  # P8_15 = GPIO1_15: right TRIG
    right_echo_pin: gpiochip1:14     # P8_16 = GPIO1_14: right ECHO via divider
/**/motor_driver:      # any namespace (a plain key only matches /motor_driver)
  ros__parameters:
    backend: gpio                 # DRV8833 on two eHRPWM modules, encoders on the eQEPs
    encoder_rate: 25.0            # Hz: half the Pi's (rate plan, docs/hardware.md)
    bridge: two_pwm               # DRV8833: AIN1/AIN2, BIN1/BIN2 all PWM
    pwm_frequency: 20000.0        # Hz: DRV8833 takes up to 250 kHz
    left_pwm: pwmchip4:0          # EHRPWM1A, P9_14 -> AIN1 (config-pin P9_14 pwm)
    left_pwm_reverse: pwmchip4:1  # EHRPWM1B, P9_16 -> AIN2 (config-pin P9_16 pwm)
    right_pwm: pwmchip7:0         # EHRPWM2A, P8_19 -> BIN1 (config-pin P8_19 pwm)
    right_pwm_reverse: pwmchip7:1 # EHRPWM2B, P8_13 -> BIN2 (config-pin P8_13 pwm)
    standby_pin: gpiochip1:17     # P9_23 = GPIO1_17 -> DRV8833 nSLEEP (high: awake)
    right_inverted: true          # the right motor is mounted mirrored
    dead_band: 0.5                # rad/s: slower commands stop the motor
    min_duty: 0.15                # MOSFET bridge: little drop, the motors start at ~15 %
    max_duty: 0.8                 # 7.4 V pack, 6 V motors
    stop_mode: brake              # zero command: both inputs high (slow decay brake)
    encoder_type: eqep            # the AM335x counts quadrature in hardware (no CPU load);
    # eQEP1/2 share pins with the HDMI framer: disable_uboot_overlay_video=1 in /boot/uEnv.txt.
    # The counterN numbers follow the probe order (`cat /sys/bus/counter/devices/*/name`).
    left_eqep_path: /sys/bus/counter/devices/counter1/count0/count   # eQEP1: P8_35 (A), P8_33 (B)
    right_eqep_path: /sys/bus/counter/devices/counter2/count0/count  # eQEP2: P8_41 (A), P8_42 (B)
    right_encoder_inverted: true  # mirrored motor: its encoder counts down going forward
# ball_detector keeps the paper's 320x240: x_angle and the close radius are in its pixels, and
# the planner and the networks (x_angle 0..320 as trained) assume them. 160x120 (the rate
# plan's first draft, docs/hardware.md) made x_angle 0..160: a centred ball read as left of
# centre, and "close" needed a ball twice as near.
/**/planner:           # any namespace (a plain key only matches /planner)
  ros__parameters:
    backend: numpy                # no torch on the robot
    time_step: 1.0                # s: the rate plan for one core (the paper: 0.5 s)
/**/pi_controller:     # any namespace (a plain key only matches /pi_controller)
  ros__parameters:
    control_rate: 25.0            # Hz: half the Pi's, still 12x the motors' 60 ms lag bandwidth
