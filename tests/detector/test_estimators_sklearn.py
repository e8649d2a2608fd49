"""scikit-learn's estimator checks on the project's own estimators.

:class:`~detector.descriptors.SceneDescriptors` passes every check. The physics baselines and the rules read
fixed, named descriptor columns (two, one and twenty) and decide FAILURE or FAVORABLE (-1/+1) whatever labels
they are shown, and :class:`~detector.physics.PhysicsDescriptors` reads a list of scans: the checks that feed
another width, other labels or a feature matrix cannot apply, and are listed in :data:`EXPECTED_FAILED` with
the reason (scikit-learn marks each as an expected failure). The contract they would check (fit returns
self, NotFittedError before fit, parameters left alone, learned state ending in ``_``, clone and pickle) is
checked below at the estimators' own widths.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from detector.descriptors import SceneDescriptors
from detector.physics import DegeneracyClassifier, ObservabilityClassifier, PhysicsDescriptors
from detector.rules import RuleClassifier

_OBS = (
    "reads exactly its two columns crb_xy, crb_yaw and decides -1/+1 whatever labels it is shown: the check "
    "feeds another width or expects its own labels back"
)
_DEG = (
    "reads exactly its one column degeneracy and learns from labels -1 (failure) / +1 (favorable) only: the "
    "check feeds another width or other labels"
)
_RULES = "reads exactly the 20 descriptor columns d1..d20 (the paper's rules): the check feeds another width"
_SCANS = "its input is a list of (N_k, 2) scans of different sizes, not a feature matrix"
_ONE_LABEL = "decides -1/+1 from the scan's physics whatever single label it was fitted on"
_NO_Y = "the rules learn nothing: y is optional"

#: Checks that cannot apply, with the reason; scikit-learn verifies that each does fail.
EXPECTED_FAILED = {
    ObservabilityClassifier: {  # 21 of the 55 checks (scikit-learn 1.9)
        "check_classifiers_classes": _OBS,
        "check_classifiers_one_label": _ONE_LABEL,
        "check_classifiers_regression_target": _OBS,
        "check_classifiers_train": _OBS,
        "check_dict_unchanged": _OBS,
        "check_dont_overwrite_parameters": _OBS,
        "check_dtype_object": _OBS,
        "check_estimators_dtypes": _OBS,
        "check_estimators_nan_inf": _OBS,
        "check_estimators_pickle": _OBS,
        "check_f_contiguous_array_estimator": _OBS,
        "check_fit2d_1feature": _OBS,
        "check_fit2d_1sample": _OBS,
        "check_fit2d_predict1d": _OBS,
        "check_fit_score_takes_y": _OBS,
        "check_methods_sample_order_invariance": _OBS,
        "check_methods_subset_invariance": _OBS,
        "check_n_features_in_after_fitting": _OBS,
        "check_pipeline_consistency": _OBS,
        "check_positive_only_tag_during_fit": _OBS,
        "check_supervised_y_2d": _OBS,
    },
    DegeneracyClassifier: {  # 28 of the 55 checks (scikit-learn 1.9)
        "check_classifier_data_not_an_array": _DEG,
        "check_classifiers_classes": _DEG,
        "check_classifiers_one_label": _ONE_LABEL,
        "check_classifiers_regression_target": _DEG,
        "check_classifiers_train": _DEG,
        "check_dict_unchanged": _DEG,
        "check_dont_overwrite_parameters": _DEG,
        "check_dtype_object": _DEG,
        "check_estimators_dtypes": _DEG,
        "check_estimators_fit_returns_self": _DEG,
        "check_estimators_nan_inf": _DEG,
        "check_estimators_overwrite_params": _DEG,
        "check_estimators_pickle": _DEG,
        "check_f_contiguous_array_estimator": _DEG,
        "check_fit2d_1feature": _DEG,
        "check_fit2d_1sample": _DEG,
        "check_fit2d_predict1d": _DEG,
        "check_fit_check_is_fitted": _DEG,
        "check_fit_idempotent": _DEG,
        "check_fit_score_takes_y": _DEG,
        "check_methods_sample_order_invariance": _DEG,
        "check_methods_subset_invariance": _DEG,
        "check_n_features_in": _DEG,
        "check_n_features_in_after_fitting": _DEG,
        "check_pipeline_consistency": _DEG,
        "check_positive_only_tag_during_fit": _DEG,
        "check_readonly_memmap_input": _DEG,
        "check_supervised_y_2d": _DEG,
    },
    RuleClassifier: {  # 29 of the 54 checks (scikit-learn 1.9)
        "check_classifier_data_not_an_array": _RULES,
        "check_classifiers_classes": _RULES,
        "check_classifiers_one_label": _ONE_LABEL,
        "check_classifiers_regression_target": _RULES,
        "check_classifiers_train": _RULES,
        "check_dict_unchanged": _RULES,
        "check_dont_overwrite_parameters": _RULES,
        "check_dtype_object": _RULES,
        "check_estimators_dtypes": _RULES,
        "check_estimators_fit_returns_self": _RULES,
        "check_estimators_nan_inf": _RULES,
        "check_estimators_overwrite_params": _RULES,
        "check_estimators_pickle": _RULES,
        "check_f_contiguous_array_estimator": _RULES,
        "check_fit2d_1feature": _RULES,
        "check_fit2d_1sample": _RULES,
        "check_fit2d_predict1d": _RULES,
        "check_fit_check_is_fitted": _RULES,
        "check_fit_idempotent": _RULES,
        "check_fit_score_takes_y": _RULES,
        "check_methods_sample_order_invariance": _RULES,
        "check_methods_subset_invariance": _RULES,
        "check_n_features_in": _RULES,
        "check_n_features_in_after_fitting": _RULES,
        "check_pipeline_consistency": _RULES,
        "check_positive_only_tag_during_fit": _RULES,
        "check_readonly_memmap_input": _RULES,
        "check_requires_y_none": _NO_Y,
        "check_supervised_y_2d": _RULES,
    },
    PhysicsDescriptors: {  # 23 of the 46 checks (scikit-learn 1.9)
        "check_complex_data": _SCANS,
        "check_dict_unchanged": _SCANS,
        "check_dtype_object": _SCANS,
        "check_estimator_sparse_array": _SCANS,
        "check_estimator_sparse_matrix": _SCANS,
        "check_estimator_sparse_tag": _SCANS,
        "check_estimators_dtypes": _SCANS,
        "check_estimators_empty_data_messages": _SCANS,
        "check_estimators_nan_inf": _SCANS,
        "check_estimators_pickle": _SCANS,
        "check_f_contiguous_array_estimator": _SCANS,
        "check_fit1d": _SCANS,
        "check_fit2d_predict1d": _SCANS,
        "check_fit_score_takes_y": _SCANS,
        "check_methods_sample_order_invariance": _SCANS,
        "check_methods_subset_invariance": _SCANS,
        "check_n_features_in": _SCANS,
        "check_n_features_in_after_fitting": _SCANS,
        "check_pipeline_consistency": _SCANS,
        "check_transformer_data_not_an_array": _SCANS,
        "check_transformer_general": _SCANS,
        "check_transformer_preserve_dtypes": _SCANS,
        "check_transformers_unfitted_stateless": _SCANS,
    },
}


def _expected_failed(estimator) -> dict:
    return EXPECTED_FAILED.get(type(estimator), {})


@pytest.mark.slow
@parametrize_with_checks(
    [
        ObservabilityClassifier(),
        DegeneracyClassifier(),
        RuleClassifier(),
        PhysicsDescriptors(),
        SceneDescriptors(),
    ],
    expected_failed_checks=_expected_failed,
)
def test_sklearn_contract(estimator, check):
    check(estimator)


# ---------------------------------------------------------------- the contract at the estimators' widths

RNG = np.random.default_rng(0)
OBS_X = np.c_[RNG.uniform(-4, 0, 40), RNG.uniform(-5, -1, 40)]  # log10 m, log10 rad
DEG_X = RNG.uniform(-6, 2, (40, 1))  # log10 of the smallest eigenvalue
DEG_Y = np.where(DEG_X[:, 0] < -2, -1, 1)


@pytest.mark.parametrize(
    "estimator, X, y",
    [
        (ObservabilityClassifier(max_sigma_xy=0.02), OBS_X, None),
        (DegeneracyClassifier(), DEG_X, DEG_Y),
        (DegeneracyClassifier(threshold=-1.0), DEG_X, DEG_Y),
    ],
    ids=["observability", "degeneracy", "degeneracy-fixed"],
)
def test_physics_baselines_keep_the_contract(estimator, X, y):
    params = estimator.get_params()
    with pytest.raises(NotFittedError):
        estimator.predict(X)
    with pytest.raises(NotFittedError):
        estimator.decision_function(X)
    assert estimator.fit(X, y) is estimator
    assert estimator.get_params() == params  # fit changes no parameter
    learned = set(vars(estimator)) - set(params)
    assert learned and all(a.endswith("_") for a in learned), learned
    assert estimator.n_features_in_ == X.shape[1]
    decision = estimator.predict(X)
    assert set(np.unique(decision)) <= {-1, 1}
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(estimator)).predict(X), decision)
    np.testing.assert_array_equal(clone(estimator).fit(X, y).predict(X), decision)
    with pytest.raises(ValueError, match="features"):
        estimator.predict(np.c_[X, X])


def test_degeneracy_threshold_is_learned_state_and_refuses_other_labels():
    clf = DegeneracyClassifier().fit(DEG_X, DEG_Y)
    assert clf.threshold is None and -2.2 < clf.threshold_ < -1.8
    np.testing.assert_array_equal(clf.predict(DEG_X), DEG_Y)  # separable: every training frame right
    with pytest.raises(ValueError, match="labels must be -1"):
        DegeneracyClassifier().fit(DEG_X, (DEG_Y > 0).astype(int))
    with pytest.raises(ValueError, match="requires y"):
        DegeneracyClassifier().fit(DEG_X)


def test_physics_descriptors_are_stateless_and_check_their_input():
    square = np.array(
        [[x, y] for x in np.linspace(-5, 5, 40) for y in (-5.0, 5.0)]
        + [[x, y] for y in np.linspace(-5, 5, 40) for x in (-5.0, 5.0)]
    )
    tr = PhysicsDescriptors(sigma_r=0.02)
    out = tr.transform([square])  # stateless: no fit needed
    assert tr.fit([square]) is tr and tr.get_params() == {"sigma_r": 0.02}
    np.testing.assert_array_equal(tr.transform([square]), out)
    assert out.shape == (1, 3) and np.isfinite(out).all()
    with pytest.raises(ValueError, match="list of"):
        tr.transform(3.0)
