"""train_lstm: train the recurrent planner (section 6 future work) and compare it with the MLPs.

    train_lstm --closed-loop-episodes 40 --out models/lstm_planner.json
    train_lstm --data demos.csv            # CSV with episode and step ids per row
    train_lstm --synthetic-episodes 60     # demonstrator-labelled random input sequences

Data: demonstration episodes, one row per planner time step (0.5 s). ``--closed-loop-episodes``
drives the demonstrator (the stand-in for section 5.2's human) through random env-like
scenarios with follower_core.closed_loop.run_episode, with execution noise so recovery states
are visited, and labels every observed input row with the demonstrator's answer. The episodes
are split BY EPISODE (seeded); the LSTM (follower_core.recurrent_training) and, as the baseline,
the Tables 1/2 MLPs (follower_core.learning.train_planner, on the same training episodes' rows)
are trained, and both, plus the shipped default MLP, are scored on the same validation episodes.
``--compare-closed-loop`` also drives both planners through env1, env2 and env3.

Writes the model JSON and ``<model>_report.md`` / ``<model>_report.json`` next to it.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

PAPER_LOSS = {'v': 0.10, 'omega': 0.0055}     # section 5.4: losses converge below these
MODELS = Path(__file__).resolve().parents[1] / 'models'


def closed_loop_episodes(count: int, seed: int, cache: Path | None = None) -> list:
    """Demonstrator episodes in random scenarios (closed loop, noisy execution), cached as npz."""
    from follower_core.recurrent_training import Episode
    if cache is not None and cache.exists():
        data = np.load(cache, allow_pickle=False)
        names = [str(n) for n in data['names']]
        if len(names) >= count:
            return [Episode(data[f'X{i}'], data[f'Y{i}'], names[i]) for i in range(count)]
    from follower_core.closed_loop import (DEMONSTRATION_NOISE, demonstrator_policy,
                                           run_episode)
    from follower_core.sim import random_scenario
    episodes = []
    for index in range(count):
        scenario_seed = seed * 1000 + index
        scenario = random_scenario(scenario_seed, n_obstacles=1 + index % 4)
        run = run_episode(scenario, demonstrator_policy(), seed=scenario_seed,
                          labeler=demonstrator_policy(), execution_noise=DEMONSTRATION_NOISE)
        keep = np.all(np.isfinite(run.features), axis=1)     # stale steps have no inputs
        if keep.sum() >= 2:
            episodes.append(Episode(run.features[keep], run.labels[keep],
                                    f'random-{scenario_seed}'))
        print(f'episode {index + 1}/{count}: {int(keep.sum())} steps', file=sys.stderr)
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f'X{i}': e.X for i, e in enumerate(episodes)}
        arrays.update({f'Y{i}': e.Y for i, e in enumerate(episodes)})
        np.savez_compressed(cache, names=np.array([e.name for e in episodes]), **arrays)
    return episodes


def compare_closed_loop(lstm_model: Any, mlp_model: Any, scenarios: tuple[str, ...]
                        ) -> list[dict[str, Any]]:
    """Drive each planner through each scenario (no noise, both followed by the rest rule as
    in the planner node); return evaluate() summaries."""
    from follower_core.closed_loop import evaluate, lstm_policy, model_policy, run_episode
    results = []
    for scenario in scenarios:
        for kind, policy in (('mlp', model_policy(mlp_model)), ('lstm', lstm_policy(lstm_model))):
            summary = evaluate(run_episode(scenario, policy))
            summary['planner'] = kind
            results.append(summary)
            print(f'{scenario} {kind}: collisions {summary["collisions"]}, at rest '
                  f'{summary["at_rest"]}, final distance {summary["final_distance"]:.2f} m',
                  file=sys.stderr)
    return results


def write_report(path_md: Path, path_json: Path, summary: dict[str, Any]) -> None:
    """The loss table (and closed-loop table) in markdown, and the same numbers as JSON."""
    path_json.write_text(json.dumps(summary, indent=1) + '\n', encoding='utf-8')
    losses = summary['validation_losses']
    lines = [
        '# Recurrent (LSTM) planner vs the MLPs',
        '',
        f'`{summary["model"]}` was made by `train_lstm {" ".join(summary["argv"])}`. Data: '
        f'{summary["dataset"]}; {summary["episodes"]} episodes, split by episode (seed '
        f'{summary["seed"]}): {summary["episodes_train"]} for training '
        f'({summary["rows_train"]} steps), {summary["episodes_val"]} for validation '
        f'({summary["rows_val"]} steps). Training took {summary["train_seconds"]["lstm"]:.0f} s '
        f'(LSTM) and {summary["train_seconds"]["mlp"]:.0f} s (MLP) on one core.',
        '',
        'Validation losses on the same held-out episodes (v: MAE in m/s, eq. 2; omega: MSE in '
        '(rad/s)^2, eq. 3; v targets clipped at 1 m/s):',
        '',
        '| planner | v MAE | omega MSE |',
        '|---|---|---|',
    ]
    for name, row in losses.items():
        lines.append(f'| {name} | {row["v"]:.5f} | {row["omega"]:.5f} |')
    lines.append(f'| paper (section 5.4, its own data) | < {PAPER_LOSS["v"]} | '
                 f'< {PAPER_LOSS["omega"]} |')
    if summary.get('closed_loop'):
        lines += ['', 'Closed loop (follower_core.closed_loop.run_episode, no noise):', '',
                  '| scenario | planner | collisions | at rest at the ball | final distance (m) '
                  '| min clearance (m) | success |', '|---|---|---|---|---|---|---|']
        for row in summary['closed_loop']:
            lines.append(f'| {row["scenario"]} | {row["planner"]} | {row["collisions"]} | '
                         f'{row["at_rest"]} | {row["final_distance"]:.2f} | '
                         f'{row["min_clearance"]:.3f} | {row["success"]} |')
    lines += ['', 'The demonstrator that labels the data is memoryless (a function of the current '
              'four inputs), so history cannot help an imitator beyond smoothing; the losses '
              'measure imitation of the demonstrator, not ball following.', '']
    path_md.write_text('\n'.join(lines), encoding='utf-8')


def main(argv: list[str] | None = None) -> int:
    """Command line entry point (console script ``train_lstm``)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--data', type=Path,
                        help='demonstration CSV: generate_dataset or recorder output with its '
                             'sidecar, or one with episode and step columns')
    source.add_argument('--closed-loop-episodes', type=int, help='run N demonstrator episodes')
    source.add_argument('--synthetic-episodes', type=int, help='N random input sequences')
    parser.add_argument('--steps', type=int, default=120, help='steps per synthetic episode')
    parser.add_argument('--cache', type=Path, help='npz cache of closed-loop episodes')
    parser.add_argument('--out', type=Path, default=MODELS / 'lstm_planner.json')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--hidden-size', type=int, default=16)
    parser.add_argument('--window', type=int, default=16, help='truncated BPTT window, steps')
    parser.add_argument('--epochs', type=int, default=300)
    parser.add_argument('--patience', type=int, default=30)
    parser.add_argument('--batch-episodes', type=int, default=4)
    parser.add_argument('--lr', type=float, default=0.01)
    parser.add_argument('--val-fraction', type=float, default=0.2)
    parser.add_argument('--baseline', type=Path, default=MODELS / 'default_planner.json',
                        help='shipped MLP model scored on the same validation episodes')
    parser.add_argument('--compare-closed-loop', action='store_true',
                        help='also drive both planners through env1, env2, env3')
    args = parser.parse_args(argv)

    from follower_core.learning import train_planner
    from follower_core.planner_model import ModelFormatError, PlannerModel
    from follower_core.recurrent_training import (episode_losses, read_episodes,
                                                  split_episodes, synthetic_episodes,
                                                  train_lstm_planner)
    shipped = None
    if args.baseline.exists():          # read first: a bad file fails before any training
        try:
            shipped = PlannerModel.load(args.baseline)
        except ModelFormatError as error:
            print(f'train_lstm: bad --baseline model: {error}', file=sys.stderr)
            return 1
    if args.data is not None:
        episodes, dataset = read_episodes(args.data), f'demonstration CSV {args.data.name}'
    elif args.closed_loop_episodes is not None:
        episodes = closed_loop_episodes(args.closed_loop_episodes, args.seed, args.cache)
        dataset = ('closed-loop demonstrator episodes in random_scenario layouts '
                   '(DEMONSTRATION_NOISE execution noise, demonstrator labels)')
    else:
        episodes = synthetic_episodes(args.synthetic_episodes, args.steps, args.seed)
        dataset = 'synthetic demonstrator-labelled input sequences'

    train_idx, val_idx = split_episodes(len(episodes), args.val_fraction, args.seed)
    start = time.monotonic()
    model, report = train_lstm_planner(
        episodes, seed=args.seed, hidden_size=args.hidden_size, window=args.window,
        epochs=args.epochs, patience=args.patience, lr=args.lr, val_indices=val_idx,
        batch_episodes=args.batch_episodes,
        dataset=dataset, progress=True)
    lstm_seconds = time.monotonic() - start
    train_rows = [episodes[i] for i in train_idx]
    val_eps = [episodes[i] for i in val_idx]
    start = time.monotonic()
    mlp, _ = train_planner(np.concatenate([e.X for e in train_rows]),
                           np.concatenate([e.Y[:, 0] for e in train_rows]),
                           np.concatenate([e.Y[:, 1] for e in train_rows]), seed=args.seed,
                           dataset=dataset + ' (training episodes of the LSTM split)')
    mlp_seconds = time.monotonic() - start

    losses = {
        'lstm (this model)': episode_losses([model.predict_sequences(e.X) for e in val_eps],
                                            val_eps),
        'mlp trained on the same training episodes': episode_losses(
            [mlp.predict_batch(e.X) for e in val_eps], val_eps),
    }
    if shipped is not None:
        losses[f'mlp shipped ({args.baseline.name})'] = episode_losses(
            [shipped.predict_batch(e.X) for e in val_eps], val_eps)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    model.training['validation_losses_vs_mlp'] = losses
    model.save(args.out)
    summary = {
        'model': args.out.name, 'argv': list(argv if argv is not None else sys.argv[1:]),
        'dataset': dataset, 'seed': args.seed, 'episodes': len(episodes),
        'episodes_train': len(train_idx), 'episodes_val': len(val_idx),
        'val_episodes': [episodes[i].name for i in val_idx],
        'rows_train': report.rows_train, 'rows_val': report.rows_val,
        'lstm': {'hidden_size': args.hidden_size, 'window': args.window,
                 'epochs_run': report.epochs_run, 'best_epoch': report.best_epoch},
        'train_seconds': {'lstm': lstm_seconds, 'mlp': mlp_seconds},
        'validation_losses': losses, 'paper_losses': PAPER_LOSS,
    }
    if args.compare_closed_loop:
        summary['closed_loop'] = compare_closed_loop(model, mlp, ('env1', 'env2', 'env3'))
        mlp.save(args.out.with_name(args.out.stem + '_baseline_mlp.json'))
    stem = args.out.with_suffix('')
    write_report(Path(f'{stem}_report.md'), Path(f'{stem}_report.json'), summary)
    for name, row in losses.items():
        print(f'{name}: v MAE {row["v"]:.5f} m/s, omega MSE {row["omega"]:.5f} (rad/s)^2')
    return 0


if __name__ == '__main__':
    sys.exit(main())
