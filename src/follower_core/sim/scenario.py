"""Scenarios of the simulated world: the public API, gathered from the modules that do the jobs.

A scenario describes the arena, the robot's start, the obstacles (static, moving, sudden,
glass), the person carrying the ball, lighting and noise. The paper's three test environments
(section 5.6) ship as ``env1``..``env3``; docs/scenarios.md explains every field.

| job | module |
|---|---|
| data model (dataclasses, colours, ``ScenarioError``) | :mod:`follower_core.sim.scenario_model` |
| YAML files: parse, validate, load, list | :mod:`follower_core.sim.scenario_parser` |
| solvability checks | :mod:`follower_core.sim.scenario_checks` |
| random solvable scenarios | :mod:`follower_core.sim.scenario_generator` |
"""
from follower_core.sim.scenario_checks import (ball_in_view_at_start, ball_path_clearance,
                                               free_corridor, outside_world,
                                               robot_start_clearance)
from follower_core.sim.scenario_generator import random_scenario
from follower_core.sim.scenario_model import (COLOURS, OBSTACLE_COLOURS, Arena, BallPath,
                                              BallSpec, Distractor, Obstacle, Scenario,
                                              ScenarioError)
from follower_core.sim.scenario_parser import (SCENARIO_DIR, list_scenarios, load_scenario,
                                               parse_scenario)

__all__ = ['COLOURS', 'OBSTACLE_COLOURS', 'SCENARIO_DIR', 'Arena', 'BallPath', 'BallSpec',
           'Distractor', 'Obstacle', 'Scenario', 'ScenarioError', 'ball_in_view_at_start',
           'ball_path_clearance', 'free_corridor', 'list_scenarios', 'load_scenario',
           'outside_world', 'parse_scenario', 'random_scenario', 'robot_start_clearance']
