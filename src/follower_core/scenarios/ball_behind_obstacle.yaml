# The ball passes behind an opaque obstacle (hidden from the camera) and reappears beyond it.
name: ball_behind_obstacle
description: The ball goes around and behind a wide box, then comes out on the far side
duration: 30.0
seed: 6
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.4}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
ball:
  path:
    height: 0.2
    start_delay: 1.0
    waypoints: [[0.9, 0.0], [0.9, 0.6], [1.7, 0.6], [1.7, 0.0], [2.4, 0.0]]
    speed: 0.15
    pause: [1.0, 0.0, 0.0, 2.0, 0.0]
obstacles:
  - {name: wide_box, centre: [1.3, 0.0], size: [0.1, 0.5], colour: blue}
