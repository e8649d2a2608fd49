"""A learner and the observability baseline, averaged by rank (a candidate of the single-scanner recipe).

:class:`ObservabilityBlend` fits a learner on the frames it is given and scores a frame by the mean of two
ranks, each an empirical distribution function taken on the *training* frames:

- the rank of the learner's failure probability among the training frames' probabilities;
- the rank of the observability margin (:meth:`detector.physics.ObservabilityClassifier.decision_score`:
  the larger of ``crb_xy`` and ``crb_yaw`` over the label rule's bounds, in decades) among the training
  frames' margins.

Both ranks lie in [0, 1], so the blend is a failure probability in the sense the decision threshold needs
(``FixedThresholdClassifier`` decides on ``predict_proba``). It is a per-frame score: a frame's score does
not depend on the other frames being scored, so a model file can ship it. Ranking within each tested log
instead would give the same ROC AUC for either member alone, and a slightly different blend.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

from slamfd.core.errors import InputError

from ..physics import ObservabilityClassifier
from ..rules import FAILURE, FAVORABLE

#: The baselines a learner can be blended with (:func:`blended`).
BLENDS = ("observability",)
#: Points of each member's stored distribution function (quantiles of the training scores).
QUANTILES = 257


def _ecdf(q: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Mid-rank of every value of ``s`` (n,) among the sorted quantiles ``q`` (Q,), in [0, 1]."""
    lo = np.searchsorted(q, s, side="left")
    hi = np.searchsorted(q, s, side="right")
    return (lo + hi) / (2.0 * len(q))


class ObservabilityBlend(ClassifierMixin, BaseEstimator):
    """Rank average of a learner's failure probability and the observability margin (module docstring).

    Parameters
    ----------
    estimator : an unfitted scikit-learn classifier with ``predict_proba`` (labels -1 failure, +1 favorable).
    crb_columns : (2,) int, the indices of ``crb_xy`` and ``crb_yaw`` (log10 m, log10 rad) among X's columns.
    weight : float in [0, 1], default 0.5: the observability rank's weight.
    max_sigma_xy, max_sigma_yaw_deg : the observability baseline's bounds (m, degrees).
    """

    def __init__(
        self,
        estimator=None,
        crb_columns=(0, 1),
        weight: float = 0.5,
        max_sigma_xy: float = 0.05,
        max_sigma_yaw_deg: float = 0.33,
    ):
        self.estimator = estimator
        self.crb_columns = crb_columns
        self.weight = weight
        self.max_sigma_xy = max_sigma_xy
        self.max_sigma_yaw_deg = max_sigma_yaw_deg

    def _margin(self, X) -> np.ndarray:
        idx = list(self.crb_columns)
        obs = ObservabilityClassifier(self.max_sigma_xy, self.max_sigma_yaw_deg).fit(X[:, idx])
        return obs.decision_score(X[:, idx])

    def _learner(self, X) -> np.ndarray:
        proba = self.estimator_.predict_proba(X)
        return np.asarray(proba[:, list(self.estimator_.classes_).index(FAILURE)], dtype=np.float64)

    def fit(self, X, y):
        """Fit the learner on ``X`` (n, D) and labels ``y`` (n,), and store both members' distribution
        functions over the training frames whose score is not NaN (a frame with a NaN bound has no
        margin). Return self."""
        if self.estimator is None:
            raise InputError("ObservabilityBlend needs an estimator")
        if not 0.0 <= float(self.weight) <= 1.0:
            raise InputError(f"ObservabilityBlend: weight must lie in [0, 1], not {self.weight}")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or len(self.crb_columns) != 2 or max(self.crb_columns) >= X.shape[1]:
            raise InputError(f"ObservabilityBlend: crb_columns {self.crb_columns} do not index X {X.shape}")
        y = np.asarray(y)
        if set(np.unique(y)) != {FAILURE, FAVORABLE}:
            raise InputError("ObservabilityBlend: the training labels must hold both -1 and +1")
        self.estimator_ = clone(self.estimator).fit(X, y)
        grid = np.linspace(0.0, 1.0, QUANTILES)
        # over the finite training scores: one NaN would make every quantile NaN, and every rank 0
        learner, margin = self._learner(X), self._margin(X)
        for name, s in (("learner's probability", learner), ("observability margin", margin)):
            if not np.isfinite(s).any():
                raise InputError(f"ObservabilityBlend: the {name} is NaN on every training frame")
        self.learner_quantiles_ = np.nanquantile(learner, grid)
        self.margin_quantiles_ = np.nanquantile(margin, grid)
        self.classes_ = np.array([FAILURE, FAVORABLE])
        self.n_features_in_ = X.shape[1]
        return self

    def blend_score(self, X) -> np.ndarray:
        """The blended failure score (n,) in [0, 1]: ``(1 - weight)`` times the learner's rank plus
        ``weight`` times the observability margin's rank.

        A NaN learner probability (a learner that passes a missing value through) ranks as 1, above
        every training frame: such a frame counts toward failure, never toward a favorable decision. (A
        NaN bound column is refused by the observability margin.)"""
        check_is_fitted(self, "estimator_")
        X = np.asarray(X, dtype=np.float64)
        w = float(self.weight)
        a = _ecdf(self.learner_quantiles_, self._learner(X))
        b = _ecdf(self.margin_quantiles_, self._margin(X))
        return (1.0 - w) * a + w * b

    def predict_proba(self, X) -> np.ndarray:
        """(n, 2) probabilities of the classes ``classes_`` (-1, +1): the blended score and its complement."""
        p = self.blend_score(X)
        return np.c_[p, 1.0 - p]

    def predict(self, X) -> np.ndarray:
        """-1 (failure) where the blended score is at least 0.5, else +1."""
        return np.where(self.blend_score(X) >= 0.5, FAILURE, FAVORABLE)


def blended(estimator, blend: str, columns) -> ObservabilityBlend:
    """``estimator`` (unfitted) blended by ``blend`` (one of :data:`BLENDS`) for features named
    ``columns``: an :class:`ObservabilityBlend` reading ``crb_xy`` and ``crb_yaw``.

    Raises
    ------
    InputError
        For an unknown blend, or columns without ``crb_xy`` and ``crb_yaw``.
    """
    if blend not in BLENDS:
        raise InputError(f"unknown blend {blend!r}; blends: {', '.join(BLENDS)}")
    cols = list(columns)
    if "crb_xy" not in cols or "crb_yaw" not in cols:
        raise InputError(f"blend {blend!r} needs the columns crb_xy and crb_yaw")
    return ObservabilityBlend(estimator, crb_columns=(cols.index("crb_xy"), cols.index("crb_yaw")))
