# odometry node (follower_drivers): wheel/encoders (raw ticks) in, odom out (eqs. 15-21).
# wheel_radius, wheel_separation, ticks_per_revolution, encoder_counter_bits and
# max_wheel_speed come from follower_bringup/config/robot.yaml (pass that file too).
# Names and defaults equal follower_core.odometry.ODOMETRY_TABLE (test/core/test_parameter_tables.py).
/**/odometry:          # any namespace (a plain key only matches /odometry)
  ros__parameters:
    left_joint_name: left_wheel_joint  # JointState name of the left wheel in wheel/encoders
    right_joint_name: right_wheel_joint  # JointState name of the right wheel
    odom_frame_id: odom           # REP 105
    base_frame_id: base_link    # child_frame_id of odom (REP 105)
    # observer: the motor-model observer on ticks and wheel/command (docs/control.md);
    # ticks: tick differences over velocity_rolling_window_size intervals
    speed_estimate: observer  # observer or ticks
    motor_time_constant: 0.06  # s, the wheels' lag behind their command (observer's model)
    wheel_command_timeout: 0.5  # s, an older wheel/command counts as zero (motor_driver command_timeout)
    # ticks only: a longer window smooths the twist but lags it: measured in docs/control.md, a window of
    # 5 made the shipped planner brush the glass pane in 2 of 5 runs; keep 1 with these encoders.
    velocity_rolling_window_size: 1  # encoder intervals the twist is averaged over, 1..100 (1 = per message)
    # variances of x, y, z (m^2), roll, pitch, yaw (rad^2); z/roll/pitch are not observed
    pose_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 0.01]  # x, y, z, roll, pitch, yaw variances (m^2, rad^2); 1e6 = not measured
    tick_plausibility_margin: 1.5  # a tick step beyond 1.5 x max_wheel_speed x dt is rejected
    stall_speed: 4.0             # rad/s: a wheel commanded this fast must tick ...
    stall_timeout: 1.0           # s: ... within this long, else no odom until it ticks (0 = off)
