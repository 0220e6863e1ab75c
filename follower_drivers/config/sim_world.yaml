# sim_world node (follower_drivers): the simulated world plus the mock camera, ultrasonic and
# motor_driver in one process. The robot geometry comes from follower_bringup/config/robot.yaml
# (pass it too); the mock drivers read their own sections (camera.yaml, ultrasonic.yaml, ...).
sim_world:
  ros__parameters:
    scenario: env1            # shipped name or path to a scenario YAML
    seed: -1                  # -1: the scenario's seed
    duration: -1.0            # s; -1: the scenario's duration
    physics_rate: 100.0       # Hz of simulated time, 10..1000
    real_time_factor: 1.0     # simulated s per wall s, 0.1..50
    exit_at_end: true         # exit 0 when the duration is reached
    ground_truth_rate: 50.0   # Hz, /sim/ground_truth/*, /sim/collision, /sim/min_clearance
    topdown_rate: 5.0         # Hz, /sim/topdown while subscribed
    topdown_size: 600         # px
    record_video: ''          # .avi path (MJPG) of the top-down view; empty: none
    video_rate: 10.0          # frames per simulated second of record_video
    summary_file: ''          # JSON summary path; empty: none
    reach_distance: 0.55      # m, robot centre to ball; the close flag (24 px) fires ~0.45 m
