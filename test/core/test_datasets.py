"""Demonstration datasets: episode ids and step indices survive the section 5.2 CSV."""
import json

import numpy as np
import pytest

from follower_core.closed_loop import Episode
from follower_core.datasets import (DatasetWriter, concatenate, episode_rows, load_dataset)
from follower_core.recording import DemonstrationWriter, metadata_path, read_demonstrations


def rows(n, offset=0.0):
    X = np.column_stack([np.full(n, 100.0 + offset), np.full(n, 200.0), np.arange(n) * 10.0,
                         np.zeros(n)])
    y = np.column_stack([np.full(n, 0.2), np.linspace(-1, 1, n)])
    return X, y


def test_episodes_round_trip_with_ids_and_steps(tmp_path):
    writer = DatasetWriter(tmp_path / 'd.csv')
    writer.add(*rows(3), scenario='a', seed=1)
    writer.add(*rows(2, offset=5.0), scenario='b', seed=2)
    writer.write({'note': 'test'})
    data = load_dataset(tmp_path / 'd.csv')
    assert data.rows == 5
    assert data.episode.tolist() == [0, 0, 0, 1, 1]
    assert data.step.tolist() == [0, 1, 2, 0, 1]
    np.testing.assert_allclose(data.X[3:, 0], 105.0)
    # the file is the recorder's format: the plain reader accepts it unchanged
    assert read_demonstrations(tmp_path / 'd.csv').shape == (5, 6)
    meta = json.loads(metadata_path(tmp_path / 'd.csv').read_text())
    assert [e['scenario'] for e in meta['episodes']] == ['a', 'b']
    sequences = data.sequences()
    assert [len(X) for X, _ in sequences] == [3, 2]


def test_recorder_csv_without_episode_table_is_one_episode(tmp_path):
    with DemonstrationWriter(tmp_path / 'rec.csv') as writer:
        for _ in range(4):
            writer.write(50, 60, 160, False, 0.1, 0.0)
    data = load_dataset(tmp_path / 'rec.csv')
    assert data.episode.tolist() == [0, 0, 0, 0]
    assert data.step.tolist() == [0, 1, 2, 3]


def test_several_files_keep_episode_ids_unique(tmp_path):
    for name in ('a.csv', 'b.csv'):
        writer = DatasetWriter(tmp_path / name)
        writer.add(*rows(2))
        writer.add(*rows(2))
        writer.write({})
    data = load_dataset([tmp_path / 'a.csv', tmp_path / 'b.csv'])
    assert data.episode.tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    both = concatenate([data, data])
    assert len(np.unique(both.episode)) == 8


def test_episode_table_that_does_not_match_the_rows_is_an_error(tmp_path):
    writer = DatasetWriter(tmp_path / 'd.csv')
    writer.add(*rows(3))
    writer.write({})
    meta_file = metadata_path(tmp_path / 'd.csv')
    meta = json.loads(meta_file.read_text())
    meta['episodes'][0]['rows'] = 7
    meta_file.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match='d.csv: episode table'):
        load_dataset(tmp_path / 'd.csv')


def test_stale_steps_and_unlabelled_steps_are_not_training_rows():
    features = np.array([[100, 100, 160, 0], [np.nan] * 4, [90, 80, 150, 1]], dtype=float)
    labels = np.array([[0.2, 0.0], [np.nan, np.nan], [0.0, 0.0]])
    episode = Episode('s', 0, 0.5, features, labels.copy(), labels.copy(), labels, {}, 0,
                      1.0, 0.3, 0.0, 1.0, 1.5)
    X, y = episode_rows(episode)
    assert X.shape == (2, 4) and np.all(np.isfinite(X)) and np.all(np.isfinite(y))


def test_coverage_rows_cover_the_input_box_and_stay_out_of_sequences(tmp_path):
    from follower_core.datasets import DatasetWriter, coverage_rows, load_dataset
    from follower_core.recurrent_training import read_episodes
    X, y = coverage_rows(3000, seed=0)
    assert X[:, 0].min() < 5 and X[:, 0].max() > 350 and X[:, 2].min() < 5 \
        and X[:, 2].max() > 315
    assert 0.25 < X[:, 3].mean() < 0.42
    close = X[:, 3] == 1
    assert np.all(y[close] == 0.0)      # the red circle means rest, whatever the sonars say
    np.testing.assert_array_equal(coverage_rows(10, seed=0)[0], coverage_rows(10, seed=0)[0])
    path = tmp_path / 'd.csv'
    writer = DatasetWriter(path)
    ramp = np.column_stack([np.linspace(50, 60, 5), np.full(5, 80.0), np.full(5, 160.0),
                            np.zeros(5)])
    writer.add(ramp, np.zeros((5, 2)), scenario='drive')
    writer.add(X[:7], y[:7], scenario='coverage', sequence=False)
    writer.write({})
    data = load_dataset(path)
    assert data.rows == 12 and len(data.sequences()) == 1
    episodes = read_episodes(path)
    assert len(episodes) == 1 and episodes[0].X.shape == (5, 4)
