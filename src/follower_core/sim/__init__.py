"""The simulated world of the follower: robot, sonars, camera, ball, obstacles (ROS-free).

Users and all integration tests run the follower against this world instead of the paper's
QuickBot (section 4) in its three test environments (section 5.6). See docs/ARCHITECTURE.md
for the API and docs/scenarios.md for the scenario files.
"""
from follower_core.sim.camera import BallProjection, CameraConfig, Lighting
from follower_core.sim.robot_model import RobotModelConfig
from follower_core.sim.scenario import (BallPath, BallSpec, Distractor, Obstacle, Scenario,
                                        ScenarioError, list_scenarios, load_scenario,
                                        parse_scenario, random_scenario)
from follower_core.sim.sonar import SonarConfig
from follower_core.sim.world import GroundTruth, World

__all__ = ['BallPath', 'BallProjection', 'BallSpec', 'CameraConfig', 'Distractor',
           'GroundTruth', 'Lighting', 'Obstacle', 'RobotModelConfig', 'Scenario',
           'ScenarioError', 'SonarConfig', 'World', 'list_scenarios', 'load_scenario',
           'parse_scenario', 'random_scenario']
