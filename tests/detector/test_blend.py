"""The rank blend of a learner and the observability baseline (detector.learn.blend): its score is the mean of
the two members' ranks among the training frames, it is a per-frame score, and a model file keeps it."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from detector.config import DetectorConfig
from detector.learn.blend import ObservabilityBlend, blended
from detector.learn.methods import make_estimator
from detector.learn.modelfile import Model, load_model, save_model
from detector.learn.predict import with_threshold
from slamfd.core.errors import InputError

LIMITS = np.log10([0.05, np.deg2rad(0.33)])


def _data(n=600, seed=0):
    """Columns (a, crb_xy, crb_yaw): failures where a is high or the bound exceeds the rule's limits."""
    rng = np.random.default_rng(seed)
    X = np.c_[rng.normal(size=n), rng.normal(-1.6, 0.4, n), rng.normal(-2.4, 0.4, n)]
    margin = np.max(X[:, 1:] - LIMITS, axis=1)
    y = np.where((X[:, 0] > 1.0) | (margin > 0.3), -1, 1)
    return X, y, margin


def _rank(train, s):
    """Mid-rank of s among the training values, in [0, 1] (with every training value as a quantile)."""
    return (np.sum(train[None, :] < s[:, None], 1) + 0.5 * np.sum(train[None, :] == s[:, None], 1)) / len(
        train
    )


def test_the_blend_is_the_mean_of_the_members_ranks_among_the_training_frames():
    X, y, margin = _data()
    est = blended(make_estimator("logistic"), "observability", ("a", "crb_xy", "crb_yaw")).fit(X, y)
    assert est.crb_columns == (1, 2)
    Xt, _, mt = _data(200, seed=1)
    p = est.estimator_.predict_proba(Xt)[:, 0]  # classes -1, +1: the failure probability
    grid = np.linspace(0, 1, len(est.margin_quantiles_))
    np.testing.assert_allclose(est.margin_quantiles_, np.quantile(margin, grid))
    expect = 0.5 * _rank(est.learner_quantiles_, p) + 0.5 * _rank(est.margin_quantiles_, mt)
    np.testing.assert_allclose(est.blend_score(Xt), expect, atol=1e-12)
    np.testing.assert_allclose(est.predict_proba(Xt).sum(axis=1), 1.0)
    # beyond every training frame: rank 1; below every one: rank 0 (observability weight 1)
    only = ObservabilityBlend(make_estimator("logistic"), (1, 2), weight=1.0).fit(X, y)
    far = np.array([[0.0, 5.0, 5.0], [0.0, -9.0, -9.0]])
    np.testing.assert_array_equal(only.blend_score(far), [1.0, 0.0])
    # a frame's score does not depend on the frames scored with it
    np.testing.assert_array_equal(est.blend_score(Xt[:7]), est.blend_score(Xt)[:7])


def test_each_member_alone_ranks_the_frames_as_that_member():
    X, y, _ = _data()
    Xt, _, mt = _data(300, seed=2)
    obs = ObservabilityBlend(make_estimator("logistic"), (1, 2), weight=1.0).fit(X, y).blend_score(Xt)
    order = np.argsort(mt)
    assert np.all(np.diff(obs[order]) >= 0)  # monotone in the margin
    learner = ObservabilityBlend(make_estimator("logistic"), (1, 2), weight=0.0).fit(X, y)
    p = learner.estimator_.predict_proba(Xt)[:, 0]
    assert np.all(np.diff(learner.blend_score(Xt)[np.argsort(p)]) >= 0)


def test_a_thresholded_blend_round_trips_through_a_model_file(tmp_path):
    X, y, _ = _data()
    est = blended(make_estimator("forest", n_estimators=20), "observability", ("a", "crb_xy", "crb_yaw"))
    model = Model(est.fit(X, y), "forest", ("a", "crb_xy", "crb_yaw"), DetectorConfig().to_yaml())
    thr = with_threshold(model, 0.6)
    Xt, _, _ = _data(100, seed=3)
    back = load_model(save_model(thr, tmp_path / "b.skops"))  # the blend is a trusted type
    np.testing.assert_array_equal(back.score(Xt), est.blend_score(Xt))
    np.testing.assert_array_equal(back.predict(Xt), np.where(est.blend_score(Xt) >= 0.6, -1, 1))


def test_a_blend_needs_the_bound_columns_a_known_baseline_and_both_labels():
    with pytest.raises(InputError, match="crb_xy and crb_yaw"):
        blended(make_estimator("logistic"), "observability", ("a", "b"))
    with pytest.raises(InputError, match="unknown blend"):
        blended(make_estimator("logistic"), "degeneracy", ("crb_xy", "crb_yaw"))
    X, y, _ = _data()
    with pytest.raises(InputError, match="both -1 and \\+1"):
        ObservabilityBlend(make_estimator("logistic"), (1, 2)).fit(X, np.ones(len(X), int))
    with pytest.raises(InputError, match="weight"):
        ObservabilityBlend(make_estimator("logistic"), (1, 2), weight=1.5).fit(X, y)


class _NanWhereMissing(ClassifierMixin, BaseEstimator):
    """A learner whose failure probability is NaN where column 0 is (a stand-in for any learner that
    passes a missing value through)."""

    def fit(self, X, y):
        self.classes_ = np.array([-1, 1])
        return self

    def predict_proba(self, X):
        p = 1.0 / (1.0 + np.exp(-np.asarray(X, dtype=np.float64)[:, 0]))
        return np.c_[p, 1.0 - p]


def test_a_nan_training_score_is_left_out_of_the_ranks_instead_of_making_every_rank_zero():
    X, y, _ = _data()
    Xn = X.copy()
    Xn[7, 0] = np.nan  # one training frame without a learner score
    est = ObservabilityBlend(_NanWhereMissing(), (1, 2), weight=0.0).fit(Xn, y)
    ok = np.isfinite(Xn[:, 0])
    p = 1.0 / (1.0 + np.exp(-X[ok, 0]))
    np.testing.assert_allclose(est.learner_quantiles_, np.quantile(p, np.linspace(0, 1, 257)))
    Xt, _, _ = _data(200, seed=4)
    pt = 1.0 / (1.0 + np.exp(-Xt[:, 0]))
    np.testing.assert_allclose(est.blend_score(Xt), _rank(est.learner_quantiles_, pt), atol=1e-12)
    assert 0.3 < est.blend_score(Xt).mean() < 0.7  # np.quantile's all-NaN quantiles gave every frame 0
    Xn[:, 0] = np.nan
    with pytest.raises(InputError, match="NaN on every training frame"):
        ObservabilityBlend(_NanWhereMissing(), (1, 2)).fit(Xn, y)


def test_a_nan_score_at_prediction_ranks_as_the_most_failure_like():
    """A frame whose learner passes a NaN probability through ranks 1 in that member: the blend counts it
    toward failure."""
    X, y, _ = _data()
    est = ObservabilityBlend(_NanWhereMissing(), (1, 2), weight=0.0).fit(X, y)
    Xt, _, _ = _data(50, seed=5)
    Xt[[3, 9], 0] = np.nan
    score = est.blend_score(Xt)
    assert score[3] == score[9] == 1.0 and (score[np.isfinite(Xt[:, 0])] < 1.0).all()
    assert (est.predict(Xt)[[3, 9]] == -1).all()
