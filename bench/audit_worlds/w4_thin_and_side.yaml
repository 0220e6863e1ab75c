name: audit_thin_and_side
description: a 3 cm pole dead ahead on the path, a box dropped beside the robot's front corner (one sonar only)
duration: 26.0
seed: 41
world: {x_min: -0.5, x_max: 4.0, y_min: -1.0, y_max: 1.0}
ball:
  path:
    height: 0.25
    waypoints: [[0.9, 0.0], [3.2, 0.0]]
    speed: 0.15
    pause: [1.0, 0.0]
obstacles:
  - {name: pole, centre: [1.6, 0.0], size: [0.03, 0.03], height: 0.15}
  - {name: corner_drop, centre: [0.75, -0.1], size: [0.1, 0.1], yaw_deg: 30, appear_at: 3.5, height: 0.12}
