"""The odometry gate: a rule in front of a learner, and its model file round trip."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression

from detector.learn.gate import OdometryGate, gated
from slamfd.core.errors import InputError


def _data(seed=0, n=200):
    rng = np.random.default_rng(seed)
    X = np.c_[rng.normal(size=n), rng.normal(size=n), rng.exponential(5.0, n)]  # the last: the gap
    y = np.where(X[:, 0] + 0.3 * X[:, 1] > 0, -1, 1)
    return X, y


def test_the_rule_decides_above_k_and_the_learner_on_its_own_columns_elsewhere():
    X, y = _data()
    gate = gated(LogisticRegression(), {"column": "gap", "k": 10.0}, ["a", "b", "gap"]).fit(X, y)
    assert gate.learner_columns == (0, 1) and gate.gate_column == 2
    alone = LogisticRegression().fit(X[:, :2], y)
    p = gate.predict_proba(X)
    fail = list(alone.classes_).index(-1)
    above = X[:, 2] > 10.0
    assert above.any() and (~above).any()
    np.testing.assert_array_equal(p[above, 0], 1.0)
    np.testing.assert_allclose(p[~above, 0], alone.predict_proba(X[~above, :2])[:, fail])
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    np.testing.assert_array_equal(gate.predict(X)[above], -1)
    np.testing.assert_array_equal(gate.predict(X)[~above], alone.predict(X[~above, :2]))
    # the learner never reads the gap: a gap below k changes nothing
    X2 = X.copy()
    X2[~above, 2] = 0.0
    np.testing.assert_array_equal(gate.predict_proba(X2), p)


def test_bad_gates_are_refused():
    with pytest.raises(InputError, match="lack"):
        gated(LogisticRegression(), {"column": "gap", "k": 3}, ["a", "b"])
    with pytest.raises(InputError, match="column: NAME"):
        gated(LogisticRegression(), {"k": 3}, ["a", "gap"])
    with pytest.raises(InputError, match="do not index"):
        OdometryGate(LogisticRegression(), learner_columns=(0, 5), gate_column=1).fit(*_data())


def test_a_gated_model_file_loads_and_decides_the_same(tmp_path):
    from detector.learn.modelfile import Model, load_model, package_version, save_model

    X, y = _data(1)
    est = gated(LogisticRegression(), {"column": "gap", "k": 8.0}, ["a", "b", "gap"]).fit(X, y)
    model = Model(
        estimator=est, method="logistic", columns=("a", "b", "gap"), config_yaml="", version=package_version()
    )
    save_model(model, tmp_path / "m.skops")
    back = load_model(tmp_path / "m.skops")
    np.testing.assert_array_equal(back.predict(X), model.predict(X))
    np.testing.assert_array_equal(back.score(X), model.score(X))
