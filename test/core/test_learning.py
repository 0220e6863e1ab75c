"""Training of the Table 1/2 networks on demonstrator labels (sections 3.3, 5.4)."""
import subprocess
from pathlib import Path

import numpy as np
import pytest
from torch import nn

import follower_core
from follower_core.demonstrator import demonstrate_batch
from follower_core.learning import (TorchPlanner, build_omega_network, build_v_network,
                                    fit_scaler, train_planner)


def describe(net):
    """[(in, out, activation after), ...] of a Sequential of Linear and ReLU."""
    modules = list(net)
    layers = []
    for i, module in enumerate(modules):
        if isinstance(module, nn.Linear):
            after = modules[i + 1] if i + 1 < len(modules) else None
            layers.append((module.in_features, module.out_features,
                           'relu' if isinstance(after, nn.ReLU) else 'linear'))
    return layers


def test_architectures_match_tables_1_and_2():
    assert describe(build_v_network()) == [(4, 6, 'relu'), (6, 6, 'relu'), (6, 1, 'linear')]
    assert describe(build_omega_network()) == [(4, 6, 'relu'), (6, 8, 'relu'), (8, 1, 'linear')]
    assert len(list(build_v_network())) == 5          # nothing but Linear/ReLU layers


def test_fit_scaler_is_standard_scaler_with_unit_scale_for_constant_columns():
    X = np.array([[1.0, 10.0, 5.0, 0.0], [3.0, 30.0, 5.0, 0.0]])
    mean, scale = fit_scaler(X)
    np.testing.assert_allclose(mean, [2.0, 20.0, 5.0, 0.0])
    np.testing.assert_allclose(scale, [1.0, 10.0, 1.0, 1.0])


def sample(n, seed):
    rng = np.random.default_rng(seed)
    X = np.column_stack([np.exp(rng.uniform(np.log(2), np.log(400), n)),
                         np.exp(rng.uniform(np.log(2), np.log(400), n)),
                         rng.uniform(0, 320, n), (rng.random(n) < 0.2).astype(float)])
    return X, demonstrate_batch(X)


@pytest.fixture(scope='module')
def small_run():
    X, y = sample(300, 0)
    return X, y, train_planner(X, y[:, 0], y[:, 1], seed=5, epochs=12, batch_size=32,
                               patience=50, progress=False)


def test_training_lowers_the_validation_loss(small_run):
    _, _, (model, report) = small_run
    for name in ('v', 'omega'):
        assert len(report.val_loss[name]) == report.epochs_run == 12
        assert report.best_val_loss(name) < 0.7 * report.val_loss[name][0]
    assert report.rows_train + report.rows_val == 300
    assert model.training['final_losses']['omega']['loss'] == 'mse'
    assert model.training['seed'] == 5 and model.training['rows'] == 300


def test_training_is_reproducible_with_the_same_seed(small_run):
    X, y, (model, report) = small_run
    again, report_again = train_planner(X, y[:, 0], y[:, 1], seed=5, epochs=12, batch_size=32,
                                        patience=50, progress=False)
    assert report_again.val_loss == report.val_loss
    np.testing.assert_array_equal(again.predict_batch(X), model.predict_batch(X))
    other, _ = train_planner(X, y[:, 0], y[:, 1], seed=6, epochs=2, progress=False)
    assert not np.array_equal(other.predict_batch(X), model.predict_batch(X))


def test_early_stopping_keeps_the_best_weights():
    X, y = sample(200, 1)
    model, report = train_planner(X, y[:, 0], y[:, 1], seed=0, epochs=40, lr=0.2, patience=3,
                                  progress=False)
    assert report.epochs_run < 40                     # a large step size stops improving early
    # The kept weights reproduce the best validation loss, not the last epoch's.
    val = np.sort(np.random.default_rng(0).permutation(200)[:40])
    err = model.predict_batch(X[val])[:, 1] - y[val, 1]
    assert np.mean(err ** 2) == pytest.approx(report.best_val_loss('omega'), rel=1e-3)


def test_v_targets_are_clipped_at_one_metre_per_second():
    X, _ = sample(200, 2)
    fast = np.full(200, 3.0)                          # every demonstration at 3 m/s
    model, _ = train_planner(X, fast, np.zeros(200), seed=0, epochs=40, lr=0.05,
                             progress=False)
    v = model.predict_batch(X)[:, 0]
    assert np.all(v <= 1.0)
    assert np.median(v) == pytest.approx(1.0, abs=0.1)   # learnt 1 m/s, not 3 m/s


def test_torch_backend_predicts_like_the_numpy_model(small_run):
    X, _, (model, _) = small_run
    np.testing.assert_allclose(TorchPlanner(model).predict_batch(X), model.predict_batch(X),
                               atol=1e-9)


def test_bad_training_data_is_refused():
    X, y = sample(50, 3)
    with pytest.raises(ValueError, match='y_omega has 49 rows'):
        train_planner(X, y[:, 0], y[:-1, 1], progress=False)
    X[4, 2] = np.nan
    with pytest.raises(ValueError, match='non-finite'):
        train_planner(X, y[:, 0], y[:, 1], progress=False)


def test_the_training_record_names_the_source_commit(small_run):
    """A model file says which code trained it (the dataset's rows come from the simulator and
    the detector, so the version number alone does not reproduce it): in this checkout, the
    commit git reports for the source, marked +dirty when tracked files have changes."""
    _, _, (model, _) = small_run
    recorded = model.training['software']['follower_source']
    source = Path(follower_core.__file__).resolve().parent
    try:
        head = subprocess.run(['git', '-C', str(source), 'rev-parse', 'HEAD'], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        assert recorded == 'unknown'
        return
    assert recorded.split('+')[0] == head
    assert recorded in (head, head + '+dirty')
