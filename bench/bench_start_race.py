"""The start of a run under load: the graph with and without sim_world's hold until it is ready.

Runs one scenario (default env2: the ball goes behind a box two seconds in) through the `sim`
launcher several times, each with the world held until the planner and the controller report
OK on diagnostics (the default) and with ``--start-at-once``, while a stress load runs beside
it: the library tests on two pytest-xdist workers at normal priority (CPU-bound work, process
pools and short-lived processes; run without test/conftest.py, which lowers their priority in
the suite). Per run: success as the follow tests judge it (at rest at the ball, path over 1 m,
no collision), path length, and the hold sim_world reported. Saves
bench/results/start_race.json, and the launcher output of each failed run in
bench/results/start_race_failed/. Needs the built workspace (`source scripts/env.sh`).

    python bench/bench_start_race.py [--scenario env2] [--runs 8] [--no-stress]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from follower_core.sim.evaluation import END_AT_REST

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
SIM = ROOT / 'install' / 'follower_bringup' / 'lib' / 'follower_bringup' / 'sim'
FAILED_LOGS = RESULTS / 'start_race_failed'


def one_run(scenario: str, hold: bool, domain: int, work: Path) -> dict:
    """One `sim` run; what the follow test would judge."""
    output = work / f'{scenario}_{"hold" if hold else "at_once"}_{time.monotonic_ns()}'
    command = [str(SIM), '--scenario', scenario, '--real-time-factor', '1.0',
               '--end-at-rest', str(END_AT_REST), '--output', str(output), '--no-video']
    if not hold:
        command.append('--start-at-once')
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    run = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    if run.returncode != 0:
        return {'hold': hold, 'error': run.stderr[-500:] or run.stdout[-500:]}
    summary = json.loads((output / 'summary.json').read_text())
    success = (summary['collisions'] == 0 and summary['path_length'] > 1.0
               and summary['ball_reached'] and summary['end'] == 'at_rest')
    result = {'hold': hold, 'success': bool(success), 'path_length': summary['path_length'],
              'start_time': summary.get('start_time', 0.0), 'end': summary['end']}
    if not success:                      # what the nodes said, for the failed run
        log = FAILED_LOGS / f'{output.name}.log'
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text(run.stdout + run.stderr)
        result['log'] = str(log.relative_to(ROOT))
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default='env2')
    parser.add_argument('--runs', type=int, default=8, help='runs of each kind (alternating)')
    parser.add_argument('--no-stress', action='store_true', help='no load beside the runs')
    parser.add_argument('--stress-priority', choices=('normal', 'suite'), default='normal',
                        help="the stress tests at normal priority, or lowered as in the suite "
                             "(test/conftest.py's niceness)")
    parser.add_argument('--out', type=Path, default=RESULTS / 'start_race.json')
    args = parser.parse_args()
    stress = None
    env = dict(os.environ, ROS_DOMAIN_ID='198', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    runs: list[dict] = []
    loads = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as work:
        for index in range(args.runs):
            for hold in (True, False):
                if not args.no_stress and (stress is None or stress.poll() is not None):
                    stress = subprocess.Popen(
                        # --noconftest: not the suite's lowered priority for these tests
                        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '-n',
                         '2', str(ROOT / 'test' / 'core')]
                        + (['--noconftest'] if args.stress_priority == 'normal' else []),
                        cwd=ROOT, env=env,
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                result = one_run(args.scenario, hold, 120 + index % 50, Path(work))
                loads.append(os.getloadavg()[0])
                runs.append(result)
                print(json.dumps(result), flush=True)
    if stress is not None and stress.poll() is None:
        stress.terminate()
        stress.wait()
    out = {'what': 'runs of the sim launcher under a stress load, with sim_world holding the '
                   'world until the graph is ready and with --start-at-once',
           'scenario': args.scenario,
           'stress': None if args.no_stress else
           f'pytest test/core -n 2, {args.stress_priority} priority',
           'machine': {'cpu': platform.machine(), 'cores': os.cpu_count()},
           'load_average_1min_min_max': [min(loads), max(loads)],
           'command_line': ' '.join(['python', 'bench/bench_start_race.py'] + sys.argv[1:])}
    for hold in (True, False):
        mine = [r for r in runs if r['hold'] == hold]
        out['hold' if hold else 'at_once'] = {
            'runs': len(mine), 'succeeded': sum(bool(r.get('success')) for r in mine),
            'errors': sum('error' in r for r in mine),
            'path_lengths': [round(r.get('path_length', float('nan')), 3) for r in mine],
            'holds_s': [r.get('start_time') for r in mine]}
    out['runs'] = runs
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + '\n')
    print(json.dumps({k: out[k] for k in ('hold', 'at_once')}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
