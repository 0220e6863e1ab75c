"""The planner node's parameters: one table (follower_core.parameters), defaults from the
dataclasses of the code that uses them, and the settings of the ROS-free planning loop.

``follower_planner/config/planner.yaml`` holds the same defaults (a test compares them); the
node declares every row with ``follower_ros.params.declare_table`` and every row is live:
model_path, backend and planner_kind reload the model (a file or combination that cannot be
used is refused with the reason and the running model stays), time_step recreates the planning
timer, the others take effect on the next command.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from follower_core.parameters import Param, Table, from_dataclass, merge, select, table
from follower_core.planner_inputs import PlannerInputs
from follower_core.planner_model import KIND_MLP
from follower_core.recurrent import KIND_LSTM
from follower_core.robot import ROBOT_TABLE
from follower_core.safety import SafetyParams, check_zones
from follower_core.search import SearchParams

BACKENDS = ('numpy', 'torch')
PLANNER_KINDS = ('auto', KIND_MLP, KIND_LSTM)
TIME_STEP = 0.5            # s, the paper's planning period (section 5.6)
# s between staleness checks (sim or wall clock, as the node's timers): a silent source stops
# the robot within sensor_timeout + WATCHDOG_PERIOD (+ transport), well inside the 50 ms the
# safety issue asks for.
WATCHDOG_PERIOD = 0.02

MODEL_TABLE: Table = table(
    Param('model_path', '', 'planner model JSON file; empty: the installed '
          'share/follower_planner/models/default_planner.json. Setting it loads the file; a '
          'file that cannot be used is refused with the reason'),
    Param('backend', 'numpy', 'inference backend: numpy (no torch import) or torch (MLP '
          'models only)', choices=BACKENDS),
    Param('planner_kind', 'auto', 'expected model kind: auto (whatever the file holds), mlp '
          '(Tables 1/2) or lstm (section 6); a file of another kind is refused',
          choices=PLANNER_KINDS),
    Param('time_step', TIME_STEP, "planning period (the paper's 0.5 s, section 5.6); setting "
          'it recreates the timer', unit='s', low=0.01, high=10.0),
)

INPUT_TABLE: Table = from_dataclass(PlannerInputs, {
    'sensor_timeout': dict(description='a sonar or the detector silent for longer than this '
                           '-> zero twist (checked every 20 ms)', unit='s', low=0.05,
                           high=60.0),
    'initial_x_angle': dict(description='x_angle used before the ball was ever seen (image '
                            'centre); at most frame_width', unit='px', low=0.0, high=4096.0),
    'frame_width': dict(description="the detector's frame width: detections with x_angle "
                        'outside 0..frame_width (or NaN) are dropped (the networks take x_angle '
                        'in 0..320 as trained)', unit='px', low=16.0, high=4096.0,
                        read_only=True),
})

SAFETY_TABLE: Table = merge(
    from_dataclass(SafetyParams, {
        'safety_enabled': dict(description='the safety layer after the network: zones, reverse '
                               'and acceleration limits (speed limits and rest always apply)'),
        'rest_when_close': dict(description='section 3.2: zero twist while the circle is red, '
                                'whatever the network says'),
    }),
    select(ROBOT_TABLE, ('max_linear_speed', 'max_angular_speed')),
    from_dataclass(SafetyParams, {
        'max_reverse_speed': dict(description='speed limit when reversing (no sonar looks '
                                  'backwards)', unit='m/s', low=0.0, high=10.0),
        'max_linear_accel': dict(description='growth of the linear speed per second (slowing '
                                 'down is never limited)', unit='m/s^2', low=0.01, high=100.0),
        'max_angular_accel': dict(description='growth of the angular speed per second',
                                  unit='rad/s^2', low=0.01, high=1000.0),
        'stop_distance': dict(description='a sonar range at or below this (or -inf) allows no '
                              'forward motion; turning in place stays allowed', unit='m',
                              low=0.0, high=4.0),
        'slow_distance': dict(description='below this sonar range the forward speed limit ramps '
                              'down to slow_speed at stop_distance', unit='m', low=0.0,
                              high=4.0),
        'slow_speed': dict(description='forward speed allowed at the stop zone edge, and while '
                           'an echo is missing', unit='m/s', low=0.0, high=10.0),
        'slow_zone_speed': dict(description='forward speed allowed at slow_distance, the top '
                                'of the slow-down ramp', unit='m/s', low=0.0, high=10.0),
        'missed_echo_hold': dict(description='a NaN range (missed echo) keeps the last one this '
                                 'long, then the forward speed is capped at slow_speed',
                                 unit='s', low=0.0, high=60.0),
        'memory_time': dict(description='how long an echo is remembered for the side zones '
                            '(0: no memory)', unit='s', low=0.0, high=60.0),
        'memory_range': dict(description='only echoes nearer than this are remembered',
                             unit='m', low=0.0, high=4.0),
        'side_margin': dict(description='a remembered echo this close beside the footprint '
                            'forbids turning towards it', unit='m', low=0.0, high=1.0),
        'side_lookahead': dict(description='a remembered echo up to this far ahead of the '
                               'footprint front also counts (and one in its straight path '
                               'turns the robot away)',
                               unit='m', low=0.0, high=2.0),
        'footprint_length': dict(description='robot footprint along x, centred on the wheel '
                                 'axle', unit='m', low=0.01, high=2.0),
        'footprint_width': dict(description='robot footprint along y', unit='m', low=0.01,
                                high=2.0),
    }))

SEARCH_TABLE: Table = from_dataclass(SearchParams, {
    'search_enabled': dict(description='bounded search for a lost ball: keep the last x_angle '
                           'keep_time s, turn towards where it was last seen, then wait'),
    'keep_time': dict(description='time the network drives on the kept x_angle (section 3.3) '
                      'after the last detection', unit='s', low=0.0, high=60.0),
    'turn_speed': dict(description='turn rate of the search turn', unit='rad/s', low=0.0,
                       high=10.0),
    'max_turn': dict(description='largest search turn (one turn = 6.283)', unit='rad',
                     low=0.0, high=6.2832),
    'max_blind_distance': dict(description='largest commanded forward travel without seeing '
                               'the ball', unit='m', low=0.0, high=10.0),
})

PLANNER_TABLE: Table = merge(MODEL_TABLE, INPUT_TABLE, SAFETY_TABLE, SEARCH_TABLE)


def check_planner_values(values: Mapping[str, Any]) -> str | None:
    """The reason a combination of planner parameters is invalid, or None."""
    if values['initial_x_angle'] > values['frame_width']:
        return (f'initial_x_angle ({values["initial_x_angle"]} px) must lie inside the frame '
                f'(frame_width {values["frame_width"]} px)')
    return check_zones(values['stop_distance'], values['slow_distance'])


@dataclasses.dataclass(frozen=True)
class LoopSettings:
    """Everything the planning loop needs besides the model (follower_core.planning)."""

    time_step: float = TIME_STEP
    sensor_timeout: float = PlannerInputs.sensor_timeout
    initial_x_angle: float = PlannerInputs.initial_x_angle
    frame_width: float = PlannerInputs.frame_width
    safety: SafetyParams = SafetyParams()
    search: SearchParams = SearchParams()


def _fields(cls: type, values: Mapping[str, Any]) -> dict[str, Any]:
    return {field.name: values[field.name] for field in dataclasses.fields(cls)
            if field.name in values}


def loop_settings(values: Mapping[str, Any]) -> LoopSettings:
    """LoopSettings from parameter values (missing names keep their defaults)."""
    return LoopSettings(safety=SafetyParams(**_fields(SafetyParams, values)),
                        search=SearchParams(**_fields(SearchParams, values)),
                        **{name: values[name] for name in ('time_step', 'sensor_timeout',
                                                           'initial_x_angle', 'frame_width')
                           if name in values})


GUARDED = LoopSettings()
# The planning loop of the demonstration recipe (docs/learning.md): no zones, no search, no
# rest rule added, only the speed limits and stale-input stops it was generated with.
UNGUARDED = LoopSettings(safety=SafetyParams(safety_enabled=False, rest_when_close=False),
                         search=SearchParams(search_enabled=False))
