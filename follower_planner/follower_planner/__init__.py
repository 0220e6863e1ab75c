"""Planner node: the two MLPs of Tables 1 and 2 turn ball and sonar readings into /cmd_vel;
teleop, recorder and training tools.
"""
