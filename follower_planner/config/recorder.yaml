recorder:
  ros__parameters:
    output_path: demonstrations.csv   # CSV of [left_cm, right_cm, x_angle_px, close, v, omega]
    source: robot                     # robot or scenario name, written to the sidecar
    time_step: 0.5                    # s, the paper's time step
    sensor_timeout: 1.0               # s
    cmd_vel_timeout: 1.0              # s
