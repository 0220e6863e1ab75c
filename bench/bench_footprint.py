"""CPU and memory of the whole robot graph on fake devices, as separate processes and as one.

Starts `robot --board rpi4 --fake-devices --video <generated clip>` (the seven nodes: camera,
ultrasonic, motor_driver, odometry, ball_detector, planner, pi_controller, at the board's
rates) in each mode, lets it warm up, then measures from /proc over a window: CPU time of every
process of the graph (utime + stime) per wall second, and resident (RSS) and proportional
(PSS: shared libraries divided among the processes that map them) memory. A second board plan
(the BeagleBone Black's rates, read from its board file: 5 Hz camera, 1 s planning, 25 Hz
control and encoders, 5 Hz sonars; 320x240 frames as on every board) runs in one process,
and the Pi 4 plan with the camera at 30 fps (issue 11's "the whole graph at 30 fps") in both
modes. Every node runs on the default executor (follower_ros.runner; ``FOLLOWER_EXECUTOR``
chooses), and the 30 fps plan also on rclpy's Python executor for comparison.
Saves bench/results/footprint.json and footprint.md (the table docs/hardware.md copies;
``--table-only`` rewrites it from the JSON). Needs the built workspace (`source scripts/env.sh`).

    python bench/bench_footprint.py [--seconds 20] [--warmup 8]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import yaml

from follower_core.params_file import PARAMETERS, node_key, node_parameters
from follower_ros.runner import DEFAULT_EXECUTOR, EXECUTOR_ENV, PYTHON_EXECUTOR

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
ROBOT = ROOT / 'install' / 'follower_bringup' / 'lib' / 'follower_bringup' / 'robot'
BOARDS = ROOT / 'follower_bringup' / 'config' / 'boards'
TICK = os.sysconf('SC_CLK_TCK')
# The BeagleBone Black's rate plan (docs/hardware.md), taken from its board file, on the Pi's
# pins (the fakes need gpiod encoders: the eQEP is a kernel counter that no fake provides here).
BBB_RATES = {'camera': 'frame_rate', 'ultrasonic': 'rate', 'motor_driver': 'encoder_rate',
             'pi_controller': 'control_rate', 'planner': 'time_step'}


def bbb_plan() -> dict[str, dict[str, float]]:
    """node -> {rate parameter: value} of follower_bringup/config/boards/beaglebone_black.yaml."""
    board = yaml.safe_load((BOARDS / 'beaglebone_black.yaml').read_text(encoding='utf-8'))
    return {node: {name: node_parameters(board, node)[name]} for node, name in BBB_RATES.items()}


COMPOSE = ROOT / 'install' / 'follower_bringup' / 'lib' / 'follower_bringup' / 'compose'
# The board's share when perception and planning run on a laptop (docs/hardware.md).
ON_BOARD = ['camera', 'ultrasonic', 'motor_driver', 'odometry', 'pi_controller']


def make_video(path: Path) -> None:
    """A 2 s clip of a yellow ball moving on a grey floor (looped by the camera node)."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 15, (320, 240))
    for i in range(30):
        frame = np.full((240, 320, 3), 90, np.uint8)
        cv2.circle(frame, (110 + 2 * i, 130), 14, (0, 220, 255), -1)
        writer.write(frame)
    writer.release()


def tree(pid: int) -> list[int]:
    """pid and all its descendants."""
    parents: dict[int, int] = {}
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                stat = Path(f'/proc/{entry}/stat').read_text()
            except OSError:
                continue
            parents[int(entry)] = int(stat.rsplit(')', 1)[1].split()[1])
    out, frontier = [pid], [pid]
    while frontier:
        frontier = [child for child, parent in parents.items() if parent in frontier]
        out += frontier
    return out


def sample(pid: int) -> dict:
    """name, CPU seconds, RSS and PSS (MiB) of one process."""
    stat = Path(f'/proc/{pid}/stat').read_text()
    fields = stat.rsplit(')', 1)[1].split()
    cmdline = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
    name = Path(cmdline[0].decode() or stat.split('(')[1].split(')')[0]).name
    if name.startswith('python') and len(cmdline) > 1:
        name = Path(cmdline[1].decode()).name
    memory = {}
    for line in Path(f'/proc/{pid}/smaps_rollup').read_text().splitlines():
        key, _, value = line.partition(':')
        if key in ('Rss', 'Pss'):
            memory[key] = int(value.split()[0]) / 1024.0
    return {'pid': pid, 'name': name, 'cpu_s': (int(fields[11]) + int(fields[12])) / TICK,
            'rss_mib': memory.get('Rss', 0.0), 'pss_mib': memory.get('Pss', 0.0)}


def measure(args: list[str], seconds: float, warmup: float, env: dict,
            program: Path = ROBOT) -> dict:
    """Run the robot launcher with ``args``; the per-process and total footprint."""
    process = subprocess.Popen([str(program), *args], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, start_new_session=True)
    try:
        time.sleep(warmup)
        if process.poll() is not None:
            raise RuntimeError(process.stdout.read().decode()[-3000:])
        before = {pid: sample(pid) for pid in tree(process.pid)}
        start = time.monotonic()
        time.sleep(seconds)
        wall = time.monotonic() - start
        after = {pid: sample(pid) for pid in tree(process.pid)}
    finally:
        os.killpg(process.pid, signal.SIGINT)
        try:
            status = process.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            status = process.wait()
    rows = []
    for pid, end in after.items():
        if pid in before:
            rows.append({'name': end['name'], 'cpu_cores': round(
                (end['cpu_s'] - before[pid]['cpu_s']) / wall, 3),
                'rss_mib': round(end['rss_mib'], 1), 'pss_mib': round(end['pss_mib'], 1)})
    return {'processes': rows, 'process_count': len(rows),
            'total_cpu_cores': round(sum(r['cpu_cores'] for r in rows), 3),
            'total_rss_mib': round(sum(r['rss_mib'] for r in rows), 1),
            'total_pss_mib': round(sum(r['pss_mib'] for r in rows), 1),
            'window_s': round(wall, 1), 'exit_status_after_sigint': status}


# The fakes alone (no ROS): fake chips, HC-SR04 look-alikes, PWM tree and motor plant, driven
# by the real backend classes with the motors at a constant command. Their CPU is part of the
# figures above but would not exist on the robot; this run measures it so it can be subtracted.
FAKES_ONLY = """
import time
from follower_core.hardware_params import (MOTOR_HARDWARE_TABLE, MOTOR_TABLE,
                                           ULTRASONIC_HARDWARE_TABLE, ULTRASONIC_TABLE)
from follower_core.parameters import defaults
from follower_drivers.hw.factory import make_motors, make_sonar
values = {**defaults(MOTOR_TABLE + MOTOR_HARDWARE_TABLE), 'max_wheel_speed': 32.0,
          'encoder_counter_bits': 16, 'ticks_per_revolution': 192}
motors = make_motors('fake', values)
sonars = make_sonar('fake', defaults(ULTRASONIC_TABLE + ULTRASONIC_HARDWARE_TABLE))
motors.set_wheel_velocity(10.0, 10.0)
try:
    while True:
        time.sleep(1.0)
except KeyboardInterrupt:
    motors.close()
    sonars.close()
"""


# What each run is, for the table (docs/hardware.md copies it).
RUN_LABELS = {
    'rpi4_plan_processes': 'Pi 4 plan, separate processes (15 Hz camera, 320x240, 0.5 s '
                           'planning, 50 Hz control)',
    'rpi4_plan_single_process': 'Pi 4 plan, `--single-process`',
    'rpi4_plan_30fps_processes': 'Pi 4 plan with the camera at 30 fps, separate processes',
    'rpi4_plan_30fps_single_process': 'Pi 4 plan with the camera at 30 fps, `--single-process`',
    'rpi4_plan_30fps_single_process_python_executor':
        'the same, `--single-process`, on the Python executor (`FOLLOWER_EXECUTOR=single`)',
    'rpi4_plan_30fps_processes_python_executor':
        'the same, separate processes, on the Python executor',
    'beaglebone_plan_single_process': 'BeagleBone plan, `--single-process` (5 Hz camera, '
                                      '320x240, 1 s planning, 25 Hz control and encoders, '
                                      '5 Hz sonars)',
    'fake_devices_alone': 'the fake devices alone (no ROS: fake chips, sonars, PWM tree, motor '
                          'plant)',
    'beaglebone_plan_drivers_and_control_only': 'BeagleBone plan, only camera, drivers, '
                                                'odometry, pi_controller (perception and '
                                                'planning on a laptop)',
}


def markdown(result: dict) -> str:
    """bench/results/footprint.md: one row per run (docs/hardware.md copies the table)."""
    lines = ['# footprint', '', f'Machine: {result["machine"]}; default executor '
             f'{result["executor"]}.', '',
             '| run (fake devices) | processes | CPU (cores) | memory |', '|---|---|---|---|']
    for name, run in result['runs'].items():
        memory = f'RSS {run["total_rss_mib"]:.0f} MiB'
        if run['process_count'] > 1 or run['total_pss_mib'] < run['total_rss_mib'] - 1:
            memory += f' (PSS {run["total_pss_mib"]:.0f} MiB)'
        lines.append(f'| {RUN_LABELS.get(name, name)} | {run["process_count"]} | '
                     f'{run["total_cpu_cores"]:.2f} | {memory} |')
    return '\n'.join(lines) + '\n'


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='measuring window, s')
    parser.add_argument('--warmup', type=float, default=8.0, help='s before measuring')
    parser.add_argument('--table-only', action='store_true',
                        help='only rewrite footprint.md from the saved footprint.json')
    options = parser.parse_args()
    if options.table_only:
        result = json.loads((RESULTS / 'footprint.json').read_text(encoding='utf-8'))
        (RESULTS / 'footprint.md').write_text(markdown(result), encoding='utf-8')
        print(markdown(result))
        return
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '197'),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', FOLLOWER_FAKE_SONAR='1.0,1.5')
    with tempfile.TemporaryDirectory() as folder:
        video = Path(folder) / 'ball.avi'
        make_video(video)
        board = yaml.safe_load((BOARDS / 'rpi4.yaml').read_text(encoding='utf-8'))
        plan = bbb_plan()
        for node, values in plan.items():
            board.setdefault(node_key(node), {PARAMETERS: {}})[PARAMETERS].update(values)
        bbb = Path(folder) / 'bbb_plan.yaml'
        bbb.write_text(yaml.safe_dump(board), encoding='utf-8')
        fast = yaml.safe_load((BOARDS / 'rpi4.yaml').read_text(encoding='utf-8'))
        fast[node_key('camera')][PARAMETERS]['frame_rate'] = 30.0
        rpi4_30 = Path(folder) / 'rpi4_30fps.yaml'
        rpi4_30.write_text(yaml.safe_dump(fast), encoding='utf-8')
        common = ['--fake-devices', '--video', str(video)]
        runs = {
            'rpi4_plan_processes': measure(['--board', 'rpi4', *common], options.seconds,
                                           options.warmup, env),
            'rpi4_plan_single_process': measure(['--board', 'rpi4', '--single-process',
                                                 *common], options.seconds, options.warmup,
                                                env),
            'rpi4_plan_30fps_processes': measure(['--board', str(rpi4_30), *common],
                                                 options.seconds, options.warmup, env),
            'rpi4_plan_30fps_single_process': measure(['--board', str(rpi4_30),
                                                       '--single-process', *common],
                                                      options.seconds, options.warmup, env),
            # The same on rclpy's Python executor (FOLLOWER_EXECUTOR=single), for comparison.
            'rpi4_plan_30fps_single_process_python_executor': measure(
                ['--board', str(rpi4_30), '--single-process', *common], options.seconds,
                options.warmup, dict(env, **{EXECUTOR_ENV: PYTHON_EXECUTOR})),
            'rpi4_plan_30fps_processes_python_executor': measure(
                ['--board', str(rpi4_30), *common], options.seconds, options.warmup,
                dict(env, **{EXECUTOR_ENV: PYTHON_EXECUTOR})),
            'beaglebone_plan_single_process': measure(['--board', str(bbb), '--single-process',
                                                       *common], options.seconds,
                                                      options.warmup, env),
            'fake_devices_alone': measure(['-c', FAKES_ONLY], options.seconds, options.warmup,
                                          env, program=Path(sys.executable)),
            'beaglebone_plan_drivers_and_control_only': measure(
                [*ON_BOARD, '--board', str(bbb), '--fake-devices', '-p', 'camera.backend=video',
                 '-p', f'camera.video_path={video}'], options.seconds, options.warmup, env,
                program=COMPOSE),
        }
    result = {'machine': {'cpu': platform.processor() or platform.machine(),
                          'cores': os.cpu_count(), 'python': platform.python_version()},
              'note': 'fake sonars, motors and encoders; camera from a 320x240 MJPG clip; '
                      'the development machine is shared with other work (upper bounds)',
              'executor': env.get(EXECUTOR_ENV, DEFAULT_EXECUTOR),
              'bbb_plan': plan, 'runs': runs}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'footprint.json').write_text(json.dumps(result, indent=2) + '\n',
                                            encoding='utf-8')
    (RESULTS / 'footprint.md').write_text(markdown(result), encoding='utf-8')
    for name, run in runs.items():
        print(f'{name}: {run["process_count"]} processes, {run["total_cpu_cores"]:.2f} cores, '
              f'RSS {run["total_rss_mib"]:.0f} MiB, PSS {run["total_pss_mib"]:.0f} MiB, '
              f'exit {run["exit_status_after_sigint"]}')
        for row in run['processes']:
            print(f'    {row["name"]:>16}: {row["cpu_cores"]:.3f} cores, RSS '
                  f'{row["rss_mib"]:.0f} MiB, PSS {row["pss_mib"]:.0f} MiB')
    print(f'saved {RESULTS / "footprint.json"}')


if __name__ == '__main__':
    main()
