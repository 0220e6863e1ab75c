"""Memory of sim_world over a long simulated run (issue 8: it grew ~8 MB per simulated minute).

Starts the built ``sim_world`` (world + mock camera, sonars, motors, the shipped configs) for
``--duration`` simulated seconds (default 600 = 10 minutes) at ``--real-time-factor`` (default
100: as fast as the CPU allows), follows its simulated time on /clock and samples the process's
resident set size (VmRSS) twice per wall second. Prints and saves bench/results/sim_memory.json:
RSS after the first simulated minute (warm-up: first renders, DDS discovery), at the end of the
run (before the nodes are torn down), the growth between them and the least-squares slope in
MB per simulated minute over minutes 1..end. ``--label before`` runs the old node for comparison
(the file keeps one entry per label).

    source scripts/env.sh
    python bench/bench_sim_memory.py                       # the built sim_world
    git show 57be966:follower_drivers/follower_drivers/sim_world_node.py > /tmp/old_sim_world.py
    python bench/bench_sim_memory.py --command 'python /tmp/old_sim_world.py' --label before \
        --real-time-factor 50 --note 'sim_world_node.py of 57be966'

Run it in its own ROS domain (``ROS_DOMAIN_ID``; default: a random one in 101..200).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import random
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
CONFIGS = [ROOT / 'follower_bringup' / 'config' / 'robot.yaml'] + [
    ROOT / 'follower_drivers' / 'config' / name
    for name in ('sim_world.yaml', 'camera.yaml', 'ultrasonic.yaml', 'motor_driver.yaml')]
WARM_UP = 60.0          # simulated s left out of the growth figures


def rss_mb(pid: int) -> float:
    """Resident set size of a process in MB (Linux /proc)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f'no VmRSS for pid {pid}')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=600.0, help='simulated s')
    parser.add_argument('--real-time-factor', type=float, default=100.0)
    parser.add_argument('--scenario', default='env1')
    parser.add_argument('--command', default='',
                        help='run this instead of install/follower_drivers/lib/.../sim_world')
    parser.add_argument('--label', default='after', help='key of this run in the JSON')
    parser.add_argument('--note', default='', help='what --command runs (kept in the JSON)')
    parser.add_argument('--out', type=Path, default=RESULTS / 'sim_memory.json')
    args = parser.parse_args(argv)

    command = shlex.split(args.command) if args.command else [
        str(ROOT / 'install' / 'follower_drivers' / 'lib' / 'follower_drivers' / 'sim_world')]
    domain = int(os.environ.get('ROS_DOMAIN_ID') or random.randint(101, 200))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RCUTILS_COLORIZED_OUTPUT='0')
    with tempfile.TemporaryDirectory() as folder:
        overrides = Path(folder) / 'overrides.yaml'
        overrides.write_text(yaml.safe_dump({'sim_world': {'ros__parameters': {
            'scenario': args.scenario, 'duration': args.duration,
            'real_time_factor': args.real_time_factor, 'exit_at_end': True}}}))
        ros_args = ['--ros-args'] + [item for path in CONFIGS + [overrides]
                                     for item in ('--params-file', str(path))]
        log_path = Path(folder) / 'sim_world.log'
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        node = rclpy.create_node('bench_sim_memory', context=context)
        clock: list[float] = [0.0]
        node.create_subscription(
            Clock, '/clock', lambda m: clock.__setitem__(0, m.clock.sec + 1e-9 * m.clock.nanosec),
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        samples: list[tuple[float, float, float]] = []     # wall s, sim s, RSS MB
        with log_path.open('wb') as log:
            started = time.monotonic()
            process = subprocess.Popen(command + ros_args, env=env, stdout=log,
                                       stderr=subprocess.STDOUT)
            next_sample = started
            while process.poll() is None:
                executor.spin_once(timeout_sec=0.05)
                now = time.monotonic()
                if now >= next_sample:
                    next_sample = now + 0.5
                    try:
                        samples.append((now - started, clock[0], rss_mb(process.pid)))
                    except (OSError, RuntimeError):
                        break
            status = process.wait()
        wall = time.monotonic() - started
        output = log_path.read_text(errors='replace')
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)

    data = np.array(samples)
    # Only the samples while the world ran: at the end the process tears its nodes down and
    # frees what they held, which would hide a growth.
    running = data[:, 1] < data[:, 1].max() - 1e-6
    sim_time, rss = data[running, 1], data[running, 2]
    late = sim_time >= WARM_UP
    if late.sum() < 3:
        print(output[-2000:], file=sys.stderr)
        print('bench_sim_memory: too few samples after the warm-up', file=sys.stderr)
        return 1
    slope = float(np.polyfit(sim_time[late] / 60.0, rss[late], 1)[0])
    first = float(rss[late][0])
    result = {
        'command': ' '.join(command), 'note': args.note, 'scenario': args.scenario,
        'exit_status': status,
        'simulated_s': float(data[:, 1].max()), 'wall_s': round(wall, 1),
        'achieved_real_time_factor': round(float(data[:, 1].max()) / wall, 2),
        'rss_mb_after_warm_up': round(first, 1),
        'rss_mb_at_end_of_run': round(float(rss[-1]), 1),
        'rss_mb_max': round(float(rss.max()), 1),
        'growth_mb_after_warm_up': round(float(rss[-1]) - first, 1),
        'slope_mb_per_sim_minute': round(slope, 3),
        'samples': [[round(w, 1), round(s, 2), round(r, 1)] for w, s, r in samples[::4]],
    }
    summary = {k: v for k, v in result.items() if k != 'samples'}
    print(json.dumps(summary, indent=2))
    saved = json.loads(args.out.read_text()) if args.out.is_file() else {}
    saved.update({'machine': f'{platform.machine()}, {os.cpu_count()} cores, '
                             f'{platform.python_version()}',
                  'warm_up_sim_s': WARM_UP, args.label: result})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(saved, indent=2) + '\n')
    print(f'saved {args.out}')
    return 0 if status == 0 else 1


if __name__ == '__main__':
    raise SystemExit(main())
