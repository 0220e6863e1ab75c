"""Why the shipped MLP fails runs of the robustness suite: each failed run replayed and traced.

    python bench/bench_robustness_failures.py     # failures of bench/results/robustness.json

For every failed run of robustness.json (``benchmark --perturbation all``) this replays the run
through the ROS-free closed loop (``follower_core.closed_loop``, exactly as the benchmark does)
and records per planner step the true pose, the ball and the person's legs, the four planner
inputs, the network's output, the command after the safety layer with the layer's reason and
the lost-ball search phase. It names the criterion that failed (rest distance, ball out of view,
collision), summarises the longest out-of-view stretch and the last approach, and runs the same
perturbed world with the demonstrator (the teacher the MLP was trained to imitate) and the MLP
without the perturbation. For the person perturbation it writes down the geometry (designed
following distance, footprint, sonar and camera mounts, where the legs are) and shows two
static worlds whose planner inputs are the same: the legs behind a centred ball and a glass
pane in front of one. Saves bench/results/robustness_failures.json and .md.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any, Iterator

import numpy as np

import follower_core.closed_loop as closed_loop
from follower_core import evaluation_suite as suite
from follower_core.demonstrator import DemonstratorParams, demonstrate
from follower_core.detection import BallDetector, DetectorParams
from follower_core.planner_model import PlannerModel
from follower_core.safety import SafetyParams
from follower_core.sim import World
from follower_core.sim.camera import CameraConfig
from follower_core.sim.perturbations import PERSON
from follower_core.sim.robot_model import RobotModelConfig
from follower_core.sim.scenario_parser import parse_scenario
from follower_core.sim.sonar import SonarConfig
from follower_planner.benchmark import model_paths, parse_key

RESULTS = Path(__file__).resolve().parent / 'results'


@contextlib.contextmanager
def recorded_decisions() -> Iterator[list[tuple[float, str, str]]]:
    """While active, every planning step of closed_loop.run_episode appends (time, what the
    safety layer changed, search phase) to the yielded list."""
    decisions: list[tuple[float, str, str]] = []
    original = closed_loop.PlanningLoop

    class RecordingLoop(original):  # type: ignore[misc, valid-type]
        def plan(self, now: float) -> Any:
            decision = super().plan(now)
            decisions.append((now, decision.limited or decision.stop_cause or '',
                              decision.phase))
            return decision
    closed_loop.PlanningLoop = RecordingLoop
    try:
        yield decisions
    finally:
        closed_loop.PlanningLoop = original


def _r(value: float, digits: int = 3) -> float | None:
    return round(float(value), digits) if math.isfinite(value) else None


def trace_run(spec: suite.RunSpec) -> dict[str, Any]:
    """The run's benchmark figures and its per-step trace."""
    with recorded_decisions() as decisions:
        result = suite.run_spec(spec, keep_trace=True)
    episode, scenario = result.pop('episode'), suite.spec_scenario(spec)
    result.pop('trace')
    person = next((o for o in scenario.obstacles if o.name == 'person'), None)
    steps = []
    for i in range(episode.rows):
        t = float(episode.steps['time'][i])
        ball = scenario.ball.path.position(t)
        row = {'t': t, 'x': _r(episode.steps['x'][i]), 'y': _r(episode.steps['y'][i]),
               'theta_deg': _r(math.degrees(episode.steps['theta'][i]), 1),
               'ball': [_r(ball[0]), _r(ball[1])],
               'ball_distance': _r(episode.steps['ball_distance'][i]),
               'left_cm': _r(episode.features[i, 0], 1),
               'right_cm': _r(episode.features[i, 1], 1),
               'x_angle_px': _r(episode.features[i, 2], 1), 'close': _r(episode.features[i, 3]),
               'seen': bool(episode.steps['ball_seen'][i] > 0.5),
               'visible': bool(episode.steps['ball_visible'][i] > 0.5),
               'network': [_r(v) for v in episode.policy_output[i]],
               'command': [_r(v) for v in episode.command[i]],
               'safety': decisions[i][1], 'phase': decisions[i][2],
               'clearance': _r(episode.steps['clearance'][i])}
        if person is not None:
            row['legs_centre'] = [_r(c) for c in person.centre_at(t)]
        steps.append(row)
    return {'result': result, 'steps': steps}


def diagnose(traced: dict[str, Any]) -> dict[str, Any]:
    """Which success criterion failed, and what happened in the longest blind stretch and in
    the last approach before the robot came to rest."""
    result, steps = traced['result'], traced['steps']
    error = result['final_distance'] - result['following_distance_target']
    failed = []
    if result['collisions']:
        failed.append('collision')
    if abs(error) > suite.DISTANCE_TOLERANCE or abs(result['final_speed']) >= suite.REST_SPEED:
        failed.append('rest distance' if abs(error) > suite.DISTANCE_TOLERANCE else 'rest speed')
    if result['longest_out_of_view'] > suite.LOST_LIMIT:
        failed.append('ball out of view')
    # the longest run of steps without a detection
    best, start = (0, 0), None
    for i, row in enumerate(steps + [{'seen': True}]):
        if not row['seen'] and start is None:
            start = i
        elif row['seen'] and start is not None:
            best = max(best, (i - start, start), key=lambda b: b[0])
            start = None
    length, first = best
    blind = steps[first:first + length]
    out: dict[str, Any] = {
        'failed_criteria': failed, 'rest_distance_error_m': _r(error),
        'longest_out_of_view_s': result['longest_out_of_view'],
        'blind_stretch': None if not blind else {
            'from_s': blind[0]['t'], 'to_s': blind[-1]['t'],
            'ball_distance_at_start_m': blind[0]['ball_distance'],
            'ball_distance_at_end_m': blind[-1]['ball_distance'],
            'phases': dict(Counter(r['phase'] for r in blind)),
            'safety': dict(Counter(r['safety'] for r in blind if r['safety'])),
            'before': steps[max(0, first - 2):first]}}
    rest = next((i for i, r in enumerate(steps) if r['close'] and r['close'] > 0.5
                 and all((s['close'] or 0) > 0.5 for s in steps[i:])), None)
    if rest is not None:
        blind_from = rest
        while blind_from > 0 and not steps[blind_from - 1]['seen']:
            blind_from -= 1
        lost = max(0, blind_from - 1)       # the last step that saw the ball before
        out['came_to_rest'] = {
            'at_s': steps[rest]['t'], 'ball_distance_m': steps[rest]['ball_distance'],
            'blind_before_rest_s': steps[rest]['t'] - steps[blind_from]['t']
            if blind_from < rest else 0.0,
            'last_seen_before_rest': steps[lost],
            'turn_that_lost_it': steps[max(0, lost - 1)],
            'blind_phases': dict(Counter(r['phase'] for r in steps[blind_from:rest]))}
    return out


def person_geometry() -> dict[str, Any]:
    """The person perturbation's geometry against the robot's (all m)."""
    size, ahead, height = PERSON
    footprint = RobotModelConfig()
    sonar, camera, safety = SonarConfig(), CameraConfig(), SafetyParams()
    following = suite.designed_following_distance(suite.base_scenario('env2'))
    near_face = ahead - 0.5 * size[0]          # legs' near face beyond the ball centre
    at_rest = following + near_face - sonar.left_mount[0]
    return {
        'designed_following_distance': _r(following),
        'designed_following_distance_is': 'robot centre (axle) to ball centre, horizontal, '
                                          'where the ball image radius reaches close_radius_px',
        'robot_footprint_length_width': [footprint.footprint_length, footprint.footprint_width],
        'robot_front_ahead_of_centre': _r(0.5 * footprint.footprint_length
                                          + footprint.footprint_offset_x),
        'sonar_mounts_x_y_yaw': [list(sonar.left_mount), list(sonar.right_mount)],
        'sonar_field_of_view_deg': _r(math.degrees(sonar.field_of_view), 1),
        'camera_mount_x': camera.mount_x,
        'legs_size_along_across': list(size), 'legs_height': height,
        'legs_centre_beyond_ball': ahead,
        'legs_near_face_beyond_ball': _r(near_face),
        'legs_offset_direction': "the walk's overall direction (first to last waypoint), "
                                 'not the robot-ball line',
        'sonar_to_legs_at_designed_distance_in_line': _r(at_rest),
        'footprint_to_legs_at_designed_distance_in_line': _r(
            following + near_face - 0.5 * footprint.footprint_length),
        'safety_stop_distance': safety.stop_distance,
        'safety_slow_distance': safety.slow_distance,
        'safety_memory_range': safety.memory_range,
        'demonstrator_avoid_distance': DemonstratorParams().avoid_distance_cm / 100.0,
        'reachable_without_touching': bool(at_rest > safety.slow_distance),
    }


def _static_features(ball_x: float, obstacle: dict[str, Any]) -> list[float]:
    """Planner inputs (left cm, right cm, x_angle px, close) of a noise-free static world."""
    scenario = parse_scenario({
        'name': 'static', 'duration': 5.0, 'seed': 0,
        'world': {'x_min': -2.0, 'x_max': 6.0, 'y_min': -3.0, 'y_max': 3.0},
        'camera': {'noise_std': 0.0},
        'sonar': {'noise_std': 0.0, 'missed_echo_probability': 0.0},
        'ball': {'radius': 0.035, 'path': {'waypoints': [[ball_x, 0.0]], 'height': 0.2}},
        'obstacles': [obstacle]}, 'static')
    world = World(scenario)
    # REP 117 +inf (no echo) reads as the maximum range, as PlannerInputs does
    left, right = (r if math.isfinite(r) else scenario.sonar.max_range
                   for r in world.sonar_ranges())
    ball = BallDetector(DetectorParams()).detect(world.render_camera())
    if ball is None:
        return [100 * left, 100 * right, math.nan, 0.0]
    return [100 * left, 100 * right, float(ball.x), float(ball.close)]


def same_inputs(model: PlannerModel) -> dict[str, Any]:
    """The person's legs behind a centred ball against glass of the same shape in front of a
    farther ball: the four planner inputs (section 3.3) are the same, so no planner on them can
    approach the one and avoid the other. Straight behind the ball, and 25 cm to the right (as
    when the robot comes at the person from the side: one sonar sees the legs)."""
    size, ahead, height = PERSON
    ball_x = 0.60                       # m, 15 cm before the designed following distance
    out = {}
    for across, where in ((0.0, 'in line'), (-0.25, '25 cm to the right')):
        legs = {'name': 'person', 'centre': [ball_x + ahead, across], 'size': list(size),
                'height': height, 'colour': 'blue'}
        glass = dict(legs, name='glass', material='glass', colour='white')
        cases = {f'legs behind the ball at {ball_x:.2f} m, {where}':
                 _static_features(ball_x, legs),
                 f'glass of the same shape there, the ball at 1.40 m, {where}':
                 _static_features(1.40, glass)}
        for name, features in cases.items():
            row = np.asarray(features, dtype=float)
            out[name] = {'features': [_r(v, 1) for v in features],
                         'mlp': [_r(v) for v in model.predict(*row)],
                         'demonstrator': [_r(v) for v in demonstrate(*row)]}
    return out


def markdown(document: dict[str, Any]) -> str:
    """The report as Markdown."""
    lines = ['# robustness failures', '',
             '| run | failed | rest distance error (m) | longest out of view (s) | longest '
             'blind stretch: phases; safety layer | last approach: the step before the ball '
             'was lost (ball m; left, right cm; x_angle px; network v, omega) -> blind, then '
             'at rest at (m) | demonstrator, same world | MLP, no perturbation |',
             '|---|---|---|---|---|---|---|---|']
    for f in document['failures']:
        d = f['diagnosis']
        blind = d['blind_stretch'] or {}
        what = ', '.join(f'{k} {v}' for k, v in blind.get('phases', {}).items())
        safety = ', '.join(f'{k} ({v})' for k, v in blind.get('safety', {}).items())
        rest = d.get('came_to_rest')
        if rest:
            turn = rest['turn_that_lost_it']
            approach = (f"t {turn['t']} s ({turn['ball_distance']}; {turn['left_cm']}, "
                        f"{turn['right_cm']}; {turn['x_angle_px']}; {turn['network']}) -> "
                        f"{rest['blind_before_rest_s']} s blind "
                        f"({', '.join(f'{k} {v}' for k, v in rest['blind_phases'].items())}), "
                        f"rest at {rest['ball_distance_m']}")
        else:
            approach = 'never at rest'
        demo, free = f['demonstrator'], f['mlp_without_perturbation']
        lines.append(
            f"| `{f['key']}` | {', '.join(d['failed_criteria'])} | {d['rest_distance_error_m']}"
            f" | {d['longest_out_of_view_s']} | {blind.get('from_s', '-')}-"
            f"{blind.get('to_s', '-')} s: {what}; {safety or 'nothing'} | {approach} "
            f"| {'success' if demo['success'] else 'fails'} "
            f"({demo['final_distance']:.3f} m, {demo['longest_out_of_view']} s) "
            f"| {'success' if free['success'] else 'fails'} |")
    geometry = document['person_geometry']
    lines += ['', '## person geometry (m)', '']
    lines += [f'- {k}: {v}' for k, v in geometry.items()]
    lines += ['', '## the same planner inputs', '',
              '| world | left cm, right cm, x_angle px, close | MLP (v, omega) | demonstrator |',
              '|---|---|---|---|']
    for name, case in document['same_inputs'].items():
        lines.append(f"| {name} | {case['features']} | {case['mlp']} | {case['demonstrator']} |")
    return '\n'.join(lines) + '\n'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--robustness', type=Path, default=RESULTS / 'robustness.json')
    parser.add_argument('--keys', default='', help='comma-separated run keys instead of the '
                        "file's failures")
    parser.add_argument('--out', type=Path, default=RESULTS / 'robustness_failures.json')
    args = parser.parse_args(argv)
    source = json.loads(args.robustness.read_text(encoding='utf-8'))
    keys = [k for k in args.keys.split(',') if k] or [f['key'] for f in source['failures']]
    paths = model_paths()
    failures = []
    for key in keys:
        spec = parse_key(key, paths)
        traced = trace_run(spec)
        demo = suite.run_spec(dataclasses.replace(spec, policy='demonstrator', model_path=''))
        free = suite.run_spec(dataclasses.replace(spec, perturbation=''))
        failures.append({
            'key': key, 'replay': f'benchmark --replay {key}',
            'result': {k: traced['result'][k] for k in (
                'success', 'at_rest', 'collisions', 'min_clearance', 'final_distance',
                'following_distance_target', 'final_speed', 'longest_out_of_view',
                'time_out_of_view')},
            'diagnosis': diagnose(traced),
            'demonstrator': {k: demo[k] for k in ('success', 'final_distance',
                                                  'longest_out_of_view', 'collisions')},
            'mlp_without_perturbation': {k: free[k] for k in ('success', 'final_distance',
                                                              'longest_out_of_view')},
            'steps': traced['steps']})
        print(f"{key}: {failures[-1]['diagnosis']['failed_criteria']}")
    document = {'command_line': ['python', 'bench/bench_robustness_failures.py']
                + list(argv or []), 'source': str(args.robustness.name),
                'source_code_fingerprint': source.get('code_fingerprint'),
                'person_geometry': person_geometry(),
                'same_inputs': same_inputs(PlannerModel.load(paths['mlp'])),
                'failures': failures}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(document, indent=1), encoding='utf-8')
    text = markdown(document)
    args.out.with_suffix('.md').write_text(text, encoding='utf-8')
    print(text)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
