"""Training of the recurrent (LSTM) planner of section 6 with torch, on demonstration episodes.

Same recipe as the MLPs (:mod:`follower_core.learning`, section 5.4): Adam (eq. 1), MAE for v
(eq. 2) and MSE for omega (eq. 3) in output units, inputs standardised like sklearn's
StandardScaler with the training split's statistics, v targets clipped at 1 m/s, a fixed seed
and early stopping on the validation loss. What differs is what a recurrent network needs:

* the data are episodes (ordered time steps of one demonstration run, 0.5 s apart, section
  5.6), and the validation split is BY EPISODE, so no validation step has a neighbour in the
  training set;
* training is truncated back-propagation through time: a mini-batch of episodes is walked
  through in windows of ``window`` steps (16 = 8 s by default), the state carried from window
  to window (detached), so the network learns with the state it will have when driving, which
  starts at zero at an episode start and is never reset inside one;
* validation runs whole episodes from the zero state, as the planner node does.

torch is imported here only; :mod:`follower_core.recurrent` runs the result with numpy.
"""
from __future__ import annotations

import csv
import dataclasses
import datetime
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from follower_core.demonstrator import DemonstratorParams, demonstrate_batch
from follower_core.learning import EarlyStopping, fit_scaler, software_versions
from follower_core.planner_model import FEATURES, NETWORK_NAMES, OUTPUT_UNITS
from follower_core.recording import COLUMNS, INPUT_COLUMNS
from follower_core.recurrent import LSTMNetwork, LSTMPlannerModel

LOSS_NAMES = {'v': 'mae', 'omega': 'mse'}


@dataclasses.dataclass(frozen=True)
class Episode:
    """One demonstration run: inputs X (T, 4) in FEATURES order and targets Y (T, 2) [v, omega]."""

    X: np.ndarray
    Y: np.ndarray
    name: str = ''

    def __post_init__(self) -> None:
        X, Y = np.asarray(self.X, dtype=np.float64), np.asarray(self.Y, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURES) or X.shape[0] < 1:
            raise ValueError(f'episode {self.name!r}: inputs must have shape (T >= 1, '
                             f'{len(FEATURES)}), got {X.shape}')
        if Y.shape != (X.shape[0], 2):
            raise ValueError(f'episode {self.name!r}: targets must have shape ({X.shape[0]}, 2),'
                             f' got {Y.shape}')
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
            raise ValueError(f'episode {self.name!r} contains non-finite values')
        object.__setattr__(self, 'X', X)
        object.__setattr__(self, 'Y', Y)


# -- data -------------------------------------------------------------------------------------
def synthetic_episodes(count: int, steps: int, seed: int,
                       params: DemonstratorParams | None = None) -> list[Episode]:
    """Demonstrator-labelled input sequences for when no recorded driving is at hand.

    A stand-in for section 5.2's recorded runs, continuous in time as a robot's inputs are:
    each sonar is a random walk in log distance (2..400 cm) that is sometimes at the 400 cm
    maximum (open space) for a stretch; x_angle is a reflecting random walk over the 320-px
    frame that freezes while the ball is lost (section 3.3 keeps the last x_angle); the close
    flag is a two-state Markov chain. The targets are the demonstrator's (v, omega). The
    inputs do not react to the outputs, so this measures imitation, not closed-loop driving.
    """
    if count < 1 or steps < 1:
        raise ValueError('count and steps must be >= 1')
    p = params or DemonstratorParams()
    rng = np.random.default_rng(seed)
    low, high = math.log(p.sonar_min_cm), math.log(p.sonar_max_cm)
    episodes = []
    for index in range(count):
        X = np.empty((steps, 4))
        log_d = rng.uniform(math.log(15.0), high, 2)
        open_side = rng.random(2) < 0.5
        x_angle = rng.uniform(0.0, p.image_width_px)
        lost = False
        close = False
        for t in range(steps):
            log_d = log_d + rng.normal(0.0, 0.15, 2)
            log_d = np.where(log_d < low, 2 * low - log_d, log_d)
            log_d = np.minimum(log_d, high)
            open_side ^= rng.random(2) < 0.04
            distance = np.where(open_side, p.sonar_max_cm, np.exp(log_d))
            lost ^= rng.random() < (0.3 if lost else 0.05)
            if not lost:
                x_angle += rng.normal(0.0, 20.0)
                x_angle = abs(x_angle)
                x_angle = p.image_width_px - abs(p.image_width_px - x_angle)
            close = (rng.random() > 0.15) if close else (not lost and rng.random() < 0.03)
            X[t] = (distance[0], distance[1], x_angle, float(close))
        episodes.append(Episode(X, demonstrate_batch(X, p), name=f'synthetic-{seed}-{index}'))
    return episodes


def read_episodes(path: str | Path) -> list[Episode]:
    """Episodes from a demonstration CSV: a recorder / generate_dataset file (episodes from
    its sidecar table, coverage rows left out) or one with ``episode`` and ``step`` columns.

    The other columns are recording.COLUMNS (left_cm, right_cm, x_angle_px, close, v_mps,
    omega_radps). Rows are grouped by episode and ordered by step; ValueError names a missing
    column, a non-number or a repeated step.
    """
    path = Path(path)
    with path.open(newline='', encoding='utf-8') as handle:
        reader = csv.DictReader(handle)
        if tuple(reader.fieldnames or ()) == COLUMNS:
            # A recorder / generate_dataset CSV: the episodes are in its sidecar table.
            from follower_core.datasets import load_dataset
            return [Episode(X, Y, name=f'{path.stem}:{number}') for number, (X, Y)
                    in enumerate(load_dataset(path).sequences())]
        missing = [c for c in ('episode', 'step', *COLUMNS) if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f'{path}: missing columns {missing} (have {reader.fieldnames})')
        rows: dict[str, list[tuple[int, list[float]]]] = {}
        for line, record in enumerate(reader, start=2):
            try:
                step = int(float(record['step']))
                values = [float(record[c]) for c in COLUMNS]
            except (TypeError, ValueError) as error:
                raise ValueError(f'{path}:{line}: not a number: {error}') from error
            rows.setdefault(str(record['episode']), []).append((step, values))
    episodes = []
    for name, items in rows.items():
        items.sort(key=lambda item: item[0])
        steps = [step for step, _ in items]
        if len(set(steps)) != len(steps):
            raise ValueError(f'{path}: episode {name} repeats a step id')
        data = np.array([values for _, values in items])
        episodes.append(Episode(data[:, :len(INPUT_COLUMNS)], data[:, len(INPUT_COLUMNS):],
                                name=name))
    if not episodes:
        raise ValueError(f'{path}: no rows')
    return episodes


def split_episodes(count: int, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train indices, validation indices) of `count` episodes, seeded; both non-empty."""
    if count < 2:
        raise ValueError(f'need at least 2 episodes for a split by episode, got {count}')
    if not 0.0 < val_fraction < 1.0:
        raise ValueError(f'val_fraction must be in (0, 1), got {val_fraction}')
    order = np.random.default_rng(seed).permutation(count)
    n_val = min(count - 1, max(1, int(round(val_fraction * count))))
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def episode_losses(predictions: Sequence[np.ndarray], episodes: Sequence[Episode],
                   v_max: float = 1.0) -> dict[str, float]:
    """MAE of v (eq. 2) and MSE of omega (eq. 3) over all steps of the episodes.

    `predictions` holds one (T, 2) array per episode; v targets are clipped to +-v_max as in
    training, so the numbers are the training losses' and comparable across planner kinds.
    """
    pred = np.concatenate([np.asarray(p) for p in predictions])
    target = np.concatenate([e.Y for e in episodes])
    if pred.shape != target.shape:
        raise ValueError(f'predictions {pred.shape} and targets {target.shape} differ')
    v_target = np.clip(target[:, 0], -v_max, v_max)
    return {'v': float(np.mean(np.abs(pred[:, 0] - v_target))),
            'omega': float(np.mean((pred[:, 1] - target[:, 1]) ** 2))}


# -- torch ------------------------------------------------------------------------------------
class RecurrentNetwork(nn.Module):
    """One output of the recurrent planner: nn.LSTM (one layer) and a linear head."""

    def __init__(self, hidden_size: int) -> None:
        super().__init__()
        self.lstm = nn.LSTM(len(FEATURES), hidden_size, num_layers=1, batch_first=True)
        self.head = nn.Linear(hidden_size, 1)

    def forward(self, z: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor] | None = None
                ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """z (B, T, 4) -> (outputs (B, T), (h, c)); state None is the zero state."""
        hidden, state = self.lstm(z, state)
        return self.head(hidden)[..., 0], state


def _padded(episodes: Sequence[Episode], mean: np.ndarray, scale: np.ndarray
            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Standardised inputs (B, T, 4), targets (B, T, 2), mask (B, T), zero-padded at the end."""
    length = max(e.X.shape[0] for e in episodes)
    z = np.zeros((len(episodes), length, len(FEATURES)))
    y = np.zeros((len(episodes), length, 2))
    mask = np.zeros((len(episodes), length))
    for row, episode in enumerate(episodes):
        steps = episode.X.shape[0]
        z[row, :steps] = (episode.X - mean) / scale
        y[row, :steps] = episode.Y
        mask[row, :steps] = 1.0
    as_tensor = lambda a: torch.as_tensor(a, dtype=torch.float32)  # noqa: E731
    return as_tensor(z), as_tensor(y), as_tensor(mask)


def _masked_loss(name: str, output: torch.Tensor, target: torch.Tensor,
                 mask: torch.Tensor) -> torch.Tensor:
    error = output - target
    per_step = error.abs() if LOSS_NAMES[name] == 'mae' else error ** 2
    return (per_step * mask).sum() / mask.sum().clamp(min=1.0)


@dataclasses.dataclass
class RecurrentTrainingReport:
    """What train_lstm_planner did; losses in output units, per epoch, per network."""

    seed: int
    train_episodes: list[int]
    val_episodes: list[int]
    rows_train: int
    rows_val: int
    epochs_run: int
    best_epoch: dict[str, int]
    train_loss: dict[str, list[float]]
    val_loss: dict[str, list[float]]
    loss_names: dict[str, str] = dataclasses.field(default_factory=lambda: dict(LOSS_NAMES))

    def best_val_loss(self, name: str) -> float:
        return self.val_loss[name][self.best_epoch[name] - 1]

    def best_train_loss(self, name: str) -> float:
        return self.train_loss[name][self.best_epoch[name] - 1]


def train_lstm_planner(episodes: Sequence[Episode], seed: int = 0, hidden_size: int = 16,
                       window: int = 16, epochs: int = 300, batch_episodes: int = 4,
                       lr: float = 0.01, val_fraction: float = 0.2, patience: int = 30,
                       v_max: float = 1.0, omega_max: float = 4.0, time_step: float = 0.5,
                       grad_clip: float = 1.0, dataset: str = 'unspecified',
                       val_indices: Sequence[int] | None = None, progress: bool = False
                       ) -> tuple[LSTMPlannerModel, RecurrentTrainingReport]:
    """Train the v and omega LSTMs on episodes; return the numpy model and a report.

    Adam (eq. 1) with MAE for v (eq. 2) and MSE for omega (eq. 3), truncated BPTT over windows
    of `window` steps with the state carried across windows, gradient norm clipped at
    `grad_clip` (LSTMs can have exploding gradients; the paper trains no recurrent network and
    says nothing about it). The split is by episode (`val_indices` to choose it, else a seeded
    `val_fraction`); each network keeps the weights of its lowest validation loss and training
    stops once neither improved for `patience` epochs. `time_step` (s) is the planning period
    the episodes were recorded at; it is stored in the model.
    """
    episodes = list(episodes)
    if val_indices is None:
        train_idx, val_idx = split_episodes(len(episodes), val_fraction, seed)
    else:
        val_idx = np.array(sorted(set(int(i) for i in val_indices)))
        train_idx = np.array([i for i in range(len(episodes)) if i not in set(val_idx)])
        if val_idx.size == 0 or train_idx.size == 0 or val_idx.min() < 0 \
                or val_idx.max() >= len(episodes):
            raise ValueError('val_indices must name some, not all, of the episodes')
    if min(hidden_size, window, epochs, batch_episodes, patience) < 1 or not lr > 0:
        raise ValueError('hidden_size, window, epochs, batch_episodes, patience must be >= 1 '
                         'and lr > 0')
    clipped = [Episode(e.X, np.column_stack([np.clip(e.Y[:, 0], -v_max, v_max), e.Y[:, 1]]),
                       e.name) for e in episodes]
    train_eps = [clipped[i] for i in train_idx]
    val_eps = [clipped[i] for i in val_idx]
    mean, scale = fit_scaler(np.concatenate([e.X for e in train_eps]))

    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    nets = {name: RecurrentNetwork(hidden_size) for name in NETWORK_NAMES}
    optims = {name: torch.optim.Adam(net.parameters(), lr=lr) for name, net in nets.items()}
    stopping = EarlyStopping(nets, patience, epochs, progress, 'train LSTM planner')
    history = stopping.history
    z_val, y_val, m_val = _padded(val_eps, mean, scale)

    previous_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    epoch = 0
    try:
        for epoch in range(1, epochs + 1):
            sums = {n: 0.0 for n in NETWORK_NAMES}
            weight = 0.0
            order = rng.permutation(len(train_eps))
            for net in nets.values():
                net.train()
            for start in range(0, order.size, batch_episodes):
                z, y, m = _padded([train_eps[i] for i in order[start:start + batch_episodes]],
                                  mean, scale)
                states: dict[str, Any] = {n: None for n in NETWORK_NAMES}
                for t0 in range(0, z.shape[1], window):
                    chunk = slice(t0, t0 + window)
                    steps = float(m[:, chunk].sum())
                    for column, name in enumerate(NETWORK_NAMES):
                        net = nets[name]
                        optims[name].zero_grad()
                        out, state = net(z[:, chunk], states[name])
                        loss = _masked_loss(name, out, y[:, chunk, column], m[:, chunk])
                        loss.backward()
                        nn.utils.clip_grad_norm_(net.parameters(), grad_clip)
                        optims[name].step()
                        states[name] = tuple(s.detach() for s in state)
                        sums[name] += loss.item() * steps
                    weight += steps
            with torch.no_grad():
                for column, name in enumerate(NETWORK_NAMES):
                    net = nets[name].eval()
                    out, _ = net(z_val)
                    val = float(_masked_loss(name, out, y_val[..., column], m_val))
                    stopping.record(epoch, name, net, sums[name] / weight, val)
            if stopping.end_epoch(epoch):
                break
    finally:
        torch.set_num_threads(previous_threads)
        stopping.close()

    stopping.restore(nets)
    report = RecurrentTrainingReport(
        seed=seed, train_episodes=train_idx.tolist(), val_episodes=val_idx.tolist(),
        rows_train=int(sum(e.X.shape[0] for e in train_eps)),
        rows_val=int(sum(e.X.shape[0] for e in val_eps)), epochs_run=epoch,
        best_epoch=stopping.best_epoch,
        train_loss=history['train'], val_loss=history['val'])
    training = {
        'dataset': dataset, 'episodes': len(episodes),
        'episodes_train': len(train_eps), 'episodes_val': len(val_eps),
        'val_episode_names': [e.name for e in val_eps],
        'rows_train': report.rows_train, 'rows_val': report.rows_val, 'seed': seed,
        'hidden_size': hidden_size, 'bptt_window_steps': window, 'epochs_max': epochs,
        'epochs_run': report.epochs_run, 'best_epoch': report.best_epoch,
        'batch_episodes': batch_episodes, 'optimizer': f'Adam(lr={lr})',
        'grad_clip_norm': grad_clip, 'patience': patience, 'v_target_clip_m_s': v_max,
        'final_losses': {name: {'loss': LOSS_NAMES[name], 'train': report.best_train_loss(name),
                                'val': report.best_val_loss(name)} for name in nets},
        'history': {name: {'train': report.train_loss[name], 'val': report.val_loss[name]}
                    for name in nets},
    }
    model = to_lstm_model(nets, mean, scale, time_step, training, v_max=v_max,
                          omega_max=omega_max)
    return model, report


def to_lstm_model(nets: dict[str, RecurrentNetwork], mean: np.ndarray, scale: np.ndarray,
                  time_step: float, training: dict[str, Any] | None = None,
                  v_max: float = 1.0, omega_max: float = 4.0) -> LSTMPlannerModel:
    """Export the torch networks and the scaler as a numpy LSTMPlannerModel (exact weights)."""
    info = dict(training or {})
    info.setdefault('software', software_versions())
    info.setdefault('date', datetime.datetime.now(datetime.timezone.utc)
                    .isoformat(timespec='seconds'))
    limits = {'v': v_max, 'omega': omega_max}
    exported = {}
    for name in NETWORK_NAMES:
        net = nets[name]
        as_array = lambda p: p.detach().double().numpy().copy()  # noqa: E731
        exported[name] = LSTMNetwork(
            as_array(net.lstm.weight_ih_l0), as_array(net.lstm.weight_hh_l0),
            as_array(net.lstm.bias_ih_l0), as_array(net.lstm.bias_hh_l0),
            as_array(net.head.weight), as_array(net.head.bias), OUTPUT_UNITS[name],
            LOSS_NAMES[name], -limits[name], limits[name])
    return LSTMPlannerModel(mean, scale, exported['v'], exported['omega'], time_step, info)
