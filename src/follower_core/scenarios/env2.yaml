# The paper's environment 2 (section 5.6, Fig. 20): 2.0-2.5 m long, two obstacles; a dimmer,
# warmer room and two distractors of other colours that the detector must ignore.
name: env2
description: Paper environment 2 - two obstacles, dim warm light, red and blue distractors
duration: 22.0
seed: 2
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.2}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
lighting: {brightness: 0.8, colour_cast: [0.9, 1.0, 1.1]}
ball:
  path:
    height: 0.2
    start_delay: 1.0
    waypoints: [[0.9, 0.0], [1.4, -0.4], [2.0, -0.35], [2.4, 0.0]]
    speed: 0.16
    pause: [1.0, 0.0, 0.0, 0.0]
obstacles:
  - {name: box1, centre: [0.5, -0.12], size: [0.1, 0.24], colour: brown}
  - {name: box2, centre: [1.6, 0.12], size: [0.15, 0.25], yaw_deg: -15, colour: white}
distractors:
  - {kind: ball, position: [2.6, 0.8, 0.25], radius: 0.04, colour: red}
  - {kind: box, position: [2.9, -0.8, 0.0], size: [0.15, 0.15, 0.15], colour: blue}
