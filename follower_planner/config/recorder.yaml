# recorder node (follower_planner): the demonstration rows of section 5.2.
# Names and defaults equal follower_core.recording.RECORDER_TABLE (test/core/test_parameter_tables.py).
/**/recorder:          # any namespace (a plain key only matches /recorder)
  ros__parameters:
    output_path: demonstrations.csv   # CSV of [left_cm, right_cm, x_angle_px, close, v, omega]; read-only
    source: robot                     # robot or scenario name, written to the sidecar; read-only
    time_step: 0.5                    # s, the paper's time step; read-only (in the sidecar)
    sensor_timeout: 1.0               # s, rows skipped while a sonar or the detector is older
    cmd_vel_timeout: 1.0              # s, rows skipped while cmd_vel is older
