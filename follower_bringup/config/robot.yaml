# The one robot description. Every node that needs the robot's geometry (pi_controller,
# odometry, motor_driver, sim_world) is started with this file, so R, L and N cannot disagree.
# Defaults: a QuickBot-class robot (two driven wheels and a caster), as in the paper's section 4.
/**:
  ros__parameters:
    wheel_radius: 0.0325          # R, m (eqs. 12-17)
    wheel_separation: 0.099       # L, m, distance between the wheel contact points (eqs. 11-14, 21)
    ticks_per_revolution: 192     # N, encoder ticks per wheel revolution (eqs. 15-17)
    encoder_counter_bits: 16      # the hardware tick counter wraps at 2**bits
    max_wheel_speed: 32.0         # rad/s, motor limit (about 1.04 m/s at the rim, section 5.4)
    max_linear_speed: 1.0         # m/s, the paper's maximum linear speed (section 5.4)
    max_angular_speed: 4.0        # rad/s
