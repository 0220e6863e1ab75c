"""A recurrent (LSTM) planner, the paper's future work (section 6), as numpy-only inference.

Section 6 proposes to "test the robot's performance using LSTMs instead of the standard neural
networks". The planner here keeps everything else of section 3.3 (Fig. 8): the same four
standardised inputs (left cm, right cm, x_angle px, close), the same two outputs (v m/s,
omega rad/s, REP 103), the same scaler convention (section 5.4) and, mirroring Tables 1 and 2,
two separate networks, one per output: the paper found that a single network predicting both
was inaccurate (section 3.3), and separate networks keep the different losses of eqs. 2 and 3
(MAE for v, MSE for omega) and their own early stopping, exactly as the MLPs are trained. Each
network is one LSTM layer (torch's ``nn.LSTM`` equations, gate order i, f, g, o) followed by a
linear head ``y = W h + b``.

Unlike the MLPs, the planner has a state (h, c per network) carried from one planning step to
the next; :class:`LSTMPlanner` holds it and ``reset()`` starts a new episode (zero state, as in
training). The model file is the MLP's JSON format (docs/planner.md) with ``kind: "lstm"``; see
docs/lstm.md for the keys. This module imports numpy only; training is in
:mod:`follower_core.recurrent_training`.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

# The MLP module's validators are reused so both kinds of file fail with the same messages.
from follower_core.planner_model import (FEATURE_NAMES, FEATURES, NETWORK_NAMES,
                                         ModelFormatError, _finite_array, _require,
                                         header_document, parse_guarded, parse_header,
                                         parse_output, read_model_document, save_document)

KIND_LSTM = 'lstm'
GATES = ('i', 'f', 'g', 'o')          # torch's gate order in weight_ih / weight_hh rows


def _sigmoid(x: np.ndarray) -> np.ndarray:
    """Logistic function via tanh: no overflow warnings for large |x|, exact to ~1 ulp."""
    return 0.5 * (1.0 + np.tanh(0.5 * x))


@dataclasses.dataclass(frozen=True)
class LSTMNetwork:
    """One LSTM layer plus a linear head with one output, its loss and its output clip.

    Weights in torch's ``nn.LSTM`` layout: ``weight_ih`` (4H, 4), ``weight_hh`` (4H, H),
    ``bias_ih`` and ``bias_hh`` (4H,), rows grouped by gate i, f, g, o; ``head_weight`` (1, H),
    ``head_bias`` (1,).
    """

    weight_ih: np.ndarray
    weight_hh: np.ndarray
    bias_ih: np.ndarray
    bias_hh: np.ndarray
    head_weight: np.ndarray
    head_bias: np.ndarray
    output_unit: str
    loss: str                       # 'mae' (eq. 2) or 'mse' (eq. 3)
    clip_min: float
    clip_max: float

    @property
    def hidden_size(self) -> int:
        return int(self.weight_hh.shape[1])

    def zero_state(self, batch: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(h, c), each (batch, H): the state at the start of an episode."""
        return np.zeros((batch, self.hidden_size)), np.zeros((batch, self.hidden_size))

    def cell(self, z: np.ndarray, h: np.ndarray, c: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One time step for standardised inputs z (B, 4): (raw output (B,), new h, new c).

        The LSTM equations as torch implements them:
        i, f, o = sigmoid(.), g = tanh(.) of W_ih z + b_ih + W_hh h + b_hh;
        c' = f * c + i * g; h' = o * tanh(c'); output = W_head h' + b_head.
        """
        gates = z @ self.weight_ih.T + self.bias_ih + h @ self.weight_hh.T + self.bias_hh
        i, f, g, o = np.split(gates, 4, axis=1)
        c = _sigmoid(f) * c + _sigmoid(i) * np.tanh(g)
        h = _sigmoid(o) * np.tanh(c)
        return (h @ self.head_weight.T + self.head_bias)[:, 0], h, c

    def forward(self, Z: np.ndarray) -> np.ndarray:
        """Raw outputs (B, T) for standardised sequences Z (B, T, 4) from the zero state."""
        h, c = self.zero_state(Z.shape[0])
        out = np.empty(Z.shape[:2])
        for t in range(Z.shape[1]):
            out[:, t], h, c = self.cell(Z[:, t], h, c)
        return out


class LSTMPlannerModel:
    """Scaler plus the v and omega LSTM networks; stateless (the state lives in LSTMPlanner)."""

    kind = KIND_LSTM

    def __init__(self, mean: np.ndarray, scale: np.ndarray, v_network: LSTMNetwork,
                 omega_network: LSTMNetwork, time_step: float,
                 training: dict[str, Any] | None = None) -> None:
        self.mean = np.asarray(mean, dtype=np.float64).reshape(len(FEATURES))
        self.scale = np.asarray(scale, dtype=np.float64).reshape(len(FEATURES))
        self.networks: dict[str, LSTMNetwork] = {'v': v_network, 'omega': omega_network}
        self.time_step = float(time_step)
        self.training: dict[str, Any] = dict(training or {})
        _parse(self.to_dict(), source='LSTMPlannerModel')

    def standardise(self, X: np.ndarray) -> np.ndarray:
        """(X - mean) / scale, as sklearn's StandardScaler.transform (section 5.4)."""
        return (X - self.mean) / self.scale

    def predict_sequences(self, X: np.ndarray) -> np.ndarray:
        """Whole episodes from the zero state: (B, T, 4) or (T, 4) -> (B, T, 2) or (T, 2).

        The outputs are clipped to each network's limits. ValueError for a wrong shape or a
        non-finite input (the caller decides the safe fallback).
        """
        X = np.asarray(X, dtype=np.float64)
        single = X.ndim == 2
        if single:
            X = X[None]
        if X.ndim != 3 or X.shape[2] != len(FEATURES):
            raise ValueError(f'LSTM planner sequences must have shape (B, T, {len(FEATURES)}) '
                             f'or (T, {len(FEATURES)}), got {X.shape}')
        _check_finite(X)
        Z = self.standardise(X)
        out = np.empty(X.shape[:2] + (2,))
        for column, name in enumerate(NETWORK_NAMES):
            net = self.networks[name]
            out[..., column] = np.clip(net.forward(Z), net.clip_min, net.clip_max)
        return out[0] if single else out

    # -- file format --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON document of this model (keys in docs/lstm.md)."""
        return {
            **header_document(KIND_LSTM, self.mean, self.scale),
            'time_step': self.time_step,
            'networks': {name: _network_to_dict(net) for name, net in self.networks.items()},
            'training': self.training,
        }

    def save(self, path: str | Path) -> None:
        """Write the model as indented JSON (atomically: a temporary file, then rename)."""
        save_document(self.to_dict(), path)

    @classmethod
    def from_dict(cls, data: Any, source: str = '<dict>') -> LSTMPlannerModel:
        """Build a model from a parsed JSON document; ModelFormatError on any problem."""
        mean, scale, networks, time_step, training = parse_guarded(_parse, data, source)
        return cls(mean, scale, networks['v'], networks['omega'], time_step, training)

    @classmethod
    def load(cls, path: str | Path) -> LSTMPlannerModel:
        """Read and validate a model file; ModelFormatError naming the problem."""
        return cls.from_dict(read_model_document(path), source=str(path))


class LSTMPlanner:
    """The running recurrent planner: one ``step`` per planning time step, ``reset`` per episode.

    ``step`` must be called every ``model.time_step`` seconds (the rate it was trained at);
    the caller resets it whenever the sequence of inputs is broken (stale inputs, a model
    error), since a state built on old inputs would steer on a world that no longer exists.
    """

    kind = KIND_LSTM

    def __init__(self, model: LSTMPlannerModel) -> None:
        self.model = model
        self.reset()

    def reset(self) -> None:
        """Back to the zero state of an episode start."""
        self._state = {name: net.zero_state() for name, net in self.model.networks.items()}

    def step(self, features: np.ndarray) -> tuple[float, float]:
        """(v m/s, omega rad/s) for one input row [left cm, right cm, x_angle px, close].

        ValueError (and no state change) for a wrong size or a non-finite input.
        """
        x = np.asarray(features, dtype=np.float64)
        if x.shape != (len(FEATURES),):
            raise ValueError(f'planner inputs must be {len(FEATURES)} values in the order '
                             f'{list(FEATURE_NAMES)}, got shape {x.shape}')
        _check_finite(x[None, None])
        z = self.model.standardise(x)[None]
        out = []
        for name in NETWORK_NAMES:
            net = self.model.networks[name]
            y, h, c = net.cell(z, *self._state[name])
            self._state[name] = (h, c)
            out.append(float(np.clip(y[0], net.clip_min, net.clip_max)))
        return out[0], out[1]


def _check_finite(X: np.ndarray) -> None:
    bad = ~np.isfinite(X)
    if bad.any():
        batch, t, col = np.argwhere(bad)[0]
        raise ValueError(f'planner input {FEATURE_NAMES[col]} is not finite '
                         f'({X[batch, t, col]!r}, sequence {batch}, step {t})')


def _network_to_dict(net: LSTMNetwork) -> dict[str, Any]:
    return {
        'type': 'lstm',
        'input_size': len(FEATURES),
        'hidden_size': net.hidden_size,
        'gate_order': list(GATES),
        'weight_ih': net.weight_ih.tolist(), 'weight_hh': net.weight_hh.tolist(),
        'bias_ih': net.bias_ih.tolist(), 'bias_hh': net.bias_hh.tolist(),
        'head': {'weight': net.head_weight.tolist(), 'bias': net.head_bias.tolist()},
        'loss': net.loss,
        'output': {'unit': net.output_unit},
        'clip': {'min': float(net.clip_min), 'max': float(net.clip_max)},
    }


def _parse(data: Any, source: str) -> tuple[np.ndarray, np.ndarray, dict[str, LSTMNetwork],
                                            float, dict[str, Any]]:
    """Validate an LSTM model document; return (mean, scale, networks, time_step, training)."""
    mean, scale = parse_header(data, source, KIND_LSTM)
    time_step = _require(data, 'time_step', source, (int, float))
    if not (math.isfinite(time_step) and time_step > 0):
        raise ModelFormatError(f'{source}: time_step must be a positive number of seconds, '
                               f'got {time_step}')
    networks_doc = _require(data, 'networks', source, dict)
    networks = {}
    for name in NETWORK_NAMES:
        if name not in networks_doc:
            raise ModelFormatError(f'{source}: missing network {name!r} in networks')
        networks[name] = _parse_network(networks_doc[name], name, f'{source}: networks.{name}')
    training = _require(data, 'training', source, dict)
    return mean, scale, networks, float(time_step), training


def _parse_network(doc: Any, name: str, where: str) -> LSTMNetwork:
    kind = _require(doc, 'type', where, str)
    if kind != 'lstm':
        raise ModelFormatError(f'{where}.type is {kind!r}, expected "lstm"')
    inputs = _require(doc, 'input_size', where, int)
    if inputs != len(FEATURES):
        raise ModelFormatError(f'{where}.input_size is {inputs}, expected {len(FEATURES)}')
    hidden = _require(doc, 'hidden_size', where, int)
    if hidden < 1:
        raise ModelFormatError(f'{where}.hidden_size must be >= 1, got {hidden}')
    order = _require(doc, 'gate_order', where, list)
    if order != list(GATES):
        raise ModelFormatError(f'{where}.gate_order is {order}, expected {list(GATES)} '
                               "(torch's nn.LSTM)")
    arrays = {
        'weight_ih': (4 * hidden, inputs), 'weight_hh': (4 * hidden, hidden),
        'bias_ih': (4 * hidden,), 'bias_hh': (4 * hidden,)}
    values = {key: _finite_array(_require(doc, key, where, list), shape, f'{where}.{key}')
              for key, shape in arrays.items()}
    head = _require(doc, 'head', where, dict)
    head_weight = _finite_array(_require(head, 'weight', f'{where}.head', list), (1, hidden),
                                f'{where}.head.weight')
    head_bias = _finite_array(_require(head, 'bias', f'{where}.head', list), (1,),
                              f'{where}.head.bias')
    unit, loss, low, high = parse_output(doc, where, name)
    return LSTMNetwork(values['weight_ih'], values['weight_hh'], values['bias_ih'],
                       values['bias_hh'], head_weight, head_bias, unit, loss, float(low),
                       float(high))
