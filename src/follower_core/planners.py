"""One interface for both planner kinds: ``load_planner(path)`` -> ``reset()``, ``step(x)``.

The planner node (section 3.3, Fig. 8: four inputs -> v, omega every time step) should not care
whether the model file holds the paper's two MLPs (Tables 1 and 2, ``kind: "mlp"``) or the
recurrent planner of its future work (section 6, ``kind: "lstm"``). Both are wrapped in an
object with ``kind``, ``model``, ``reset()`` (start of an episode; the MLP has no memory, so it
does nothing) and ``step(features) -> (v, omega)``. numpy only.
"""
from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from follower_core.planner_model import (FEATURES, KIND_MLP, ModelFormatError, PlannerModel,
                                         read_model_document)
from follower_core.recurrent import KIND_LSTM, LSTMPlanner, LSTMPlannerModel

KINDS = (KIND_MLP, KIND_LSTM)


class Planner(Protocol):
    """What the planner node drives: a stepping (v, omega) predictor."""

    kind: str

    def reset(self) -> None: ...

    def step(self, features: np.ndarray) -> tuple[float, float]: ...


class MLPPlanner:
    """The Tables 1/2 MLPs behind the stepping interface; history is ignored (no state)."""

    kind = KIND_MLP

    def __init__(self, model: PlannerModel, predictor: object | None = None) -> None:
        self.model = model
        # Any object with predict(left, right, x_angle, close), e.g. the torch TorchPlanner.
        self.predictor = predictor if predictor is not None else model

    def reset(self) -> None:
        """Nothing to forget: each MLP step depends on the current inputs only."""

    def step(self, features: np.ndarray) -> tuple[float, float]:
        """(v m/s, omega rad/s) for [left cm, right cm, x_angle px, close]; ValueError if bad."""
        x = np.asarray(features, dtype=np.float64)
        if x.shape != (len(FEATURES),):
            raise ValueError(f'planner inputs must be {len(FEATURES)} values, got shape '
                             f'{x.shape}')
        return self.predictor.predict(*x)


def rest_when_close(features: np.ndarray, command: tuple[float, float]) -> tuple[float, float]:
    """Section 3.2: "the robot falls into a state of rest irrespective of the x_angle if the
    object is close", i.e. while the circle is red.

    The paper states this as a rule of the method, not only as something the networks learn; a
    network trained on closed-loop demonstrations rarely sees the red circle together with,
    say, both sonars at 4 m, and may creep there. The planner node and the closed-loop runner
    apply it after the network (parameter ``rest_when_close``).
    """
    return (0.0, 0.0) if features[3] >= 0.5 else command


def model_kind(path: str | Path) -> str:
    """The ``kind`` of a model file ('mlp' or 'lstm'); ModelFormatError if unreadable."""
    data = read_model_document(path)
    kind = data.get('kind') if isinstance(data, dict) else None
    if kind is None:
        raise ModelFormatError(f'{path}: missing key \'kind\'')
    if kind not in KINDS:
        raise ModelFormatError(f'{path}: unknown model kind {kind!r} (supported: '
                               f'{list(KINDS)})')
    return kind


def load_planner(path: str | Path, expected_kind: str = 'auto') -> MLPPlanner | LSTMPlanner:
    """Load a model file of either kind as a stepping planner.

    ``expected_kind`` 'auto' takes the file's kind; 'mlp' or 'lstm' also checks that the file
    holds that kind. ModelFormatError names any problem with the file; ValueError an unknown
    ``expected_kind``.
    """
    if expected_kind not in ('auto',) + KINDS:
        raise ValueError(f'planner kind must be "auto", "mlp" or "lstm", got {expected_kind!r}')
    kind = model_kind(path)
    if expected_kind != 'auto' and kind != expected_kind:
        raise ModelFormatError(f'{path}: holds a {kind!r} model, but a {expected_kind!r} '
                               'model was asked for')
    if kind == KIND_MLP:
        return MLPPlanner(PlannerModel.load(path))
    return LSTMPlanner(LSTMPlannerModel.load(path))
