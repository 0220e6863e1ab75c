"""Demonstration datasets: closed-loop episodes -> the section 5.2 CSV, and back, with ids.

The paper records ``[left distance, right distance, x_angle, close, v, omega]`` every time step
while a person drives (section 5.2). Simulated demonstrations are written in exactly the CSV of
:mod:`follower_core.recording` (so the recorder's files and these are interchangeable), with the
demonstrator's clean label as (v, omega). Every row belongs to an episode: the sidecar JSON
holds an ``episodes`` table (id, scenario, seed, DAgger round, driver, first row, row count)
whose rows are contiguous and in step order, so :func:`load_dataset` gives every row an
episode id and a step index and sequences (e.g. for a recurrent planner) can be cut from it.
A CSV without that table (e.g. from the ``recorder`` node) is one episode.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from follower_core.demonstrator import DemonstratorParams, demonstrate_batch

from follower_core.recording import (DemonstrationWriter, read_demonstrations, read_metadata)


@dataclasses.dataclass
class Dataset:
    """Rows of planner inputs and labels with their episode id and step index."""

    X: np.ndarray          # (N, 4) [left cm, right cm, x_angle px, close]
    y: np.ndarray          # (N, 2) [v m/s, omega rad/s]
    episode: np.ndarray    # (N,) int episode id (unique across concatenated files)
    step: np.ndarray       # (N,) int step index within the episode (0, 1, ...)
    sources: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    # episodes that are no time series (coverage rows): sequences() leaves them out
    unordered: frozenset[int] = frozenset()

    @property
    def rows(self) -> int:
        """Number of rows."""
        return int(self.X.shape[0])

    def sequences(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(X, y) of every episode in step order, e.g. for training a recurrent planner."""
        out = []
        for episode_id in np.unique(self.episode):
            if int(episode_id) in self.unordered:
                continue
            rows = np.nonzero(self.episode == episode_id)[0]
            rows = rows[np.argsort(self.step[rows], kind='stable')]
            out.append((self.X[rows], self.y[rows]))
        return out


def episode_rows(episode: Any) -> tuple[np.ndarray, np.ndarray]:
    """(X, y) rows of a closed-loop Episode that can go into a dataset.

    Steps without features (stale inputs: the planner did not plan) or without a label are
    dropped; the label is the labeler's (the demonstrator's) answer, never the noisy command.
    """
    keep = np.all(np.isfinite(episode.features), axis=1) & \
        np.all(np.isfinite(episode.labels), axis=1)
    return episode.features[keep], episode.labels[keep]


class DatasetWriter:
    """Write episodes into a recording CSV and keep the episode table for the sidecar."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.episodes: list[dict[str, Any]] = []
        self.rows = 0
        self._rows: list[np.ndarray] = []

    def add(self, X: np.ndarray, y: np.ndarray, **info: Any) -> None:
        """Append one episode's rows with its description (scenario, seed, round, driver)."""
        X = np.asarray(X, dtype=np.float64).reshape(-1, 4)
        y = np.asarray(y, dtype=np.float64).reshape(-1, 2)
        if X.shape[0] != y.shape[0]:
            raise ValueError(f'episode has {X.shape[0]} input rows but {y.shape[0]} labels')
        if X.shape[0] == 0:
            return
        self.episodes.append({'id': len(self.episodes), 'first_row': self.rows,
                              'rows': int(X.shape[0]), **info})
        self._rows.append(np.hstack([X, y]))
        self.rows += int(X.shape[0])

    def write(self, metadata: dict[str, Any]) -> Path:
        """Write the CSV and its sidecar (metadata plus the episode table)."""
        meta = dict(metadata)
        meta['episodes'] = self.episodes
        meta['rows'] = self.rows
        with DemonstrationWriter(self.path, meta) as writer:
            for block in self._rows:
                writer.write_many(block.tolist())
        return self.path


def load_dataset(paths: str | Path | Sequence[str | Path]) -> Dataset:
    """Read one or more demonstration CSVs (recorder or generate_dataset) into a Dataset.

    Episode ids are renumbered so they stay unique across files. A sidecar whose episode table
    does not cover the file's rows exactly raises ValueError naming the file.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    if not paths:
        raise ValueError('no demonstration CSV given')
    blocks, episodes, steps, sources = [], [], [], []
    unordered: set[int] = set()
    next_id = 0
    for path in paths:
        data = read_demonstrations(path)
        meta = read_metadata(path)
        table = meta.get('episodes') or [{'id': 0, 'first_row': 0, 'rows': data.shape[0]}]
        ids = np.full(data.shape[0], -1, dtype=np.int64)
        index = np.zeros(data.shape[0], dtype=np.int64)
        for entry in table:
            first, count = int(entry['first_row']), int(entry['rows'])
            if first < 0 or count < 0 or first + count > data.shape[0]:
                raise ValueError(f'{path}: episode table entry {entry.get("id")} covers rows '
                                 f'{first}..{first + count - 1} of a file with '
                                 f'{data.shape[0]} rows')
            ids[first:first + count] = next_id
            index[first:first + count] = np.arange(count)
            if entry.get('sequence') is False:
                unordered.add(next_id)
            next_id += 1
        if np.any(ids < 0):
            raise ValueError(f'{path}: {int(np.sum(ids < 0))} rows belong to no episode of the '
                             'sidecar table')
        blocks.append(data)
        episodes.append(ids)
        steps.append(index)
        sources.append({'path': str(path), 'rows': int(data.shape[0]),
                        'episodes': len(table), 'metadata': meta})
    data = np.concatenate(blocks)
    return Dataset(X=data[:, :4], y=data[:, 4:6], episode=np.concatenate(episodes),
                   step=np.concatenate(steps), sources=sources, unordered=frozenset(unordered))


def concatenate(datasets: Iterable[Dataset]) -> Dataset:
    """Aggregate datasets (DAgger's D <- D u D_i), keeping episode ids unique."""
    datasets = list(datasets)
    offset = 0
    parts = []
    unordered: set[int] = set()
    for dataset in datasets:
        parts.append(dataset.episode + offset)
        unordered.update(offset + episode for episode in dataset.unordered)
        offset += int(dataset.episode.max()) + 1 if dataset.rows else 0
    return Dataset(X=np.concatenate([d.X for d in datasets]),
                   y=np.concatenate([d.y for d in datasets]),
                   episode=np.concatenate(parts),
                   step=np.concatenate([d.step for d in datasets]),
                   sources=[s for d in datasets for s in d.sources],
                   unordered=frozenset(unordered))


def coverage_rows(count: int, seed: int,
                  params: DemonstratorParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Inputs sampled over the whole input box, labelled by the demonstrator (section 5.2).

    Closed-loop demonstrations visit only the states the demonstrator's own driving leads to:
    the close flag, for instance, comes almost only with the walls 1-3 m away, so a network
    never learns that a red circle means rest (section 3.2) whatever the sonars read, and says
    v = 0.1 m/s with both sonars at 4 m. These rows are what a person would answer if asked
    what to do in any state: sonar distances log-uniform over the HC-SR04's 2-400 cm (each
    side on its own, one in five rows with both far), x_angle uniform over the frame, the close
    flag in a third of the rows; the label is the demonstrator's output.
    """
    if count < 0:
        raise ValueError(f'coverage row count must be >= 0, got {count}')
    p = params or DemonstratorParams()
    rng = np.random.default_rng([seed, 97])
    log_low, log_high = np.log(p.sonar_min_cm), np.log(p.sonar_max_cm)
    distances = np.exp(rng.uniform(log_low, log_high, size=(count, 2)))
    far = rng.random(count) < 0.2
    distances[far] = rng.uniform(200.0, p.sonar_max_cm, size=(int(far.sum()), 2))
    x_angle = rng.uniform(0.0, p.image_width_px, size=count)
    close = (rng.random(count) < 1.0 / 3.0).astype(np.float64)
    X = np.column_stack([distances, x_angle, close])
    return X, demonstrate_batch(X, p)
