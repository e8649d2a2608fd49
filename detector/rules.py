"""The paper's inference rules (section IV-E.1) as a scikit-learn classifier over the 20 descriptors."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_array, check_is_fitted

from slamfd.core.errors import InputError

from .descriptors import N_DESCRIPTORS

FAILURE, FAVORABLE = -1, 1


def apply_rules(d: np.ndarray) -> np.ndarray:
    """Decide every row of a descriptor array by the paper's rules, first match wins.

    1. Failure if there are only parallel line-segments (``d5 == d7 == d17 > 0``).
    2. Failure if there are only concentric circle-arcs (``d5 == d9 == d19 > 0``).
    3. Failure if there are only noisy elements (``d5 == d13 > 0``).
    4. Failure if there are only non-qualified elements (``d5 == d15 > 0``).
    5. Favorable if there is at least one smooth curve (``d11 >= 1``).
    6. Favorable if there are at least two elements in {line-segment, circle-arc, non-qualified} (``d7 + d9 +
       d15 >= 2``).
    7. Otherwise failure (an empty scan included).

    Parameters
    ----------
    d : ndarray of shape (n, 20)

    Returns
    -------
    ndarray of shape (n,), int64: +1 favorable, -1 failure.
    """
    j, lines, arcs, smooth = d[:, 4], d[:, 6], d[:, 8], d[:, 10]
    noisy, nq, par, conc = d[:, 12], d[:, 14], d[:, 16], d[:, 18]
    some = j > 0
    fail = (
        (some & (lines == j) & (par == j))
        | (some & (arcs == j) & (conc == j))
        | (some & (noisy == j))
        | (some & (nq == j))
    )
    good = ~fail & ((smooth >= 1) | (lines + arcs + nq >= 2))
    return np.where(good, FAVORABLE, FAILURE).astype(np.int64)


class RuleClassifier(ClassifierMixin, BaseEstimator):
    """Inference rules for SLAM failure detection (paper IV-E.1), as a classifier needing no training.

    ``fit`` learns nothing: it validates ``X`` and records ``classes_ = [-1, 1]``. ``predict`` works unfitted
    too, since the rules are fixed.

    Notes
    -----
    scikit-learn's generic estimator checks do not apply: they feed random matrices of 1 to 10 columns and
    expect a classifier to learn arbitrary labels, while these rules read exactly the 20 descriptor columns
    and learn nothing. The tests check cloning, ``fit``/``classes_``, ``score`` and the rule table instead.

    Examples
    --------
    >>> import numpy as np
    >>> d = np.zeros((1, 20)); d[0, [4, 10]] = 1      # one element, a smooth curve
    >>> RuleClassifier().predict(d)
    array([1])
    """

    def fit(self, X, y=None):
        """Validate ``X`` (n, 20) and return ``self``."""
        X = self._check(X, reset=True)
        self.classes_ = np.array([FAILURE, FAVORABLE])
        return self

    def _check(self, X, reset: bool = False) -> np.ndarray:
        try:
            X = check_array(X, dtype=np.float64, ensure_all_finite="allow-nan")
        except ValueError as err:
            raise InputError(f"RuleClassifier: descriptors: {err}") from None
        if X.shape[1] != N_DESCRIPTORS:
            raise InputError(
                f"RuleClassifier: descriptors must have shape (n, {N_DESCRIPTORS}), but had shape {X.shape}"
            )
        if reset:
            self.n_features_in_ = N_DESCRIPTORS
        return X

    def predict(self, X) -> np.ndarray:
        """+1 (favorable) or -1 (failure) for every row of ``X`` (n, 20); a row with a NaN descriptor (a
        scan that could not be described) is decided -1, as :meth:`detector.learn.modelfile.Model.predict`
        decides it. An infinite descriptor is refused (InputError)."""
        if hasattr(self, "classes_"):
            check_is_fitted(self)
        X = self._check(X)
        nan = np.isnan(X).any(axis=1)
        out = np.full(len(X), FAILURE, dtype=np.int64)
        if (~nan).any():
            out[~nan] = apply_rules(X[~nan])
        return out

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        return tags
