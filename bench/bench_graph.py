"""Cost of the whole node graph: the `sim` launcher on env1, measured from outside.

Runs the full follower (sim_world with the mock drivers, odometry, ball_detector, planner,
pi_controller: five processes) on a scenario and reports the wall time, the CPU time of all
processes, the achieved real-time factor and the largest resident memory of any process, then
saves bench/results/graph.json. Needs the built workspace (`source scripts/env.sh`).

    python bench/bench_graph.py [--scenario env1] [--real-time-factor 1.0]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
SIM = ROOT / 'install' / 'follower_bringup' / 'lib' / 'follower_bringup' / 'sim'


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default='env1')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as output:
        env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '199'))
        start = time.perf_counter()
        run = subprocess.run([str(SIM), '--scenario', args.scenario, '--real-time-factor',
                              str(args.real_time_factor), '--output', output, '--no-video'],
                             env=env, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        if run.returncode != 0:
            raise SystemExit(f'sim failed ({run.returncode}):\n{run.stdout[-3000:]}')
        summary = json.loads((Path(output) / 'summary.json').read_text())
    cpu = usage.ru_utime + usage.ru_stime
    result = {
        'machine': f'{platform.processor() or platform.machine()}, {os.cpu_count()} cores',
        'scenario': args.scenario, 'requested_real_time_factor': args.real_time_factor,
        'simulated_s': summary['duration'], 'wall_s': round(wall, 2),
        'achieved_real_time_factor': round(summary['duration'] / wall, 2),
        'cpu_s_all_processes': round(cpu, 2),
        'cpu_cores_busy': round(cpu / wall, 2),
        'max_rss_mib_one_process': round(usage.ru_maxrss / 1024, 1),
        'run_summary': summary,
    }
    print(json.dumps(result, indent=2))
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'graph.json').write_text(json.dumps(result, indent=2) + '\n')


if __name__ == '__main__':
    main()
