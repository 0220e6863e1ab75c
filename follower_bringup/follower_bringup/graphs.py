"""The follower's node graphs as lists of NodeSpec: what each launcher script starts.

Every node gets the shared robot description (follower_bringup/config/robot.yaml) first and its
own package's parameter file after it, so node files may refine but the geometry is one file.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from follower_bringup.process_launcher import NodeSpec, config_file, package_share

# (package, executable, parameter file) of the nodes that are the same on robot and simulator.
PROCESSING_NODES = [
    ('follower_drivers', 'odometry', 'odometry.yaml'),
    ('follower_perception', 'ball_detector', 'ball_detector.yaml'),
    ('follower_planner', 'planner', 'planner.yaml'),
    ('follower_control', 'pi_controller', 'pi_controller.yaml'),
]
# The hardware drivers; in simulation sim_world hosts mock versions of them in one process.
DRIVER_NODES = [
    ('follower_drivers', 'camera', 'camera.yaml'),
    ('follower_drivers', 'ultrasonic', 'ultrasonic.yaml'),
    ('follower_drivers', 'motor_driver', 'motor_driver.yaml'),
]
ALL_NODES = {exe: (pkg, exe, cfg) for pkg, exe, cfg in PROCESSING_NODES + DRIVER_NODES}
ALL_NODES['sim_world'] = ('follower_drivers', 'sim_world', 'sim_world.yaml')

# The graph's topics (relative names, so they follow --namespace) that --bag records and
# --foxglove serves. Not /ball/debug_image or /sim/topdown: they are computed only while
# someone subscribes (the Foxglove bridge asks for the debug image only while a client views it).
# diagnostics: every node's status, so a bag says why the robot stopped (stale input, a
# refused command, a device fault) next to what it sensed.
GRAPH_TOPICS = ['camera/image_raw', 'ball/detection', 'ball/close', 'range/left', 'range/right',
                'wheel/encoders', 'odom', 'cmd_vel', 'cmd_vel_controlled', 'wheel/command',
                'diagnostics']
# The diagnostics statuses that say the graph is live: the planner plans on live sonar and
# ball inputs, the controller on live cmd_vel and odom. sim_world holds the world until both
# are OK (start_when_ready), so a run starts with the robot, however slowly the nodes start.
READY_STATUSES = ['planner', 'pi_controller']
SIM_TOPICS = GRAPH_TOPICS + ['/clock', 'sim/ground_truth/odom', 'sim/ground_truth/ball',
                             'sim/collision', 'sim/min_clearance']


def robot_yaml() -> Path:
    return config_file('follower_bringup', 'robot.yaml')


def node_spec(executable: str, *, sim_time: bool, params: dict[str, Any] | None = None,
              extra_param_files: list[Path] | None = None) -> NodeSpec:
    """NodeSpec of one of the follower's nodes with the robot description and its own YAML."""
    if executable not in ALL_NODES:
        raise KeyError(f'unknown node {executable!r}; known: {sorted(ALL_NODES)}')
    package, exe, cfg = ALL_NODES[executable]
    files = [robot_yaml(), config_file(package, cfg)] + list(extra_param_files or [])
    merged = {'use_sim_time': True} if sim_time else {}
    merged.update(params or {})
    return NodeSpec(package=package, executable=exe, param_files=files, params=merged)


def sim_graph(scenario: str, *, real_time_factor: float = 1.0, seed: int = -1,
              duration: float = -1.0, end_at_rest: float = 0.0, model_path: str = '',
              wait_ready: bool = True,
              summary_file: str = '',
              video_file: str = '',
              planner_params: dict[str, Any] | None = None) -> list[NodeSpec]:
    """The full graph on the simulated world: sim_world (with the mock drivers) + processing.

    ``duration`` in simulated s; -1 keeps the scenario's own. ``end_at_rest`` > 0 ends the run
    once the robot has rested that long at the stopped ball. ``wait_ready`` holds the world
    until the planner and the controller report OK (READY_STATUSES); False starts it at once.
    """
    drivers_config = package_share('follower_drivers') / 'config'
    mock_driver_files = [drivers_config / cfg for _, _, cfg in DRIVER_NODES
                         if (drivers_config / cfg).is_file()]
    world_params: dict[str, Any] = {'scenario': scenario, 'real_time_factor': real_time_factor,
                                    'seed': seed, 'duration': float(duration),
                                    'end_at_rest': float(end_at_rest), 'exit_at_end': True,
                                    'start_when_ready': ','.join(READY_STATUSES)
                                    if wait_ready else ''}
    if summary_file:
        world_params['summary_file'] = summary_file
    if video_file:
        world_params['record_video'] = video_file
    world = node_spec('sim_world', sim_time=False, params=world_params,
                      extra_param_files=mock_driver_files)
    world.ends_launch = True
    planner = dict(planner_params or {})
    if model_path:
        planner['model_path'] = model_path
    specs = [world]
    for _, exe, _ in PROCESSING_NODES:
        specs.append(node_spec(exe, sim_time=True, params=planner if exe == 'planner' else None))
    return specs


def robot_graph(*, camera_device: str = '', video_file: str = '',
                model_path: str = '') -> list[NodeSpec]:
    """The full graph on the real drivers (camera, sonars, motors).

    The camera is a V4L2 device (``camera_device``, default from camera.yaml) or, to replay
    footage, a video file (``video_file``).
    """
    camera: dict[str, Any] = {}
    if camera_device:
        camera = {'backend': 'v4l2', 'device': camera_device}
    if video_file:
        camera = {'backend': 'video', 'video_path': video_file}
    specs = []
    for _, exe, _ in DRIVER_NODES:
        specs.append(node_spec(exe, sim_time=False,
                               params=camera if exe == 'camera' else None))
    for _, exe, _ in PROCESSING_NODES:
        params = {'model_path': model_path} if exe == 'planner' and model_path else None
        specs.append(node_spec(exe, sim_time=False, params=params))
    return specs
