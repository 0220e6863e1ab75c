"""The recurrent (LSTM) planner of section 6: numpy inference, model file, training, dispatch."""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import torch

from follower_core.closed_loop import lstm_policy
from follower_core.learning import train_planner
from follower_core.planner_model import ModelFormatError
from follower_core.planners import MLPPlanner, load_planner
from follower_core.recurrent import LSTMPlanner, LSTMPlannerModel
from follower_core.recurrent_training import (Episode, RecurrentNetwork, episode_losses,
                                              read_episodes, split_episodes,
                                              synthetic_episodes, to_lstm_model,
                                              train_lstm_planner)


def random_model(seed: int = 3, hidden: int = 8) -> tuple[LSTMPlannerModel, dict]:
    torch.manual_seed(seed)
    nets = {'v': RecurrentNetwork(hidden), 'omega': RecurrentNetwork(hidden)}
    mean = np.array([150.0, 150.0, 160.0, 0.2])
    scale = np.array([120.0, 110.0, 90.0, 0.4])
    return to_lstm_model(nets, mean, scale, time_step=0.5, v_max=10.0, omega_max=10.0), nets


@pytest.fixture(scope='module')
def episodes() -> list[Episode]:
    return synthetic_episodes(30, 40, seed=5)


@pytest.fixture(scope='module')
def trained(episodes):
    return train_lstm_planner(episodes, seed=1, hidden_size=8, epochs=25, patience=25,
                              lr=0.01, batch_episodes=6)


def test_numpy_forward_matches_torch_within_1e6(episodes) -> None:
    model, nets = random_model()
    X = np.stack([e.X for e in episodes[:4]])          # (4, 40, 4)
    z = torch.as_tensor(model.standardise(X), dtype=torch.float32)
    with torch.no_grad():
        expected = np.stack([nets[name](z)[0].double().numpy() for name in ('v', 'omega')],
                            axis=-1)
    got = model.predict_sequences(X)
    assert np.max(np.abs(got - expected)) < 1e-6
    # Stepping one row at a time (what the node does) gives the same sequence.
    planner = LSTMPlanner(model)
    stepped = np.array([planner.step(row) for row in X[1]])
    assert np.max(np.abs(stepped - got[1])) < 1e-12


def test_reset_starts_a_new_episode_and_history_matters(episodes) -> None:
    model, _ = random_model()
    planner = LSTMPlanner(model)
    rows = episodes[0].X
    first = [planner.step(row) for row in rows[:10]]
    after_history = planner.step(rows[0])
    planner.reset()
    assert planner.step(rows[0]) == first[0]
    assert after_history != first[0]       # same input, other history: other output


def test_closed_loop_lstm_policy_steps_like_the_node_and_rests_when_close(episodes) -> None:
    model, _ = random_model()
    rows = episodes[0].X[:10].copy()
    rows[5, 3] = 1.0                                     # the red circle at step 5
    plain = lstm_policy(model, rest_when_close=False)
    ruled = lstm_policy(model)
    reference = LSTMPlanner(model)
    for index, row in enumerate(rows):
        expected = reference.step(row)
        assert plain(row) == expected                   # state carried from call to call
        assert ruled(row) == ((0.0, 0.0) if index == 5 else expected)
    assert expected != (0.0, 0.0)


def test_step_refuses_bad_inputs_without_touching_the_state(episodes) -> None:
    model, _ = random_model()
    planner, reference = LSTMPlanner(model), LSTMPlanner(model)
    rows = episodes[1].X
    planner.step(rows[0])
    reference.step(rows[0])
    with pytest.raises(ValueError, match='x_angle is not finite'):
        planner.step(np.array([100.0, 100.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match='4 values'):
        planner.step(np.array([100.0, 100.0, 160.0]))
    assert planner.step(rows[1]) == reference.step(rows[1])


def test_save_and_load_give_the_same_planner(tmp_path, episodes) -> None:
    model, _ = random_model()
    path = tmp_path / 'lstm.json'
    model.save(path)
    loaded = load_planner(path)
    assert isinstance(loaded, LSTMPlanner) and loaded.kind == 'lstm'
    assert loaded.model.time_step == 0.5
    X = episodes[2].X
    assert np.array_equal(loaded.model.predict_sequences(X), model.predict_sequences(X))
    with pytest.raises(ModelFormatError, match="holds a 'lstm' model, but a 'mlp'"):
        load_planner(path, 'mlp')


def test_mlp_files_load_as_a_memoryless_planner(tmp_path, episodes) -> None:
    rows = np.concatenate([e.X for e in episodes[:5]])
    targets = np.concatenate([e.Y for e in episodes[:5]])
    mlp, _ = train_planner(rows, targets[:, 0], targets[:, 1], epochs=2, progress=False)
    path = tmp_path / 'mlp.json'
    mlp.save(path)
    planner = load_planner(path, 'auto')
    assert isinstance(planner, MLPPlanner) and planner.kind == 'mlp'
    out = [planner.step(row) for row in rows[:5]]
    planner.reset()
    assert out == [mlp.predict(*row) for row in rows[:5]]
    with pytest.raises(ModelFormatError, match="but a 'lstm' model was asked for"):
        load_planner(path, 'lstm')


@pytest.mark.parametrize('edit, message', [
    (lambda d: d.update(kind='gru'), "unknown model kind 'gru'"),
    (lambda d: d.pop('time_step'), "missing key 'time_step'"),
    (lambda d: d.update(time_step=-0.5), 'time_step must be a positive'),
    (lambda d: d['networks']['omega'].pop('weight_hh'), "networks.omega: missing key 'weight_hh'"),
    (lambda d: d['networks']['v'].update(weight_ih=[[0.0] * 4] * 3),
     r'networks.v.weight_ih has shape \(3, 4\), expected \(32, 4\)'),
    (lambda d: d['networks']['v']['head'].update(bias=[float('nan')]),
     'networks.v.head.bias contains non-finite'),
    (lambda d: d['networks']['v'].update(gate_order=['i', 'g', 'f', 'o']), 'gate_order'),
    (lambda d: d['scaler'].update(scale=[1.0, 0.0, 1.0, 1.0]), 'scale must be positive'),
])
def test_corrupt_lstm_files_name_the_problem(tmp_path, edit, message) -> None:
    model, _ = random_model()
    document = copy.deepcopy(model.to_dict())
    edit(document)
    path = tmp_path / 'bad.json'
    path.write_text(json.dumps(document))
    with pytest.raises(ModelFormatError, match=message):
        load_planner(path)


def test_unreadable_files_are_clear_errors(tmp_path) -> None:
    with pytest.raises(ModelFormatError, match='cannot read the model file'):
        load_planner(tmp_path / 'absent.json')
    (tmp_path / 'text.json').write_text('not json')
    with pytest.raises(ModelFormatError, match='not valid JSON'):
        load_planner(tmp_path / 'text.json')


def test_training_imitates_the_demonstrator_on_held_out_episodes(episodes, trained) -> None:
    model, report = trained
    val = [episodes[i] for i in report.val_episodes]
    # The split is by episode: no episode is on both sides.
    assert set(report.val_episodes).isdisjoint(report.train_episodes)
    assert len(report.val_episodes) == 6 and report.rows_val == 6 * 40
    losses = episode_losses([model.predict_sequences(e.X) for e in val], val)
    # The kept weights are the best validation epoch, and the numpy model scores the same.
    assert losses['v'] == pytest.approx(report.best_val_loss('v'), rel=1e-4)
    assert losses['omega'] == pytest.approx(report.best_val_loss('omega'), rel=1e-4)
    # Learned something: far better than predicting the mean target.
    target = np.concatenate([e.Y for e in val])
    assert losses['omega'] < 0.3 * np.var(target[:, 1])
    assert losses['v'] < 0.5 * np.mean(np.abs(target[:, 0] - target[:, 0].mean()))
    assert report.val_loss['omega'][-1] < report.val_loss['omega'][0]


def test_training_is_reproducible_with_a_seed(episodes, trained) -> None:
    again, report = train_lstm_planner(episodes, seed=1, hidden_size=8, epochs=25, patience=25,
                                       lr=0.01, batch_episodes=6)
    assert report.val_loss == trained[1].val_loss
    X = episodes[0].X
    assert np.array_equal(again.predict_sequences(X), trained[0].predict_sequences(X))


def test_split_by_episode_and_csv_episodes(tmp_path) -> None:
    train, val = split_episodes(10, 0.2, seed=0)
    assert len(val) == 2 and sorted(np.concatenate([train, val])) == list(range(10))
    path = tmp_path / 'demo.csv'
    path.write_text('episode,step,left_cm,right_cm,x_angle_px,close,v_mps,omega_radps\n'
                    'b,1,50,60,170,0,0.2,-0.1\n'
                    'a,0,400,400,160,0,0.25,0.0\n'
                    'b,0,55,65,165,0,0.21,-0.05\n')
    loaded = read_episodes(path)
    assert [e.name for e in loaded] == ['b', 'a']
    assert loaded[0].X[:, 0].tolist() == [55.0, 50.0]          # ordered by step
    assert loaded[0].Y[:, 1].tolist() == [-0.05, -0.1]
    (tmp_path / 'nostep.csv').write_text('episode,left_cm\n1,2\n')
    with pytest.raises(ValueError, match="missing columns"):
        read_episodes(tmp_path / 'nostep.csv')
