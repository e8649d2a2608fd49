"""The single-scanner default model: a calibrated decision threshold decides its frames, and the shipped file
records the recipe it was made by (one of the declared candidates of the nested choice), its threshold and the
rig it was trained for."""

from __future__ import annotations

import numpy as np
import pytest

from detector.config import DetectorConfig
from detector.learn.methods import make_estimator
from detector.learn.modelfile import Model, load_model, save_model
from detector.learn.predict import DEFAULT_SCANNER_MODEL, DEFAULT_SCANNER_RECIPE, with_threshold
from slamfd.core.errors import InputError


def _model():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(400, 3))
    y = np.where(X[:, 0] + 0.5 * rng.normal(size=400) > 0.8, -1, 1)  # about a fifth fail
    est = make_estimator("logistic").fit(X, y)
    return Model(est, "logistic", ("a", "b", "c"), DetectorConfig().to_yaml()), rng.normal(size=(300, 3))


@pytest.mark.parametrize("threshold", [0.1, 0.3, 0.75])
def test_a_thresholded_model_decides_failure_at_its_threshold_and_keeps_its_scores(tmp_path, threshold):
    model, X = _model()
    thr = with_threshold(model, threshold)
    np.testing.assert_array_equal(thr.score(X), model.score(X))
    np.testing.assert_array_equal(thr.predict(X), np.where(model.score(X) >= threshold, -1, 1))
    assert thr.trained_on["threshold"] == thr.params["threshold"] == threshold
    back = load_model(save_model(thr, tmp_path / "m.skops"))  # a standard scikit-learn type: trusted
    np.testing.assert_array_equal(back.predict(X), thr.predict(X))
    assert back.trained_on["threshold"] == threshold


def test_the_threshold_changes_the_decisions_and_must_be_a_probability():
    model, X = _model()
    low, high = with_threshold(model, 0.1).predict(X), with_threshold(model, 0.9).predict(X)
    assert (low == -1).sum() > (model.predict(X) == -1).sum() > (high == -1).sum()
    for bad in (0.0, 1.0, 1.5):
        with pytest.raises(InputError, match="threshold"):
            with_threshold(model, bad)


def test_the_shipped_scanner_model_records_its_recipe_threshold_and_rig():
    from sklearn.model_selection import FixedThresholdClassifier

    from detector.experiments.logs import COLUMN_SETS, SCANNER_CANDIDATES, THRESHOLDS, Candidate

    r = DEFAULT_SCANNER_RECIPE
    params = tuple(sorted(r["params"].items()))
    cand = Candidate(tuple(r["presets"]), r["columns"], r["method"], params, r.get("blend", ""))
    assert cand in SCANNER_CANDIDATES and r["threshold"] in THRESHOLDS  # chosen among the declared ones
    model = load_model(DEFAULT_SCANNER_MODEL)
    assert model.trained_on["recipe"] == r
    assert model.method == r["method"] and model.columns == tuple(COLUMN_SETS[r["columns"]])
    assert isinstance(model.estimator, FixedThresholdClassifier)
    assert model.estimator.threshold == model.trained_on["threshold"] == r["threshold"]
    assert {k: model.params[k] for k in r["params"]} == r["params"]
    rig = model.trained_on["rig"]
    assert rig["sensors"] == 1 and rig["fov_left"] - rig["fov_right"] == pytest.approx(180.0, abs=1.5)


def test_two_training_sets_join_with_their_sequences_kept_apart():
    from detector.learn.data import LearningSet, joined

    def ls(name, n, seqs, seed):
        rng = np.random.default_rng(seed)
        return LearningSet(
            name, f"{name}.h5", rng.normal(size=(n, 2)), np.where(rng.random(n) < 0.3, -1, 1), ("a", "b"),
            np.repeat(np.arange(seqs), n // seqs), np.array([f"s{i}" for i in range(seqs)]),
            np.full(n, "f"), np.full(n, "train"), f"hash-{name}", "",
        )  # fmt: skip

    a, b = ls("one", 6, 2, 0), ls("two", 9, 3, 1)
    j = joined([a, b])
    np.testing.assert_array_equal(j.X, np.vstack([a.X, b.X]))
    np.testing.assert_array_equal(j.y, np.r_[a.y, b.y])
    np.testing.assert_array_equal(j.groups, [0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4])
    # a frame's group names its own sequence (the first set's names alone left the second's unnamed)
    names = [f"s{k}" for k in (0, 0, 0, 1, 1, 1, 0, 0, 0, 1, 1, 1, 2, 2, 2)]
    assert list(j.sequence_names[j.groups]) == names
    assert j.name == "one+two" and j.spec_hash == "hash-one+hash-two"


def test_a_model_file_without_a_parameter_its_reader_expects_gets_the_default_and_decides_alike(tmp_path):
    """A file written by a newer scikit-learn lacks the parameters that version removed (multi_class in
    1.8); read by an older one, each missing parameter is given its default, so get_params and the
    decisions work and are unchanged."""
    from sklearn.linear_model import LogisticRegression

    from detector.learn.modelfile import fill_missing_params

    model, X = _model()
    thr = with_threshold(model, 0.3)
    path = save_model(thr, tmp_path / "m.skops")
    back = load_model(path)
    logistic = [o for o in _estimators(back.estimator) if isinstance(o, LogisticRegression)]
    assert logistic, "the pipeline holds a logistic regression"
    for est in logistic:  # as a file of a version without these parameters reads
        del est.C, est.max_iter
    with pytest.raises(AttributeError):
        logistic[0].get_params()
    assert fill_missing_params(back.estimator) is back.estimator
    assert all(est.C == 1.0 and est.max_iter == 100 for est in logistic)  # LogisticRegression's defaults
    np.testing.assert_array_equal(back.predict(X), thr.predict(X))
    np.testing.assert_array_equal(back.score(X), thr.score(X))
    back.estimator.get_params(deep=True)


def _estimators(obj, seen=None):
    """Every object reachable from ``obj`` through attributes, lists, tuples and dicts."""
    seen = set() if seen is None else seen
    if id(obj) in seen or isinstance(obj, (np.ndarray, str, int, float)):
        return []
    seen.add(id(obj))
    found = [obj]
    children = vars(obj).values() if hasattr(obj, "__dict__") else ()
    if isinstance(obj, (list, tuple)):
        children = obj
    for child in children:
        found += _estimators(child, seen)
    return found
