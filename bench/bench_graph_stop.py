"""How often stopping a graph hangs: short `sim` runs, each ended by its scenario, repeated.

Once sim_world ends a run, the launcher stops the other four processes. A process that has not
exited STOP_TIMEOUT (10 s) after its SIGINT is a hang (the launcher says so: STILL_RUNNING); the
bench then saves that process's threads (``gdb -batch -ex 'thread apply all bt'`` where gdb
exists) and lets the launcher escalate. Fast DDS 2.14 can deadlock a participant's destruction
against discovery callbacks of peers leaving at the same moment (docs/ARCHITECTURE.md,
"Stopping a graph"); the launcher stops its processes one at a time against it.

Runs alternate between a short run at twice real time (``--duration 6``) and the follow tests'
run (real time, ``--end-at-rest`` END_AT_REST), on transparent_obstacle, ``--parallel`` graphs
at once (each on its own ROS domain), so the machine is as loaded as by the test suite.

Saves bench/results/graph_stop_<label>.json (per run: launcher status, hung processes, wall
time) and the thread dumps beside it. Needs the built workspace (`source scripts/env.sh`).

    python bench/bench_graph_stop.py [--runs 120] [--parallel 3] [--label sequential]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from follower_bringup.process_launcher import STILL_RUNNING
from follower_core.sim.evaluation import END_AT_REST

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
SIM = ROOT / 'install' / 'follower_bringup' / 'lib' / 'follower_bringup' / 'sim'
HUNG = re.compile(r'\[launcher\] ' + re.escape(STILL_RUNNING).replace(
    re.escape('{name}'), '(.+)').replace(re.escape('{signal}'), 'SIGINT'))
STARTED = re.compile(r'\[launcher\] started (\S+) \(pid (\d+)\)')
SCENARIO = 'transparent_obstacle'
KINDS = (('--real-time-factor', '2.0', '--duration', '6'),
         ('--real-time-factor', '1.0', '--end-at-rest', str(END_AT_REST)))   # the follow tests'


def one_run(index: int, domain: int, work: Path, dumps: Path) -> dict:
    """One `sim` run; the processes that hung at its stop, with their threads saved."""
    command = [str(SIM), '--scenario', SCENARIO, *KINDS[index % len(KINDS)], '--no-video',
               '--output', str(work / f'run{index}')]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    start = time.monotonic()
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    pids: dict[str, int] = {}
    hung: list[str] = []
    lines: list[str] = []
    for line in process.stdout:
        lines.append(line)
        if match := STARTED.search(line):
            pids[match[1]] = int(match[2])
        if match := HUNG.search(line):
            for name in match[1].split(', '):
                hung.append(name)
                if shutil.which('gdb') and name in pids:
                    dump = dumps / f'run{index}_{name}_threads.txt'
                    subprocess.run(['gdb', '-p', str(pids[name]), '-batch', '-ex',
                                    'thread apply all bt'], stdout=dump.open('w'),
                                   stderr=subprocess.STDOUT, timeout=60, check=False)
    status = process.wait()
    result = {'run': index, 'kind': ' '.join(KINDS[index % len(KINDS)]), 'status': status,
              'hung': hung, 'wall_s': round(time.monotonic() - start, 1)}
    if status != 0:
        log = dumps / f'run{index}.log'
        log.write_text(''.join(lines), encoding='utf-8')
        result['log'] = str(log.relative_to(ROOT))
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=120)
    parser.add_argument('--parallel', type=int, default=3, help='graphs at once')
    parser.add_argument('--label', default='sequential', help='names the output files')
    parser.add_argument('--domain', type=int, default=150, help='first ROS domain id')
    args = parser.parse_args()
    out = RESULTS / f'graph_stop_{args.label}.json'
    dumps = RESULTS / f'graph_stop_{args.label}'
    shutil.rmtree(dumps, ignore_errors=True)
    dumps.mkdir(parents=True)
    commit = subprocess.run(['git', '-C', str(ROOT), 'rev-parse', '--short', 'HEAD'],
                            capture_output=True, text=True, check=False).stdout.strip()
    loads: list[float] = []
    done = threading.Event()

    def watch_load() -> None:
        while not done.wait(10.0):
            loads.append(os.getloadavg()[0])

    threading.Thread(target=watch_load, daemon=True).start()
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as work, ThreadPoolExecutor(args.parallel) as pool:
        futures = [pool.submit(one_run, i, args.domain + i % args.parallel, Path(work), dumps)
                   for i in range(args.runs)]
        runs = []
        for future in futures:
            runs.append(future.result())
            print(f'run {len(runs)}/{args.runs}: status {runs[-1]["status"]}, '
                  f'hung {runs[-1]["hung"] or "none"}', flush=True)
    done.set()
    hung_runs = [r for r in runs if r['hung']]
    report = {
        'machine': {'cpu': platform.machine(), 'cores': os.cpu_count(),
                    'python': platform.python_version()},
        'command_line': ['python', 'bench/bench_graph_stop.py', '--runs', str(args.runs),
                         '--parallel', str(args.parallel), '--label', args.label],
        'commit': commit, 'scenario': SCENARIO, 'parallel': args.parallel,
        'runs': len(runs), 'runs_with_a_hung_stop': len(hung_runs),
        'hung_processes': sorted({name for r in hung_runs for name in r['hung']}),
        'failed_runs': sum(r['status'] != 0 for r in runs),
        'wall_s': round(time.monotonic() - start, 1),
        'load_average': {'min': min(loads, default=None), 'max': max(loads, default=None)},
        'per_run': runs,
    }
    out.write_text(json.dumps(report, indent=1) + '\n', encoding='utf-8')
    if not any(dumps.iterdir()):
        dumps.rmdir()
    print(f'{len(hung_runs)} of {len(runs)} runs had a process hang at the stop; '
          f'{report["failed_runs"]} runs failed; {out.relative_to(ROOT)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
