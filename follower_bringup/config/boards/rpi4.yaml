# Raspberry Pi 4 Model B (1 cm header = the 40-pin J8; BCM numbering = gpiochip0 offsets).
# Wiring: docs/hardware.md, "Raspberry Pi 4/5". Given after robot.yaml and the packages' own
# files (the robot launcher: --board rpi4), so every value here wins over their defaults.
# Pins are CHIP:LINE (libgpiod); PWM outputs pwmchipN:CHANNEL (/sys/class/pwm).
/**:
  ros__parameters:
    # Robot constants of this build (docs/hardware.md: measuring R, L and N).
    wheel_radius: 0.0325          # m, R: 65 mm wheels
    wheel_separation: 0.099       # m, L: contact point to contact point
    ticks_per_revolution: 192     # N: 48 CPR magnetic encoder x4 edges, 1:1 at the wheel shaft
    encoder_counter_bits: 16      # software counter width (the odometry handles the wrap)
    max_wheel_speed: 32.0         # rad/s: 300 rpm motors at 6 V
/**/camera:            # any namespace (a plain key only matches /camera)
  ros__parameters:
    backend: v4l2                 # a USB webcam (UVC)
    device: /dev/video0           # first V4L2 device
    frame_rate: 15.0              # Hz: the rate plan of docs/hardware.md for a Pi 4
/**/ultrasonic:        # any namespace (a plain key only matches /ultrasonic)
  ros__parameters:
    backend: gpio                 # HC-SR04s on the 40-pin header
    rate: 10.0                    # Hz published; pings alternate 60 ms apart (8.3 Hz each)
    left_trigger_pin: gpiochip0:23   # header pin 16, BCM 23: left TRIG
    left_echo_pin: gpiochip0:24      # header pin 18, BCM 24: left ECHO via 1k/2k divider
    right_trigger_pin: gpiochip0:25  # header pin 22, BCM 25: right TRIG
    right_echo_pin: gpiochip0:8      # header pin 24, BCM 8: right ECHO via 1k/2k divider
/**/motor_driver:      # any namespace (a plain key only matches /motor_driver)
  ros__parameters:
    backend: gpio                 # H-bridge and encoders on the header
    bridge: l298n                 # IN1/IN2 + ENA per motor (the Pi 4 has two hardware PWMs)
    pwm_frequency: 20000.0        # Hz: inaudible; the L298N switches up to 40 kHz
    left_pwm: pwmchip0:0          # PWM0 on BCM 12 (header pin 32) -> ENA (dtoverlay=pwm-2chan,pin=12,func=4,pin2=13,func2=4)
    right_pwm: pwmchip0:1         # PWM1 on BCM 13 (header pin 33) -> ENB
    left_in1: gpiochip0:5         # header pin 29, BCM 5 -> IN1
    left_in2: gpiochip0:6         # header pin 31, BCM 6 -> IN2
    right_in1: gpiochip0:16       # header pin 36, BCM 16 -> IN3
    right_in2: gpiochip0:20       # header pin 38, BCM 20 -> IN4
    right_inverted: true          # the right motor is mounted mirrored
    dead_band: 0.5                # rad/s: slower commands stop the motor
    min_duty: 0.25                # the L298N drops ~2 V: below 25 % the motors only hum
    max_duty: 0.9                 # 7.4 V pack, 6 V motors + the bridge's drop
    stop_mode: brake              # zero command: short the motor (stops in ~2 cm)
    encoder_type: quadrature      # A and B of both Hall encoders, x4
    left_encoder_a: gpiochip0:17  # header pin 11, BCM 17: left A
    left_encoder_b: gpiochip0:27  # header pin 13, BCM 27: left B
    right_encoder_a: gpiochip0:22 # header pin 15, BCM 22: right A
    right_encoder_b: gpiochip0:26 # header pin 37, BCM 26: right B
    right_encoder_inverted: true  # mirrored motor: its encoder counts down going forward
/**/ball_detector:     # any namespace (a plain key only matches /ball_detector)
  ros__parameters:
    frame_width: 320              # px: the paper's working size
    frame_height: 240             # px
/**/planner:           # any namespace (a plain key only matches /planner)
  ros__parameters:
    backend: numpy                # no torch on the robot
    time_step: 0.5                # s: the paper's planning period
