# An empty room for odometry tests: drive a square and compare the odometry with the truth.
name: square
description: Empty 4 m x 4 m room without a ball (odometry tests)
duration: 60.0
seed: 7
world: {x_min: -1.5, x_max: 2.5, y_min: -1.5, y_max: 2.5}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
