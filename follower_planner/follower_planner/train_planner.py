"""train_planner: fit the Table 1/2 networks on demonstration CSVs; write model and report.

Section 5.4: Adam, MAE for v, MSE for omega, standardised inputs, v targets clipped at 1 m/s;
here with a validation split, a fixed seed and early stopping
(:func:`follower_core.learning.train_planner`). Writes the model JSON, ``<stem>_report.md`` and
``.json`` with the final losses next to the paper's, the loss curves (Figs. 13-14) and the
prediction against the demonstrator on the sudden_obstacle sequence (Figs. 15-16), plus the
closed-loop results on the shipped scenarios unless ``--no-evaluate``.

    train_planner my_robot.csv --out my_model.json            # your own recorded data
    train_planner --from-scratch --seed 0 --out model.json    # generate_dataset, then train
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

EVALUATION_SCENARIOS = ('env1', 'env2', 'env3', 'sudden_obstacle', 'transparent_obstacle',
                        'ball_behind_obstacle')


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    from follower_planner.generate_dataset import add_generation_arguments
    parser = argparse.ArgumentParser(prog='train_planner', description=__doc__.splitlines()[0])
    parser.add_argument('csv', nargs='*', type=Path, help='demonstration CSVs (section 5.2)')
    parser.add_argument('--out', type=Path, required=True, help='model JSON to write')
    parser.add_argument('--from-scratch', action='store_true',
                        help='first run generate_dataset with the generation options below')
    parser.add_argument('--dataset-out', type=Path, default=None,
                        help='--from-scratch: where the generated CSV goes '
                             '(default <out stem>_data.csv)')
    parser.add_argument('--epochs', type=int, default=300)
    parser.add_argument('--patience', type=int, default=30)
    parser.add_argument('--val-fraction', type=float, default=0.2)
    parser.add_argument('--no-evaluate', action='store_true',
                        help='skip the closed-loop runs on the shipped scenarios')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG figures')
    add_generation_arguments(parser)
    return parser


def sudden_obstacle_sequence(model) -> tuple[object, np.ndarray]:
    """Figs. 15-16 data: the demonstrator drives sudden_obstacle; the network predicts."""
    from follower_core.closed_loop import demonstrator_policy, run_episode
    expert = demonstrator_policy()
    episode = run_episode('sudden_obstacle', expert, labeler=expert)
    keep = np.all(np.isfinite(episode.features), axis=1)
    predictions = np.full_like(episode.labels, np.nan)
    predictions[keep] = model.predict_batch(episode.features[keep])
    return episode, predictions


def evaluate_model(model) -> list[dict]:
    """Closed-loop result of the model on every shipped evaluation scenario."""
    from follower_core.closed_loop import evaluate, model_policy, run_episode
    return [evaluate(run_episode(name, model_policy(model))) for name in EVALUATION_SCENARIOS]


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``train_planner``."""
    from follower_core.datasets import load_dataset
    from follower_core.learning import train_planner
    from follower_core.training_report import plot_losses, plot_sequence, write_report
    from follower_planner.generate_dataset import config_from_args, generate

    args = build_parser().parse_args(argv)
    words = list(sys.argv[1:] if argv is None else argv)
    command_line = 'train_planner ' + ' '.join(words)
    paths = list(args.csv)
    if args.from_scratch:
        data_path = args.dataset_out or args.out.with_name(args.out.stem + '_data.csv')
        generate(config_from_args(args), data_path, command_line=['train_planner'] + words)
        paths.append(data_path)
    if not paths:
        print('train_planner: give demonstration CSVs or --from-scratch', file=sys.stderr)
        return 2
    try:
        dataset = load_dataset(paths)
    except (OSError, ValueError) as error:
        print(f'train_planner: cannot read the demonstrations: {error}', file=sys.stderr)
        return 1
    started = time.process_time()
    model, report = train_planner(
        dataset.X, dataset.y[:, 0], dataset.y[:, 1], seed=args.seed, epochs=args.epochs,
        patience=args.patience, val_fraction=args.val_fraction,
        progress=not args.no_progress,
        dataset=', '.join(str(path) for path in paths) + f' ({dataset.rows} rows, '
                f'{len(np.unique(dataset.episode))} episodes)')
    seconds = time.process_time() - started
    model.training['command_line'] = command_line
    model.training['training_cpu_seconds'] = round(seconds, 1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    model.save(args.out)

    info: dict = {'command_line': command_line, 'training_seconds': round(seconds, 1),
                  'datasets': [str(path) for path in paths], 'rows': dataset.rows}
    sequence = None
    stem = args.out.with_suffix('')
    if not args.no_plots:
        info['loss_plot'] = str(plot_losses(report, Path(f'{stem}_loss.png')))
        episode, predictions = sudden_obstacle_sequence(model)
        keep = np.all(np.isfinite(predictions), axis=1)
        error = np.abs(predictions[keep] - episode.labels[keep])
        sequence = {'rows': int(keep.sum()), 'mae_v': float(error[:, 0].mean()),
                    'mae_omega': float(error[:, 1].mean())}
        info['sequence_plot'] = str(plot_sequence(episode, predictions,
                                                  Path(f'{stem}_sudden_obstacle.png')))
    if not args.no_evaluate:
        info['evaluation'] = evaluate_model(model)
    paths_written = write_report(args.out, report, info, sequence)
    for name in ('v', 'omega'):
        print(f'{name}: {report.loss_names[name]} train {report.best_train_loss(name):.5f} '
              f'val {report.best_val_loss(name):.5f}')
    for row in info.get('evaluation', []):
        print(f'{row["scenario"]}: success {row["success"]}, collisions {row["collisions"]}, '
              f'final distance {row["final_distance"]:.2f} m')
    print(f'trained in {seconds:.1f} s CPU; wrote {args.out}, {paths_written["markdown"]}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
