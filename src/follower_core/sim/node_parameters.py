"""The sim_world node's parameters: the one table (defaults, units, ranges, live or read-only).

``follower_drivers/config/sim_world.yaml`` repeats the defaults for ``--params-file`` users;
test/core/test_parameter_tables.py checks it against this table. The robot description rows come
from :data:`follower_core.robot.ROBOT_TABLE`, all read-only here (the World is built with them).
"""
from __future__ import annotations

from follower_core.parameters import Param, Table, merge, replace, table
from follower_core.robot import ROBOT_TABLE

SIM_WORLD_TABLE: Table = table(
    Param('scenario', 'env1', "a shipped scenario name (env1, ...) or a path to a scenario "
          'YAML file', read_only=True),
    Param('seed', -1, "random seed of the world; -1 = the scenario's own seed",
          low=-1, high=2_147_483_647, read_only=True),
    Param('duration', -1.0, "run length in simulated time; -1 = the scenario's duration; "
          'a value below the current time ends the run at the next step', unit='s',
          low=-1.0, high=86400.0),
    Param('physics_rate', 100.0, 'physics steps per simulated second', unit='Hz',
          low=10.0, high=1000.0, read_only=True),
    Param('real_time_factor', 1.0, 'simulated seconds per wall-clock second; the run is '
          'slower when the CPU cannot keep up', low=0.1, high=100.0),
    Param('end_at_rest', 0.0, 'end the run early once the ball has stopped and the robot has '
          'been at rest within reach of it for this long; 0 = always run the full duration',
          unit='s', low=0.0, high=3600.0),
    Param('start_when_ready', '', 'comma-separated names of diagnostics statuses (on '
          'the diagnostics topic) that must each report OK before the world starts; until '
          'then the clock runs and the sensors report, but the world holds still (robot and '
          'ball at their start, no scenario time passes), so nodes that start or discover '
          'each other slowly do not miss the start of the scenario; empty: start at once',
          read_only=True),
    Param('ready_timeout', 30.0, 'simulated time of holding after which the world starts '
          'even if start_when_ready is not met (with a warning naming the statuses)',
          unit='s', low=0.0, high=3600.0, read_only=True),
    Param('exit_at_end', True, 'end the process (status 0) when the duration is reached; '
          'false: freeze the world and keep running'),
    Param('ground_truth_rate', 50.0, 'rate of the /sim/... ground-truth topics in simulated '
          'time, at most physics_rate', unit='Hz', low=1.0, high=1000.0),
    Param('topdown_rate', 5.0, 'rate of sim/topdown while subscribed, simulated time',
          unit='Hz', low=0.1, high=30.0),
    Param('topdown_size', 600, 'size of the top-down view', unit='px', low=100, high=2000),
    Param('record_video', '', 'path of an .avi (MJPG) of the top-down view; empty: none',
          read_only=True),
    Param('video_rate', 10.0, 'frames per simulated second of record_video', unit='Hz',
          low=1.0, high=60.0, read_only=True),
    Param('summary_file', '', 'path of a JSON summary written at the end; empty: none'),
)


def _read_only(source: Table) -> Table:
    for param in source:
        source = replace(source, param.name, read_only=True)
    return source


SIM_WORLD_PARAMETERS: Table = merge(SIM_WORLD_TABLE, _read_only(ROBOT_TABLE))


def check_sim_world(values: dict) -> str | None:
    """Cross-parameter check: the ground truth cannot be faster than the physics."""
    if values['ground_truth_rate'] > values['physics_rate']:
        return (f"ground_truth_rate ({values['ground_truth_rate']:g} Hz) must be at most "
                f"physics_rate ({values['physics_rate']:g} Hz)")
    return None
