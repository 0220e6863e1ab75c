name: audit_glass_angle_specular
description: a glass pane at 40 deg across the path (sonar sees every surface), and a second pane dropped late
duration: 28.0
seed: 31
sonar: {max_incidence: 0.52}
world: {x_min: -0.5, x_max: 4.0, y_min: -1.3, y_max: 1.3}
ball:
  path:
    height: 0.2
    waypoints: [[0.9, 0.0], [2.0, -0.2], [3.2, 0.2]]
    speed: 0.2
    pause: [1.0, 0.0, 0.0]
obstacles:
  - {name: glass_tilt, centre: [0.6, 0.02], size: [0.03, 0.45], yaw_deg: 40, material: glass}
  - {name: glass_drop, centre: [2.3, -0.05], size: [0.03, 0.5], yaw_deg: -30, material: glass,
     appear_at: 10.0}
