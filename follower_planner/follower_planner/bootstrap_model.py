"""Train the provisional default planner model from the hand-written demonstrator.

Run as ``python -m follower_planner.bootstrap_model`` (from the workspace with scripts/env.sh
sourced). It is a stand-in, not the paper's model: the paper trained on 5000 rows recorded
while a person drove the robot (sections 5.2, 5.4); here 5000 input rows are sampled to cover
the feature space, labelled by :mod:`follower_core.demonstrator`, and fitted with
:func:`follower_core.learning.train_planner` (seed 0). The rows are not states a robot visits,
so the model has never seen its own mistakes; a model trained on simulated demonstrations
(with DAgger) is meant to replace it.

Writes the model given by the required ``--out`` and ``<out stem>_report.md`` next to it. It
never writes the shipped ``models/default_planner.json`` unless asked to explicitly: that
model is made by ``train_planner --from-scratch --seed 0`` (docs/learning.md).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from follower_core.demonstrator import DemonstratorParams, demonstrate_batch
from follower_core.learning import TrainingReport, train_planner

PAPER_LOSS = {'v': 0.10, 'omega': 0.0055}     # section 5.4: losses converge below these


def sample_inputs(rows: int, seed: int, params: DemonstratorParams) -> np.ndarray:
    """Planner inputs covering the feature space: log-uniform sonar distances, near/far mixes.

    Half the rows draw both sonars independently (all near/far combinations), a quarter draw
    both near each other (a wall or an obstacle dead ahead seen by both sonars), and a quarter
    have one or both sonars at maximum range (no echo, the common case in the open).
    x_angle is uniform over the frame and close is 1 in about 20 % of the rows.
    """
    rng = np.random.default_rng(seed)
    low, high = np.log(params.sonar_min_cm), np.log(params.sonar_max_cm)
    left = np.exp(rng.uniform(low, high, rows))
    right = np.exp(rng.uniform(low, high, rows))
    kind = rng.random(rows)
    together = (kind >= 0.5) & (kind < 0.75)
    right[together] = np.clip(left[together] * np.exp(rng.normal(0.0, 0.3, together.sum())),
                              params.sonar_min_cm, params.sonar_max_cm)
    open_side = kind >= 0.75
    which = rng.integers(0, 3, rows)            # 0 left free, 1 right free, 2 both free
    left[open_side & (which != 1)] = params.sonar_max_cm
    right[open_side & (which != 0)] = params.sonar_max_cm
    x_angle = rng.uniform(0.0, params.image_width_px, rows)
    close = (rng.random(rows) < 0.2).astype(np.float64)
    return np.stack([left, right, x_angle, close], axis=1)


def write_report(path: Path, report: TrainingReport, model_name: str, rows: int) -> None:
    """A short markdown report: losses of the kept weights next to the paper's."""
    lines = [
        '# Provisional default planner model',
        '',
        f'`{model_name}` was made by `python -m follower_planner.bootstrap_model`: {rows} input '
        'rows sampled over the feature space (not recorded driving), labelled by the '
        'hand-written demonstrator (`follower_core.demonstrator`), trained with '
        f'`train_planner` (seed {report.seed}, {report.rows_train} training and '
        f'{report.rows_val} validation rows, {report.epochs_run} epochs run, early stopping).',
        '',
        '| network | loss | best epoch | train | validation | paper (section 5.4) |',
        '|---|---|---|---|---|---|',
    ]
    for name in ('v', 'omega'):
        lines.append(f'| {name} | {report.loss_names[name].upper()} | {report.best_epoch[name]} '
                     f'| {report.best_train_loss(name):.5f} | {report.best_val_loss(name):.5f} '
                     f'| < {PAPER_LOSS[name]} |')
    lines += [
        '',
        'Losses are in the output units (m/s for the v MAE, (rad/s)^2 for the omega MSE). '
        'They measure how well the networks imitate the demonstrator on sampled inputs, not '
        'how well the robot follows a ball: the paper\'s losses are on its human driving data, '
        'so the numbers are comparable in scale only.',
        '',
    ]
    path.write_text('\n'.join(lines), encoding='utf-8')


def main(argv: list[str] | None = None) -> int:
    """Sample, label, train and write the default model and its report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rows', type=int, default=5000)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--out', type=Path, required=True,
                        help='model JSON to write (required, so that a bare run never '
                             'overwrites the shipped model)')
    args = parser.parse_args(argv)

    params = DemonstratorParams()
    X = sample_inputs(args.rows, args.seed, params)
    y = demonstrate_batch(X, params)
    model, report = train_planner(
        X, y[:, 0], y[:, 1], seed=args.seed,
        dataset=f'bootstrap: {args.rows} sampled inputs labelled by '
                f'follower_core.demonstrator ({params})')
    args.out.parent.mkdir(parents=True, exist_ok=True)
    model.save(args.out)
    report_path = args.out.with_name(args.out.stem + '_report.md')
    write_report(report_path, report, args.out.name, args.rows)
    for name in ('v', 'omega'):
        print(f'{name}: {report.loss_names[name]} train {report.best_train_loss(name):.5f} '
              f'val {report.best_val_loss(name):.5f} (paper < {PAPER_LOSS[name]})')
    print(f'wrote {args.out} and {report_path}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
