"""The planner networks of section 3.3 (Fig. 8, Tables 1 and 2) as a numpy-only inference path.

A :class:`PlannerModel` holds the input standardisation (sklearn's ``StandardScaler``, section
5.4) and two multilayer perceptrons: one for the linear velocity v (Table 1: 4-6-6-1, ReLU,
ReLU, linear) and one for the angular velocity omega (Table 2: 4-6-8-1). It is stored in one
human-readable JSON file (no pickle) that also records how it was made; see ``docs/planner.md``
for every key. This module imports numpy only, never torch, so a robot that only runs the
planner does not pay for a deep-learning framework; training lives in
:mod:`follower_core.learning`.

The inputs are in the paper's order (section 3.3): left sonar distance (cm, section 5.1), right
sonar distance (cm), x_angle (px, 0..320, section 5.3) and the close flag (1 red circle, 0
green, section 3.2). The outputs are v (m/s) and omega (rad/s, counter-clockwise positive as in
REP 103; the paper does not give a sign convention).
"""
from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

FORMAT_NAME = 'follower_planner_model'
FORMAT_VERSION = 1
KIND_MLP = 'mlp'

# (name, unit, description) in the order the networks take them (section 3.3, Fig. 8).
FEATURES: tuple[tuple[str, str, str], ...] = (
    ('left_distance', 'cm', 'left sonar (sensor 1) obstacle distance, 2..400'),
    ('right_distance', 'cm', 'right sonar (sensor 2) obstacle distance, 2..400'),
    ('x_angle', 'px', 'horizontal ball centre in the 320-px frame, 0..320'),
    ('close', '1', 'ball close flag: 1 red circle (close), 0 green (far)'),
)
FEATURE_NAMES: tuple[str, ...] = tuple(name for name, _, _ in FEATURES)
NETWORK_NAMES: tuple[str, ...] = ('v', 'omega')
OUTPUT_UNITS: dict[str, str] = {'v': 'm/s', 'omega': 'rad/s'}
ACTIVATIONS: tuple[str, ...] = ('relu', 'linear')
_T = TypeVar('_T')


class ModelFormatError(ValueError):
    """A planner model file is unreadable or inconsistent; the message names the problem.

    The message is always one line (a command prints it as is and exits 1).
    """

    def __init__(self, message: object) -> None:
        super().__init__(' '.join(str(message).split()))


# What a validator can raise on a document of unexpected shape beyond its own checks (e.g. an
# integer too large for a float, a list where a number belongs): reported as ModelFormatError.
_MALFORMED = (TypeError, ValueError, OverflowError, KeyError, IndexError, AttributeError,
              RecursionError, MemoryError)


def parse_guarded(parse: Callable[[Any, str], _T], data: Any, source: str) -> _T:
    """``parse(data, source)``, with any failure on a malformed document a ModelFormatError."""
    try:
        return parse(data, source)
    except ModelFormatError:
        raise
    except _MALFORMED as error:
        raise ModelFormatError(f'{source}: malformed model file '
                               f'({type(error).__name__}: {error})') from None


@dataclasses.dataclass(frozen=True)
class DenseLayer:
    """One fully connected layer: ``activation(x @ weight.T + bias)`` (torch's layout)."""

    weight: np.ndarray      # (out, in)
    bias: np.ndarray        # (out,)
    activation: str         # 'relu' or 'linear'


@dataclasses.dataclass(frozen=True)
class MLPNetwork:
    """A multilayer perceptron with one output, its training loss and its output clip limits."""

    layers: tuple[DenseLayer, ...]
    output_unit: str
    loss: str                       # 'mae' (eq. 2) or 'mse' (eq. 3), recorded for the reader
    clip_min: float
    clip_max: float

    @property
    def layer_sizes(self) -> list[int]:
        """Neurons per layer, input first (e.g. [4, 6, 6, 1] for Table 1)."""
        return [int(self.layers[0].weight.shape[1])] + [int(lyr.bias.shape[0])
                                                        for lyr in self.layers]

    @property
    def activations(self) -> list[str]:
        """Activation of every non-input layer (e.g. ['relu', 'relu', 'linear'])."""
        return [lyr.activation for lyr in self.layers]

    def forward(self, z: np.ndarray) -> np.ndarray:
        """Raw network output (N,) for standardised inputs z (N, 4), before clipping."""
        h = z
        for layer in self.layers:
            h = h @ layer.weight.T + layer.bias
            if layer.activation == 'relu':
                h = np.maximum(h, 0.0)
        return h[:, 0]


class PlannerModel:
    """Scaler plus the v and omega networks (section 3.3); predicts (v, omega) from 4 inputs."""

    kind = KIND_MLP

    def __init__(self, mean: np.ndarray, scale: np.ndarray, v_network: MLPNetwork,
                 omega_network: MLPNetwork, training: dict[str, Any] | None = None) -> None:
        self.mean = np.asarray(mean, dtype=np.float64).reshape(len(FEATURES))
        self.scale = np.asarray(scale, dtype=np.float64).reshape(len(FEATURES))
        self.networks: dict[str, MLPNetwork] = {'v': v_network, 'omega': omega_network}
        self.training: dict[str, Any] = dict(training or {})
        # Reuse the file validation so a hand-built model obeys the same rules as a loaded one.
        _parse(self.to_dict(), source='PlannerModel')

    # -- inference ----------------------------------------------------------------------------
    def standardise(self, X: np.ndarray) -> np.ndarray:
        """(X - mean) / scale, as sklearn's StandardScaler.transform (section 5.4)."""
        return (X - self.mean) / self.scale

    def predict_batch(self, X: np.ndarray) -> np.ndarray:
        """(N, 4) inputs in FEATURES order -> (N, 2) clipped [v m/s, omega rad/s].

        Raises ValueError for a wrong shape or non-finite inputs: the caller (the planner
        node) decides the safe fallback, this function never returns garbage.
        """
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURES):
            raise ValueError(f'planner inputs must have shape (N, {len(FEATURES)}) in the order '
                             f'{list(FEATURE_NAMES)}, got shape {X.shape}')
        bad = ~np.isfinite(X)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise ValueError(f'planner input {FEATURE_NAMES[col]} is not finite '
                             f'({X[row, col]!r}, row {row})')
        z = self.standardise(X)
        out = np.empty((X.shape[0], 2))
        for column, name in enumerate(NETWORK_NAMES):
            net = self.networks[name]
            out[:, column] = np.clip(net.forward(z), net.clip_min, net.clip_max)
        return out

    def predict(self, left_cm: float, right_cm: float, x_angle_px: float,
                close: float | bool) -> tuple[float, float]:
        """One planning step (Fig. 8): (v m/s, omega rad/s) for the four inputs."""
        v, omega = self.predict_batch(np.array([[left_cm, right_cm, x_angle_px,
                                                 float(close)]], dtype=np.float64))[0]
        return float(v), float(omega)

    # -- file format --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON document of this model (format described in docs/planner.md)."""
        return {
            **header_document(KIND_MLP, self.mean, self.scale),
            'networks': {name: _network_to_dict(net) for name, net in self.networks.items()},
            'training': self.training,
        }

    def save(self, path: str | Path) -> None:
        """Write the model as indented JSON (atomically: a temporary file, then rename)."""
        save_document(self.to_dict(), path)

    @classmethod
    def from_dict(cls, data: Any, source: str = '<dict>') -> PlannerModel:
        """Build a model from a parsed JSON document; raise ModelFormatError on any problem."""
        mean, scale, networks, training = parse_guarded(_parse, data, source)
        return cls(mean, scale, networks['v'], networks['omega'], training)

    @classmethod
    def load(cls, path: str | Path) -> PlannerModel:
        """Read and validate a model file; raise ModelFormatError naming the problem."""
        return cls.from_dict(read_model_document(path), source=str(path))


def _network_to_dict(net: MLPNetwork) -> dict[str, Any]:
    return {
        'layer_sizes': net.layer_sizes,
        'activations': net.activations,
        'layers': [{'weight': lyr.weight.tolist(), 'bias': lyr.bias.tolist()}
                   for lyr in net.layers],
        'loss': net.loss,
        'output': {'unit': net.output_unit},
        'clip': {'min': float(net.clip_min), 'max': float(net.clip_max)},
    }


def _require(mapping: Any, key: str, where: str, kind: type | tuple[type, ...]) -> Any:
    if not isinstance(mapping, dict):
        raise ModelFormatError(f'{where} must be a JSON object')
    if key not in mapping:
        raise ModelFormatError(f'{where}: missing key {key!r}')
    value = mapping[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        names = kind.__name__ if isinstance(kind, type) else '/'.join(k.__name__ for k in kind)
        raise ModelFormatError(f'{where}.{key} must be {names}, got {type(value).__name__}')
    return value


def _finite_array(value: Any, shape: tuple[int, ...], where: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ModelFormatError(f'{where} is not a numeric array: {error}') from error
    if array.shape != shape:
        raise ModelFormatError(f'{where} has shape {array.shape}, expected {shape}')
    if not np.all(np.isfinite(array)):
        raise ModelFormatError(f'{where} contains non-finite values (NaN or inf)')
    return array


def header_document(kind: str, mean: np.ndarray, scale: np.ndarray) -> dict[str, Any]:
    """The keys every planner model file starts with (format, version, kind, features, scaler)."""
    return {
        'format': FORMAT_NAME,
        'version': FORMAT_VERSION,
        'kind': kind,
        'features': [{'name': n, 'unit': u, 'description': d} for n, u, d in FEATURES],
        'scaler': {'type': 'standard', 'mean': np.asarray(mean).tolist(),
                   'scale': np.asarray(scale).tolist()},
    }


def save_document(document: dict[str, Any], path: str | Path) -> None:
    """Write a model document as indented JSON, atomically (a temporary file, then rename)."""
    path = Path(path)
    text = json.dumps(document, indent=1, allow_nan=False)
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_text(text + '\n', encoding='utf-8')
    tmp.replace(path)


def read_model_document(path: str | Path) -> Any:
    """The parsed JSON of a model file of any kind; ModelFormatError if unreadable or not JSON.

    NaN/Infinity literals parse here; the validators then name where they are.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as error:
        raise ModelFormatError(f'{path}: cannot read the model file: {error}') from None
    try:
        return json.loads(text)
    except RecursionError:
        # json's C decoder recurses per nesting level: 100000 levels exhaust the stack.
        raise ModelFormatError(f'{path}: not a model file: JSON nested too deeply') from None
    except ValueError as error:     # JSONDecodeError, or an integer of more than 4300 digits
        raise ModelFormatError(f'{path}: not valid JSON: {error}') from None


def parse_output(doc: dict, where: str, name: str) -> tuple[str, str, float, float]:
    """A network's shared tail (loss, output unit, clip): (unit, loss, clip_min, clip_max)."""
    loss = _require(doc, 'loss', where, str)
    output = _require(doc, 'output', where, dict)
    unit = _require(output, 'unit', f'{where}.output', str)
    if unit != OUTPUT_UNITS[name]:
        raise ModelFormatError(f'{where}.output.unit is {unit!r}, expected '
                               f'{OUTPUT_UNITS[name]!r}')
    clip = _require(doc, 'clip', where, dict)
    low = _require(clip, 'min', f'{where}.clip', (int, float))
    high = _require(clip, 'max', f'{where}.clip', (int, float))
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ModelFormatError(f'{where}.clip must be finite with min < max, got [{low}, {high}]')
    return unit, loss, float(low), float(high)


def parse_header(data: Any, source: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Validate what every planner model file shares (format, version, kind, features, scaler).

    Returns the scaler's (mean, scale); raises ModelFormatError naming the problem.
    """
    if not isinstance(data, dict):
        raise ModelFormatError(f'{source}: the model file must hold a JSON object')
    fmt = _require(data, 'format', source, str)
    if fmt != FORMAT_NAME:
        raise ModelFormatError(f'{source}: format is {fmt!r}, expected {FORMAT_NAME!r}')
    version = _require(data, 'version', source, int)
    if version != FORMAT_VERSION:
        raise ModelFormatError(f'{source}: unsupported format version {version} '
                               f'(this code reads version {FORMAT_VERSION})')
    found_kind = _require(data, 'kind', source, str)
    if found_kind != kind:
        raise ModelFormatError(f'{source}: model kind is {found_kind!r}, expected {kind!r}')
    features = _require(data, 'features', source, list)
    got = [(f.get('name'), f.get('unit')) if isinstance(f, dict) else f for f in features]
    want = [(name, unit) for name, unit, _ in FEATURES]
    if got != want:
        raise ModelFormatError(f'{source}: wrong feature order or units {got}, expected {want}')
    scaler = _require(data, 'scaler', source, dict)
    if scaler.get('type') != 'standard':
        raise ModelFormatError(f'{source}: scaler.type must be "standard", '
                               f'got {scaler.get("type")!r}')
    n = len(FEATURES)
    mean = _finite_array(_require(scaler, 'mean', f'{source}: scaler', list), (n,),
                         f'{source}: scaler.mean')
    scale = _finite_array(_require(scaler, 'scale', f'{source}: scaler', list), (n,),
                          f'{source}: scaler.scale')
    if np.any(scale <= 0):
        raise ModelFormatError(f'{source}: scaler.scale must be positive, got {scale.tolist()}')
    return mean, scale


def _parse(data: Any, source: str) -> tuple[np.ndarray, np.ndarray, dict[str, MLPNetwork],
                                            dict[str, Any]]:
    """Validate a model document; return (mean, scale, networks, training)."""
    mean, scale = parse_header(data, source, KIND_MLP)
    networks_doc = _require(data, 'networks', source, dict)
    networks = {}
    for name in NETWORK_NAMES:
        if name not in networks_doc:
            raise ModelFormatError(f'{source}: missing network {name!r} in networks')
        networks[name] = _parse_network(networks_doc[name], name, f'{source}: networks.{name}')
    training = _require(data, 'training', source, dict)
    return mean, scale, networks, training


def _parse_network(doc: Any, name: str, where: str) -> MLPNetwork:
    sizes = _require(doc, 'layer_sizes', where, list)
    if len(sizes) < 2 or not all(isinstance(s, int) and not isinstance(s, bool) and s > 0
                                 for s in sizes):
        raise ModelFormatError(f'{where}.layer_sizes must be positive integers, got {sizes}')
    if sizes[0] != len(FEATURES) or sizes[-1] != 1:
        raise ModelFormatError(f'{where}.layer_sizes must start with {len(FEATURES)} inputs and '
                               f'end with 1 output, got {sizes}')
    activations = _require(doc, 'activations', where, list)
    if len(activations) != len(sizes) - 1:
        raise ModelFormatError(f'{where}.activations has {len(activations)} entries for '
                               f'{len(sizes) - 1} layers')
    for activation in activations:
        if activation not in ACTIVATIONS:
            raise ModelFormatError(f'{where}: unknown activation {activation!r} '
                                   f'(supported: {list(ACTIVATIONS)})')
    layers_doc = _require(doc, 'layers', where, list)
    if len(layers_doc) != len(sizes) - 1:
        raise ModelFormatError(f'{where}.layers has {len(layers_doc)} entries, layer_sizes '
                               f'{sizes} needs {len(sizes) - 1}')
    layers = []
    for index, (layer_doc, activation) in enumerate(zip(layers_doc, activations)):
        at = f'{where}.layers[{index}]'
        weight = _finite_array(_require(layer_doc, 'weight', at, list),
                               (sizes[index + 1], sizes[index]), f'{at}.weight')
        bias = _finite_array(_require(layer_doc, 'bias', at, list), (sizes[index + 1],),
                             f'{at}.bias')
        layers.append(DenseLayer(weight, bias, activation))
    unit, loss, low, high = parse_output(doc, where, name)
    return MLPNetwork(tuple(layers), unit, loss, float(low), float(high))
