# sim_world node (follower_drivers): the simulated world plus the mock camera, ultrasonic and
# motor_driver in one process. The robot geometry comes from follower_bringup/config/robot.yaml
# (pass it too); the mock drivers read their own sections (camera.yaml, ultrasonic.yaml, ...).
# The defaults, ranges and live/read-only flags are follower_core.sim.node_parameters'
# SIM_WORLD_TABLE (test/core/test_parameter_tables.py checks this file against it). "Ball
# reached" in the summary is follower_core.sim.evaluation.REACH_DISTANCE (0.6 m).
/**/sim_world:         # any namespace (a plain key only matches /sim_world)
  ros__parameters:
    scenario: env1            # shipped name or path to a scenario YAML (read-only)
    seed: -1                  # -1: the scenario's seed (read-only)
    duration: -1.0            # s; -1: the scenario's duration
    physics_rate: 100.0       # Hz of simulated time, 10..1000 (read-only)
    real_time_factor: 1.0     # simulated s per wall s, 0.1..100 (live)
    end_at_rest: 0.0          # s at rest at the stopped ball that end the run early; 0: off
    start_when_ready: ''      # comma-separated diagnostics statuses that must be OK before
                              # the world starts (it holds still meanwhile); empty: at once
    ready_timeout: 30.0       # s of holding after which it starts anyway (read-only)
    exit_at_end: true         # exit 0 when the duration is reached
    ground_truth_rate: 50.0   # Hz, /sim/ground_truth/*, /sim/collision, /sim/min_clearance
    topdown_rate: 5.0         # Hz, /sim/topdown while subscribed
    topdown_size: 600         # px
    record_video: ''          # .avi path (MJPG) of the top-down view; empty: none (read-only)
    video_rate: 10.0          # frames per simulated second of record_video (read-only)
    summary_file: ''          # JSON summary path; empty: none
