planner:
  ros__parameters:
    model_path: ""              # empty: share/follower_planner/models/default_planner.json
    backend: numpy              # numpy (no torch import) or torch (MLP models only)
    planner_kind: auto          # auto (the file's kind), mlp or lstm (refuse another kind)
    rest_when_close: true       # section 3.2: zero twist while the circle is red, whatever the net says
    time_step: 0.5              # s, the paper's planning period (section 5.6), 0.01..10
    sensor_timeout: 1.0         # s, older sonar/detector data -> zero twist, 0.05..60
    initial_x_angle: 160.0      # px, used before the ball was ever seen (image centre), 0..320
    max_linear_speed: 1.0       # m/s, |v| limit (section 5.4), 0..10
    max_angular_speed: 4.0      # rad/s, |omega| limit (robot.yaml max_angular_speed), 0..50
