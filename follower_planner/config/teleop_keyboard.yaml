teleop_keyboard:
  ros__parameters:
    speed: 0.25             # m/s per linear key step
    turn: 1.0               # rad/s per angular key step
    max_linear_speed: 1.0   # m/s (section 5.4)
    max_angular_speed: 4.0  # rad/s
    publish_rate: 10.0      # Hz
