# PI velocity controller (paper eqs. 5-9) -> wheel speed commands (eq. 14).
# The robot geometry (wheel_radius, wheel_separation, max_*_speed) comes from
# follower_bringup/config/robot.yaml, which launchers pass to every node.
# Names and defaults equal follower_core.pi_controller.PI_TABLE (test/core/test_parameter_tables.py).
/**/pi_controller:     # any namespace (a plain key only matches /pi_controller)
  ros__parameters:
    kp_v: 1.5                   # proportional gain of the v loop, 1/1 (eq. 5)
    ki_v: 0.15                  # integral gain of the v loop, 1/s (eq. 5)
    kp_omega: 1.5               # proportional gain of the omega loop (eq. 7)
    ki_omega: 0.15              # integral gain of the omega loop, 1/s (eq. 7)
    max_correction_v: 2.0       # m/s, limit of |u_v|
    max_correction_omega: 8.0   # rad/s, limit of |u_omega|
    max_integral_v: 0.5         # m/s, limit of |ki_v * integral(e_v)| (anti-windup clamp)
    max_integral_omega: 2.0     # rad/s, limit of |ki_omega * integral(e_omega)|
    reference_time_constant: 0.12  # s, the integral acts on (reference model - measured); 0 = eq. 5's error
    control_rate: 50.0          # Hz, timer rate of eqs. 5-9
    cmd_vel_timeout: 1.25       # s without cmd_vel -> desired zero (2.5 planner time steps)
    odom_timeout: 0.5           # s without odom -> zero wheel command (do not drive blind)
    odom_plausibility_margin: 1.5  # odom |v| > 1.5 x max_linear_speed (or omega) -> fault, wheels zero
