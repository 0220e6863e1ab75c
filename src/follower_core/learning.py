"""Training of the planner networks (section 3.3, Tables 1 and 2; section 5.4) with torch.

The paper built its networks in TensorFlow/Keras (section 5.1); this module rebuilds them in
torch with the same layers, optimiser (Adam, eq. 1) and losses (MAE for v, eq. 2; MSE for
omega, eq. 3), standardises the inputs like sklearn's StandardScaler (section 5.4), clips the v
targets at 1 m/s (section 5.4) and exports the result as a numpy-only
:class:`~follower_core.planner_model.PlannerModel`. The paper does not say whether the targets
were scaled too; the losses it reports (< 0.10 and < 0.0055) are plausible in m/s and rad/s,
so only the inputs are standardised here and the losses are in the output units.
"""
from __future__ import annotations

import dataclasses
import datetime
import math
import platform
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from follower_core import __version__ as core_version
from follower_core.planner_model import (FEATURES, MLPNetwork, DenseLayer, PlannerModel,
                                         OUTPUT_UNITS)

V_LAYER_SIZES = (4, 6, 6, 1)        # Table 1
OMEGA_LAYER_SIZES = (4, 6, 8, 1)    # Table 2


def _mlp(sizes: tuple[int, ...]) -> nn.Sequential:
    modules: list[nn.Module] = []
    for index in range(len(sizes) - 1):
        modules.append(nn.Linear(sizes[index], sizes[index + 1]))
        if index < len(sizes) - 2:
            modules.append(nn.ReLU())
    return nn.Sequential(*modules)


def build_v_network() -> nn.Sequential:
    """Table 1: 4 inputs, hidden 6 ReLU, hidden 6 ReLU, 1 linear output (v, m/s)."""
    return _mlp(V_LAYER_SIZES)


def build_omega_network() -> nn.Sequential:
    """Table 2: 4 inputs, hidden 6 ReLU, hidden 8 ReLU, 1 linear output (omega, rad/s)."""
    return _mlp(OMEGA_LAYER_SIZES)


def fit_scaler(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean, scale) as sklearn's StandardScaler.fit (population std; 1 where it is ~0)."""
    X = _check_inputs(X)
    mean = X.mean(axis=0)
    std = X.std(axis=0)
    # sklearn treats a (near-)zero variance column as scale 1 so it passes through centred.
    tiny = 10 * np.finfo(np.float64).eps * np.maximum(np.abs(mean), 1.0)
    scale = np.where(std < tiny, 1.0, std)
    return mean, scale


@dataclasses.dataclass
class TrainingReport:
    """What train_planner did: per-epoch losses (output units) and the kept (best) epochs."""

    seed: int
    rows_train: int
    rows_val: int
    epochs_run: int
    best_epoch: dict[str, int]                       # per network, 1-based
    train_loss: dict[str, list[float]]               # per network, per epoch
    val_loss: dict[str, list[float]]                 # per network, per epoch
    loss_names: dict[str, str]

    def best_val_loss(self, name: str) -> float:
        """Validation loss of the kept weights of network `name`."""
        return self.val_loss[name][self.best_epoch[name] - 1]

    def best_train_loss(self, name: str) -> float:
        """Training loss at the epoch whose weights were kept for network `name`."""
        return self.train_loss[name][self.best_epoch[name] - 1]


def _check_inputs(X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != len(FEATURES) or X.shape[0] < 2:
        raise ValueError(f'training inputs must have shape (N >= 2, {len(FEATURES)}), '
                         f'got {X.shape}')
    if not np.all(np.isfinite(X)):
        raise ValueError('training inputs contain non-finite values')
    return X


def _check_targets(y: np.ndarray, rows: int, name: str) -> np.ndarray:
    y = np.asarray(y, dtype=np.float64).reshape(-1)
    if y.shape[0] != rows:
        raise ValueError(f'{name} has {y.shape[0]} rows, the inputs have {rows}')
    if not np.all(np.isfinite(y)):
        raise ValueError(f'{name} contains non-finite values')
    return y


def train_planner(X: np.ndarray, y_v: np.ndarray, y_omega: np.ndarray, seed: int = 0,
                  epochs: int = 300, batch_size: int = 32, lr: float = 0.01,
                  val_fraction: float = 0.2, patience: int = 30, progress: bool = True,
                  v_max: float = 1.0, omega_max: float = 4.0,
                  dataset: str = 'unspecified') -> tuple[PlannerModel, TrainingReport]:
    """Train the Table 1 and Table 2 networks; return the exported model and a report.

    Adam (eq. 1) on MAE for v (eq. 2) and MSE for omega (eq. 3), inputs standardised with the
    training split's statistics (section 5.4), v targets clipped to [-v_max, v_max] (section
    5.4 clips at +1 m/s; the symmetric clip is the physical limit either way). A fraction
    `val_fraction` of the rows is held out; each network keeps the weights of its lowest
    validation loss and training stops once neither improved for `patience` epochs.
    `omega_max` (rad/s) is the clip stored with the omega network (the robot's limit).
    """
    X = _check_inputs(X)
    y_v = np.clip(_check_targets(y_v, X.shape[0], 'y_v'), -v_max, v_max)
    y_omega = _check_targets(y_omega, X.shape[0], 'y_omega')
    if not 0.0 < val_fraction < 1.0:
        raise ValueError(f'val_fraction must be in (0, 1), got {val_fraction}')
    if epochs < 1 or batch_size < 1 or patience < 1 or not lr > 0:
        raise ValueError('epochs, batch_size, patience must be >= 1 and lr > 0')

    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    order = rng.permutation(X.shape[0])
    n_val = max(1, int(round(val_fraction * X.shape[0])))
    val_idx, train_idx = order[:n_val], order[n_val:]
    if train_idx.size == 0:
        raise ValueError('no training rows left after the validation split')
    mean, scale = fit_scaler(X[train_idx])

    def tensor(a: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(a, dtype=torch.float32)

    z = tensor((X - mean) / scale)
    targets = {'v': tensor(y_v).unsqueeze(1), 'omega': tensor(y_omega).unsqueeze(1)}
    nets = {'v': build_v_network(), 'omega': build_omega_network()}
    losses = {'v': nn.L1Loss(), 'omega': nn.MSELoss()}
    optims = {name: torch.optim.Adam(net.parameters(), lr=lr) for name, net in nets.items()}
    stopping = EarlyStopping(nets, patience, epochs, progress, 'train planner')
    history = stopping.history

    previous_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    epoch = 0
    try:
        for epoch in range(1, epochs + 1):
            shuffled = train_idx[rng.permutation(train_idx.size)]
            sums = {'v': 0.0, 'omega': 0.0}
            for name, net in nets.items():
                net.train()
            for start in range(0, shuffled.size, batch_size):
                batch = torch.as_tensor(shuffled[start:start + batch_size])
                for name, net in nets.items():
                    optims[name].zero_grad()
                    loss = losses[name](net(z[batch]), targets[name][batch])
                    loss.backward()
                    optims[name].step()
                    sums[name] += loss.item() * batch.numel()
            with torch.no_grad():
                for name, net in nets.items():
                    net.eval()
                    val = float(losses[name](net(z[val_idx]), targets[name][val_idx]))
                    stopping.record(epoch, name, net, sums[name] / shuffled.size, val)
            if stopping.end_epoch(epoch):
                break
    finally:
        torch.set_num_threads(previous_threads)
        stopping.close()

    stopping.restore(nets)
    report = TrainingReport(
        seed=seed, rows_train=int(train_idx.size), rows_val=int(val_idx.size),
        epochs_run=epoch, best_epoch=stopping.best_epoch,
        train_loss=history['train'], val_loss=history['val'],
        loss_names={'v': 'mae', 'omega': 'mse'})
    training = {
        'dataset': dataset, 'rows': int(X.shape[0]), 'rows_train': report.rows_train,
        'rows_val': report.rows_val, 'seed': seed, 'epochs_max': epochs,
        'epochs_run': report.epochs_run, 'best_epoch': report.best_epoch,
        'batch_size': batch_size, 'optimizer': f'Adam(lr={lr})', 'patience': patience,
        'v_target_clip_m_s': v_max,
        'final_losses': {name: {'loss': report.loss_names[name],
                                'train': report.best_train_loss(name),
                                'val': report.best_val_loss(name)} for name in nets},
        'history': {name: {'train': report.train_loss[name], 'val': report.val_loss[name]}
                    for name in nets},
    }
    model = to_planner_model(nets['v'], nets['omega'], mean, scale, training,
                             v_max=v_max, omega_max=omega_max)
    return model, report


class EarlyStopping:
    """Per network: loss history, and the weights of the lowest validation loss so far.

    Training stops once no network improved for ``patience`` epochs; ``restore`` then loads
    each network's best weights (section 5.4's "loss converges", without over-fitting).
    """

    def __init__(self, nets: dict[str, nn.Module], patience: int, epochs: int,
                 progress: bool, description: str) -> None:
        self.patience = patience
        self.history: dict[str, dict[str, list[float]]] = {
            'train': {name: [] for name in nets}, 'val': {name: [] for name in nets}}
        self._best = {name: (math.inf, 0, _state(net)) for name, net in nets.items()}
        self._bar = None
        if progress:
            from tqdm import tqdm
            # disable=None: draw the bar on a terminal only, not into logs and pipes.
            self._bar = tqdm(total=epochs, desc=description, unit='epoch', leave=False,
                             disable=None)

    def record(self, epoch: int, name: str, net: nn.Module, train_loss: float,
               val_loss: float) -> None:
        self.history['train'][name].append(train_loss)
        self.history['val'][name].append(val_loss)
        if val_loss < self._best[name][0]:
            self._best[name] = (val_loss, epoch, _state(net))

    def end_epoch(self, epoch: int) -> bool:
        """Update the progress bar; True when every network stopped improving."""
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(v_val=f'{self.history["val"]["v"][-1]:.4f}',
                                  omega_val=f'{self.history["val"]["omega"][-1]:.5f}')
        return all(epoch - best_epoch >= self.patience
                   for _, best_epoch, _ in self._best.values())

    @property
    def best_epoch(self) -> dict[str, int]:
        return {name: best[1] for name, best in self._best.items()}

    def restore(self, nets: dict[str, nn.Module]) -> None:
        for name, net in nets.items():
            net.load_state_dict(self._best[name][2])

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _state(net: nn.Module) -> dict[str, torch.Tensor]:
    return {key: value.detach().clone() for key, value in net.state_dict().items()}


def source_revision() -> str:
    """The git commit of the follower_core source that runs (``+dirty`` with uncommitted
    changes), or ``unknown`` outside a git checkout: the version number alone does not say
    which code generated a model's data (docs/learning.md, "Reproducing the shipped model")."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(['git', '-C', str(here), 'rev-parse', 'HEAD'], check=True,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(['git', '-C', str(here), 'status', '--porcelain',
                                '--untracked-files=no'], check=True, capture_output=True,
                               text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return head + ('+dirty' if dirty else '')


def software_versions() -> dict[str, str]:
    """Versions recorded in a model file's training block, with the source's git revision."""
    return {'python': platform.python_version(), 'numpy': np.__version__,
            'torch': torch.__version__, 'follower_core': core_version,
            'follower_source': source_revision()}


def _export_network(net: nn.Sequential, loss: str, unit: str, clip_min: float,
                    clip_max: float) -> MLPNetwork:
    linears = [module for module in net if isinstance(module, nn.Linear)]
    modules = list(net)
    layers = []
    for linear in linears:
        position = modules.index(linear)
        follows = modules[position + 1] if position + 1 < len(modules) else None
        if follows is not None and not isinstance(follows, (nn.ReLU, nn.Linear)):
            raise ValueError(f'cannot export layer {type(follows).__name__}: only Linear and '
                             'ReLU are supported')
        activation = 'relu' if isinstance(follows, nn.ReLU) else 'linear'
        layers.append(DenseLayer(linear.weight.detach().double().numpy().copy(),
                                 linear.bias.detach().double().numpy().copy(), activation))
    return MLPNetwork(tuple(layers), unit, loss, clip_min, clip_max)


def to_planner_model(v_net: nn.Sequential, omega_net: nn.Sequential, mean: np.ndarray,
                     scale: np.ndarray, training: dict[str, Any] | None = None,
                     v_max: float = 1.0, omega_max: float = 4.0) -> PlannerModel:
    """Export torch networks and the scaler as a numpy PlannerModel (float32 weights exact)."""
    info = dict(training or {})
    info.setdefault('software', software_versions())
    info.setdefault('date', datetime.datetime.now(datetime.timezone.utc)
                    .isoformat(timespec='seconds'))
    return PlannerModel(
        mean, scale,
        _export_network(v_net, 'mae', OUTPUT_UNITS['v'], -v_max, v_max),
        _export_network(omega_net, 'mse', OUTPUT_UNITS['omega'], -omega_max, omega_max),
        info)


def to_torch_networks(model: PlannerModel) -> dict[str, nn.Sequential]:
    """Rebuild torch networks (float64) from a PlannerModel, e.g. for the torch backend."""
    nets = {}
    for name, network in model.networks.items():
        net = _mlp(tuple(network.layer_sizes)).double()
        linears = [module for module in net if isinstance(module, nn.Linear)]
        if [layer.activation for layer in network.layers] != \
                ['relu'] * (len(linears) - 1) + ['linear']:
            raise ValueError(f'network {name}: only ReLU hidden layers and a linear output '
                             'can be rebuilt in torch')
        with torch.no_grad():
            for linear, layer in zip(linears, network.layers):
                linear.weight.copy_(torch.as_tensor(layer.weight))
                linear.bias.copy_(torch.as_tensor(layer.bias))
        nets[name] = net.eval()
    return nets


class TorchPlanner:
    """The same predictions as PlannerModel, computed by torch (the node's "torch" backend)."""

    def __init__(self, model: PlannerModel) -> None:
        self.model = model
        self.nets = to_torch_networks(model)

    def predict_batch(self, X: np.ndarray) -> np.ndarray:
        """(N, 4) -> (N, 2) clipped [v, omega]; ValueError on bad shape or non-finite input."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURES) or not np.all(np.isfinite(X)):
            raise ValueError(f'planner inputs must be finite with shape (N, {len(FEATURES)}), '
                             f'got shape {X.shape}')
        z = torch.as_tensor(self.model.standardise(X))
        out = np.empty((X.shape[0], 2))
        with torch.no_grad():
            for column, name in enumerate(('v', 'omega')):
                net = self.model.networks[name]
                out[:, column] = np.clip(self.nets[name](z)[:, 0].numpy(), net.clip_min,
                                         net.clip_max)
        return out

    def predict(self, left_cm: float, right_cm: float, x_angle_px: float,
                close: float | bool) -> tuple[float, float]:
        """One planning step with torch: (v m/s, omega rad/s)."""
        v, omega = self.predict_batch(np.array([[left_cm, right_cm, x_angle_px,
                                                 float(close)]]))[0]
        return float(v), float(omega)
