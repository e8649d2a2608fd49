"""A post-registration verifier in the manner of CorAl (Adolfsson et al., "CorAl: Introspection for robust
radar and lidar perception in diverse environments using differential entropy", RAS 2022): is a registered
pair of scans aligned?

Two scans A and B, B already moved into A's frame by the registration, are aligned when putting them
together adds no disorder: about each point, the returns of the *joint* cloud within ``radius`` spread no
wider than those of the point's *own* scan. CorAl measures the spread by the differential entropy of the
Gaussian of a neighbourhood, ``H = 0.5 log det(2 pi e Sigma)`` (nats; 2D here), and a misalignment shows as a
joint entropy above the separate one where the scans overlap (a wall seen twice, side by side).

Features of a pair (:func:`pair_features`), at each radius of ``radii``, on the points of either scan that
have at least ``min_neighbours`` returns of the other scan within the radius (the overlap):

0. ``mean_gain``: the mean of ``H_joint - H_separate`` over the overlap points;
1. ``median_gain`` and 2. ``q90_gain``: its median and 90th percentile;
3. ``overlap``: the share of the points of both scans in the overlap;
4. ``separate``: the mean separate entropy of the overlap points (how structured the scene is).

Every covariance takes the scanner's own noise, ``noise`` m, on its diagonal, so a straight wall's
neighbourhood has a finite entropy. A pair with no overlap gets the features of :data:`NO_OVERLAP`.

The classifier (:class:`Verifier`: a random forest, or a logistic regression) is trained on
misalignments injected into well-aligned real scan pairs (:func:`injected_pairs`): consecutive scans of a
corrected log placed by the corrected relative pose, then offset by a seeded random transform. The labels
are exact: an injected offset above ``max_translation`` (0.15 m) or ``max_rotation`` (1 degree), the project's
label-rule thresholds, is a misalignment (+1), anything smaller aligned (-1). "Well aligned" rests on the
corrected poses, a SLAM's estimate: a pair the SLAM got wrong is trained as aligned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slamfd.core.errors import InputError
from slamfd.core.poses import compose, relative, transform

__all__ = [
    "BASE_FEATURES",
    "Verifier",
    "VerifierConfig",
    "feature_names",
    "injected_pairs",
    "pair_features",
    "registered_pairs",
]

#: The features of a pair at one radius (module docstring).
BASE_FEATURES = ("mean_gain", "median_gain", "q90_gain", "overlap", "separate")
#: The features at one radius of a pair without overlap: no entropy gain measured, no overlap.
NO_OVERLAP = np.array([0.0, 0.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class VerifierConfig:
    """Settings of the verifier. Lengths in metres, angles in radians.

    Parameters
    ----------
    radii : tuple of float, default (0.3, 1.0)
        Neighbourhood radii of the entropies (CorAl's ``r``): the features are computed at each. A small
        radius resolves small offsets; an offset beyond it leaves a wall's two copies out of each other's
        neighbourhoods (no overlap, no gain), which the larger radius still sees.
    min_neighbours : int, default 4
        A point enters the overlap with at least this many returns of the other scan within ``radius``
        (and this many of its own).
    noise : float, default 0.01
        Range noise of the scanner: ``noise**2`` is added to every covariance's diagonal.
    max_translation, max_rotation : float, default 0.15 and 1 degree
        An injected offset above either is a misalignment.
    offset_translation, offset_rotation : float, default 0.5 and 4 degrees
        Half the injected offsets are drawn uniformly within the aligned box (translation at most
        ``max_translation`` in a uniform direction, rotation at most ``max_rotation`` either way), half
        uniformly over ``[0, offset_translation]`` x ``[-offset_rotation, offset_rotation]`` outside it.
    """

    radii: tuple = (0.3, 1.0)
    min_neighbours: int = 4
    noise: float = 0.01
    max_translation: float = 0.15
    max_rotation: float = math.radians(1.0)
    offset_translation: float = 0.5
    offset_rotation: float = math.radians(4.0)


def _entropies(points: np.ndarray, owner: np.ndarray, radius: float, config: VerifierConfig):
    """Per point of ``points`` (N, 2): separate and joint entropy (N,) each, and the count of returns of the
    other scan within the radius (N,). ``owner`` (N,) is 0 for A, 1 for B."""
    from scipy.sparse import csr_matrix
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    n = len(points)
    i = np.r_[pairs[:, 0], pairs[:, 1], np.arange(n)]
    j = np.r_[pairs[:, 1], pairs[:, 0], np.arange(n)]
    same = owner[i] == owner[j]
    x, y = points[:, 0], points[:, 1]
    moments = np.column_stack([np.ones(n), x, y, x * x, x * y, y * y])

    def stats(mask):
        m = csr_matrix((np.ones(int(mask.sum())), (i[mask], j[mask])), shape=(n, n))
        s = m @ moments
        count = s[:, 0]
        mean = s[:, 1:3] / count[:, None]
        cxx = s[:, 3] / count - mean[:, 0] ** 2 + config.noise**2
        cxy = s[:, 4] / count - mean[:, 0] * mean[:, 1]
        cyy = s[:, 5] / count - mean[:, 1] ** 2 + config.noise**2
        det = np.maximum(cxx * cyy - cxy**2, config.noise**4)
        return count, 0.5 * np.log((2 * math.pi * math.e) ** 2 * det)

    own, h_sep = stats(same)
    both, h_joint = stats(np.ones(len(i), dtype=bool))
    return h_sep, h_joint, both - own, own


def _features_at(points, owner, radius: float, cfg: VerifierConfig) -> np.ndarray:
    """The five features of :data:`BASE_FEATURES` at one radius."""
    h_sep, h_joint, other, own = _entropies(points, owner, radius, cfg)
    overlap = (other >= cfg.min_neighbours) & (own >= cfg.min_neighbours)
    if not overlap.any():
        return NO_OVERLAP.copy()
    gain = (h_joint - h_sep)[overlap]
    return np.array(
        [
            float(gain.mean()),
            float(np.median(gain)),
            float(np.quantile(gain, 0.9)),
            float(overlap.mean()),
            float(h_sep[overlap].mean()),
        ]
    )


def feature_names(config: VerifierConfig | None = None) -> tuple[str, ...]:
    """The names of the features of :func:`pair_features`: each of :data:`BASE_FEATURES` at each radius."""
    cfg = config or VerifierConfig()
    return tuple(f"{name}@{r:g}" for r in cfg.radii for name in BASE_FEATURES)


def pair_features(a_xy, b_xy, config: VerifierConfig | None = None) -> np.ndarray:
    """The CorAl features (:func:`feature_names`: shape (5 R,) for R radii) of scan ``a_xy`` (N, 2) and scan
    ``b_xy`` (M, 2), both in one frame (B registered into A's), metres (module docstring)."""
    cfg = config or VerifierConfig()
    a = np.asarray(a_xy, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=np.float64).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return np.tile(NO_OVERLAP, len(cfg.radii))
    points = np.vstack([a, b])
    owner = np.r_[np.zeros(len(a), dtype=np.int8), np.ones(len(b), dtype=np.int8)]
    return np.concatenate([_features_at(points, owner, float(r), cfg) for r in cfg.radii])


def _draw_offset(rng: np.random.Generator, cfg: VerifierConfig) -> tuple[float, float]:
    """An offset's translation (m) and rotation (rad): with probability 1/2 uniform within the aligned box
    (at most ``max_translation`` and ``max_rotation``), else uniform over the offset ranges outside it."""
    if rng.random() < 0.5:
        return rng.uniform(0.0, cfg.max_translation), rng.uniform(-cfg.max_rotation, cfg.max_rotation)
    while True:
        t = rng.uniform(0.0, cfg.offset_translation)
        rot = rng.uniform(-cfg.offset_rotation, cfg.offset_rotation)
        if t > cfg.max_translation or abs(rot) > cfg.max_rotation:
            return t, rot


def injected_pairs(scans, poses, config: VerifierConfig | None = None, seed: int = 0, step: int = 1):
    """Features and exact labels of misalignments injected into the consecutive scan pairs of a log.

    Parameters
    ----------
    scans : list of F arrays (N_k, 2), metres, each scan in its robot frame.
    poses : array (F, 3), the corrected poses (world frame): scan k is placed in the frame of scan k-step by
        the corrected relative pose, then moved by a random offset (``config``'s offset ranges).
    config : :class:`VerifierConfig`.
    seed : seed of ``numpy.random.default_rng`` for the offsets (one offset a pair, in order).
    step : pair scan k with scan k - step.

    Returns
    -------
    X : (P, 5 R) float64, the features (:func:`feature_names`); y : (P,) int, +1 misaligned, -1 aligned;
    offsets : (P, 3) the injected offsets (m, m, rad).
    """
    cfg = config or VerifierConfig()
    if not (cfg.offset_translation > cfg.max_translation or cfg.offset_rotation > cfg.max_rotation):
        raise InputError(
            f"offset_translation {cfg.offset_translation:g} m and offset_rotation "
            f"{cfg.offset_rotation:g} rad must reach beyond max_translation or max_rotation, or no offset "
            f"is a misalignment"
        )
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if len(poses) != len(scans):
        raise InputError(f"{len(scans)} scans need {len(scans)} poses, but there were {len(poses)}")
    rng = np.random.default_rng(seed)
    X, y, offsets = [], [], []
    for k in range(step, len(scans)):
        t, rot = _draw_offset(rng, cfg)
        heading = rng.uniform(-math.pi, math.pi)
        offset = np.array([t * math.cos(heading), t * math.sin(heading), rot])
        placed = compose(offset, relative(poses[k - step], poses[k]))
        b = transform(placed, np.asarray(scans[k], dtype=np.float64).reshape(-1, 2))
        X.append(pair_features(scans[k - step], b, cfg))
        y.append(1 if (t > cfg.max_translation or abs(rot) > cfg.max_rotation) else -1)
        offsets.append(offset)
    return (
        np.array(X, dtype=np.float64).reshape(-1, 5 * len(cfg.radii)),
        np.array(y, dtype=np.int64),
        np.array(offsets).reshape(-1, 3),
    )


def registered_pairs(scans, odom, sequence=None, config: VerifierConfig | None = None) -> np.ndarray:
    """The CorAl features of every frame's registration, as a SLAM would have it: scan k registered onto
    scan k - 1 by small-gicp (:func:`slam.match.register`) from the odometry prior, then judged by the
    features of the pair so placed. This scores the same frames the failure detector scores, after the
    registration that the detector judges before it.

    Parameters
    ----------
    scans : list of F arrays (N_k, 2), metres, each scan in its robot frame.
    odom : array (F, 3), the odometry poses: the prior of scan k is ``relative(odom[k-1], odom[k])``.
    sequence : optional (F,), the sequence of every frame: a sequence's first frame has no pair.
    config : :class:`VerifierConfig`.

    Returns
    -------
    (F, 5 R) float64; a frame without a previous scan gets the features of :data:`NO_OVERLAP`.
    """
    from slam.match import register

    cfg = config or VerifierConfig()
    odom = np.asarray(odom, dtype=np.float64).reshape(-1, 3)
    F = len(scans)
    if len(odom) != F:
        raise InputError(f"{F} scans need {F} odometry poses, but there were {len(odom)}")
    seq = np.zeros(F, dtype=np.int64) if sequence is None else np.asarray(sequence).reshape(F)
    out = np.tile(NO_OVERLAP, (F, len(cfg.radii)))
    for k in range(1, F):
        if seq[k] != seq[k - 1]:
            continue
        a = np.asarray(scans[k - 1], dtype=np.float64).reshape(-1, 2)
        b = np.asarray(scans[k], dtype=np.float64).reshape(-1, 2)
        placed = register(b, a, relative(odom[k - 1], odom[k]))
        out[k] = pair_features(a, transform(placed, b), cfg)
    return out


class Verifier:
    """A classifier on CorAl features: +1 misaligned, -1 aligned.

    Parameters
    ----------
    config : :class:`VerifierConfig` (the features' settings).
    model : ``"logistic"`` (a logistic regression on the standardized features) or ``"forest"`` (a random
        forest of 200 trees, leaves of at least 5 pairs, seeded).
    """

    def __init__(self, config: VerifierConfig | None = None, model: str = "forest"):
        if model not in ("logistic", "forest"):
            raise InputError(f"the verifier's model must be logistic or forest, but was {model!r}")
        self.config = config or VerifierConfig()
        self.model = model

    def fit(self, X, y) -> Verifier:
        """Fit on features ``X`` (P, 5 R) and labels ``y`` (P,) in {-1, +1}; returns self."""
        from sklearn.ensemble import RandomForestClassifier
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        y = np.asarray(y)
        if set(np.unique(y)) - {-1, 1} or len(np.unique(y)) < 2:
            raise InputError("the verifier learns from labels -1 (aligned) and +1 (misaligned), both present")
        if self.model == "logistic":
            self.model_ = make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000))
        else:
            self.model_ = RandomForestClassifier(
                n_estimators=200, min_samples_leaf=5, random_state=0, n_jobs=1
            )
        self.model_.fit(np.asarray(X, dtype=np.float64), y)
        return self

    def score(self, X) -> np.ndarray:
        """Probability of misalignment (P,) of features ``X`` (P, 5 R)."""
        width = 5 * len(self.config.radii)
        return self.model_.predict_proba(np.asarray(X, dtype=np.float64).reshape(-1, width))[:, 1]

    def predict(self, X) -> np.ndarray:
        """+1 (misaligned) or -1 (aligned) for features ``X`` (P, 5 R)."""
        return np.where(self.score(X) > 0.5, 1, -1)

    def verify(self, a_xy, b_xy) -> float:
        """Probability that scan ``b_xy`` (M, 2), registered into the frame of ``a_xy`` (N, 2), is
        misaligned."""
        return float(self.score(pair_features(a_xy, b_xy, self.config))[0])
