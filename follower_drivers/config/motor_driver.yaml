# motor_driver node (follower_drivers): /wheel/command in, /wheel/encoders (raw ticks) out.
# max_wheel_speed comes from follower_bringup/config/robot.yaml (pass that file too).
motor_driver:
  ros__parameters:
    backend: gpio             # real hardware: not implemented on this machine; sim in sim_world
    command_timeout: 0.5      # s, 0.01..10: stop the wheels when commands stop
    encoder_rate: 50.0        # Hz, 1..1000
    left_joint_name: left_wheel_joint  # JointState name of the left wheel
    right_joint_name: right_wheel_joint  # JointState name of the right wheel
