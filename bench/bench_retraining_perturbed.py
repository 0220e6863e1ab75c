"""Does adding a perturbation to the data generation help the planner? A reduced-scale check.

    python bench/bench_retraining_perturbed.py [--perturbations person] [--rows 1500]

Trains two planners with generate_dataset's recipe at reduced scale (``--rows`` demonstrator
rows, ``--dagger-rounds`` rounds, same seed): a control, and one where ``--perturbed-fraction``
of the random episodes run in a world with ``--perturbations`` (generate_dataset
``--perturbations``). Both, and the shipped model, then run the robustness benchmark's reduced
set (env2, sudden_obstacle and random 90000-90002 at world seed 1) with and without the
perturbations, and the six shipped scenarios at world seed 1, through the ROS-free closed loop.
The data generation's scenario seeds are disjoint from these (evaluation_suite). Saves
bench/results/retraining_perturbed.json. About 10 minutes on 2 loaded cores.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path
from typing import Any

from follower_core import evaluation_suite as suite
from follower_core.learning import train_planner
from follower_planner.benchmark import model_paths
from follower_planner.generate_dataset import GenerationConfig, generate

RESULTS = Path(__file__).resolve().parent / 'results'


def evaluation_specs(model_path: str, perturbations: list[str]) -> list[suite.RunSpec]:
    """The robustness set with and without each perturbation, and the shipped scenarios."""
    specs = []
    for name in [''] + perturbations:
        specs += suite.suite_specs(['mlp'], world_seeds=[1], random_count=3,
                                   shipped=['env2', 'sudden_obstacle'],
                                   model_paths={'mlp': model_path}, perturbation=name)
    specs += suite.suite_specs(['mlp'], world_seeds=[1], random_count=0,
                               model_paths={'mlp': model_path})
    return list({spec.key: spec for spec in specs}.values())


def summarise(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Per perturbation ('none'): runs, successes, collisions, smallest clearance, failures."""
    out: dict[str, Any] = {}
    for r in results:
        group = out.setdefault(r['perturbation'] or 'none', {
            'runs': 0, 'success': 0, 'runs_with_collision': 0, 'min_clearance': float('inf'),
            'rest_distance_error_mean': 0.0, 'longest_out_of_view_mean': 0.0, 'failures': []})
        group['runs'] += 1
        group['success'] += int(r['success'])
        group['runs_with_collision'] += int(r['collisions'] > 0)
        group['min_clearance'] = min(group['min_clearance'], r['min_clearance'])
        group['rest_distance_error_mean'] += abs(r['final_distance']
                                                 - r['following_distance_target'])
        group['longest_out_of_view_mean'] += r['longest_out_of_view']
        if not r['success']:
            group['failures'].append(r['key'])
    for group in out.values():
        group['rest_distance_error_mean'] /= group['runs']
        group['longest_out_of_view_mean'] /= group['runs']
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--perturbations', default='person')
    parser.add_argument('--perturbed-fraction', type=float, default=0.33)
    parser.add_argument('--rows', type=int, default=1500)
    parser.add_argument('--dagger-rounds', type=int, default=1)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', type=Path, default=RESULTS / 'retraining_perturbed.json')
    args = parser.parse_args(argv)
    names = [n for n in args.perturbations.split(',') if n]
    document: dict[str, Any] = {
        'command_line': ['python', 'bench/bench_retraining_perturbed.py'] + list(argv or []),
        'held_out': 'evaluation scenarios are the benchmark reserved seeds 90000-90002 and the '
                    'shipped scenarios; training scenarios are generate_dataset seeds',
        'models': {}}
    with tempfile.TemporaryDirectory(prefix='retrain-perturbed-') as work:
        paths = {'shipped': model_paths()['mlp']}
        for variant, perturbations in (('control', ()), ('perturbed', tuple(names))):
            started = time.perf_counter()
            config = GenerationConfig(rows=args.rows, seed=args.seed,
                                      dagger_rounds=args.dagger_rounds, progress=False,
                                      workers=args.workers, perturbations=perturbations,
                                      perturbed_fraction=args.perturbed_fraction
                                      if perturbations else 0.0)
            data = generate(config, Path(work) / f'{variant}.csv',
                            command_line=document['command_line'])
            model, _ = train_planner(data.X, data.y[:, 0], data.y[:, 1], seed=args.seed,
                                     progress=False)
            paths[variant] = str(Path(work) / f'{variant}.json')
            model.save(paths[variant])
            document['models'][variant] = {
                'config': {k: v for k, v in dataclasses.asdict(config).items()
                           if k not in ('noise', 'progress', 'workers')},
                'rows': data.rows, 'seconds': round(time.perf_counter() - started, 1)}
            print(f'{variant}: {data.rows} rows', flush=True)
        document['models']['shipped'] = {'path': 'follower_planner/models/default_planner.json'}
        for variant, path in paths.items():
            results = suite.run_specs(evaluation_specs(path, names), workers=args.workers,
                                      progress=False)
            document['models'][variant]['evaluation'] = summarise(results)
            print(variant, json.dumps(document['models'][variant]['evaluation']), flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(document, indent=1), encoding='utf-8')
    print(f'saved {args.out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
