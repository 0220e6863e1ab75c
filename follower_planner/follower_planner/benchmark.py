"""benchmark: the scenario suite for the planner and its baselines, ROS-free and through ROS.

    benchmark                                  # the full suite, then the ROS graph subset
    benchmark --workers 2 --random 100         # local process pool (default: 2 workers)
    benchmark --ray-address auto               # the same runs on a Ray cluster
    benchmark --replay mlp:env1:3:0.5          # one run again, its figures printed
    benchmark --replay mlp:env1:3:0.5 --ros    # the same run through the full ROS graph
    benchmark --period-study                   # the MLP planned every 0.5 s, 0.2 s, 0.07 s
    benchmark --perturbation all --world-seeds 1 --random 2   # robustness.json

(a) Every run of :mod:`follower_core.evaluation_suite` (shipped scenarios x world seeds and
random scenarios from reserved seeds) for each policy through the ROS-free closed loop;
(b) a stated subset of the MLP runs through the full ROS graph of separate processes on
simulated time (``ros2 run follower_bringup sim --scenario <varied world>.yaml --seed N``),
recorded from its topics and scored by the same ``metrics``. Writes JSON and a Markdown
table, and lists every failed run with the command that replays it.
"""
from __future__ import annotations

import argparse
import functools
import hashlib
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from follower_core import evaluation_suite as suite
from follower_core.closed_loop import CAMERA_RATE

PACKAGE = 'follower_planner'
RESULTS = Path('bench') / 'results'
# The ROS subset: every shipped scenario (world seed 1) and the first 7 reserved random ones.
ROS_SUBSET = tuple(f'{name}:1' for name in suite.SHIPPED_SCENARIOS) + tuple(
    f'random:{seed}:1' for seed in suite.reserved_random_seeds(7))
# A ROS run whose detector processed fewer frames than this fraction of the camera's frame rate
# (frames dropped on a loaded machine: best-effort QoS) is flagged 'starved' in the comparison.
STARVED_FRACTION = 0.5
CAMERA_FPS = CAMERA_RATE        # the camera node's frame_rate default, as the closed loop uses
PERIODS = (0.5, 0.2, 0.07)      # s; 0.07 s: every camera frame (15 fps = 0.067 s, 10 ms grid)


def shipped_model(name: str) -> str:
    """Path of a model shipped in share/follower_planner/models (or the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory(PACKAGE)) / 'models' / name
        if path.is_file():
            return str(path)
    except (ImportError, LookupError, ValueError):
        pass
    path = Path(__file__).resolve().parents[1] / 'models' / name
    if not path.is_file():
        raise FileNotFoundError(f'shipped model {name} not found (build the workspace)')
    return str(path)


def model_paths(mlp_model: str | Path | None = None) -> dict[str, str]:
    """Model file of each learned policy (``mlp_model``: another MLP planner model than the
    shipped one, for the mlp and mlp_unguarded policies, e.g. a retrained candidate)."""
    mlp = str(mlp_model) if mlp_model else shipped_model('default_planner.json')
    if not Path(mlp).is_file():
        raise FileNotFoundError(f'MLP model {mlp} not found')
    return {'mlp': mlp, 'mlp_unguarded': mlp, 'lstm': shipped_model('lstm_planner.json')}


def parse_key(key: str, paths: dict[str, str]) -> suite.RunSpec:
    """policy:scenario:seed[:time_step] (scenario may be random:<n>) -> RunSpec."""
    parts = key.split(':')
    if len(parts) >= 4 and parts[1] == 'random':
        parts = [parts[0], f'random:{parts[2]}'] + parts[3:]
    if len(parts) not in (3, 4, 5):
        raise ValueError(f'run key {key!r} must be '
                         'policy:scenario:seed[:time_step[:perturbation]]')
    step = float(parts[3]) if len(parts) >= 4 else 0.5
    perturbation = parts[4] if len(parts) == 5 else ''
    return suite.RunSpec(parts[0], parts[1], int(parts[2]), step, paths.get(parts[0], ''),
                         perturbation)


# Packages whose code a ROS graph run executes (the closed loop runs follower_core alone).
ROS_PACKAGES = ('follower_ros', 'follower_drivers', 'follower_perception', 'follower_planner',
                'follower_control', 'follower_bringup')


def _hash_tree(digest: Any, root: Path, patterns: tuple[str, ...] = ('*.py', '*.yaml')) -> None:
    for pattern in patterns:
        for path in sorted(root.rglob(pattern)):
            if '__pycache__' in path.parts:
                continue
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())


@functools.lru_cache(maxsize=None)
def code_fingerprint(ros: bool = False) -> str:
    """SHA-256 (16 hex digits) of the code and data a run executes: every .py and .yaml file of
    follower_core (world, scenarios, loop, safety layer, metrics), and with ``ros`` those of
    the ROS packages and their installed config files."""
    digest = hashlib.sha256()
    names = ('follower_core',) + (ROS_PACKAGES if ros else ())
    for name in names:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            digest.update(f'{name}: missing'.encode())
            continue
        for location in spec.submodule_search_locations:
            _hash_tree(digest, Path(location))
        if ros:
            try:
                from ament_index_python.packages import get_package_share_directory
                config = Path(get_package_share_directory(name)) / 'config'
                if config.is_dir():
                    _hash_tree(digest, config, ('*.yaml',))
            except (ImportError, LookupError, ValueError):
                pass
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=None)
def _file_hash(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16] if path else ''


def run_fingerprint(spec: suite.RunSpec, ros: bool = False) -> str:
    """What a cached result of ``spec`` must have been made with to be served again: the code
    fingerprint and the model file's content (a retrained model or any code change reruns)."""
    return f'{code_fingerprint(ros)}-{_file_hash(spec.model_path)}'


def replay_command(spec: suite.RunSpec, ros: bool = False, mlp_model: str | None = None) -> str:
    """The command that runs one benchmark run again."""
    model = f' --mlp-model {mlp_model}' if mlp_model else ''
    return f"benchmark --replay {spec.key}{' --ros' if ros else ''}{model}"


# ----------------------------------------------------------------------------- ROS graph runs
class _Recorder:
    """An rclpy node on its own context recording what metrics() needs from the graph."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from geometry_msgs.msg import PointStamped, Twist
        from nav_msgs.msg import Odometry
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('benchmark_recorder', context=self.context)
        self.now = 0.0
        self.truth: list[tuple[float, ...]] = []
        self.ball: dict[float, tuple[float, float]] = {}
        self.commands: list[tuple[float, float, float]] = []
        self.controlled: list[tuple[float, float, float]] = []
        self.odometry: list[tuple[float, ...]] = []
        self.detections: list[float] = []
        qos = qos_profile_sensor_data

        def stamp(msg: Any) -> float:
            return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec

        def on_clock(msg: Clock) -> None:
            self.now = msg.clock.sec + 1e-9 * msg.clock.nanosec

        def on_truth(msg: Odometry) -> None:
            q = msg.pose.pose.orientation
            theta = 2.0 * np.arctan2(q.z, q.w)
            self.truth.append((stamp(msg), msg.pose.pose.position.x, msg.pose.pose.position.y,
                               theta, msg.twist.twist.linear.x, msg.twist.twist.angular.z))

        def on_ball(msg: PointStamped) -> None:
            self.ball[round(stamp(msg), 6)] = (msg.point.x, msg.point.y)

        def on_cmd(msg: Twist) -> None:
            self.commands.append((self.now, msg.linear.x, msg.angular.z))

        def on_controlled(msg: Twist) -> None:
            self.controlled.append((self.now, msg.linear.x, msg.angular.z))

        def on_odom(msg: Odometry) -> None:
            q = msg.pose.pose.orientation
            self.odometry.append((stamp(msg), msg.pose.pose.position.x,
                                  msg.pose.pose.position.y, 2.0 * np.arctan2(q.z, q.w),
                                  msg.twist.twist.linear.x, msg.twist.twist.angular.z))

        def on_detection(msg: PointStamped) -> None:
            self.detections.append(stamp(msg))
        self.node.create_subscription(Clock, 'clock', on_clock, qos)
        self.node.create_subscription(Odometry, 'sim/ground_truth/odom', on_truth, qos)
        self.node.create_subscription(PointStamped, 'sim/ground_truth/ball', on_ball, qos)
        self.node.create_subscription(Twist, 'cmd_vel', on_cmd, 10)
        self.node.create_subscription(Twist, 'cmd_vel_controlled', on_controlled, 10)
        self.node.create_subscription(Odometry, 'odom', on_odom, qos)
        self.node.create_subscription(PointStamped, 'ball/detection', on_detection, qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def shift(self, start: float) -> None:
        """Move every recorded time back by ``start`` s and drop what came before it (the
        hold before the world started)."""
        def rows(items: list) -> list:
            return [(row[0] - start, *row[1:]) for row in items if row[0] >= start - 1e-9]
        self.truth, self.commands = rows(self.truth), rows(self.commands)
        self.controlled, self.odometry = rows(self.controlled), rows(self.odometry)
        self.ball = {round(t - start, 6): xy for t, xy in self.ball.items() if t >= start - 1e-9}
        self.detections = [t - start for t in self.detections if t >= start - 1e-9]

    def close(self) -> None:
        import rclpy
        self._stop.set()
        self.thread.join(timeout=5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _sim_command(scenario_file: Path, seed: int, output: Path, rtf: float) -> list[str]:
    args = ['--scenario', str(scenario_file), '--seed', str(seed), '--output', str(output),
            '--no-video', '--real-time-factor', f'{rtf:g}']
    ros2 = shutil.which('ros2')
    if ros2:
        return [ros2, 'run', 'follower_bringup', 'sim'] + args
    return [sys.executable, '-m', 'follower_bringup.sim'] + args


def run_ros(spec: suite.RunSpec, work: Path, *, domain_id: int, real_time_factor: float = 1.0,
            timeout: float = 600.0, keep_topics: bool = False) -> dict[str, Any]:
    """One MLP run through the full ROS graph (separate processes, simulated time).

    ``keep_topics`` adds the recorded series under 'topics' (lists of rows: truth
    [t, x, y, theta, v, omega], ball [t, x, y], odom [t, x, y, theta, v, omega] in the odom
    frame, cmd_vel and cmd_vel_controlled [t, v, omega], detection stamps).
    """
    if spec.policy != 'mlp' or spec.time_step != 0.5:
        raise ValueError('the ROS graph runs the shipped MLP at the planner default 0.5 s')
    scenario = suite.spec_scenario(spec)
    name = spec.key.replace(':', '_')
    scenario_file = suite.write_scenario(scenario, work / f'{name}.yaml')
    output = work / name
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    recorder = _Recorder(domain_id)
    started = time.monotonic()
    try:
        process = subprocess.run(_sim_command(scenario_file, spec.world_seed, output,
                                              real_time_factor),
                                 env=env, capture_output=True, text=True, timeout=timeout)
    finally:
        time.sleep(0.5)        # the last messages in flight
        recorder.close()
    wall = time.monotonic() - started
    summary_file = output / 'summary.json'
    if process.returncode != 0 or not summary_file.is_file():
        raise RuntimeError(f'ROS run {spec.key} failed (exit {process.returncode}): '
                           f'{process.stderr[-2000:]}')
    summary = json.loads(summary_file.read_text(encoding='utf-8'))
    # Clock time = sim_world's hold before the world started + world time: back to world time
    # (the scenario's, in which obstacle appearances are given); the hold is left out.
    recorder.shift(float(summary.get('start_time', 0.0)))
    truth = np.array(sorted(recorder.truth))
    ball = np.array([recorder.ball.get(round(t, 6), (np.nan, np.nan)) for t in truth[:, 0]])
    keep = np.isfinite(ball[:, 0])
    truth, ball = truth[keep], ball[keep]
    commands = np.array(recorder.commands).reshape(-1, 3)
    duration = float(summary['duration'])
    periods = int(duration // spec.time_step)
    detections = np.asarray(recorder.detections)
    seen = np.array([np.any((detections > (k - 1) * spec.time_step)
                            & (detections <= k * spec.time_step))
                     for k in range(1, periods + 1)], dtype=bool)
    trace = suite.RunTrace(
        time=truth[:, 0], x=truth[:, 1], y=truth[:, 2], v=truth[:, 4], omega=truth[:, 5],
        ball_x=ball[:, 0], ball_y=ball[:, 1], command_time=commands[:, 0],
        command_v=commands[:, 1], command_omega=commands[:, 2], seen=seen,
        seen_period=spec.time_step, collisions=int(summary['collisions']),
        min_clearance=float(summary['min_clearance']),
        path_length=float(summary['path_length']), theta=truth[:, 3])
    result: dict[str, Any] = {'key': spec.key, 'policy': spec.policy, 'scenario': spec.scenario,
                              'world_seed': spec.world_seed, 'time_step': spec.time_step,
                              'runner': 'ros_graph', 'wall_seconds': wall,
                              # the phase the planner's steps had against the world (its timer
                              # started with its process): the closed loop is compared at it
                              'planner_phase': suite.step_phase(commands[:, 0], spec.time_step),
                              # detections per simulated second (of CAMERA_FPS frames)
                              'detection_rate': len(detections) / duration if duration else 0.0}
    result.update(suite.metrics(trace, suite.designed_following_distance(scenario)))
    result.update(suite.rule_reaction(scenario, trace,
                                      summary.get('obstacle_appearances', ())))
    if keep_topics:
        result['topics'] = {
            'truth': truth.tolist(),
            'ball': np.column_stack([truth[:, 0], ball]).tolist(),
            'odom': sorted(recorder.odometry), 'cmd_vel': commands.tolist(),
            'cmd_vel_controlled': recorder.controlled, 'detections': detections.tolist(),
            'robot_start': list(scenario.robot_start)}
    return result


# ----------------------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='benchmark', description=__doc__.split('\n\n')[0])
    parser.add_argument('--policies', default=','.join(suite.POLICIES),
                        help='comma-separated, of ' + ', '.join(suite.POLICIES))
    parser.add_argument('--world-seeds', default=','.join(map(str, suite.WORLD_SEEDS)),
                        help='world seeds of every shipped scenario')
    parser.add_argument('--random', type=int, default=suite.RANDOM_COUNT,
                        help='random scenarios from the reserved seeds (90000 on)')
    parser.add_argument('--random-world-seeds', default='1',
                        help='world seeds of every random scenario')
    parser.add_argument('--baseline-random', type=int, default=None,
                        help='random scenarios for the policies other than mlp (default: '
                             '--random; the first ones of the same reserved seeds)')
    parser.add_argument('--baseline-world-seeds', default=None,
                        help='world seeds of the shipped scenarios for the policies other than '
                             'mlp (default: --world-seeds)')
    parser.add_argument('--cache', type=Path, default=None,
                        help='JSON-lines file of finished runs: runs found there are not run '
                             'again, new ones are appended (resume, or split a suite over '
                             'several invocations)')
    parser.add_argument('--shipped', default=','.join(suite.SHIPPED_SCENARIOS),
                        help='shipped scenarios to run (comma-separated, empty: none)')
    parser.add_argument('--workers', type=int, default=2, help='local worker processes')
    parser.add_argument('--ray-address', default=None,
                        help="run on Ray: 'auto', 'ray://host:port', or 'local' (new local "
                             'instance); needs the optional ray package')
    parser.add_argument('--ros-subset', default=','.join(ROS_SUBSET),
                        help='scenario:seed runs of the MLP through the ROS graph '
                             '(empty: none)')
    parser.add_argument('--real-time-factor', type=float, default=1.0,
                        help='of the ROS graph runs')
    parser.add_argument('--period-study', action='store_true',
                        help='instead of the suite: the MLP at each planning period of '
                             '--periods on the shipped scenarios and --random scenarios')
    parser.add_argument('--periods', default=','.join(f'{p:g}' for p in PERIODS))
    parser.add_argument('--perturbation', default=None,
                        help="instead of the suite: the MLP with each comma-separated "
                             "perturbation of follower_core.sim.perturbations ('all': every "
                             'one), and without, on the shipped scenarios at --world-seeds and '
                             '--random scenarios; writes robustness.json')
    parser.add_argument('--mlp-model', default=None,
                        help='model JSON of the mlp policies (default: the shipped '
                             'default_planner.json), e.g. a candidate of bench_retraining.py')
    parser.add_argument('--replay', default=None,
                        help='policy:scenario:seed[:time_step]: run that one again and print '
                             'its result (exit status 0 if it succeeds, 3 if it fails; no file '
                             'is written)')
    parser.add_argument('--ros', action='store_true', help='with --replay: through ROS')
    parser.add_argument('--out', type=Path, default=None,
                        help='JSON path (default bench/results/benchmark.json, '
                             'planning_period.json with --period-study)')
    parser.add_argument('--no-progress', action='store_true')
    return parser


def _ints(text: str) -> list[int]:
    return [int(s) for s in text.split(',') if s.strip()]


def _domain() -> int:
    return int(os.environ.get('ROS_DOMAIN_ID', str(1 + os.getpid() % 100)))


def replay(args: argparse.Namespace) -> int:
    """Run one key again and print its figures."""
    spec = parse_key(args.replay, model_paths(args.mlp_model))
    if args.ros:
        with tempfile.TemporaryDirectory(prefix='benchmark-') as work:
            result = run_ros(spec, Path(work), domain_id=_domain(),
                             real_time_factor=args.real_time_factor)
    else:
        result = suite.run_spec(spec)
    result['fingerprint'] = run_fingerprint(spec, ros=args.ros)
    print(json.dumps(result, indent=1))
    return 0 if result['success'] else 3


def _read_cache(path: Path | None) -> dict[str, dict[str, Any]]:
    """Finished runs of a --cache file by key ('ros_graph/' + key for ROS graph runs) and
    fingerprint: ``cache.get(cache_key(spec))`` serves a run only if it was made by the same
    code and model (:func:`run_fingerprint`); older lines are ignored, never served."""
    cache: dict[str, dict[str, Any]] = {}
    if path is not None and path.is_file():
        for line in path.read_text(encoding='utf-8').splitlines():
            if line.strip():
                result = json.loads(line)
                prefix = 'ros_graph/' if result.get('runner') == 'ros_graph' else ''
                cache[f"{prefix}{result['key']}@{result.get('fingerprint', '')}"] = result
    return cache


def cache_key(spec: suite.RunSpec, ros: bool = False) -> str:
    """The key of ``spec``'s result in a cache read by :func:`_read_cache`."""
    return f"{'ros_graph/' if ros else ''}{spec.key}@{run_fingerprint(spec, ros)}"


def _append_cache(path: Path | None, result: dict[str, Any]) -> None:
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open('a', encoding='utf-8') as stream:
            stream.write(json.dumps(result) + '\n')


def run_ros_subset(keys: list[str], paths: dict[str, str], rtf: float, progress: bool,
                   cache_file: Path | None = None) -> list[dict[str, Any]]:
    """The ROS graph subset, one run at a time (each is 5 processes)."""
    from tqdm import tqdm
    cache = _read_cache(cache_file)
    results = []
    with tempfile.TemporaryDirectory(prefix='benchmark-ros-') as work:
        for key in tqdm(keys, desc='ros graph', unit='run', disable=None if progress else True):
            spec = parse_key(f'mlp:{key}:0.5', paths)
            cached = cache.get(cache_key(spec, ros=True))
            if cached is not None and 'error' not in cached:
                results.append(cached)
                continue
            try:
                result = run_ros(spec, Path(work), domain_id=_domain(), real_time_factor=rtf)
                result['fingerprint'] = run_fingerprint(spec, ros=True)
                _append_cache(cache_file, result)
            except (RuntimeError, subprocess.TimeoutExpired) as error:
                print(f'benchmark: {error}', file=sys.stderr)
                result = {'key': spec.key, 'runner': 'ros_graph', 'error': str(error),
                          'success': False}
            results.append(result)
    return results


def same_phase_runs(ros: list[dict[str, Any]], paths: dict[str, str]) -> dict[str, Any]:
    """The closed loop repeated at each ROS run's own planner phase (a few seconds each)."""
    out = {}
    for r in ros:
        if 'error' not in r and 'planner_phase' in r:
            out[r['key']] = suite.run_spec(parse_key(r['key'], paths), phase=r['planner_phase'])
    return out


def compare(closed: list[dict[str, Any]], ros: list[dict[str, Any]],
            same_phase: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ROS graph runs against the same runs of the closed loop: at the ROS run's own
    planner phase where ``same_phase`` has it (agreement counts those), and at the suite's
    phase (``success_suite_phase``)."""
    by_key = {r['key']: r for r in closed}
    same_phase = same_phase or {}
    rows = []
    for r in ros:
        suite_run = by_key.get(r['key'])
        c = same_phase.get(r['key'], suite_run)
        if c is None or 'error' in r:
            continue
        rows.append({'key': r['key'], 'success_closed_loop': c['success'],
                     'planner_phase_ros': r.get('planner_phase'),
                     'planner_phase_closed_loop': c.get('planner_phase'),
                     'success_suite_phase': None if suite_run is None else suite_run['success'],
                     'planner_phase_suite': None if suite_run is None
                     else suite_run.get('planner_phase'),
                     'success_ros': r['success'],
                     'min_clearance_closed_loop': c['min_clearance'],
                     'min_clearance_ros': r['min_clearance'],
                     'final_distance_closed_loop': c['final_distance'],
                     'final_distance_ros': r['final_distance'],
                     'path_length_closed_loop': c['path_length'],
                     'path_length_ros': r['path_length'],
                     'reaction_rule_closed_loop': c.get('reaction_time_rule'),
                     'reaction_rule_ros': r.get('reaction_time_rule'),
                     'longest_out_of_view_closed_loop': c['longest_out_of_view'],
                     'longest_out_of_view_ros': r['longest_out_of_view'],
                     'detection_rate_ros': r.get('detection_rate'),
                     'starved': r.get('detection_rate', CAMERA_FPS)
                     < STARVED_FRACTION * CAMERA_FPS})
    agree = sum(row['success_closed_loop'] == row['success_ros'] for row in rows)
    return {'runs': len(rows), 'success_agreement': agree,
            'agreement_rate': agree / len(rows) if rows else None,
            'starved_runs': sum(row['starved'] for row in rows),
            'errors': [r['key'] for r in ros if 'error' in r], 'rows': rows}


def comparison_table(comparison: dict[str, Any]) -> str:
    """The comparison rows: the loop at the ROS run's planner phase; the suite's own run too."""
    def phase(value: Any) -> str:
        return '-' if value is None else f'{value:.2f}'

    lines = ['| run | planner phase ROS (s) | success loop / ROS | loop at the suite\'s phase '
             '| min clearance loop / ROS (m) | final distance loop / ROS (m) | path loop / ROS '
             '(m) | longest out of view loop / ROS (s) | ROS detections / s |',
             '|---|---|---|---|---|---|---|---|---|']
    for row in comparison['rows']:
        suite_cell = '-' if row.get('success_suite_phase') is None else \
            f"{row['success_suite_phase']} ({phase(row.get('planner_phase_suite'))} s)"
        lines.append(f"| {row['key']} | {phase(row.get('planner_phase_ros'))} "
                     f"| {row['success_closed_loop']} / {row['success_ros']} | {suite_cell} "
                     f"| {row['min_clearance_closed_loop']:.3f} / {row['min_clearance_ros']:.3f} "
                     f"| {row['final_distance_closed_loop']:.3f} / "
                     f"{row['final_distance_ros']:.3f} "
                     f"| {row['path_length_closed_loop']:.2f} / {row['path_length_ros']:.2f} "
                     f"| {row['longest_out_of_view_closed_loop']:.1f} / "
                     f"{row['longest_out_of_view_ros']:.1f} "
                     f"| {row['detection_rate_ros'] or 0.0:.1f}"
                     f"{' (starved)' if row['starved'] else ''} |")
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``benchmark``."""
    args = build_parser().parse_args(argv)
    progress = not args.no_progress
    try:
        if args.replay:
            return replay(args)
        paths = model_paths(args.mlp_model)
        policies = [p for p in args.policies.split(',') if p]
        shipped = [s for s in args.shipped.split(',') if s]
        if args.perturbation:
            from follower_core.sim.perturbations import PERTURBATIONS
            names = list(PERTURBATIONS) if args.perturbation == 'all' else \
                [n for n in args.perturbation.split(',') if n]
            for name in names:
                if name not in PERTURBATIONS:
                    raise ValueError(f'unknown perturbation {name!r}; known: '
                                     f'{sorted(PERTURBATIONS)}')
            specs = []
            for name in [''] + names:
                specs += suite.suite_specs(['mlp'], world_seeds=_ints(args.world_seeds),
                                           random_count=args.random, shipped=shipped,
                                           random_world_seeds=_ints(args.random_world_seeds),
                                           model_paths=paths, perturbation=name)
        elif args.period_study:
            specs = []
            for period in (float(p) for p in args.periods.split(',') if p):
                specs += suite.suite_specs(['mlp'], world_seeds=_ints(args.world_seeds),
                                           random_count=args.random, shipped=shipped,
                                           random_world_seeds=_ints(args.random_world_seeds),
                                           time_step=period, model_paths=paths)
        else:
            specs = []
            for policy in policies:
                count = args.random if policy == 'mlp' or args.baseline_random is None \
                    else args.baseline_random
                seeds = args.world_seeds if policy == 'mlp' or not args.baseline_world_seeds \
                    else args.baseline_world_seeds
                specs += suite.suite_specs([policy], world_seeds=_ints(seeds),
                                           random_count=count, shipped=shipped,
                                           random_world_seeds=_ints(args.random_world_seeds),
                                           model_paths=paths)
        cache = _read_cache(args.cache)
        todo = [spec for spec in specs if cache_key(spec) not in cache]
        fingerprints = {spec.key: run_fingerprint(spec) for spec in todo}

        def finished(result: dict[str, Any]) -> None:
            result['fingerprint'] = fingerprints[result['key']]
            _append_cache(args.cache, result)
        started = time.perf_counter()
        new = suite.run_specs(todo, workers=args.workers, ray_address=args.ray_address,
                              progress=progress, on_result=finished)
        wall = time.perf_counter() - started
        done = {r['key']: r for r in new}
        results = [cache.get(cache_key(spec)) or done[spec.key] for spec in specs]
        summary = suite.summarise(results)
        shared = {(r['scenario'], r['world_seed']) for r in results if r['policy'] != 'mlp'}
        mlp_shared = [r for r in results if r['policy'] == 'mlp'
                      and (r['scenario'], r['world_seed']) in shared]
        if not (args.period_study or args.perturbation) and mlp_shared and \
                len(mlp_shared) < sum(r['policy'] == 'mlp' for r in results):
            # the baselines ran fewer runs: the MLP on exactly those, for a like-for-like row
            summary['mlp (baseline runs)'] = suite.summarise(mlp_shared)['mlp']
        ros_results: list[dict[str, Any]] = []
        ros_keys = [k for k in args.ros_subset.split(',') if k] \
            if not (args.period_study or args.perturbation) else []
        ros_wall = 0.0
        if ros_keys:
            started = time.perf_counter()
            ros_results = run_ros_subset(ros_keys, paths, args.real_time_factor, progress,
                                         args.cache)
            ros_wall = time.perf_counter() - started
    except (ValueError, FileNotFoundError, ImportError) as error:
        print(f'benchmark: {error}', file=sys.stderr)
        return 1
    name = 'planning_period' if args.period_study else \
        'robustness' if args.perturbation else 'benchmark'
    out = args.out or RESULTS / f'{name}.json'
    failures = [{'key': r['key'], 'command': replay_command(parse_key(r['key'], paths),
                                                            mlp_model=args.mlp_model)}
                for r in results if not r['success']]
    document: dict[str, Any] = {
        'command_line': ['benchmark'] + list(sys.argv[1:] if argv is None else argv),
        'workers': args.workers, 'ray_address': args.ray_address,
        'mlp_model': args.mlp_model,
        'closed_loop_wall_seconds': wall, 'ros_graph_wall_seconds': ros_wall,
        'runs_from_cache': len(results) - len(new),
        'code_fingerprint': code_fingerprint(),
        'definitions': {'distance_tolerance_m': suite.DISTANCE_TOLERANCE,
                        'rest_speed_mps': suite.REST_SPEED, 'lost_limit_s': suite.LOST_LIMIT,
                        'reaction_zone_m': suite.REACTION_ZONE,
                        'sudden_obstacle_rule': suite.SUDDEN_RULE,
                        'random_seeds': 'evaluation_suite.reserved_random_seeds'},
        'summary': summary, 'failures': failures, 'runs': results}
    table = suite.markdown_table(summary, smoothness=args.period_study)
    if args.perturbation:
        document['robustness'] = suite.robustness_summary(results)
        table = suite.robustness_table(document['robustness'])
    text = [f'# {name}', '', table, '']
    if ros_results:
        ros_summary = suite.summarise([r for r in ros_results if 'error' not in r])
        comparison = compare(results, ros_results, same_phase_runs(ros_results, paths))
        ros_failures = [{'key': r['key'], 'command': replay_command(
            parse_key(r['key'], paths), ros=True, mlp_model=args.mlp_model)}
            for r in ros_results if not r['success']]
        document.update(ros_graph={'summary': ros_summary, 'comparison': comparison,
                                   'failures': ros_failures, 'runs': ros_results})
        text += ['## ROS graph subset (MLP, separate processes, simulated time)', '',
                 suite.markdown_table({'mlp (ROS graph, reaction by rule)': s
                                       for s in ros_summary.values()}),
                 '', f"success agrees with the closed loop on {comparison['success_agreement']}"
                 f"/{comparison['runs']} shared runs (the loop at each ROS run's planner "
                 f"phase)", '', comparison_table(comparison), '']
        failures += ros_failures
    text += ['## failed runs', ''] + [f"- `{f['command']}`" for f in failures] + ['']
    markdown = '\n'.join(text)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(document, indent=1), encoding='utf-8')
    out.with_suffix('.md').write_text(markdown, encoding='utf-8')
    print(markdown)
    print(f'{len(results)} closed-loop runs ({len(new)} run now, the rest from --cache) in '
          f'{wall:.0f} s wall ({args.workers} workers), '
          f'{len(ros_results)} ROS graph runs in {ros_wall:.0f} s; saved {out} and '
          f"{out.with_suffix('.md')}")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
