"""scikit-learn's shared estimator contract over every learner pipeline and the SignedLog1p transformer.

The learners run with fewer members than their defaults (``n_estimators``, ``max_iter``) so the ~40 checks
per estimator stay quick; the contract does not depend on those sizes. Checks that do not apply are listed
in :data:`EXPECTED_FAILED` with the reason, and scikit-learn verifies that they do fail as expected.
"""

from __future__ import annotations

import pytest
import sklearn
from sklearn.ensemble import BaggingClassifier, RandomForestClassifier
from sklearn.neural_network import MLPClassifier
from sklearn.utils.estimator_checks import parametrize_with_checks

from detector.learn.methods import LEARNERS, SignedLog1p, make_estimator

SMALL = {
    "logistic": {},
    "mlp": {"hidden": (8,)},
    "ensemble-mlp": {"hidden": (8,), "n_estimators": 3},
    "forest": {"n_estimators": 10},
    "adaboost": {"n_estimators": 10},
    "hgb": {"max_iter": 20},
}


def _estimators():
    # the pipelines' final steps: Pipeline itself fits its steps in place, which two generic checks
    # (check_estimators_overwrite_params, check_dont_overwrite_parameters) reject by design
    return [SignedLog1p(), *[make_estimator(m, **SMALL[m]).steps[-1][1] for m in LEARNERS]]


_EARLY_STOPPING = (
    "the MLPs stop early on a 10 % validation split, which the checks' 10- to 30-sample sets are too small "
    "to hold (and partial_fit refuses early stopping); the descriptors of a dataset are thousands of frames"
)
_WEIGHTS = "bootstrap resampling draws different samples for a weight of 2 than for a repeated row"
_MLP_FAILS = (
    "check_classifiers_one_label",
    "check_classifiers_train",
    "check_estimators_nan_inf",
    "check_fit2d_1feature",
    "check_fit_score_takes_y",
    "check_n_features_in_after_fitting",
    "check_estimators_partial_fit_n_features",
)
#: Checks that do not apply, with the reason; scikit-learn verifies that each does fail.
EXPECTED_FAILED = {
    MLPClassifier: {
        **dict.fromkeys(_MLP_FAILS, _EARLY_STOPPING),
        "check_sample_weight_equivalence_on_sparse_data": _EARLY_STOPPING,
    },
    BaggingClassifier: {
        **dict.fromkeys(
            (
                "check_classifiers_one_label",
                "check_classifiers_train",
                "check_estimators_nan_inf",
                "check_fit2d_1feature",
            ),
            _EARLY_STOPPING,
        ),
        "check_sample_weights_not_an_array": _EARLY_STOPPING,
        "check_sample_weights_pandas_series": _EARLY_STOPPING,  # run only where pandas is installed
        "check_sample_weight_equivalence_on_dense_data": _WEIGHTS,
        "check_sample_weight_equivalence_on_sparse_data": _WEIGHTS,
    },
    RandomForestClassifier: {
        "check_sample_weight_equivalence_on_dense_data": _WEIGHTS,
        "check_sample_weight_equivalence_on_sparse_data": _WEIGHTS,
    },
}


#: The same before scikit-learn 1.7 (the declared floor is 1.6), where the MLP takes no ``sample_weight``
#: (so a bagging of MLPs refuses one) and its early stopping cannot score string classes: found by running
#: these checks at the floor (the minimum-versions job runs them now; it left the slow tests out then).
_NO_MLP_WEIGHTS = "scikit-learn < 1.7: the MLP takes no sample_weight, so the bagging of MLPs refuses one"
EXPECTED_FAILED_BEFORE_1_7 = {
    MLPClassifier: {
        "check_classifiers_classes": "scikit-learn < 1.7: the MLP's early stopping scores string classes "
        "with isnan, which an object array refuses",
    },
    BaggingClassifier: {
        "check_n_features_in_after_fitting": _EARLY_STOPPING,
        **dict.fromkeys(
            (
                "check_sample_weights_list",
                "check_sample_weights_shape",
                "check_sample_weights_not_overwritten",
                "check_classifiers_one_label_sample_weights",
            ),
            _NO_MLP_WEIGHTS,
        ),
    },
}


#: And the checks that the early stopping fails from scikit-learn 1.7 on but passes before it (measured at
#: the floor, 1.6.0, by the minimum-versions job: they came out XPASS).
PASSING_BEFORE_1_7 = {
    MLPClassifier: ("check_classifiers_one_label",),
    BaggingClassifier: ("check_classifiers_train",),
}


def _expected_failed(estimator) -> dict:
    out = dict(EXPECTED_FAILED.get(type(estimator), {}))
    if tuple(int(v) for v in sklearn.__version__.split(".")[:2]) < (1, 7):
        out.update(EXPECTED_FAILED_BEFORE_1_7.get(type(estimator), {}))
        for name in PASSING_BEFORE_1_7.get(type(estimator), ()):
            out.pop(name, None)
    return out


@pytest.mark.slow
@parametrize_with_checks(_estimators(), expected_failed_checks=_expected_failed)
def test_sklearn_contract(estimator, check):
    check(estimator)
