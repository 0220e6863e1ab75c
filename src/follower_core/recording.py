"""Demonstration data as in section 5.2: one row per time step, the planner's inputs and outputs.

The paper records, while a person drives the robot by hand, ``[left distance, right distance,
x_angle, close colour, v, omega]`` every time step and trains the networks on it. Rows are
written to CSV with the units in the header; a sidecar JSON (``<file>.meta.json``) says what
produced them (robot parameters, time step, scenario or robot name, software version). Every
row is flushed to the OS as it is written, so stopping the recorder at any moment (Ctrl-C,
SIGTERM, a crash) loses no row already taken.

``RECORDER_TABLE`` is the recorder node's parameter table. What the sidecar states (file, source,
time step, robot description) is read-only while recording: a change would make the sidecar
describe rows it did not produce. The timeouts only decide which rows are skipped and are live.
"""
from __future__ import annotations

import csv
import datetime
import json
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

import follower_core
from follower_core.parameters import Param, Table, table

COLUMNS = ('left_cm', 'right_cm', 'x_angle_px', 'close', 'v_mps', 'omega_radps')
INPUT_COLUMNS = COLUMNS[:4]

RECORDER_TABLE: Table = table(
    Param('output_path', 'demonstrations.csv',
          'CSV of [left_cm, right_cm, x_angle_px, close, v, omega] (sidecar .meta.json beside '
          'it)', read_only=True),
    Param('source', 'robot', 'robot or scenario name, written to the sidecar', read_only=True),
    Param('time_step', 0.5, "sampling period, the paper's time step (written to the sidecar)",
          unit='s', low=0.01, high=10.0, read_only=True),
    Param('sensor_timeout', 1.0, 'rows are skipped while a sonar or the detector is older than '
          'this', unit='s', low=0.05, high=60.0),
    Param('cmd_vel_timeout', 1.0, 'rows are skipped while cmd_vel is older than this', unit='s',
          low=0.05, high=60.0),
)


def metadata_path(csv_path: str | Path) -> Path:
    """Where the sidecar of a demonstration CSV lives."""
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.name + '.meta.json')


class DemonstrationWriter:
    """Append-only CSV writer of demonstration rows with a metadata sidecar."""

    def __init__(self, path: str | Path, metadata: dict[str, Any] | None = None,
                 *, durable: bool = False) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.durable = durable   # also fsync each row (survives a power cut, costs time)
        self.rows = 0
        self._file = self.path.open('w', newline='', encoding='utf-8')
        self._csv = csv.writer(self._file)
        self._csv.writerow(COLUMNS)
        self._file.flush()
        meta = {'columns': list(COLUMNS),
                'units': {'left_cm': 'cm', 'right_cm': 'cm', 'x_angle_px': 'px (0..320)',
                          'close': '0 or 1 (red circle)', 'v_mps': 'm/s', 'omega_radps': 'rad/s'},
                'software': f'follower_core {follower_core.__version__}',
                'created': datetime.datetime.now(datetime.timezone.utc).isoformat()}
        meta.update(metadata or {})
        metadata_path(self.path).write_text(json.dumps(meta, indent=2, sort_keys=True) + '\n',
                                            encoding='utf-8')

    def write(self, left_cm: float, right_cm: float, x_angle_px: float, close: bool | float,
              v: float, omega: float) -> None:
        """Append one time step; non-finite values are refused (they would poison training)."""
        row = [float(left_cm), float(right_cm), float(x_angle_px), float(bool(close)),
               float(v), float(omega)]
        bad = [name for name, value in zip(COLUMNS, row) if not math.isfinite(value)]
        if bad:
            raise ValueError(f'demonstration row has non-finite {", ".join(bad)}: {row}')
        self._csv.writerow([f'{value:.6g}' for value in row])
        self._file.flush()
        if self.durable:
            os.fsync(self._file.fileno())
        self.rows += 1

    def write_many(self, rows: Iterable[Iterable[float]]) -> None:
        for row in rows:
            self.write(*row)

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> 'DemonstrationWriter':
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()


def read_demonstrations(path: str | Path) -> np.ndarray:
    """Load a demonstration CSV as an (N, 6) float array in COLUMNS order.

    A last line cut short by an interrupted writer is ignored; any other malformed row raises
    ValueError naming the file and line.
    """
    path = Path(path)
    with path.open(newline='', encoding='utf-8') as stream:
        lines = list(csv.reader(stream))
    if not lines or tuple(lines[0]) != COLUMNS:
        raise ValueError(f'{path}: header must be {",".join(COLUMNS)}')
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        try:
            if len(line) != len(COLUMNS):
                raise ValueError(f'{len(line)} fields')
            rows.append([float(value) for value in line])
        except ValueError as error:
            if number == len(lines):      # a torn last line: the writer was stopped mid-row
                break
            raise ValueError(f'{path}:{number}: malformed row ({error})') from error
    data = np.asarray(rows, dtype=np.float64).reshape(-1, len(COLUMNS))
    if not np.isfinite(data).all():
        raise ValueError(f'{path}: non-finite values in the data')
    return data


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The sidecar of a demonstration CSV ({} when there is none)."""
    meta = metadata_path(path)
    return json.loads(meta.read_text(encoding='utf-8')) if meta.is_file() else {}
