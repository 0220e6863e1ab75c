# The paper's environment 1 (section 5.6, Fig. 19): about 2.3 m long, three rectangular
# obstacles near the straight line, the ball carried slowly (0.15 m/s) on a thread.
name: env1
description: Paper environment 1 - three rectangle obstacles, slow ball, about 2.3 m
duration: 25.0
seed: 1
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.2}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
ball:
  radius: 0.035
  path:
    height: 0.2
    start_delay: 1.0
    waypoints: [[0.95, 0.0], [1.3, 0.45], [1.9, 0.5], [2.2, 0.1], [2.5, -0.1]]
    speed: 0.15
    pause: [1.0, 0.0, 1.0, 0.0, 0.0]
obstacles:
  - {name: box1, centre: [0.5, -0.14], size: [0.1, 0.22], colour: brown}
  - {name: box2, centre: [1.5, -0.1], size: [0.12, 0.2], colour: blue}
  - {name: box3, centre: [2.05, -0.45], size: [0.2, 0.14], yaw_deg: 20, colour: grey}
