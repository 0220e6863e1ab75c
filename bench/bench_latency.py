"""Cost of the whole graph as separate processes: latency, CPU and memory per node, sim speed.

Two graphs, each started by its launcher's own code, with the camera at 15 and at 30 fps, and
a probe in this process that records, with the system clock, when each message arrives:

* robot: ``robot --board rpi4 --fake-devices --video <clip>`` (camera, ultrasonic,
  motor_driver, odometry, ball_detector, planner, pi_controller: seven processes on wall-clock
  time; sonars, motors and encoders on fake devices, the camera replaying a generated clip). A
  frame's stamp is the camera's system time when it published the frame.
* sim: the `sim` launcher's graph (follower_bringup.graphs.sim_graph: sim_world with the mock
  camera, sonars and motors, odometry, ball_detector, planner, pi_controller; five processes) on
  env1 at real time. /clock (published after every physics step) maps a simulated time to the
  wall time at which the world reached it, so a frame's stamp gives the wall time of its
  capture. The world holds until the probe hears every topic (its diagnostics status is added
  to sim_world's start_when_ready).

Recorded: /ball/detection (it carries the stamp of its camera frame); /cmd_vel (the planner's
twist: no header; a planning-step twist is told from a safety re-check by its place in the
0.5 s rhythm: of simulated time on the sim graph, of the timer's wall-clock grid on the robot);
/wheel/command (pi_controller; it answers a new cmd_vel at once).

How a wheel command is tied to its frame: the planner's step uses the latest detection that
arrived before it (the newest x_angle, section 3.3), so a planning-step cmd_vel belongs to the
last detection the probe saw before it, and that detection to its frame (stamp); the wheel
command it causes is the first one after that cmd_vel. Per planning step:

    total      = wheel command arrival - the frame's capture
    wait       = the planning tick - the detection's arrival (the frame waiting for the 0.5 s
                 tick; up to one planning period by design)
    processing = total - wait (frame -> detection, planner, pi_controller, transport)

Every run is repeated per executor (``--executors``, follower_ros.runner's FOLLOWER_EXECUTOR;
the first, by default the runner's default, also runs the reaction and speed measurements).

Floors (issue 11), on both graphs: processing p99 <= 20 ms (i.e. latency <= 20 ms + the
planning period's wait); the whole graph at 30 fps below one core; the reaction to a sudden
obstacle (scenario sudden_obstacle, follower_core.evaluation_suite's rule: the first planner
command after the appearance that is slower than, or turns away from, the last one before it)
within one planning period + 100 ms. Also measured: CPU (cores, = % of one core / 100) and RSS
of every process over the window (/proc, as bench_footprint.py), detections per second on the
robot graph (did the detector keep up), the simulator's achieved real-time factor at 1x and as
fast as it can go, and the load average (the machine is shared).

Saves bench/results/latency.json and latency.md (the README copies its tables) and prints
them. Needs the built workspace (`source scripts/env.sh`). Run it alone: other work on the
machine inflates every figure.

    python bench/bench_latency.py [--seconds 30] [--warmup 6] [--executors events,single]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import yaml

from bench_footprint import BOARDS, ROBOT, make_video, sample, tree   # as the footprint bench
from follower_core.evaluation_suite import step_phase
from follower_core.params_file import PARAMETERS, node_key
from follower_core.planner_config import TIME_STEP   # the planner's default time_step

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
PROBE = 'latency_probe'         # the probe's node name = its diagnostics status
PROCESSING_FLOOR = 0.020        # s, the 20 ms (on top of the planning period's wait)
REACTION_FLOOR = TIME_STEP + 0.100
STEP_WINDOW = 0.030            # s: planner twists arrive within this of their tick
# Starts the graph exactly as `sim` does (same specs, same Launcher), plus a camera rate file.
LAUNCH = """
import sys
from follower_bringup.graphs import sim_graph
from follower_bringup.process_launcher import Launcher
scenario, rtf, duration, camera_file, summary, probe = sys.argv[1:7]
specs = sim_graph(scenario, real_time_factor=float(rtf), duration=float(duration),
                  summary_file=summary)
specs[0].param_files.append(camera_file)
# The world also waits for the probe to hear every topic it records (its status below).
specs[0].params['start_when_ready'] += ',' + probe
sys.exit(Launcher(specs).run())
"""


class Probe:
    """Subscribes the chain's topics and keeps (system time of arrival, data) of every message.

    The system clock, because on the robot graph (wall-clock ROS time) a frame's stamp is the
    camera's system time; on the sim graph /clock maps stamps to arrival times of this clock.
    """

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import PointStamped, Twist
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node(PROBE)
        self.clock: list[tuple[float, float]] = []
        self.detections: list[tuple[float, float]] = []
        self.cmd_vel: list[tuple[float, float, float, float]] = []
        self.wheels: list[tuple[float, float]] = []
        self.truth: list[tuple[float, float, float, float]] = []
        reliable = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)

        def stamp(header) -> float:
            return header.stamp.sec + header.stamp.nanosec * 1e-9

        def sim_now() -> float:
            return self.clock[-1][1] if self.clock else math.nan

        def on_truth(m) -> None:
            q = m.pose.pose.orientation
            self.truth.append((stamp(m.header), m.pose.pose.position.x, m.pose.pose.position.y,
                               2.0 * math.atan2(q.z, q.w)))

        sub = self.node.create_subscription
        self._subs = [
            sub(Clock, '/clock', lambda m: self.clock.append(
                (time.time(), m.clock.sec + m.clock.nanosec * 1e-9)),
                QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)),
            sub(PointStamped, '/ball/detection', lambda m: self.detections.append(
                (time.time(), stamp(m.header))), qos_profile_sensor_data),
            sub(Twist, '/cmd_vel', lambda m: self.cmd_vel.append(
                (time.time(), sim_now(), m.linear.x, m.angular.z)), reliable),
            sub(JointState, '/wheel/command', lambda m: self.wheels.append(
                (time.time(), stamp(m.header))), reliable),
            sub(Odometry, '/sim/ground_truth/odom', on_truth, reliable),
        ]
        # OK on diagnostics once every recorded topic has a publisher: the sim graph's world
        # holds until then (start_when_ready), so no run starts before the probe listens.
        from follower_ros.diagnostics import OK, WARN, StatusReporter
        status = StatusReporter(self.node, period=0.1)
        subs = self._subs

        def report() -> None:
            heard = all(s.get_publisher_count() > 0 for s in subs)
            status.report(OK if heard else WARN, 'listening' if heard else 'discovering',
                          time.monotonic())

        self._status_timer = self.node.create_timer(0.1, report)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def reset(self) -> None:
        for records in (self.clock, self.detections, self.cmd_vel, self.wheels, self.truth):
            records.clear()

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.node.destroy_node()
        self.rclpy.shutdown()


def start_graph(scenario: str, rtf: float, duration: float, fps: float, folder: Path,
                env: dict) -> subprocess.Popen:
    camera = folder / f'camera_{fps:g}.yaml'
    camera.write_text(yaml.safe_dump({node_key('camera'): {PARAMETERS: {
        'frame_rate': float(fps)}}}), encoding='utf-8')
    return subprocess.Popen([sys.executable, '-c', LAUNCH, scenario, str(rtf), str(duration),
                             str(camera), str(folder / 'summary.json'), PROBE], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)


def stop_graph(process: subprocess.Popen) -> int:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGINT)
    try:
        return process.wait(timeout=30.0)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        return process.wait()


def wait_for(condition, timeout: float, process: subprocess.Popen,
             log: Path | None = None) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if process.poll() is not None:
            text = log.read_text(errors='replace') if log else process.stdout.read().decode()
            raise RuntimeError('the graph ended early:\n' + text[-3000:])
        if time.monotonic() > end:
            raise RuntimeError('timed out waiting for the graph')
        time.sleep(0.05)


def percentiles(values: list[float]) -> dict:
    if not values:
        return {'n': 0}
    a = np.asarray(values) * 1000.0
    return {'n': int(a.size), 'p50_ms': round(float(np.percentile(a, 50)), 2),
            'p99_ms': round(float(np.percentile(a, 99)), 2),
            'max_ms': round(float(np.max(a)), 2)}


PARTS = ('total', 'wait', 'processing', 'detect', 'plan', 'control')


def add_step(rows: dict, frame: float, detection: float, tick: float, command: float,
             wheel: float) -> None:
    """One planning step's parts (module docstring) from its five wall times."""
    total = wheel - frame
    wait = max(0.0, tick - detection)
    rows['total'].append(total)
    rows['wait'].append(wait)
    rows['processing'].append(total - wait)
    rows['detect'].append(detection - frame)
    rows['plan'].append(max(0.0, command - max(tick, detection)))
    rows['control'].append(wheel - command)


def chain_latencies(probe: Probe) -> dict:
    """Frame -> detection -> planning step -> wheel command, per planning step."""
    clock = np.asarray(probe.clock)
    if clock.size == 0 or not probe.cmd_vel:
        return {'error': 'no /clock or no cmd_vel seen'}
    clock_wall, clock_sim = clock[:, 0], clock[:, 1]

    def wall_at(sim: float) -> float:
        """Wall time at which the world reached ``sim`` (its first /clock at or after it)."""
        k = int(np.searchsorted(clock_sim, sim - 1e-6))
        return float(clock_wall[min(k, len(clock_wall) - 1)])

    detections = np.asarray(probe.detections) if probe.detections else np.zeros((0, 2))
    wheels = np.asarray(probe.wheels)
    cmd = np.asarray(probe.cmd_vel)
    # The planning steps: the cmd_vels on the 0.5 s rhythm (the re-checks fall between).
    rhythm = step_phase(cmd[:, 1], TIME_STEP)
    offset = np.abs(np.mod(cmd[:, 1] - rhythm + TIME_STEP / 2, TIME_STEP) - TIME_STEP / 2)
    steps = cmd[offset <= 0.011]
    every_detection = [w - wall_at(s) for w, s in detections]
    rows: dict[str, list[float]] = {name: [] for name in PARTS}
    for wall, sim, _, _ in steps:
        before = np.flatnonzero(detections[:, 0] < wall) if len(detections) else []
        after = np.flatnonzero(wheels[:, 0] >= wall) if len(wheels) else []
        if len(before) == 0 or len(after) == 0:
            continue
        d_wall, d_stamp = detections[before[-1]]
        if sim - d_stamp > 1.0:                      # the ball was not in view: no frame
            continue
        w_wall = float(wheels[after[0], 0])
        frame = wall_at(d_stamp)
        tick = wall_at(sim)
        add_step(rows, frame, d_wall, tick, wall, w_wall)
    out = {name: percentiles(values) for name, values in rows.items()}
    out['every_frame_to_detection'] = percentiles(every_detection)
    span = clock_sim[-1] - clock_sim[0]
    out['achieved_real_time_factor'] = round(float(span / (clock_wall[-1] - clock_wall[0])), 3)
    return out


def planning_ticks(arrivals: np.ndarray, period: float = TIME_STEP,
                   window: float = STEP_WINDOW) -> tuple[np.ndarray, np.ndarray]:
    """The planning steps among cmd_vel arrivals on wall-clock time, and their timer ticks.

    The planner's timer fires on a fixed grid (start + k * period); its twists arrive a little
    after each tick, the safety re-checks at any time. The grid's phase is taken as the start
    of the ``window`` (s) that holds the most arrival phases: the fastest step's own time is
    then counted as wait, not as processing (a bias of that step's planner time, well under a
    millisecond here; see the plan column). Returns (indices of the steps, their ticks).
    """
    phase = np.mod(arrivals, period)
    lag = np.mod(phase[None, :] - phase[:, None], period)       # [i, j]: j after start i
    counts = (lag <= window).sum(axis=1)
    start = phase[int(np.argmax(counts))]
    offset = np.mod(phase - start, period)
    steps = np.flatnonzero(offset <= window)
    return steps, arrivals[steps] - offset[steps]


def robot_chain_latencies(probe: Probe) -> dict:
    """The chain of the robot graph (wall-clock time): stamps are the camera's system time."""
    if not probe.cmd_vel or not probe.detections or not probe.wheels:
        return {'error': 'no cmd_vel, detection or wheel command seen'}
    detections = np.asarray(probe.detections)
    wheels = np.asarray(probe.wheels)
    arrivals = np.asarray(probe.cmd_vel)[:, 0]
    steps, ticks = planning_ticks(arrivals)
    rows: dict[str, list[float]] = {name: [] for name in PARTS}
    for wall, tick in zip(arrivals[steps], ticks):
        before = np.flatnonzero(detections[:, 0] < wall)
        after = np.flatnonzero(wheels[:, 0] >= wall)
        if len(before) == 0 or len(after) == 0:
            continue
        d_wall, frame = detections[before[-1]]
        w_wall = float(wheels[after[0], 0])
        add_step(rows, frame, d_wall, tick, wall, w_wall)
    out = {name: percentiles(values) for name, values in rows.items()}
    out['every_frame_to_detection'] = percentiles(
        [w - stamp for w, stamp in probe.detections])
    out['planning_steps'] = int(len(steps))
    out['cmd_vel_messages'] = int(len(arrivals))
    span = detections[-1, 1] - detections[0, 1]
    out['detections_per_s'] = round(float((len(detections) - 1) / span), 2) if span > 0 else 0.0
    return out


def measure_robot(probe: Probe, fps: float, seconds: float, warmup: float, folder: Path,
                  env: dict) -> dict:
    """The robot graph (`robot --board rpi4 --fake-devices --video clip`, seven processes on
    wall-clock time) with the camera at ``fps``: latency chain and per-process footprint."""
    video = folder / 'ball.avi'
    if not video.exists():
        make_video(video)
    board = yaml.safe_load((BOARDS / 'rpi4.yaml').read_text(encoding='utf-8'))
    board[node_key('camera')][PARAMETERS]['frame_rate'] = float(fps)
    board_path = folder / f'rpi4_{fps:g}fps.yaml'
    board_path.write_text(yaml.safe_dump(board), encoding='utf-8')
    log = (folder / f'robot_{fps:g}.log').open('wb')
    probe.reset()
    process = subprocess.Popen([str(ROBOT), '--board', str(board_path), '--fake-devices',
                                '--video', str(video)],
                               env=env, stdout=log,   # fake sonars at their default echoes
                               stderr=subprocess.STDOUT, start_new_session=True)
    try:
        wait_for(lambda: len(probe.cmd_vel) >= 2 and len(probe.wheels) > 0, 90.0, process,
                 log=folder / f'robot_{fps:g}.log')
        time.sleep(warmup)                  # wall-clock graph: warming up takes wall time
        result = window(probe, process, seconds, robot_chain_latencies)
    finally:
        status = stop_graph(process)
        log.close()
    return {'camera_fps': fps, **result, 'exit_status': status}


def window(probe: Probe, process: subprocess.Popen, seconds: float, latencies) -> dict:
    """One measuring window on a running graph: its latency chain (``latencies(probe)``),
    each process's CPU and RSS, the load average before and after."""
    probe.reset()
    load_before = os.getloadavg()
    before = {pid: sample(pid) for pid in tree(process.pid)}
    start = time.monotonic()
    time.sleep(seconds)
    wall = time.monotonic() - start
    after = {pid: sample(pid) for pid in tree(process.pid)}
    load_after = os.getloadavg()
    return {'window_s': round(wall, 1),
            'load_average_1min_before_after': [round(load_before[0], 2),
                                               round(load_after[0], 2)],
            'latency': latencies(probe), **footprint(before, after, wall)}


def footprint(pids_before: dict, pids_after: dict, wall: float) -> dict:
    rows = []
    for pid, end in pids_after.items():
        if pid in pids_before:
            name = 'launcher' if end['name'] in ('-c', 'robot') else end['name']
            rows.append({'name': name, 'cpu_percent': round(
                100.0 * (end['cpu_s'] - pids_before[pid]['cpu_s']) / wall, 1),
                'rss_mib': round(end['rss_mib'], 1)})
    return {'processes': rows,
            'total_cpu_cores': round(sum(r['cpu_percent'] for r in rows) / 100.0, 3),
            'total_rss_mib': round(sum(r['rss_mib'] for r in rows), 1)}


def measure_fps(probe: Probe, fps: float, seconds: float, warmup: float, folder: Path,
                env: dict) -> dict:
    """One run on env1 at real time: latency chain and per-process footprint."""
    probe.reset()
    process = start_graph('env1', 1.0, warmup + seconds + 4.0, fps, folder, env)
    try:
        wait_for(lambda: probe.clock and probe.clock[-1][1] >= warmup, 60.0, process)
        result = window(probe, process, seconds, chain_latencies)
    finally:
        status = stop_graph(process)
    return {'camera_fps': fps, **result, 'exit_status': status}


def measure_reaction(probe: Probe, fps: float, folder: Path, env: dict) -> dict:
    """sudden_obstacle through the graph: the rule reaction time, to cmd_vel and to wheels."""
    from follower_core import evaluation_suite as suite
    from follower_core.sim import load_scenario
    scenario = load_scenario('sudden_obstacle')
    (index,) = suite.sudden_obstacles(scenario)
    obstacle = scenario.obstacles[index]
    probe.reset()
    summary = folder / 'summary.json'
    summary.unlink(missing_ok=True)
    process = start_graph('sudden_obstacle', 1.0, obstacle.appear_at + 3.0, fps, folder, env)
    try:
        process.wait(timeout=180.0)          # the run ends at its duration and writes summary
    except subprocess.TimeoutExpired:
        pass
    finally:
        status = stop_graph(process)
    # Stamps are clock time: the start hold (summary start_time) plus world time.
    hold = json.loads(summary.read_text(encoding='utf-8'))['start_time']
    truth = np.asarray(probe.truth) - np.array([hold, 0.0, 0.0, 0.0])
    k = int(np.searchsorted(truth[:, 0], obstacle.appear_at))
    distance, lateral = suite.obstacle_ahead(tuple(truth[min(k, len(truth) - 1), 1:4]),
                                             obstacle, obstacle.appear_at)
    cmd = np.asarray(probe.cmd_vel) - np.array([0.0, hold, 0.0, 0.0])
    # A twist heard before this run's first /clock has no simulated time (e.g. the final
    # zero twist of the graph measured before): not one of this run's commands.
    cmd = cmd[np.isfinite(cmd[:, 1])]
    before = np.flatnonzero(cmd[:, 1] < obstacle.appear_at - 1e-9)
    held = np.repeat(cmd[before[-1], 2:4][None, :], len(cmd), axis=0)
    reaction = suite.reaction_time(cmd[:, 1], cmd[:, 2:4], held, obstacle.appear_at, lateral)
    out = {'scenario': 'sudden_obstacle', 'camera_fps': fps, 'appear_at': obstacle.appear_at,
           'obstacle_distance_m': round(distance, 3), 'definition': 'evaluation_suite rule',
           'reaction_to_cmd_vel_s': None if reaction is None else round(reaction, 3),
           'floor_s': REACTION_FLOOR, 'start_hold_s': hold, 'exit_status': status}
    if reaction is not None:
        sim_at = obstacle.appear_at + reaction
        k = int(np.flatnonzero(cmd[:, 1] >= sim_at - 1e-6)[0])
        wheels = np.asarray(probe.wheels)
        later = np.flatnonzero(wheels[:, 0] >= cmd[k, 0])
        if later.size:
            out['reaction_to_wheel_command_s'] = round(
                reaction + float(wheels[later[0], 0] - cmd[k, 0]), 3)
    return out


def measure_sim_speed(probe: Probe, folder: Path, env: dict, sim_seconds: float) -> dict:
    """The whole graph with sim_world asked for 20x: how fast the simulation really runs."""
    probe.reset()
    process = start_graph('env1', 20.0, sim_seconds + 1.0, 15.0, folder, env)
    try:
        wait_for(lambda: probe.clock and probe.clock[-1][1] >= 1.0, 60.0, process)
        first = probe.clock[-1]
        wait_for(lambda: probe.clock[-1][1] >= sim_seconds, 120.0, process)
        last = probe.clock[-1]
    finally:
        status = stop_graph(process)
    return {'requested_real_time_factor': 20.0, 'camera_fps': 15.0,
            'achieved_real_time_factor': round((last[1] - first[1]) / (last[0] - first[0]), 2),
            'exit_status': status}


def latency_row(label: str, executor: str, run: dict) -> str:
    """One row of the latency table: p50 / p99 ms of each part, and the graph's cores."""
    lat = run['latency']

    def cell(name: str) -> str:
        part = lat.get(name, {})
        if not part.get('n'):
            return '-'
        return f'{part["p50_ms"]:.0f} / {part["p99_ms"]:.0f}'

    return (f'| {label} | {executor} | {cell("total")} | {cell("wait")} | '
            f'{cell("processing")} | {cell("detect")} | {cell("plan")} | {cell("control")} | '
            f'{run["total_cpu_cores"]:.2f} |')


def markdown(result: dict) -> str:
    """bench/results/latency.md: the latency and per-process tables (the README copies them)."""
    lines = ['# latency', '', f'Machine: {result["machine"]}; planning period '
             f'{TIME_STEP:g} s. Milliseconds, p50 / p99; cores = CPU of the graph\'s processes.',
             '', '| graph, camera | executor | total | wait | processing | frame -> detection '
             '| planner | -> wheel command | cores |', '|---|---|---|---|---|---|---|---|---|']
    for executor, runs in result['runs_by_executor'].items():
        for name, run in runs.items():
            graph, fps = name.split('_', 1)
            lines.append(latency_row(f'{graph}, {fps.replace("_", " ")}', executor, run))
    default = result['runs_by_executor'][result['executor']]
    names = list(default)
    lines += ['', f'Per process, executor {result["executor"]}: CPU (% of one core), RSS', '',
              '| process | ' + ' | '.join(n.replace('_', ' ') for n in names) + ' |',
              '|---' * (len(names) + 1) + '|']
    processes: dict[str, dict[str, str]] = {}
    for name in names:
        for row in default[name]['processes']:
            processes.setdefault(row['name'], {})[name] = \
                f'{row["cpu_percent"]:.0f} %, {row["rss_mib"]:.0f} MiB'
    for process, cells in processes.items():
        lines.append(f'| {process} | ' + ' | '.join(cells.get(n, '-') for n in names) + ' |')
    lines.append('| **all** | ' + ' | '.join(
        f'**{default[n]["total_cpu_cores"] * 100:.0f} %, {default[n]["total_rss_mib"]:.0f} '
        'MiB**' for n in names) + ' |')
    return '\n'.join(lines) + '\n'


def graph_floors(runs: dict, graph: str) -> dict:
    """Issue 11's cost floors on one graph, at 30 fps (the issue's rate): processing p99 and
    cores; the 15 fps processing p99 beside them (not a floor)."""
    at30, at15 = runs[f'{graph}_30_fps'], runs.get(f'{graph}_15_fps')
    p99 = at30['latency']['processing'].get('p99_ms', math.inf)
    return {
        'processing_p99_ms_at_30_fps': p99,
        'processing_p99_within_20_ms_at_30_fps': p99 <= PROCESSING_FLOOR * 1e3,
        'processing_p99_ms_at_15_fps': None if at15 is None
        else at15['latency']['processing'].get('p99_ms'),
        'graph_cores_at_30_fps': at30['total_cpu_cores'],
        'graph_under_one_core_at_30_fps': at30['total_cpu_cores'] < 1.0,
    }


def main() -> None:
    from follower_ros.runner import DEFAULT_EXECUTOR, EXECUTOR_ENV, EXECUTORS
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=30.0, help='window per run, s')
    parser.add_argument('--warmup', type=float, default=6.0, help='simulated s before it')
    parser.add_argument('--executors', default=','.join(
        [DEFAULT_EXECUTOR] + [e for e in EXECUTORS if e != DEFAULT_EXECUTOR]),
        help='the nodes\' executors to measure, the first for the reaction and speed runs')
    args = parser.parse_args()
    executors = [e.strip() for e in args.executors.split(',') if e.strip()]
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.setdefault('ROS_DOMAIN_ID', '173'),
               ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.setdefault(
                   'ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
    probe = Probe()
    by_executor: dict[str, dict] = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            for executor in executors:
                run_env = dict(env, **{EXECUTOR_ENV: executor})
                runs = {}
                for fps in (15.0, 30.0):
                    runs[f'robot_{fps:g}_fps'] = measure_robot(
                        probe, fps, args.seconds, args.warmup, folder, run_env)
                    runs[f'sim_{fps:g}_fps'] = measure_fps(
                        probe, fps, args.seconds, args.warmup, folder, run_env)
                by_executor[executor] = runs
            first = dict(env, **{EXECUTOR_ENV: executors[0]})
            reaction = measure_reaction(probe, 30.0, folder, first)
            speed = measure_sim_speed(probe, folder, first, 15.0)
    finally:
        probe.close()
    runs = by_executor[executors[0]]
    floors = {'robot': graph_floors(runs, 'robot'), 'sim': graph_floors(runs, 'sim'),
              'reaction_s': reaction['reaction_to_cmd_vel_s'],
              'reaction_within_period_plus_100_ms': reaction['reaction_to_cmd_vel_s']
              is not None and reaction['reaction_to_cmd_vel_s'] <= REACTION_FLOOR}
    result = {'machine': {'cpu': platform.processor() or platform.machine(),
                          'cores': os.cpu_count(), 'python': platform.python_version()},
              'command_line': ['python', 'bench/bench_latency.py', *sys.argv[1:]],
              'note': 'robot: the robot launcher\'s seven processes on fake sonars and motors, '
                      'the camera replaying a clip, wall-clock time; sim: sim_world + 4 nodes '
                      'on env1 at real time (simulated time); a shared 2-core machine: see the '
                      'load averages',
              'planner_time_step_s': TIME_STEP, 'executor': executors[0],
              'runs_by_executor': by_executor, 'sudden_obstacle': reaction,
              'sim_speed': speed, 'floors': floors}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'latency.json').write_text(json.dumps(result, indent=2) + '\n',
                                          encoding='utf-8')
    table = markdown(result)
    (RESULTS / 'latency.md').write_text(table, encoding='utf-8')
    print(table)
    print(f'sudden obstacle: reaction {reaction.get("reaction_to_cmd_vel_s")} s to cmd_vel, '
          f'{reaction.get("reaction_to_wheel_command_s")} s to the wheels '
          f'(floor {REACTION_FLOOR:g} s)')
    print(f'sim speed: {runs["sim_15_fps"]["latency"].get("achieved_real_time_factor")}x at '
          f'1x requested, {speed["achieved_real_time_factor"]}x at 20x requested')
    print(f'floors: {json.dumps(floors)}')
    print(f'saved {RESULTS / "latency.json"} and latency.md')


if __name__ == '__main__':
    main()
