# A glass pane (section 2: cameras miss transparent obstacles, ultrasound does not) stands
# across the straight line between the robot and the ball; the camera sees the ball through it.
name: transparent_obstacle
description: A glass pane between the robot and the ball
duration: 22.0
seed: 5
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.2}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
ball:
  path:
    height: 0.2
    start_delay: 1.0
    waypoints: [[1.0, 0.0], [1.6, 0.1], [2.4, 0.0]]
    speed: 0.15
    pause: [1.0, 0.0, 0.0]
obstacles:
  - {name: glass_pane, centre: [0.6, -0.02], size: [0.04, 0.35], material: glass}
