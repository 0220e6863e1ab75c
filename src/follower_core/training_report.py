"""Training report of the planner networks: losses vs the paper's, Figs. 13-16 as PNGs.

Section 5.4 reports the losses converging below 0.10 (v, MAE) and 0.0055 (omega, MSE) with the
loss curves of Figs. 13-14, and compares the networks' predictions with the recorded outputs
on a sudden-obstacle sequence in Figs. 15-16. This module writes the same: a markdown and a
JSON report, ``<stem>_loss.png`` (both loss curves) and ``<stem>_sudden_obstacle.png``
(prediction against the demonstrator's label along the closed-loop sequence). Plots use
matplotlib's Agg backend (no display needed).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

PAPER_LOSS = {'v': 0.10, 'omega': 0.0055}     # section 5.4: losses converge below these


def losses_summary(report: Any) -> dict[str, dict[str, float]]:
    """Final (kept-epoch) train and validation losses per network, with the paper's bound."""
    return {name: {'loss': report.loss_names[name], 'best_epoch': report.best_epoch[name],
                   'train': report.best_train_loss(name), 'val': report.best_val_loss(name),
                   'paper_below': PAPER_LOSS[name],
                   'below_paper': bool(report.best_val_loss(name) < PAPER_LOSS[name])}
            for name in ('v', 'omega')}


def plot_losses(report: Any, path: Path) -> Path:
    """Figs. 13-14: training and validation loss per epoch of both networks."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for axis, name, unit in zip(axes, ('v', 'omega'), ('MAE, m/s', 'MSE, (rad/s)^2')):
        epochs = np.arange(1, len(report.train_loss[name]) + 1)
        axis.plot(epochs, report.train_loss[name], label='training')
        axis.plot(epochs, report.val_loss[name], label='validation')
        axis.axhline(PAPER_LOSS[name], color='grey', linestyle=':', label='paper bound')
        axis.axvline(report.best_epoch[name], color='k', linewidth=0.7, label='kept epoch')
        axis.set_yscale('log')
        axis.set_xlabel('epoch')
        axis.set_ylabel(f'loss ({unit})')
        axis.set_title(f'{name} network (Fig. {13 if name == "v" else 14})')
        axis.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sequence(episode: Any, predictions: np.ndarray, path: Path) -> Path:
    """Figs. 15-16: network prediction vs demonstrator label along a closed-loop sequence."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = episode.steps['time']
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for column, (axis, name, unit) in enumerate(zip(axes, ('v', 'omega'), ('m/s', 'rad/s'))):
        axis.step(t, episode.labels[:, column], where='post', label='demonstrator (label)')
        axis.step(t, predictions[:, column], where='post', linestyle='--', label='network')
        axis.set_ylabel(f'{name} ({unit})')
        axis.legend(fontsize=8)
    axes[0].set_title(f'{episode.scenario}: prediction against the label (Figs. 15-16)')
    axes[1].set_xlabel('time (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(model_path: Path, report: Any, info: dict[str, Any],
                 sequence: dict[str, Any] | None = None) -> dict[str, Path]:
    """Write ``<stem>_report.md`` and ``<stem>_report.json`` beside the model; return paths."""
    stem = model_path.with_suffix('')
    losses = losses_summary(report)
    document = {'model': model_path.name, 'losses': losses, 'epochs_run': report.epochs_run,
                'rows_train': report.rows_train, 'rows_val': report.rows_val,
                'seed': report.seed, **info}
    if sequence is not None:
        document['sudden_obstacle_sequence'] = sequence
    json_path = Path(f'{stem}_report.json')
    json_path.write_text(json.dumps(document, indent=2, default=str) + '\n', encoding='utf-8')
    lines = [f'# Planner model `{model_path.name}`', '',
             f'Trained by `{info.get("command_line", "train_planner")}` on '
             f'{report.rows_train + report.rows_val} rows ({report.rows_train} training, '
             f'{report.rows_val} validation; seed {report.seed}; {report.epochs_run} epochs run '
             f'with early stopping; {info.get("training_seconds", "?")} s of training).', '',
             '| network | loss | kept epoch | train | validation | paper (section 5.4) |',
             '|---|---|---|---|---|---|']
    for name, entry in losses.items():
        lines.append(f'| {name} | {entry["loss"].upper()} | {entry["best_epoch"]} | '
                     f'{entry["train"]:.5f} | {entry["val"]:.5f} | < {entry["paper_below"]} |')
    lines += ['', 'Losses are in the output units (m/s for the v MAE, (rad/s)^2 for the omega '
              'MSE) and measure how well the networks imitate the demonstrator on its own '
              'closed-loop states; the paper\'s are on human driving, so they compare in scale '
              'only.', '']
    for key in ('loss_plot', 'sequence_plot'):
        if key in info:
            lines.append(f'![{key}]({Path(info[key]).name})')
    if sequence is not None:
        lines += ['', f'Sudden-obstacle sequence ({sequence["rows"]} steps): mean absolute '
                  f'error v {sequence["mae_v"]:.4f} m/s, omega {sequence["mae_omega"]:.4f} rad/s.']
    if 'evaluation' in info:
        lines += ['', '## Closed loop with this model', '',
                  '| scenario | success | collisions | min clearance (m) | final distance (m) |',
                  '|---|---|---|---|---|']
        for row in info['evaluation']:
            lines.append(f'| {row["scenario"]} | {row["success"]} | {row["collisions"]} | '
                         f'{row["min_clearance"]:.3f} | {row["final_distance"]:.2f} |')
    md_path = Path(f'{stem}_report.md')
    md_path.write_text('\n'.join(lines) + '\n', encoding='utf-8')
    return {'markdown': md_path, 'json': json_path}
