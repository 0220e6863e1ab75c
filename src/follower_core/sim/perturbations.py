"""Robot and sensor perturbations within what real builds vary by (the robustness benchmark).

Each entry of :data:`PERTURBATIONS` changes a scenario the way one real build differs from the
simulator's description: the camera mounted or built differently, sonar beams and echoes, the
wheels and motors, the light and the ball, the person carrying the ball. The magnitudes are
here and only here; the simulator options they set (``SonarConfig.max_incidence``,
``crosstalk_probability``, ``mount_z``; ``RobotModelConfig.motor_dead_band``,
``wheel_radius_scale``, ``wheel_separation_scale``; ``Obstacle.follow_path``) default to "as
described", so an unperturbed scenario runs exactly as before. The robot description the nodes
use (R, L, ticks) is never changed: a perturbed wheel radius is one the software does not know.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from follower_core.sim.camera import CameraConfig
from follower_core.sim.scenario_model import COLOURS, Obstacle, Scenario
from follower_core.sim.sonar import SonarConfig

# --- magnitudes (one place) -------------------------------------------------------------------
_FOV_DEG = f'{math.degrees(CameraConfig().horizontal_fov):.0f}'    # the described camera
_CONE_DEG = f'{math.degrees(SonarConfig().field_of_view):.0f}'     # the described sonar cone
CAMERA_FOV_DEG = (56.0, 68.0)      # deg, the description's 62 deg -/+ 10 % (lens tolerance)
CAMERA_HEIGHT_CHANGE = 0.03        # m higher than described (0.10 m)
CAMERA_TILT_CHANGE = 0.10          # rad (5.7 deg) more upward tilt than described (0.10 rad)
SONAR_BEAM = 0.52                  # rad (30 deg): a wide HC-SR04 cone instead of 15 deg
SONAR_NOISE = (0.03, 0.05)         # m range noise, missed-echo probability (cheap modules)
SONAR_MAX_INCIDENCE = 0.70         # rad (40 deg) from square-on: beyond it no echo
SONAR_CROSSTALK = 0.10             # probability a sonar hears the other's echo first
LOW_OBSTACLE = (0.08, 0.06)        # sonar axis height (m), obstacle height (m): below the beam
WHEEL_SLIP = (0.05, 1.0)           # slip std, encoder jitter (ticks): a dusty floor, worn encoders
MOTOR = (0.12, 1.5)                # motor time constant (s), dead band (rad/s, 0.05 m/s at rim)
WHEEL_SCALE = 0.05                 # wheel radius and separation off by 5 %
LIGHT = (0.6, 1.4)                 # brightness: a dim room, a bright one
WARM_LIGHT = (0.8, 1.0, 1.2)       # B, G, R gains of warm (incandescent) light
BALL_BGR = {'orange': (0, 180, 240), 'green': (0, 240, 232)}   # hue 45 deg, 62 deg (55 deg)
PERSON = ((0.25, 0.40), 0.20, 0.9)  # footprint (m along, across the walk), centre ahead of the
#                                     ball (m), height (m): the legs of the person with the ball


def _camera(scenario: Scenario, **changes: float) -> Scenario:
    return dataclasses.replace(scenario, camera=dataclasses.replace(scenario.camera, **changes))


def _sonar(scenario: Scenario, **changes: float) -> Scenario:
    return dataclasses.replace(scenario, sonar=dataclasses.replace(scenario.sonar, **changes))


def _robot(scenario: Scenario, **changes: float) -> Scenario:
    return dataclasses.replace(scenario, robot_model=dataclasses.replace(scenario.robot_model,
                                                                         **changes))


def _low_obstacles(scenario: Scenario) -> Scenario:
    mount, height = LOW_OBSTACLE
    low = tuple(dataclasses.replace(o, height=height) for o in scenario.obstacles)
    return dataclasses.replace(_sonar(scenario, mount_z=mount), obstacles=low)


def _ball_colour(scenario: Scenario, colour: tuple[int, int, int]) -> Scenario:
    if scenario.ball is None:
        return scenario
    return dataclasses.replace(scenario, ball=dataclasses.replace(scenario.ball, colour=colour))


def _lighting(scenario: Scenario, **changes: object) -> Scenario:
    return dataclasses.replace(scenario,
                               lighting=dataclasses.replace(scenario.lighting, **changes))


def _person(scenario: Scenario) -> Scenario:
    if scenario.ball is None:
        return scenario
    size, ahead, height = PERSON
    person = Obstacle(centre=scenario.ball.path.waypoints[0], size=size, height=height,
                      colour=COLOURS['blue'], follow_path=scenario.ball.path,
                      follow_offset=(ahead, 0.0), name='person')
    return dataclasses.replace(scenario, obstacles=scenario.obstacles + (person,))


PERTURBATIONS: dict[str, tuple[str, Callable[[Scenario], Scenario]]] = {
    'camera_fov_narrow': (f'camera field of view {CAMERA_FOV_DEG[0]:g} deg ({_FOV_DEG} described)',
                          lambda s: _camera(s, horizontal_fov=math.radians(CAMERA_FOV_DEG[0]))),
    'camera_fov_wide': (f'camera field of view {CAMERA_FOV_DEG[1]:g} deg ({_FOV_DEG} described)',
                        lambda s: _camera(s, horizontal_fov=math.radians(CAMERA_FOV_DEG[1]))),
    'camera_high': (f'camera {100 * CAMERA_HEIGHT_CHANGE:g} cm higher',
                    lambda s: _camera(s, mount_z=s.camera.mount_z + CAMERA_HEIGHT_CHANGE)),
    'camera_tilt': (f'camera tilted {math.degrees(CAMERA_TILT_CHANGE):.1f} deg further up',
                    lambda s: _camera(s, tilt=s.camera.tilt + CAMERA_TILT_CHANGE)),
    'sonar_wide_beam': (f'sonar cone {math.degrees(SONAR_BEAM):.0f} deg ({_CONE_DEG} described)',
                        lambda s: _sonar(s, field_of_view=SONAR_BEAM)),
    'sonar_noisy': (f'sonar noise {100 * SONAR_NOISE[0]:g} cm, {100 * SONAR_NOISE[1]:g} % missed '
                    'echoes', lambda s: _sonar(s, noise_std=SONAR_NOISE[0],
                                               missed_echo_probability=SONAR_NOISE[1])),
    'sonar_angled_surfaces': (f'no echo from surfaces turned over '
                              f'{math.degrees(SONAR_MAX_INCIDENCE):.0f} deg from square-on',
                              lambda s: _sonar(s, max_incidence=SONAR_MAX_INCIDENCE)),
    'sonar_crosstalk': (f'{100 * SONAR_CROSSTALK:g} % of readings hear the other sonar',
                        lambda s: _sonar(s, crosstalk_probability=SONAR_CROSSTALK)),
    'low_obstacles': (f'obstacles {100 * LOW_OBSTACLE[1]:g} cm tall, sonars at '
                      f'{100 * LOW_OBSTACLE[0]:g} cm', _low_obstacles),
    'wheel_slip': (f'wheel slip std {WHEEL_SLIP[0]:g}, encoder jitter {WHEEL_SLIP[1]:g} ticks',
                   lambda s: _robot(s, slip_std=WHEEL_SLIP[0], encoder_noise_std=WHEEL_SLIP[1])),
    'motor_lag_dead_band': (f'motor lag {MOTOR[0]:g} s, dead band {MOTOR[1]:g} rad/s',
                            lambda s: _robot(s, motor_time_constant=MOTOR[0],
                                             motor_dead_band=MOTOR[1])),
    'wheel_radius_plus5': (f'true wheel radius {100 * WHEEL_SCALE:g} % larger than described',
                           lambda s: _robot(s, wheel_radius_scale=1.0 + WHEEL_SCALE)),
    'wheel_radius_minus5': (f'true wheel radius {100 * WHEEL_SCALE:g} % smaller than described',
                            lambda s: _robot(s, wheel_radius_scale=1.0 - WHEEL_SCALE)),
    'wheel_separation_plus5': (f'true wheel separation {100 * WHEEL_SCALE:g} % larger than '
                               'described',
                               lambda s: _robot(s, wheel_separation_scale=1.0 + WHEEL_SCALE)),
    'wheel_separation_minus5': (f'true wheel separation {100 * WHEEL_SCALE:g} % smaller than '
                                'described',
                                lambda s: _robot(s, wheel_separation_scale=1.0 - WHEEL_SCALE)),
    'dim_light': (f'brightness x{LIGHT[0]:g}', lambda s: _lighting(s, brightness=LIGHT[0])),
    'bright_light': (f'brightness x{LIGHT[1]:g}', lambda s: _lighting(s, brightness=LIGHT[1])),
    'warm_light': ('warm light (B, G, R gains ' + ', '.join(f'{g:g}' for g in WARM_LIGHT) + ')',
                   lambda s: _lighting(s, colour_cast=WARM_LIGHT)),
    'ball_orange': ('an orange-yellow ball (hue 45 deg; the described ball 55 deg)',
                    lambda s: _ball_colour(s, BALL_BGR['orange'])),
    'ball_greenish': ('a greenish-yellow ball (hue 62 deg)',
                      lambda s: _ball_colour(s, BALL_BGR['green'])),
    'person': (f'the person carrying the ball: {PERSON[0][0]:g} x {PERSON[0][1]:g} m legs '
               f'{PERSON[1]:g} m ahead of the ball, an obstacle', _person),
}


def perturb(scenario: Scenario, name: str) -> Scenario:
    """The scenario with perturbation ``name`` applied ('' or 'none': unchanged)."""
    if name in ('', 'none'):
        return scenario
    if name not in PERTURBATIONS:
        raise ValueError(f'unknown perturbation {name!r}; known: {sorted(PERTURBATIONS)}')
    return PERTURBATIONS[name][1](scenario)
