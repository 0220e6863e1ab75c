"""Planner cost: inference time per step (numpy vs torch) and the planner process's memory.

Prints the numbers, saves bench/results/planner.json and two figures:
bench/results/planner_inference.png (time per step, RSS) and bench/results/planner_losses.png
(per-epoch training and validation losses of the shipped model, the analogue of the paper's
Figs. 13 and 14, read from the model file's training history).

    python bench/bench_planner.py [--model PATH] [--steps 2000]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
DEFAULT_MODEL = ROOT / 'follower_planner' / 'models' / 'default_planner.json'

# Run in a fresh interpreter: RSS after loading the model and planning once.
RSS_PROBE = """
import sys
from follower_core.planner_model import PlannerModel
model = PlannerModel.load(sys.argv[1])
predictor = model
if sys.argv[2] == 'torch':
    from follower_core.learning import TorchPlanner
    predictor = TorchPlanner(model)
predictor.predict(120.0, 80.0, 250.0, 0)
rss_kib = next(int(line.split()[1]) for line in open('/proc/self/status')
               if line.startswith('VmRSS:'))
print(rss_kib, 'torch' in sys.modules)
"""


def time_per_step(predictor, inputs: np.ndarray) -> dict[str, float]:
    """Wall time of predict() per call over the input rows, in microseconds."""
    for row in inputs[:50]:
        predictor.predict(*row)
    samples = np.empty(len(inputs))
    for index, row in enumerate(inputs):
        start = time.perf_counter()
        predictor.predict(*row)
        samples[index] = time.perf_counter() - start
    samples *= 1e6
    return {'median_us': float(np.median(samples)), 'p95_us': float(np.percentile(samples, 95)),
            'max_us': float(samples.max()), 'steps': int(len(inputs))}


def rss(model_path: Path, backend: str) -> dict[str, float | bool]:
    out = subprocess.run([sys.executable, '-c', RSS_PROBE, str(model_path), backend],
                         capture_output=True, text=True, check=True).stdout.split()
    return {'rss_mib': int(out[0]) / 1024.0, 'torch_imported': out[1] == 'True'}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--model', type=Path, default=DEFAULT_MODEL)
    parser.add_argument('--steps', type=int, default=2000)
    args = parser.parse_args()

    from follower_core.learning import TorchPlanner
    from follower_core.planner_model import PlannerModel
    model = PlannerModel.load(args.model)
    rng = np.random.default_rng(0)
    inputs = np.column_stack([rng.uniform(2, 400, args.steps), rng.uniform(2, 400, args.steps),
                              rng.uniform(0, 320, args.steps), rng.integers(0, 2, args.steps)])
    results = {
        'model': str(args.model.relative_to(ROOT) if args.model.is_relative_to(ROOT)
                     else args.model),
        'time_per_step': {'numpy': time_per_step(model, inputs),
                          'torch': time_per_step(TorchPlanner(model), inputs)},
        'process_memory': {'numpy': rss(args.model, 'numpy'), 'torch': rss(args.model, 'torch')},
        'paper_time_step_s': 0.5,
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'planner.json').write_text(json.dumps(results, indent=1) + '\n')
    for backend in ('numpy', 'torch'):
        t = results['time_per_step'][backend]
        m = results['process_memory'][backend]
        print(f'{backend:5s}: {t["median_us"]:8.1f} us/step median, {t["p95_us"]:8.1f} us p95; '
              f'process RSS {m["rss_mib"]:6.1f} MiB (torch imported: {m["torch_imported"]})')
    plot(results, model)
    print(f'saved {RESULTS / "planner.json"} and figures in {RESULTS}')


def plot(results: dict, model) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    backends = ['numpy', 'torch']
    fig, (ax_time, ax_mem) = plt.subplots(1, 2, figsize=(8, 3.2))
    ax_time.bar(backends, [results['time_per_step'][b]['median_us'] for b in backends],
                color=['tab:blue', 'tab:orange'])
    ax_time.set_ylabel('median time per planning step (us)')
    ax_mem.bar(backends, [results['process_memory'][b]['rss_mib'] for b in backends],
               color=['tab:blue', 'tab:orange'])
    ax_mem.set_ylabel('planner process RSS (MiB)')
    fig.suptitle('planner inference cost (time step budget: 0.5 s)')
    fig.tight_layout()
    fig.savefig(RESULTS / 'planner_inference.png', dpi=110)
    plt.close(fig)

    history = model.training.get('history')
    if not history:
        return
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    paper = {'v': 0.10, 'omega': 0.0055}
    for ax, name, label in zip(axes, ('v', 'omega'), ('MAE of v (m/s)', 'MSE of omega')):
        ax.plot(history[name]['train'], label='training')
        ax.plot(history[name]['val'], label='validation')
        ax.axhline(paper[name], color='grey', linestyle='--', label='paper bound (sec. 5.4)')
        ax.set_yscale('log')
        ax.set_xlabel('epoch')
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    fig.suptitle('losses per epoch of the shipped model (cf. Figs. 13, 14)')
    fig.tight_layout()
    fig.savefig(RESULTS / 'planner_losses.png', dpi=110)
    plt.close(fig)


if __name__ == '__main__':
    main()
