# A sudden obstacle (section 5.4, Figs. 15-16): at t = 2.5 s a box appears across the straight
# line between the robot and the ball, about 0.3-0.4 m ahead of a robot that follows; it is
# 0.5 m wide so that the outward-angled sonars see it (their cones leave a narrow blind wedge
# straight ahead). It appears at 2.5 s (at 4 s it appeared on top of a robot that follows)
# and the run lasts 26 s, time for the detour.
# The box is 0.12 m high (a shoebox dropped in the robot's way), below the ball hanging at
# 0.2 m, so the camera keeps seeing the ball over it. With the default 0.3 m height it hid the
# ball for the whole detour, which tested a blind search that the paper's memoryless planner
# (section 3.3: only the last x_angle) cannot do, not the reaction to a sudden obstacle of
# section 5.4; the robot then drove on along its detour heading and ended ~2.5 m from the ball.
name: sudden_obstacle
description: A box appears at t = 2.5 s between the robot and the ball
duration: 26.0
seed: 4
world: {x_min: -0.5, x_max: 3.2, y_min: -1.2, y_max: 1.2}
robot:
  start: {x: 0.0, y: 0.0, theta: 0.0}
ball:
  path:
    height: 0.2
    waypoints: [[1.0, 0.0], [1.45, 0.35], [2.4, 0.35]]
    speed: 0.15
    pause: [1.5, 0.0, 0.0]
obstacles:
  - {name: sudden_box, centre: [0.85, -0.02], size: [0.08, 0.5], appear_at: 2.5, height: 0.12,
     colour: brown}
