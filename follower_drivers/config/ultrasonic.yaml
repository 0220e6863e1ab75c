# ultrasonic node (follower_drivers): range/left and range/right (HC-SR04, REP 117).
# The pins below are a Raspberry Pi 4's (follower_bringup/config/boards/rpi4.yaml); the board
# files set them for each board. The pin rows exist only with backend gpio or fake.
/**/ultrasonic:        # any namespace (a plain key only matches /ultrasonic)
  ros__parameters:
    backend: gpio             # gpio (HC-SR04s on gpiod lines) | fake (fake devices) | sim (sim_world)
    rate: 10.0                # Hz, 0.1..50; pings in turn >= min_ping_interval apart
    left_frame_id: sonar_left_link  # header.frame_id of range/left
    right_frame_id: sonar_right_link  # header.frame_id of range/right
    left_trigger_pin: gpiochip0:23    # CHIP:LINE of the left TRIG
    left_echo_pin: gpiochip0:24       # left ECHO (through a 5 V -> 3.3 V divider)
    right_trigger_pin: gpiochip0:25   # right TRIG
    right_echo_pin: gpiochip0:8       # right ECHO (divided)
    temperature: 20.0         # C, -40..60: air temperature for the speed of sound (live)
    echo_timeout: 0.05        # s, 0.005..0.5: no echo start / end within it -> NaN (live)
    min_ping_interval: 0.06   # s, >= 0.06: least time between two pings (datasheet)
