name: audit_big_room
description: wide room, diagonal ball path, an L-shaped pair of boxes, a box dropped at 45 deg right in front while following
duration: 30.0
seed: 21
world: {x_min: -1.0, x_max: 5.0, y_min: -1.0, y_max: 3.0}
lighting: {brightness: 0.85}
ball:
  path:
    height: 0.2
    waypoints: [[0.9, 0.1], [2.2, 1.2], [3.6, 1.6]]
    speed: 0.25
    pause: [1.0, 0.0, 0.0]
obstacles:
  - {name: L_long, centre: [1.0, 1.2], size: [0.6, 0.08]}
  - {name: L_short, centre: [0.74, 0.95], size: [0.08, 0.5]}
  - {name: diag_drop, centre: [1.45, 0.55], size: [0.08, 0.45], yaw_deg: -45, appear_at: 5.0,
     height: 0.12}
