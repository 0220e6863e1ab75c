# The paper's environment 3 (section 5.6, Fig. 21): 2.0-2.5 m long, a slalom of two obstacles,
# a shadow band across the view and a green distractor ball.
name: env3
description: Paper environment 3 - slalom of two obstacles, shadow band, green distractor
duration: 22.0
seed: 3
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.2}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
lighting:
  brightness: 1.1
  shadow: {columns: [200, 260], factor: 0.6}
ball:
  path:
    height: 0.2
    start_delay: 1.0
    # starts at y = -0.12 (was 0.05, hidden behind box1 from the robot's start)
    waypoints: [[0.9, -0.12], [1.35, 0.45], [1.9, 0.45], [2.4, 0.1]]
    speed: 0.15
    pause: [1.0, 0.0, 1.0, 0.0]
obstacles:
  - {name: box1, centre: [0.5, 0.12], size: [0.1, 0.24], colour: grey}
  - {name: box2, centre: [1.75, -0.05], size: [0.2, 0.15], yaw_deg: 30, colour: brown}
distractors:
  - {kind: ball, position: [2.8, 0.9, 0.3], radius: 0.04, colour: green}
