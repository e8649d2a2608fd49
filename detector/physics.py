"""Physics baselines beside the paper's detector: how well does the scan's geometry constrain the pose?

Both baselines read only the scan (no training set needed), through three *physics descriptors*
(:class:`PhysicsDescriptors`, columns :data:`PHYSICS_NAMES`), all log10:

===============  ========================================================================================
``crb_xy``       the worst translational standard deviation (m) of the Cramér-Rao bound of the scan, from
                 normals estimated on it and debiased for their error (Censi 2007;
                 :func:`slamfd.core.observability.estimated_crb`, capped at 1000)
``crb_yaw``      its yaw standard deviation (rad)
``degeneracy``   the degeneracy factor of Zhang, Kaess & Singh (2016): the smallest eigenvalue of the
                 point-to-line ICP Hessian ``sum J J^T``, ``J = [n_x, n_y, p_x n_y - p_y n_x]`` over the
                 returns with an estimated normal (1e-12 when there are none)
===============  ========================================================================================

1. :class:`ObservabilityClassifier`: failure when ``crb_xy`` or ``crb_yaw`` exceeds the label rule's bound
   (0.05 m, 0.33 degrees by default). It learns nothing. Its failure score is the larger margin, in decades.
2. :class:`DegeneracyClassifier`: failure when the degeneracy factor is below a threshold. Zhang et al. set
   it by hand per sensor; ``fit`` chooses the threshold that decides the training frames best (or keeps a
   given one). Its failure score is minus the factor, in decades.

They are registered as the methods ``observability`` and ``degeneracy`` (:mod:`detector.learn.methods`) and
run in ``slamfd evaluate --baselines`` beside the rules and the learners.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from slamfd.core.errors import InputError

from .rules import FAILURE, FAVORABLE

#: Column names of the physics descriptors, in order (their one home).
PHYSICS_NAMES: tuple[str, ...] = ("crb_xy", "crb_yaw", "degeneracy")
_TINY = 1e-12


def physics_vector(xy, origin=(0.0, 0.0), sigma_r: float = 0.03) -> np.ndarray:
    """The three physics descriptors (3,) of one scan ``xy`` (N, 2), metres, seen from ``origin``."""
    from realdata.labels import RealLabelConfig
    from slamfd.core.observability import debiased_crb, estimate_normals

    cfg = RealLabelConfig(sigma_r=sigma_r)
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    normal, beta, var = estimate_normals(xy, origin, cfg)  # once, for the bound and the degeneracy
    sxy, syaw = debiased_crb(xy, normal, beta, var, sigma_r=cfg.sigma_r)
    ok = np.isfinite(beta)
    lam = _TINY
    if ok.sum() >= 3:
        p, n = xy[ok], normal[ok]
        J = np.c_[n, p[:, 0] * n[:, 1] - p[:, 1] * n[:, 0]]
        lam = max(float(np.linalg.eigvalsh(J.T @ J)[0]), _TINY)
    return np.log10([max(sxy, _TINY), max(syaw, _TINY), lam])


class PhysicsDescriptors(TransformerMixin, BaseEstimator):
    """Scans -> (n, 3) physics descriptors (:data:`PHYSICS_NAMES`).

    Parameters
    ----------
    sigma_r : float, default 0.03
        Range noise of the scanner (m), for the Cramér-Rao bound.
    """

    def __init__(self, sigma_r: float = 0.03):
        self.sigma_r = sigma_r

    def fit(self, scans=None, y=None):
        """Check ``scans`` (a list of (N_k, 2) arrays) when given; nothing is learned. Return self."""
        if scans is not None:
            self._scans(scans)
        return self

    @staticmethod
    def _scans(scans) -> list:
        if isinstance(scans, (str, bytes)) or not hasattr(scans, "__len__"):
            raise InputError(
                f"PhysicsDescriptors: expected a list of (N, 2) scans, but got {type(scans).__name__}"
            )
        return list(scans)

    def transform(self, scans, origins=None) -> np.ndarray:
        """``scans``: list of (N_k, 2) arrays; ``origins``: optional (n, 2) sensor centres, one a scan."""
        scans = self._scans(scans)
        out = np.zeros((len(scans), len(PHYSICS_NAMES)))
        for k, xy in enumerate(scans):
            o = (0.0, 0.0) if origins is None else origins[k]
            out[k] = physics_vector(xy, o, self.sigma_r)
        return out

    def get_feature_names_out(self, input_features=None):
        """The descriptor names :data:`PHYSICS_NAMES`."""
        return np.array(PHYSICS_NAMES, dtype=object)

    def __sklearn_is_fitted__(self) -> bool:
        return True  # stateless: nothing to fit

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        return tags


class _ColumnsClassifier(ClassifierMixin, BaseEstimator):
    """A classifier that reads named physics columns: ``X`` is (n, k) in the order of :attr:`columns`."""

    columns: tuple[str, ...] = ()

    def _check(self, X, reset: bool = False) -> np.ndarray:
        """``X`` validated by scikit-learn (``reset``: records ``n_features_in_``), ``len(columns)`` wide."""
        if not reset:
            check_is_fitted(self)
        try:
            X = validate_data(self, X, reset=reset, dtype=np.float64)
        except ValueError as err:
            raise InputError(f"{type(self).__name__}: {err}") from None
        if X.shape[1] != len(self.columns):
            raise InputError(
                f"{type(self).__name__} reads the columns {','.join(self.columns)}, but was "
                f"given {X.shape[1]} columns"
            )
        return X

    @staticmethod
    def _labels(y) -> np.ndarray:
        """``y`` (n,) checked: class labels, each FAILURE (-1) or FAVORABLE (+1)."""
        y = np.asarray(y)
        check_classification_targets(y)
        if not np.isin(y, (FAILURE, FAVORABLE)).all():
            raise InputError(f"labels must be {FAILURE} (failure) or {FAVORABLE} (favorable)")
        return y

    def predict(self, X) -> np.ndarray:
        """FAILURE (-1) or FAVORABLE (+1) for every row of ``X``."""
        return np.where(self.decision_score(X) > 0, FAILURE, FAVORABLE).astype(np.int64)

    def decision_function(self, X) -> np.ndarray:
        """Positive for favorable (scikit-learn's convention for ``classes_[1]``): minus the failure score."""
        return -self.decision_score(X)


class ObservabilityClassifier(_ColumnsClassifier):
    """Failure when the estimated Cramér-Rao bound exceeds the label rule's thresholds. Learns nothing.

    Parameters
    ----------
    max_sigma_xy : float, default 0.05
        Metres: the label rule's ``crb_sigma_xy``.
    max_sigma_yaw_deg : float, default 0.33
        Degrees: the label rule's ``crb_sigma_yaw_deg``.

    Reads the columns ``crb_xy, crb_yaw`` (log10 m, log10 rad).
    """

    columns = ("crb_xy", "crb_yaw")

    def __init__(self, max_sigma_xy: float = 0.05, max_sigma_yaw_deg: float = 0.33):
        self.max_sigma_xy = max_sigma_xy
        self.max_sigma_yaw_deg = max_sigma_yaw_deg

    def fit(self, X, y=None):
        """Check ``X`` (n, 2) (and ``y`` when given) and record the classes; nothing is learned."""
        X = self._check(X, reset=True)
        if y is not None:
            check_classification_targets(y)  # labels are not used
        self.classes_ = np.array([FAILURE, FAVORABLE])
        return self

    def decision_score(self, X) -> np.ndarray:
        """Failure score: the larger margin over the two thresholds, in decades (> 0 means failure)."""
        X = self._check(X)
        limits = np.log10([self.max_sigma_xy, np.deg2rad(self.max_sigma_yaw_deg)])
        return np.max(X - limits, axis=1)


class DegeneracyClassifier(_ColumnsClassifier):
    """Failure when the degeneracy factor (log10) is below ``threshold``; ``fit`` chooses it if None.

    Parameters
    ----------
    threshold : float or None, default None
        log10 of the smallest acceptable eigenvalue. None: the value that decides the training frames best
        (the midpoint between consecutive sorted training values, ties to the lower one).

    Reads the column ``degeneracy``.
    """

    columns = ("degeneracy",)

    def __init__(self, threshold: float | None = None):
        self.threshold = threshold

    def fit(self, X, y=None):
        """Learn the threshold on ``X`` (n, 1) against the labels ``y`` (n,) when none is given."""
        if y is None:
            raise InputError("DegeneracyClassifier requires y to be passed, but the target y is None")
        X = self._check(X, reset=True)
        y = self._labels(y)
        if len(y) != len(X):
            raise InputError(f"DegeneracyClassifier: {len(X)} rows of X but {len(y)} labels")
        self.classes_ = np.array([FAILURE, FAVORABLE])
        if self.threshold is not None:
            self.threshold_ = float(self.threshold)
            return self
        v = X[:, 0]
        order = np.argsort(v, kind="stable")
        vs, fail = v[order], (y[order] == FAILURE).astype(np.int64)
        # flagging the k lowest values: correct = failures among them + favorables above them
        correct = np.r_[0, np.cumsum(fail)] + (np.sum(1 - fail) - np.r_[0, np.cumsum(1 - fail)])
        k = int(np.argmax(correct))
        if k == 0:
            self.threshold_ = float(vs[0]) - 1.0
        elif k == len(vs):
            self.threshold_ = float(vs[-1]) + 1.0
        else:
            self.threshold_ = float(0.5 * (vs[k - 1] + vs[k]))
        return self

    def decision_score(self, X) -> np.ndarray:
        """Failure score: how many decades the factor lies below the threshold (> 0 means failure)."""
        X = self._check(X)
        return self.threshold_ - X[:, 0]
