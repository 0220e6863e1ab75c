"""The planner model file and its numpy inference path (section 3.3, Tables 1 and 2)."""
import copy
import json
import subprocess
import sys

import numpy as np
import pytest

from follower_core.planner_model import (FEATURE_NAMES, DenseLayer, MLPNetwork, ModelFormatError,
                                         PlannerModel)


def random_network(sizes, rng, unit, loss, clip):
    layers = tuple(DenseLayer(rng.normal(0, 0.7, (sizes[i + 1], sizes[i])),
                              rng.normal(0, 0.2, sizes[i + 1]),
                              'relu' if i < len(sizes) - 2 else 'linear')
                   for i in range(len(sizes) - 1))
    return MLPNetwork(layers, unit, loss, -clip, clip)


@pytest.fixture
def model():
    rng = np.random.default_rng(0)
    return PlannerModel(mean=[80.0, 80.0, 160.0, 0.2], scale=[90.0, 90.0, 92.0, 0.4],
                        v_network=random_network((4, 6, 6, 1), rng, 'm/s', 'mae', 1.0),
                        omega_network=random_network((4, 6, 8, 1), rng, 'rad/s', 'mse', 4.0),
                        training={'dataset': 'random weights for tests'})


def random_inputs(n, seed=1):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(2, 400, n), rng.uniform(2, 400, n),
                            rng.uniform(0, 320, n), rng.integers(0, 2, n)])


def test_save_load_round_trip_gives_identical_predictions(model, tmp_path):
    path = tmp_path / 'model.json'
    model.save(path)
    loaded = PlannerModel.load(path)
    X = random_inputs(500)
    np.testing.assert_array_equal(loaded.predict_batch(X), model.predict_batch(X))
    assert loaded.training['dataset'] == 'random weights for tests'
    assert loaded.networks['v'].layer_sizes == [4, 6, 6, 1]
    assert loaded.networks['omega'].layer_sizes == [4, 6, 8, 1]


def test_file_is_human_readable_json_with_the_feature_order(model, tmp_path):
    path = tmp_path / 'model.json'
    model.save(path)
    doc = json.loads(path.read_text())
    assert [f['name'] for f in doc['features']] == list(FEATURE_NAMES)
    assert [f['unit'] for f in doc['features']] == ['cm', 'cm', 'px', '1']
    assert doc['kind'] == 'mlp' and doc['version'] == 1
    assert doc['networks']['v']['clip'] == {'min': -1.0, 'max': 1.0}


def test_predict_matches_predict_batch_and_clips_to_the_limits(model):
    X = random_inputs(200)
    batch = model.predict_batch(X)
    assert model.predict(*X[7]) == pytest.approx(tuple(batch[7]))
    assert np.all(np.abs(batch[:, 0]) <= 1.0) and np.all(np.abs(batch[:, 1]) <= 4.0)
    raw_v = model.networks['v'].forward(model.standardise(X))
    assert np.any(np.abs(raw_v) > 1.0), 'test weights should exceed the clip somewhere'
    np.testing.assert_allclose(batch[:, 0], np.clip(raw_v, -1.0, 1.0))


def test_standardisation_is_sklearn_style(model):
    z = model.standardise(np.array([[170.0, -10.0, 160.0, 1.0]]))
    np.testing.assert_allclose(z, [[1.0, -1.0, 0.0, 2.0]])


def test_numpy_forward_pass_equals_torch_networks():
    torch = pytest.importorskip('torch')
    from follower_core.learning import build_omega_network, build_v_network, to_planner_model
    torch.manual_seed(3)
    v_net, omega_net = build_v_network(), build_omega_network()
    mean, scale = np.array([50.0, 60.0, 160.0, 0.3]), np.array([40.0, 45.0, 90.0, 0.45])
    exported = to_planner_model(v_net, omega_net, mean, scale, v_max=1e6, omega_max=1e6)
    X = random_inputs(1000, seed=4)
    z = torch.as_tensor((X - mean) / scale, dtype=torch.float32)
    with torch.no_grad():
        expected = np.column_stack([v_net(z)[:, 0].numpy(), omega_net(z)[:, 0].numpy()])
    np.testing.assert_allclose(exported.predict_batch(X), expected, rtol=0, atol=1e-6)


def test_numpy_path_does_not_import_torch(tmp_path, model):
    path = tmp_path / 'model.json'
    model.save(path)
    code = ('import sys; from follower_core.planner_model import PlannerModel; '
            f'PlannerModel.load({str(path)!r}).predict(100, 100, 160, 0); '
            'print("torch" in sys.modules)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == 'False'


def test_non_finite_or_misshaped_inputs_raise_value_error(model):
    with pytest.raises(ValueError, match='left_distance'):
        model.predict(float('nan'), 100.0, 160.0, 0)
    with pytest.raises(ValueError, match='x_angle'):
        model.predict(100.0, 100.0, float('inf'), 0)
    with pytest.raises(ValueError, match='shape'):
        model.predict_batch(np.zeros((2, 3)))


def corrupt(doc, how):
    doc = copy.deepcopy(doc)
    if how == 'missing network':
        del doc['networks']['omega']
    elif how == 'wrong layer shape':
        doc['networks']['v']['layers'][1]['weight'] = np.zeros((5, 6)).tolist()
    elif how == 'nan weight':
        doc['networks']['omega']['layers'][0]['weight'][2][1] = float('nan')
    elif how == 'wrong feature order':
        doc['features'][0], doc['features'][1] = doc['features'][1], doc['features'][0]
    elif how == 'unknown version':
        doc['version'] = 99
    elif how == 'unknown activation':
        doc['networks']['v']['activations'][0] = 'tanh'
    elif how == 'missing scaler':
        del doc['scaler']
    elif how == 'unknown kind':
        doc['kind'] = 'lstm'
    elif how == 'zero scale':
        doc['scaler']['scale'][2] = 0.0
    return doc


@pytest.mark.parametrize('how, message', [
    ('missing network', "missing network 'omega'"),
    ('wrong layer shape', 'networks.v.layers[1].weight has shape (5, 6), expected (6, 6)'),
    ('nan weight', 'networks.omega.layers[0].weight contains non-finite'),
    ('wrong feature order', 'wrong feature order'),
    ('unknown version', 'unsupported format version 99'),
    ('unknown activation', "unknown activation 'tanh'"),
    ('missing scaler', "missing key 'scaler'"),
    ('unknown kind', "model kind is 'lstm', expected 'mlp'"),
    ('zero scale', 'scale must be positive'),
])
def test_corrupt_model_files_name_the_problem(model, tmp_path, how, message):
    path = tmp_path / 'bad.json'
    # allow_nan: the NaN case must reach the validator as a literal NaN in the file.
    path.write_text(json.dumps(corrupt(model.to_dict(), how), allow_nan=True))
    with pytest.raises(ModelFormatError) as error:
        PlannerModel.load(path)
    assert message in str(error.value)
    assert str(path) in str(error.value)


def test_truncated_or_missing_file_raises_model_format_error(model, tmp_path):
    path = tmp_path / 'model.json'
    model.save(path)
    text = path.read_text()
    path.write_text(text[:len(text) // 2])
    with pytest.raises(ModelFormatError, match='not valid JSON'):
        PlannerModel.load(path)
    with pytest.raises(ModelFormatError, match='cannot read'):
        PlannerModel.load(tmp_path / 'absent.json')


def _bad_files(model, folder):
    """Every kind of bad model file a user can hand the planner: name -> (path, message)."""
    good = model.to_dict()
    files = {}

    def write(name, text, message):
        path = folder / f'{name}.json'
        path.write_text(text)
        files[name] = (path, message)

    files['missing'] = (folder / 'absent.json', 'cannot read the model file')
    write('not_json', 'this is not json {', 'not valid JSON')
    write('empty', '', 'not valid JSON')
    write('nested', '[' * 100000 + ']' * 100000, 'nested too deeply')
    write('nested_object', '{"a":' * 100000 + '1' + '}' * 100000, 'nested too deeply')
    write('huge_integer', json.dumps(dict(good, version=1)).replace(
        '"version": 1', '"version": 1' + '0' * 5000), 'not valid JSON')
    write('list_document', '[1, 2, 3]', ('must hold a JSON object', "missing key 'kind'"))
    write('wrong_kind', json.dumps(dict(good, kind='transformer')), "'transformer'")
    write('no_kind', json.dumps({k: v for k, v in good.items() if k != 'kind'}),
          "missing key 'kind'")
    write('wrong_shapes', json.dumps(corrupt(good, 'wrong layer shape')), 'has shape (5, 6)')
    write('nan_weights', json.dumps(corrupt(good, 'nan weight'), allow_nan=True),
          'non-finite')
    ragged = copy.deepcopy(good)
    ragged['networks']['v']['layers'][0]['weight'][0] = [1.0, [2.0]]
    write('ragged_weights', json.dumps(ragged), 'networks.v.layers[0].weight')
    overflow = copy.deepcopy(good)
    overflow['networks']['v']['clip']['max'] = 10 ** 400
    write('overflowing_clip', json.dumps(overflow), 'malformed model file')
    binary = folder / 'binary.json'
    binary.write_bytes(b'\xff\xfe\x00\x01')
    files['binary'] = (binary, 'cannot read the model file')
    return files


@pytest.mark.parametrize('name', [
    'missing', 'not_json', 'empty', 'nested', 'nested_object', 'huge_integer', 'list_document',
    'wrong_kind', 'no_kind', 'wrong_shapes', 'nan_weights', 'ragged_weights',
    'overflowing_clip', 'binary'])
def test_every_bad_model_file_is_one_model_format_error_line(model, tmp_path, name):
    from follower_core.planners import load_planner
    from follower_core.recurrent import LSTMPlannerModel
    path, message = _bad_files(model, tmp_path)[name]
    loaders = [load_planner, PlannerModel.load]
    if name not in ('wrong_kind', 'no_kind', 'wrong_shapes', 'nan_weights', 'ragged_weights',
                    'overflowing_clip'):
        loaders.append(LSTMPlannerModel.load)      # the LSTM reader fails the same way
    for load in loaders:
        with pytest.raises(ModelFormatError) as error:
            load(path)
        text = str(error.value)
        assert '\n' not in text and len(text) < 600, text
        assert str(path) in text
        assert any(part in text for part in
                   ((message,) if isinstance(message, str) else message)), (load, text)


def test_an_lstm_reader_given_an_mlp_file_and_bad_lstm_files_are_format_errors(model, tmp_path):
    from follower_core.recurrent import LSTMPlannerModel
    path = tmp_path / 'mlp.json'
    model.save(path)
    with pytest.raises(ModelFormatError, match="model kind is 'mlp', expected 'lstm'"):
        LSTMPlannerModel.load(path)
