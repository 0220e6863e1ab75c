# planner node parameters: the defaults of follower_core.planner_config.PLANNER_TABLE
# (test/core/test_parameter_tables.py checks they are the same). Every one is live.
/**/planner:           # any namespace (a plain key only matches /planner)
  ros__parameters:
    model_path: ""
    backend: numpy                  # numpy | torch
    planner_kind: auto              # auto | mlp | lstm
    time_step: 0.5                  # s, 0.01..10
    sensor_timeout: 1.0             # s, 0.05..60
    initial_x_angle: 160.0          # px, 0..4096
    frame_width: 320.0              # px, 16..4096
    safety_enabled: true
    rest_when_close: true
    max_reverse_speed: 0.1          # m/s, 0..10
    max_linear_accel: 1.0           # m/s^2, 0.01..100
    max_angular_accel: 8.0          # rad/s^2, 0.01..1000
    stop_distance: 0.12             # m, 0..4
    slow_distance: 0.35             # m, 0..4
    slow_speed: 0.05                # m/s, 0..10
    slow_zone_speed: 0.2            # m/s, 0..10
    missed_echo_hold: 0.3           # s, 0..60
    memory_time: 4.0                # s, 0..60
    memory_range: 0.8               # m, 0..4
    side_margin: 0.1                # m, 0..1
    side_lookahead: 0.25            # m, 0..2
    footprint_length: 0.15          # m, 0.01..2
    footprint_width: 0.12           # m, 0.01..2
    search_enabled: true
    keep_time: 2.0                  # s, 0..60
    turn_speed: 1.0                 # rad/s, 0..10
    max_turn: 6.283185307179586              # rad, 0..6.2832
    max_blind_distance: 1.0         # m, 0..10
