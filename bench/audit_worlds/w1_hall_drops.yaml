name: audit_hall_drops
description: narrow hall; a box dropped 8 cm in front of the robot at 6 s that then slides out, a tilted box dropped 0.3 m ahead at 12 s
duration: 30.0
seed: 11
world: {x_min: -0.4, x_max: 5.0, y_min: -0.9, y_max: 0.9}
ball:
  path:
    height: 0.22
    waypoints: [[0.9, 0.0], [4.3, 0.1]]
    speed: 0.3
    pause: [1.0, 0.0]
obstacles:
  - {name: close_drop, centre: [1.265, 0.0], size: [0.06, 0.4], appear_at: 6.0, height: 0.12,
     velocity: [0.0, -0.05]}
  - {name: tilted_drop, centre: [2.69, 0.05], size: [0.1, 0.45], yaw_deg: 35, appear_at: 12.0,
     height: 0.12}
