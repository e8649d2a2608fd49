"""The decision makers of paper section IV-E: the inference rules and the learners, in one registry.

Every method maps the descriptor columns of a frame to a decision (+1 favorable, -1 failure) and to a
*failure score*, higher for a more likely failure (:func:`failure_score`):

1. ``rules``: the paper's inference rules (IV-E.1, :class:`detector.RuleClassifier`). It learns nothing
   and reads exactly the 20 paper descriptors. Its score is 1 for failure and 0 for favorable.
2. The five learners of IV-E.2, each a scikit-learn pipeline:

   ================  =================================================================================
   ``logistic``      logit regression
   ``mlp``           multilayer perceptron
   ``ensemble-mlp``  a bagged ensemble of MLPs, each trained on a bootstrap sample
   ``forest``        decision forest (random forest)
   ``adaboost``      adaptive boosting (SAMME) of shallow decision trees
   ================  =================================================================================

3. ``hgb``: histogram gradient boosting, beside the paper's five.
4. The physics baselines ``observability`` (Censi's Cramér-Rao bound from estimated normals) and
   ``degeneracy`` (Zhang, Kaess & Singh's degeneracy factor), which read the physics descriptors of
   :mod:`detector.physics` instead of the paper's 20 (:data:`METHOD_COLUMNS`).

Scaling. The descriptors are non-negative counts, cardinals, an angle and a distance, with heavy tails (a
vegetation frame has thousands of points, a tunnel a few hundred). The models that are sensitive to
feature scale (``logistic``, ``mlp``, ``ensemble-mlp``) first take :class:`SignedLog1p` then a
``StandardScaler``; the tree models need neither, since a monotone transform of a feature does not change
the splits a tree can make.

Hyper-parameters. The defaults in :data:`DEFAULTS` were chosen by :func:`detector.learn.cv.tune`: a grid
search (the grids are :data:`GRIDS`) scored by the correct classification rate under 5-fold
cross-validation that groups frames by sequence, so one environment is never in two folds, on the
training split of the ``fd`` preset at full size (15,686 frames, 80 environments). The measured
cross-validation rates are in ``docs/decision.md``. The members of ``ensemble-mlp`` take the hyper-parameters
chosen for ``mlp`` (a grid point of the ensemble costs eight MLP fits per fold). ``slamfd train --tune``
repeats the search on any dataset.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.ensemble import (
    AdaBoostClassifier,
    BaggingClassifier,
    HistGradientBoostingClassifier,
    RandomForestClassifier,
)
from sklearn.linear_model import LogisticRegression
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils.validation import check_is_fitted, validate_data

from slamfd.core.errors import InputError

from ..physics import DegeneracyClassifier, ObservabilityClassifier
from ..rules import FAILURE, FAVORABLE, RuleClassifier
from .names import BASELINES, LEARNERS, METHODS, TITLES  # noqa: F401 (re-exported)


class SignedLog1p(TransformerMixin, BaseEstimator):
    """``sign(x) * log(1 + |x|)`` on every column: compresses heavy-tailed counts, keeps 0 at 0.

    Stateless; ``fit`` only records the number of features (and names).

    Examples
    --------
    >>> SignedLog1p().fit_transform([[0.0, np.e - 1.0, -(np.e - 1.0)]])
    array([[ 0.,  1., -1.]])
    """

    def fit(self, X, y=None):
        """Record the number of features (and their names) of ``X`` (n, k); return self."""
        validate_data(self, X, reset=True)
        return self

    def transform(self, X):
        """``sign(X) * log1p(|X|)``, same shape (n, k) as ``X``."""
        check_is_fitted(self, "n_features_in_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return np.sign(X) * np.log1p(np.abs(X))


def _scaled(model) -> Pipeline:
    return Pipeline([("log", SignedLog1p()), ("scale", StandardScaler()), ("model", model)])


def _logistic(C: float = 1.0) -> Pipeline:
    return _scaled(LogisticRegression(C=C, max_iter=2000))


def _mlp(hidden: tuple = (64, 32), alpha: float = 1e-3, random_state: int = 0) -> Pipeline:
    return _scaled(
        MLPClassifier(
            hidden_layer_sizes=hidden,
            alpha=alpha,
            max_iter=400,
            early_stopping=True,
            n_iter_no_change=20,
            random_state=random_state,
        )
    )


def _ensemble_mlp(
    hidden: tuple = (64, 32), alpha: float = 1e-3, n_estimators: int = 8, random_state: int = 0
) -> Pipeline:
    member = MLPClassifier(
        hidden_layer_sizes=hidden, alpha=alpha, max_iter=400, early_stopping=True, n_iter_no_change=20
    )
    return _scaled(BaggingClassifier(member, n_estimators=n_estimators, random_state=random_state))


def _forest(
    n_estimators: int = 200,
    min_samples_leaf: int = 2,
    max_features: str | float = "sqrt",
    random_state: int = 0,
) -> Pipeline:
    return Pipeline(
        [
            (
                "model",
                RandomForestClassifier(
                    n_estimators=n_estimators,
                    min_samples_leaf=min_samples_leaf,
                    max_features=max_features,
                    random_state=random_state,
                ),
            )
        ]
    )


def _adaboost(
    n_estimators: int = 300, max_depth: int = 3, learning_rate: float = 0.5, random_state: int = 0
) -> Pipeline:
    return Pipeline(
        [
            (
                "model",
                AdaBoostClassifier(
                    DecisionTreeClassifier(max_depth=max_depth),
                    n_estimators=n_estimators,
                    learning_rate=learning_rate,
                    random_state=random_state,
                ),
            )
        ]
    )


def _hgb(
    max_iter: int = 300,
    learning_rate: float = 0.1,
    max_leaf_nodes: int = 31,
    random_state: int = 0,
    monotonic_cst=None,
) -> Pipeline:
    return Pipeline(
        [
            (
                "model",
                HistGradientBoostingClassifier(
                    max_iter=max_iter,
                    learning_rate=learning_rate,
                    max_leaf_nodes=max_leaf_nodes,
                    early_stopping=False,
                    random_state=random_state,
                    monotonic_cst=monotonic_cst,
                ),
            )
        ]
    )


def _rules() -> RuleClassifier:
    return RuleClassifier()


#: Method name -> factory of an unfitted estimator (keyword arguments are its hyper-parameters).
FACTORIES: dict[str, Callable] = {
    "rules": _rules,
    "logistic": _logistic,
    "mlp": _mlp,
    "ensemble-mlp": _ensemble_mlp,
    "forest": _forest,
    "adaboost": _adaboost,
    "hgb": _hgb,
    "observability": ObservabilityClassifier,
    "degeneracy": DegeneracyClassifier,
}
#: The columns a method reads when it does not read the descriptor columns it is given.
METHOD_COLUMNS: dict[str, tuple[str, ...]] = {
    "observability": ObservabilityClassifier.columns,
    "degeneracy": DegeneracyClassifier.columns,
}

#: Hyper-parameter grids searched by :func:`detector.learn.cv.tune` (keyword arguments of the factories).
GRIDS: dict[str, dict[str, list]] = {
    "logistic": {"C": [0.01, 0.1, 1.0, 10.0]},
    "mlp": {"hidden": [(32,), (64, 32), (128, 64)], "alpha": [1e-4, 1e-3, 1e-2]},
    "ensemble-mlp": {"hidden": [(32,), (64, 32)], "alpha": [1e-3, 1e-2]},
    "forest": {"min_samples_leaf": [1, 2, 5, 10], "max_features": ["sqrt", 0.5]},
    "adaboost": {"max_depth": [1, 2, 3], "learning_rate": [0.1, 0.5, 1.0]},
    "hgb": {"learning_rate": [0.05, 0.1], "max_leaf_nodes": [15, 31, 63]},
}
#: The chosen hyper-parameters (see the module docstring): what ``make_estimator(name)`` builds.
DEFAULTS: dict[str, dict] = {
    "rules": {},
    "logistic": {"C": 1.0},
    "mlp": {"hidden": (64, 32), "alpha": 1e-2},
    "ensemble-mlp": {"hidden": (64, 32), "alpha": 1e-2},  # the members take the MLP's choice
    "forest": {"min_samples_leaf": 10, "max_features": "sqrt"},
    "adaboost": {"max_depth": 3, "learning_rate": 1.0},
    "hgb": {"learning_rate": 0.1, "max_leaf_nodes": 63},
    "observability": {},
    "degeneracy": {},
}


def check_method(name: str) -> str:
    """Return ``name`` if it is a method, else raise an error that lists the methods."""
    if name not in FACTORIES:
        raise InputError(f"unknown method {name!r}; methods: {', '.join(FACTORIES)}")
    return name


#: The fewest training frames a method fits on: the MLPs stop early on a validation split of 10 % of the
#: frames, which must hold both labels (``mlp``: 20 frames give it 2). Each member of ``ensemble-mlp`` sees
#: the frames its bootstrap did not draw with weight 0, and fails when its split holds only such frames:
#: about exp(-0.1 n) a member (0.7 % at 50 frames, 5e-5 at 100), which :func:`fit_checked` reports in one
#: line.
MIN_TRAIN_FRAMES = {"mlp": 20, "ensemble-mlp": 50}


def check_trainable(method: str, y, where: str = "") -> None:
    """Refuse, in one line that starts with ``where``, training ``method`` on the labels ``y``: too few
    frames (:data:`MIN_TRAIN_FRAMES`) or fewer than 2 of a label."""
    need = MIN_TRAIN_FRAMES.get(method)
    if need is None:
        return
    labels, counts = np.unique(np.asarray(y), return_counts=True)
    if len(y) < need or len(labels) < 2 or counts.min() < 2:
        names = ["failure" if v == FAILURE else "favorable" for v in labels]
        held = ", ".join(f"{n} {name}" for n, name in zip(counts, names, strict=True))
        raise InputError(
            f"{where}method {method!r} needs at least {need} training frames with 2 of each label (it "
            f"stops early on 10 % of them), but was given {len(y)} ({held or 'none'}): train it on more "
            f"frames, or choose a method without early stopping (forest, logistic, hgb)"
        )


def fit_checked(est, X, y, method: str, where: str = ""):
    """``est.fit(X, y)`` for ``method``, after :func:`check_trainable`; a bagged MLP member whose
    early-stopping split drew none of the frames (scikit-learn's "Sample weights must contain at least one
    non-zero number") is one :class:`InputError` line, not a traceback."""
    check_trainable(method, y, where)
    try:
        return est.fit(X, y)
    except ValueError as err:
        if "at least one non-zero" not in str(err):
            raise
        raise InputError(
            f"{where}method {method!r}: a member of the ensemble drew none of the frames of its "
            f"early-stopping split, which happens on small training sets ({len(y)} frames here): train it "
            f"on more frames, or choose another method"
        ) from None


def make_estimator(name: str, **params):
    """An unfitted estimator of method ``name`` with the chosen hyper-parameters, updated by ``params``.

    Parameters
    ----------
    name : one of :data:`METHODS`.
    **params : hyper-parameters of that method's factory (see :data:`GRIDS`), for example ``C=0.1``.

    Raises
    ------
    InputError
        For an unknown method or hyper-parameter.
    """
    factory = FACTORIES[check_method(name)]
    kw = {**DEFAULTS[name], **params}
    try:
        return factory(**kw)
    except TypeError as err:
        raise InputError(f"method {name!r}: {err}") from None


def failure_score(estimator, X) -> np.ndarray:
    """Score of every row, higher for a more likely failure: the probability of class -1 where the estimator
    gives probabilities, else minus its ``decision_function`` (positive means favorable), else 1 for a
    failure decision and 0 for favorable.

    Returns
    -------
    ndarray of shape (n,), float64.
    """
    classes = list(getattr(estimator, "classes_", [FAILURE, FAVORABLE]))
    if hasattr(estimator, "predict_proba") and not isinstance(estimator, RuleClassifier):  # the learners
        proba = estimator.predict_proba(X)
        if FAILURE in classes:
            return np.asarray(proba[:, classes.index(FAILURE)], dtype=np.float64)
        return np.zeros(len(proba))  # trained on favorable frames only: no failure seen
    if hasattr(estimator, "decision_function"):
        return -np.asarray(estimator.decision_function(X), dtype=np.float64)
    return (np.asarray(estimator.predict(X)) == FAILURE).astype(np.float64)
