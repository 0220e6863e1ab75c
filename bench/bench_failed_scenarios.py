"""The scenarios the shipped MLP failed in the benchmark, run with every baseline.

    python bench/bench_failed_scenarios.py            # failures of bench/results/benchmark.json

Reads the MLP's failed runs from benchmark.json, runs the same scenario and world seed with
each other policy (demonstrator, lstm, mlp_unguarded, follow_only) through the ROS-free closed
loop, prints a table and saves bench/results/benchmark_failures_baselines.json: where a
baseline does better than the MLP, and where it fails too.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from follower_core import evaluation_suite as suite
from follower_planner.benchmark import model_paths, parse_key

RESULTS = Path(__file__).resolve().parent / 'results'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--benchmark', type=Path, default=RESULTS / 'benchmark.json')
    parser.add_argument('--policies', default='demonstrator,lstm,mlp_unguarded,follow_only')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', type=Path, default=RESULTS / 'benchmark_failures_baselines.json')
    args = parser.parse_args(argv)
    document = json.loads(args.benchmark.read_text(encoding='utf-8'))
    failed = document['summary']['mlp']['failures']
    paths = model_paths()
    specs = []
    for key in failed:
        mlp = parse_key(key, paths)
        specs += [parse_key(f'{policy}:{mlp.scenario}:{mlp.world_seed}:{mlp.time_step:g}', paths)
                  for policy in args.policies.split(',') if policy]
    results = suite.run_specs(specs, workers=args.workers, progress=False)
    mlp_runs = {r['key']: r for r in document['runs']}
    rows = []
    for key in failed:
        mlp = mlp_runs[key]
        row = {'scenario': mlp['scenario'], 'world_seed': mlp['world_seed'],
               'mlp': {k: mlp[k] for k in ('success', 'collisions', 'final_distance',
                                           'longest_out_of_view', 'min_clearance')}}
        for r in results:
            if r['scenario'] == mlp['scenario'] and r['world_seed'] == mlp['world_seed']:
                row[r['policy']] = {k: r[k] for k in ('success', 'collisions', 'final_distance',
                                                      'longest_out_of_view', 'min_clearance')}
        rows.append(row)
    policies = ['mlp'] + [p for p in args.policies.split(',') if p]
    lines = ['| scenario | ' + ' | '.join(policies) + ' |', '|---' * (len(policies) + 1) + '|']
    for row in rows:
        cells = [f"{'ok' if row[p]['success'] else 'failed'} ({row[p]['final_distance']:.2f} m, "
                 f"{row[p]['collisions']} coll.)" if p in row else '-' for p in policies]
        lines.append(f"| {row['scenario']}:{row['world_seed']} | " + ' | '.join(cells) + ' |')
    table = '\n'.join(lines)
    print(table)
    args.out.write_text(json.dumps({'command_line': ['bench/bench_failed_scenarios.py']
                                    + list(sys.argv[1:] if argv is None else argv),
                                    'rows': rows, 'runs': results}, indent=1),
                        encoding='utf-8')
    args.out.with_suffix('.md').write_text(table + '\n', encoding='utf-8')
    print(f'saved {args.out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
