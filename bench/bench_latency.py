"""Cost of the whole graph as separate processes: latency, CPU and memory per node, sim speed.

Starts the `sim` launcher's graph (follower_bringup.graphs.sim_graph, started by its Launcher:
sim_world with the mock camera, sonars and motors, odometry, ball_detector, planner,
pi_controller; five processes) with the camera at 15 and at 30 fps, and a probe in this
process that records, with its own steady clock, when each message arrives:

* /clock (sim_world publishes it after every physics step): maps a simulated time to the wall
  time at which the world reached it, so a frame's stamp gives the wall time of its capture;
* /ball/detection (it carries the stamp of its camera frame);
* /cmd_vel (the planner's twist: no header; a planning-step twist is told from a safety
  re-check by its time in the 0.5 s rhythm);
* /wheel/command (pi_controller; it answers a new cmd_vel at once).

How a wheel command is tied to its frame: the planner's step uses the latest detection that
arrived before it (the newest x_angle, section 3.3), so a planning-step cmd_vel belongs to the
last detection the probe saw before it, and that detection to its frame (stamp); the wheel
command it causes is the first one after that cmd_vel. Per planning step:

    total      = wheel command arrival - the world reaching the frame's stamp
    wait       = the planning tick - the detection's arrival (the frame waiting for the 0.5 s
                 tick; up to one planning period by design)
    processing = total - wait (frame -> detection, planner, pi_controller, transport)

Floors (issue 11): processing p99 <= 20 ms (i.e. latency <= 20 ms + the planning period's
wait); the whole graph at 30 fps below one core; the reaction to a sudden obstacle (scenario
sudden_obstacle, follower_core.evaluation_suite's rule: the first planner command after the
appearance that is slower than, or turns away from, the last one before it) within one
planning period + 100 ms. Also measured: CPU (cores, = % of one core / 100) and RSS of every
process over the window (/proc, as bench_footprint.py), the simulator's achieved real-time
factor at 1x and as fast as it can go, and the load average (the machine is shared).

Saves bench/results/latency.json and prints a table. Needs the built workspace
(`source scripts/env.sh`). Run it alone: other work on the machine inflates every figure.

    python bench/bench_latency.py [--seconds 30] [--warmup 6]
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

from bench_footprint import sample, tree   # the /proc readings of the footprint bench

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
TIME_STEP = 0.5                 # s, the planner's default time_step
PROCESSING_FLOOR = 0.020        # s, the 20 ms (on top of the planning period's wait)
REACTION_FLOOR = TIME_STEP + 0.100
# Starts the graph exactly as `sim` does (same specs, same Launcher), plus a camera rate file.
LAUNCH = """
import sys
from follower_bringup.graphs import sim_graph
from follower_bringup.process_launcher import Launcher
scenario, rtf, duration, camera_file, summary = sys.argv[1:6]
specs = sim_graph(scenario, real_time_factor=float(rtf), duration=float(duration),
                  summary_file=summary)
specs[0].param_files.append(camera_file)
sys.exit(Launcher(specs).run())
"""


class Probe:
    """Subscribes the chain's topics and keeps (steady wall time, data) of every message."""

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
        self.node = rclpy.create_node('latency_probe')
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
                (time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)),
                QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)),
            sub(PointStamped, '/ball/detection', lambda m: self.detections.append(
                (time.monotonic(), stamp(m.header))), qos_profile_sensor_data),
            sub(Twist, '/cmd_vel', lambda m: self.cmd_vel.append(
                (time.monotonic(), sim_now(), m.linear.x, m.angular.z)), reliable),
            sub(JointState, '/wheel/command', lambda m: self.wheels.append(
                (time.monotonic(), stamp(m.header))), reliable),
            sub(Odometry, '/sim/ground_truth/odom', on_truth, reliable),
        ]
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
    camera.write_text(yaml.safe_dump({'/**/camera': {'ros__parameters': {
        'frame_rate': float(fps)}}}), encoding='utf-8')
    return subprocess.Popen([sys.executable, '-c', LAUNCH, scenario, str(rtf), str(duration),
                             str(camera), str(folder / 'summary.json')], env=env,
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


def wait_for(condition, timeout: float, process: subprocess.Popen) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if process.poll() is not None:
            raise RuntimeError('the graph ended early:\n' + process.stdout.read().decode()[-3000:])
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
    phase = np.round(np.mod(cmd[:, 1], TIME_STEP), 2)
    values, counts = np.unique(phase, return_counts=True)
    rhythm = float(values[np.argmax(counts)])
    offset = np.abs(np.mod(cmd[:, 1] - rhythm + TIME_STEP / 2, TIME_STEP) - TIME_STEP / 2)
    steps = cmd[offset <= 0.011]
    every_detection = [w - wall_at(s) for w, s in detections]
    rows = {'total': [], 'wait': [], 'processing': [], 'detect': [], 'plan': [],
            'control': []}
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
        total = w_wall - frame
        wait = max(0.0, tick - d_wall)
        rows['total'].append(total)
        rows['wait'].append(wait)
        rows['processing'].append(total - wait)
        rows['detect'].append(d_wall - frame)
        rows['plan'].append(max(0.0, wall - max(tick, d_wall)))
        rows['control'].append(w_wall - wall)
    out = {name: percentiles(values) for name, values in rows.items()}
    out['every_frame_to_detection'] = percentiles(every_detection)
    span = clock_sim[-1] - clock_sim[0]
    out['achieved_real_time_factor'] = round(float(span / (clock_wall[-1] - clock_wall[0])), 3)
    return out


def footprint(pids_before: dict, pids_after: dict, wall: float) -> dict:
    rows = []
    for pid, end in pids_after.items():
        if pid in pids_before:
            name = 'launcher' if end['name'] == '-c' else end['name']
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
        probe.reset()
        load_before = os.getloadavg()
        before = {pid: sample(pid) for pid in tree(process.pid)}
        start = time.monotonic()
        time.sleep(seconds)
        wall = time.monotonic() - start
        after = {pid: sample(pid) for pid in tree(process.pid)}
        load_after = os.getloadavg()
        latency = chain_latencies(probe)
    finally:
        status = stop_graph(process)
    return {'camera_fps': fps, 'window_s': round(wall, 1),
            'load_average_1min_before_after': [round(load_before[0], 2),
                                               round(load_after[0], 2)],
            'latency': latency, **footprint(before, after, wall), 'exit_status': status}


def measure_reaction(probe: Probe, fps: float, folder: Path, env: dict) -> dict:
    """sudden_obstacle through the graph: the rule reaction time, to cmd_vel and to wheels."""
    from follower_core import evaluation_suite as suite
    from follower_core.sim import load_scenario
    scenario = load_scenario('sudden_obstacle')
    (index,) = suite.sudden_obstacles(scenario)
    obstacle = scenario.obstacles[index]
    probe.reset()
    process = start_graph('sudden_obstacle', 1.0, obstacle.appear_at + 3.0, fps, folder, env)
    try:
        wait_for(lambda: probe.clock and probe.clock[-1][1] >= obstacle.appear_at + 2.5,
                 120.0, process)
    finally:
        status = stop_graph(process)
    truth = np.asarray(probe.truth)
    k = int(np.searchsorted(truth[:, 0], obstacle.appear_at))
    distance, lateral = suite.obstacle_ahead(tuple(truth[min(k, len(truth) - 1), 1:4]),
                                             obstacle, obstacle.appear_at)
    cmd = np.asarray(probe.cmd_vel)
    before = np.flatnonzero(cmd[:, 1] < obstacle.appear_at - 1e-9)
    held = np.repeat(cmd[before[-1], 2:4][None, :], len(cmd), axis=0)
    reaction = suite.reaction_time(cmd[:, 1], cmd[:, 2:4], held, obstacle.appear_at, lateral)
    out = {'scenario': 'sudden_obstacle', 'camera_fps': fps, 'appear_at': obstacle.appear_at,
           'obstacle_distance_m': round(distance, 3), 'definition': 'evaluation_suite rule',
           'reaction_to_cmd_vel_s': None if reaction is None else round(reaction, 3),
           'floor_s': REACTION_FLOOR, 'exit_status': status}
    if reaction is not None:
        sim_at = obstacle.appear_at + reaction
        k = int(np.flatnonzero(np.abs(cmd[:, 1] - sim_at) < 1e-9)[0])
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=30.0, help='window per run, s')
    parser.add_argument('--warmup', type=float, default=6.0, help='simulated s before it')
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.setdefault('ROS_DOMAIN_ID', '173'),
               ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.setdefault(
                   'ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
    probe = Probe()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            runs = {f'{fps:g}_fps': measure_fps(probe, fps, args.seconds, args.warmup, folder,
                                                env) for fps in (15.0, 30.0)}
            reaction = measure_reaction(probe, 30.0, folder, env)
            speed = measure_sim_speed(probe, folder, env, 15.0)
    finally:
        probe.close()
    at30 = runs['30_fps']
    floors = {
        'processing_p99_ms_at_30_fps': at30['latency']['processing'].get('p99_ms'),
        'processing_p99_within_20_ms': all(
            run['latency']['processing'].get('p99_ms', math.inf) <= PROCESSING_FLOOR * 1e3
            for run in runs.values()),
        'graph_cores_at_30_fps': at30['total_cpu_cores'],
        'graph_under_one_core_at_30_fps': at30['total_cpu_cores'] < 1.0,
        'reaction_s': reaction['reaction_to_cmd_vel_s'],
        'reaction_within_period_plus_100_ms': reaction['reaction_to_cmd_vel_s'] is not None
        and reaction['reaction_to_cmd_vel_s'] <= REACTION_FLOOR,
    }
    result = {'machine': {'cpu': platform.processor() or platform.machine(),
                          'cores': os.cpu_count(), 'python': platform.python_version()},
              'note': 'simulated robot (sim_world + 4 nodes, separate processes) on env1 at '
                      'real time; a shared 2-core machine: see the load averages',
              'planner_time_step_s': TIME_STEP, 'runs': runs, 'sudden_obstacle': reaction,
              'sim_speed': speed, 'floors': floors}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'latency.json').write_text(json.dumps(result, indent=2) + '\n',
                                          encoding='utf-8')
    print(f'{"":>14} {"total p50/p99 ms":>18} {"wait p50":>9} {"processing p50/p99 ms":>22} '
          f'{"cores":>6} {"RSS MiB":>8} {"load":>10}')
    for name, run in runs.items():
        lat = run['latency']
        print(f'{name:>14} {lat["total"].get("p50_ms")!s:>8}/{lat["total"].get("p99_ms")!s:<9} '
              f'{lat["wait"].get("p50_ms")!s:>9} {lat["processing"].get("p50_ms")!s:>11}/'
              f'{lat["processing"].get("p99_ms")!s:<10} {run["total_cpu_cores"]:6.2f} '
              f'{run["total_rss_mib"]:8.0f} {run["load_average_1min_before_after"]!s:>10}')
        for row in run['processes']:
            print(f'{"":>16}{row["name"]:>14}: {row["cpu_percent"]:5.1f} % CPU, '
                  f'RSS {row["rss_mib"]:.0f} MiB')
    print(f'sudden obstacle: reaction {reaction.get("reaction_to_cmd_vel_s")} s to cmd_vel, '
          f'{reaction.get("reaction_to_wheel_command_s")} s to the wheels '
          f'(floor {REACTION_FLOOR:g} s)')
    print(f'sim speed: {runs["15_fps"]["latency"].get("achieved_real_time_factor")}x at 1x '
          f'requested, {speed["achieved_real_time_factor"]}x at 20x requested')
    print(f'floors: {floors}')
    print(f'saved {RESULTS / "latency.json"}')


if __name__ == '__main__':
    main()
