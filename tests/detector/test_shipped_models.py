"""The shipped model files load with the installed scikit-learn and skops, whatever their versions within
the declared floors, and decide: a fast test, so that the minimum-versions job (which runs the fast tests)
checks it. At the floors, skops 0.11 once refused the car model's HistGradientBoosting internals, and
scikit-learn 1.6 printed a version warning for each of its estimators."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from detector.learn.modelfile import load_model
from detector.learn.predict import DEFAULT_MODEL, DEFAULT_SCANNER_MODEL
from slamfd.core.errors import SlamfdWarning


@pytest.mark.parametrize("path", [DEFAULT_MODEL, DEFAULT_SCANNER_MODEL], ids=lambda p: p.name)
def test_a_shipped_model_loads_with_at_most_one_warning_and_decides(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = load_model(path)
    assert [w.category for w in caught] in ([], [SlamfdWarning]), [str(w.message) for w in caught]
    X = np.random.default_rng(0).uniform(0.0, 2.0, (64, len(model.columns)))
    decisions = model.predict(X)
    scores = model.score(X)
    assert decisions.shape == scores.shape == (64,)
    assert set(np.unique(decisions)) <= {-1, 1} and np.isfinite(scores).all()
