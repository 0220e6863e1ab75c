"""The full reproduction of the shipped planner model, with its own figures.

Runs docs/learning.md's recipe exactly as the shipped model records it (its
``training.command_line``; today ``train_planner --from-scratch --seed 0``: generate_dataset
with 5000 demonstrator rows and 4 DAgger rounds, then training, the report and the figures)
into a scratch folder laid out as the repository (so the files record the shipped relative
paths), then checks what the shipped
model promises: the final losses against section 5.4's thresholds, the closed-loop test of
test/core/test_closed_loop.py (follows, rests at the ball, touches nothing) on the five
must-pass scenarios for the world seeds None, 1, 2 and 3, and whether the retrained files equal
the shipped ones (same seed, same code, same machine: same data, same weights; the dataset's
rows come from the simulator and the detector, so a change to either since the shipped model
was trained gives other files). ``--reference DIR`` compares with an earlier run's
``--out-dir`` instead. Prints and saves bench/results/retraining.json. About 10-16 minutes on
2 cores (generation most of it).

    source scripts/env.sh
    python bench/bench_retraining.py [--out-dir /tmp/retrain] [--install]
        [--perturbations person --perturbed-fraction 0.33] [--seed N] [--json FILE]
        [--reference DIR]

``--perturbations``/``--perturbed-fraction``/``--seed`` train another recipe (a candidate);
``recipe_matches_shipped`` in the JSON says whether the file comparisons mean "same seed, same
files". ``bench_retraining_compare.py`` decides whether a candidate is better.

``--install`` then copies the model, its report and figures and the dataset over the shipped
ones (follower_planner/models, follower_planner/data); run ``bash scripts/setup.sh`` after it.
The reduced-scale check of the same recipe runs in the test suite
(test/core/test_training_command.py::test_the_retraining_recipe_at_reduced_scale...).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from follower_core.closed_loop import evaluate, model_policy, run_episode
from follower_core.planner_model import PlannerModel

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
SHIPPED_MODEL = ROOT / 'follower_planner' / 'models' / 'default_planner.json'
SHIPPED_DATA = ROOT / 'follower_planner' / 'data' / 'demonstrations.csv'
MUST_PASS = ('env1', 'env2', 'env3', 'sudden_obstacle', 'transparent_obstacle')
SEEDS = (None, 1, 2, 3)
PAPER = {'v': 0.10, 'omega': 0.0055}      # section 5.4: validation losses below these


def follows_and_rests(result: dict) -> bool:
    """test_closed_loop.check_follows_and_rests as a predicate."""
    return bool(result['collisions'] == 0 and result['at_rest']
                and result['seen_fraction'] > 0.2)


def weights_difference(a: PlannerModel, b: PlannerModel) -> float:
    """Largest absolute difference of any weight or bias (inf if the shapes differ)."""
    worst = 0.0
    for name in ('v', 'omega'):
        for la, lb in zip(a.networks[name].layers, b.networks[name].layers):
            if la.weight.shape != lb.weight.shape:
                return float('inf')
            worst = max(worst, float(np.max(np.abs(la.weight - lb.weight))),
                        float(np.max(np.abs(la.bias - lb.bias))))
    return worst


def shipped_recipe(model_path: Path = SHIPPED_MODEL) -> dict:
    """The generation options of the shipped model's training record that change its data.

    Read from ``training.command_line`` (what ``train_planner`` recorded when it wrote the
    model), so that this bench retrains what was shipped, not what the defaults are today.
    """
    from follower_planner.train_planner import build_parser
    record = json.loads(model_path.read_text()).get('training', {})
    words = str(record.get('command_line', '')).split()[1:]
    args = build_parser().parse_args(words + ['--out', 'unused.json'])
    return {'seed': args.seed, 'perturbations': args.perturbations,
            'perturbed_fraction': args.perturbed_fraction}


def recipe_words(recipe: dict) -> list[str]:
    """train_planner options of a recipe (no perturbation options when there are none)."""
    words = ['--from-scratch', '--seed', str(recipe['seed'])]
    if recipe['perturbations'] and recipe['perturbed_fraction'] > 0:
        words += ['--perturbations', recipe['perturbations'],
                  '--perturbed-fraction', repr(recipe['perturbed_fraction'])]
    return words


def main(argv: list[str] | None = None) -> int:
    from follower_planner.train_planner import main as train_main
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out-dir', type=Path, default=None,
                        help='where the model, data and figures go (default: a temporary '
                             'folder, removed unless --keep)')
    parser.add_argument('--keep', action='store_true')
    parser.add_argument('--install', action='store_true',
                        help='copy the results over the shipped model and dataset')
    parser.add_argument('--json', type=Path, default=RESULTS / 'retraining.json')
    parser.add_argument('--reference', type=Path, default=None,
                        help="compare the files with an earlier run's --out-dir instead of "
                             'the shipped ones (does the same code give the same files?)')
    parser.add_argument('--seed', type=int, default=None,
                        help="default: the shipped model's recorded seed")
    parser.add_argument('--perturbations', default=None,
                        help='generate_dataset --perturbations (default: as the shipped model '
                             "records it; '' for none)")
    parser.add_argument('--perturbed-fraction', type=float, default=None,
                        help='generate_dataset --perturbed-fraction (default: as recorded)')
    args = parser.parse_args(argv)
    shipped_words = recipe_words(shipped_recipe())
    recipe = shipped_recipe()
    for key in recipe:
        if getattr(args, key) is not None:
            recipe[key] = getattr(args, key)

    folder = args.out_dir or Path(tempfile.mkdtemp(prefix='retrain_'))
    folder.mkdir(parents=True, exist_ok=True)
    # the shipped layout inside the scratch folder, run from there: the model and dataset
    # record the same relative command line as the shipped ones (docs/learning.md's)
    relative_model = SHIPPED_MODEL.relative_to(ROOT)
    relative_data = SHIPPED_DATA.relative_to(ROOT)
    folder = folder.resolve()
    model_path, data_path = folder / relative_model, folder / relative_data
    model_path.parent.mkdir(parents=True, exist_ok=True)
    data_path.parent.mkdir(parents=True, exist_ok=True)
    command = recipe_words(recipe) + ['--out', str(relative_model),
                                      '--dataset-out', str(relative_data), '--no-progress']
    wall0, cpu0 = time.perf_counter(), time.process_time()
    here = Path.cwd()
    os.chdir(folder)
    try:
        status = train_main(command)
    finally:
        os.chdir(here)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    if status != 0:
        print(f'bench_retraining: train_planner failed with status {status}')
        return 1
    model = PlannerModel.load(model_path)
    reference_model, reference_data = SHIPPED_MODEL, SHIPPED_DATA
    if args.reference is not None:
        reference_model = args.reference.resolve() / relative_model
        reference_data = args.reference.resolve() / relative_data
    shipped = PlannerModel.load(reference_model)
    losses = model.training['final_losses']

    closed_loop = []
    for name in MUST_PASS:
        for seed in SEEDS:
            result = evaluate(run_episode(name, model_policy(model), seed=seed))
            closed_loop.append({'scenario': name, 'seed': seed,
                                'follows_and_rests': follows_and_rests(result),
                                'final_distance': round(result['final_distance'], 3),
                                'min_clearance': round(result['min_clearance'], 3),
                                'collisions': result['collisions']})
    passed = sum(row['follows_and_rests'] for row in closed_loop)
    same_data = reference_data.is_file() and data_path.read_bytes() == reference_data.read_bytes()
    summary = {
        'command': 'train_planner ' + ' '.join(command),
        'machine': f'{platform.machine()}, {os.cpu_count()} cores, '
                   f'python {platform.python_version()}',
        'wall_s': round(wall, 1), 'cpu_s': round(cpu, 1),
        'rows': model.training['rows'],
        'recipe': recipe,
        'shipped_recipe': shipped_recipe(),
        # the file comparisons below say something only when the recipes are the same
        'recipe_matches_shipped': recipe_words(recipe) == shipped_words,
        # what the "_to_shipped" figures compare with: the shipped files or --reference's
        'reference': 'shipped' if args.reference is None else str(args.reference),
        'final_val_losses': {name: losses[name]['val'] for name in ('v', 'omega')},
        'paper_thresholds': PAPER,
        'below_paper': {name: losses[name]['val'] < PAPER[name] for name in PAPER},
        'closed_loop_passed': f'{passed}/{len(closed_loop)}',
        'closed_loop': closed_loop,
        'dataset_identical_to_shipped': bool(same_data),
        'max_weight_difference_to_shipped': weights_difference(model, shipped),
        'shipped_final_val_losses': {name: shipped.training['final_losses'][name]['val']
                                     for name in ('v', 'omega')},
    }
    print(json.dumps({k: v for k, v in summary.items() if k != 'closed_loop'}, indent=2))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(summary, indent=2) + '\n')
    print(f'saved {args.json}; model and figures in {folder}')
    if args.install:
        for path in model_path.parent.glob('default_planner*'):
            shutil.copy2(path, SHIPPED_MODEL.parent / path.name)
        for path in data_path.parent.glob('demonstrations*'):
            shutil.copy2(path, SHIPPED_DATA.parent / path.name)
        print('installed over the shipped model and dataset: run bash scripts/setup.sh')
    if args.out_dir is None and not args.keep:
        shutil.rmtree(folder)
    return 0 if passed == len(closed_loop) and all(summary['below_paper'].values()) else 1


if __name__ == '__main__':
    raise SystemExit(main())
