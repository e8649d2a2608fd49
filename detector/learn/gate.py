"""A rule in front of a learner: a frame whose registration disagrees with the odometry by more than ``k``
expected errors is a failure, whatever the learner says (a candidate of the car recipe).

The disagreement is the ``shape_odom_gap`` column (:mod:`detector.scanshape`): the registration onto the
previous scan against the odometry increment, in units of the odometry model's expected error for the
step. A static world puts it near 1; a world that moved (traffic that the registration follows), a
registration that slid along a corridor or jumped a pitch, far above. A learner cannot read that from
its training set when the traffic is held out (trees do not extrapolate); the rule needs no traffic in
training, only ``k``, which the recipe chose by leave-one-family-out (docs/decision.md).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

from slamfd.core.errors import InputError

from ..rules import FAILURE, FAVORABLE


class OdometryGate(ClassifierMixin, BaseEstimator):
    """Failure where column ``gate_column`` of X exceeds ``k``; elsewhere the learner on ``learner_columns``.

    Parameters
    ----------
    estimator : an unfitted scikit-learn classifier with ``predict_proba`` (labels -1 failure, +1 favorable).
    learner_columns : ints, the columns of X the learner reads.
    gate_column : int, the column of X the rule reads (``shape_odom_gap``, in expected errors).
    k : float, the rule's bound (expected errors).
    """

    def __init__(self, estimator=None, learner_columns=(0,), gate_column: int = 0, k: float = 20.0):
        self.estimator = estimator
        self.learner_columns = learner_columns
        self.gate_column = gate_column
        self.k = k

    def fit(self, X, y):
        """Fit the learner on its columns of ``X`` (n, D) and the labels ``y`` (n,). Return self."""
        if self.estimator is None:
            raise InputError("OdometryGate needs an estimator")
        X = np.asarray(X, dtype=np.float64)
        cols = list(self.learner_columns)
        if X.ndim != 2 or not cols or max(cols + [int(self.gate_column)]) >= X.shape[1]:
            raise InputError(
                f"OdometryGate: columns {cols} and {self.gate_column} do not index X of shape {X.shape}"
            )
        self.estimator_ = clone(self.estimator).fit(X[:, cols], np.asarray(y))
        self.classes_ = np.array([FAILURE, FAVORABLE])
        self.n_features_in_ = X.shape[1]
        return self

    def gated(self, X) -> np.ndarray:
        """Whether the rule decides each row of ``X`` (n, D): (n,) bool."""
        return np.asarray(X, dtype=np.float64)[:, int(self.gate_column)] > float(self.k)

    def predict_proba(self, X) -> np.ndarray:
        """(n, 2) probabilities of the classes ``classes_`` (-1, +1): 1 for a failure where the rule decides,
        else the learner's."""
        check_is_fitted(self, "estimator_")
        X = np.asarray(X, dtype=np.float64)
        proba = self.estimator_.predict_proba(X[:, list(self.learner_columns)])
        p = np.asarray(proba[:, list(self.estimator_.classes_).index(FAILURE)], dtype=np.float64)
        p = np.where(self.gated(X), 1.0, p)
        return np.c_[p, 1.0 - p]

    def predict(self, X) -> np.ndarray:
        """-1 (failure) where the rule decides or the learner's failure probability is at least 0.5."""
        return np.where(self.predict_proba(X)[:, 0] >= 0.5, FAILURE, FAVORABLE)


def gated(estimator, gate: dict, columns) -> OdometryGate:
    """``estimator`` (unfitted) behind the rule ``gate`` (``{"column": NAME, "k": K}``) for features named
    ``columns``: the learner reads every column but the rule's.

    Raises
    ------
    InputError
        When ``columns`` lack the rule's column or ``gate`` is malformed.
    """
    try:
        name, k = str(gate["column"]), float(gate["k"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"a gate is {{column: NAME, k: NUMBER}}, not {gate!r}") from None
    cols = list(columns)
    if name not in cols:
        raise InputError(f"the gate reads the column {name!r}, which the columns lack")
    g = cols.index(name)
    return OdometryGate(
        estimator, learner_columns=tuple(i for i in range(len(cols)) if i != g), gate_column=g, k=k
    )
