# teleop_keyboard node (follower_planner): keys -> cmd_vel (section 5.2).
# max_linear_speed and max_angular_speed come from follower_bringup/config/robot.yaml.
# Names and defaults equal follower_core.teleop.TELEOP_TABLE (test/core/test_parameter_tables.py).
/**/teleop_keyboard:   # any namespace (a plain key only matches /teleop_keyboard)
  ros__parameters:
    speed: 0.25             # m/s per linear key step
    turn: 1.0               # rad/s per angular key step
    publish_rate: 10.0      # Hz
