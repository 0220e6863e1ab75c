# ultrasonic node (follower_drivers): /range/left and /range/right (HC-SR04, REP 117).
ultrasonic:
  ros__parameters:
    backend: gpio             # real hardware: not implemented on this machine; sim in sim_world
    rate: 10.0                # Hz, 0.1..50
    left_frame_id: sonar_left_link  # header.frame_id of /range/left
    right_frame_id: sonar_right_link  # header.frame_id of /range/right
