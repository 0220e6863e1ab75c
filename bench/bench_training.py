"""Training cost: the two networks of Tables 1 and 2 on 5000 demonstration rows, one CPU core.

Issue 5 asks that the paper's data set size (5000 rows, section 5.4) trains in under a minute
on one core. This times `follower_core.learning.train_planner` (torch limited to one thread,
the same settings `train_planner` uses) on the first 5000 rows of the shipped demonstrations,
prints the figures and saves bench/results/training.json.

    python bench/bench_training.py [--rows 5000] [--repeats 2]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import time
from pathlib import Path

from follower_core.datasets import load_dataset
from follower_core.learning import train_planner

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / 'follower_planner' / 'data' / 'demonstrations.csv'
RESULTS = ROOT / 'bench' / 'results'


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rows', type=int, default=5000)
    parser.add_argument('--repeats', type=int, default=2)
    args = parser.parse_args()
    data = load_dataset(DATA)
    X, y = data.X[:args.rows], data.y[:args.rows]
    runs = []
    for repeat in range(args.repeats):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        _, report = train_planner(X, y[:, 0], y[:, 1], seed=repeat, progress=False,
                                  dataset=str(DATA))
        runs.append({'seed': repeat, 'wall_s': round(time.perf_counter() - wall0, 2),
                     'cpu_s': round(time.process_time() - cpu0, 2),
                     'epochs': report.epochs_run,
                     'val_loss': {name: report.best_val_loss(name) for name in ('v', 'omega')}})
        print(f"seed {repeat}: {runs[-1]['wall_s']} s wall, {runs[-1]['cpu_s']} s CPU, "
              f"{report.epochs_run} epochs, val v MAE {runs[-1]['val_loss']['v']:.4f}, "
              f"omega MSE {runs[-1]['val_loss']['omega']:.5f}")
    result = {
        'machine': f'{platform.processor() or platform.machine()}, {os.cpu_count()} cores, '
                   f'Python {platform.python_version()}',
        'rows': int(X.shape[0]), 'torch_threads': 1, 'runs': runs,
        'max_rss_mib': round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        'paper_losses': {'v_mae_below': 0.10, 'omega_mse_below': 0.0055},
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'training.json').write_text(json.dumps(result, indent=2) + '\n')
    print(f"max RSS {result['max_rss_mib']} MiB; saved {RESULTS / 'training.json'}")


if __name__ == '__main__':
    main()
