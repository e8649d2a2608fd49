"""The 20 scene descriptors (paper section IV-D) and the whole extraction: scan -> clusters -> elements ->
D_t.

Descriptors, in the paper's order and numbering (angles in rad, lengths in m, counts and cardinals in
points or
elements):

====  ======================================================================================================
d1    maximal difference of the line-segments' incline angles (eq. 4), modulo pi: the length of the
      shortest arc
      of the pi-periodic circle that holds every incline, ``pi - (largest circular gap)``; 0 with fewer than 2
      line-segments
d2    diameter (largest pairwise distance) of the centres of the large-circle-arcs (radius >=
      ``large_radius``,
      eq. 5); 0 with fewer than 2 of them
d3    card(Z_t): points in the scan
d4    card(I_t): isolated points
d5    number of elements J                      d6   their cardinal (points in elements, = d3 - d4)
d7    number of line-segments                   d8   their cardinal
d9    number of circle-arcs (any radius)        d10  their cardinal
d11   number of smooth-curves                   d12  their cardinal
d13   number of noisy-curves                    d14  their cardinal
d15   number of non-qualified elements          d16  their cardinal
d17   number of parallel line-segments: those whose incline is within ``parallel_tolerance`` (mod pi) of at
      least one other line-segment's                                 d18  their cardinal
d19   number of concentric arcs: large-circle-arcs whose centre is within ``concentric_tolerance`` times the
      smaller radius of at least one other large-circle-arc's centre  d20  their cardinal
====  ======================================================================================================

Every descriptor of an empty scan is 0. All descriptors are finite for every finite input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import validate_data

from slamfd.core.clustering import cluster_points, windows
from slamfd.core.errors import InputError

from .characterize import CIRCLE, LINE, Elements, characterize_elements, pack_params
from .config import DetectorConfig

#: Column names of the descriptor array, in the paper's numbering.
DESCRIPTOR_NAMES: tuple[str, ...] = tuple(f"d{i}" for i in range(1, 21))
N_DESCRIPTORS = 20


@njit(cache=True)
def _count_descriptors(d, n_points, labels, cls, offsets):
    """d3..d16 into ``d`` (20,): points, isolated points, elements, their points, and every class's elements
    and points (d7 + 2 (c - 1) and d8 + 2 (c - 1) for class code c)."""
    n_el = cls.shape[0]
    d[2] = n_points
    iso = 0
    for i in range(labels.shape[0]):
        if labels[i] < 0:
            iso += 1
    d[3] = iso
    d[4] = n_el
    d[5] = n_points - iso
    for j in range(n_el):
        c = cls[j]
        k = offsets[j + 1] - offsets[j]
        d[6 + 2 * (c - 1)] += 1.0
        d[7 + 2 * (c - 1)] += k


@njit(cache=True)
def _incline_spread(th):
    """The largest difference of the line inclines ``th`` (L,), rad, taken modulo pi: pi minus the largest
    gap between neighbours on the circle of inclines, >= 0."""
    nl = th.shape[0]
    srt = np.sort(th)
    gap = srt[0] + np.pi - srt[nl - 1]
    for q in range(1, nl):
        g = srt[q] - srt[q - 1]
        if g > gap:
            gap = g
    return max(np.pi - gap, 0.0)


@njit(cache=True)
def _line_descriptors(d, cls, offsets, line, par_tol):
    """d1 (:func:`_incline_spread`), d17 and d18 (the line-segments parallel, within ``par_tol`` rad, to
    another one, and their points) into ``d`` (20,); nothing with fewer than two line-segments."""
    n_el = cls.shape[0]
    nl = 0
    for j in range(n_el):
        if cls[j] == LINE:
            nl += 1
    if nl < 2:
        return
    th = np.empty(nl)
    ids = np.empty(nl, np.int64)
    q = 0
    for j in range(n_el):
        if cls[j] == LINE:
            th[q] = line[j, 2]
            ids[q] = j
            q += 1
    d[0] = _incline_spread(th)
    for a in range(nl):
        for b in range(nl):
            if a == b:
                continue
            diff = abs(th[a] - th[b]) % np.pi
            diff = min(diff, np.pi - diff)
            if diff <= par_tol:
                d[16] += 1.0
                d[17] += offsets[ids[a] + 1] - offsets[ids[a]]
                break


@njit(cache=True)
def _arc_descriptors(d, cls, offsets, circle, large_radius, conc_tol):
    """d2 (the largest distance between two large circle-arcs' centres, m), d19 and d20 (the large arcs
    concentric, within ``conc_tol`` of the smaller radius, with another one, and their points) into ``d``."""
    n_el = cls.shape[0]
    for a in range(n_el):
        if cls[a] != CIRCLE or circle[a, 2] < large_radius:
            continue
        conc = False
        for b in range(n_el):
            if b == a or cls[b] != CIRCLE or circle[b, 2] < large_radius:
                continue
            dx = circle[a, 0] - circle[b, 0]
            dy = circle[a, 1] - circle[b, 1]
            dist = np.sqrt(dx * dx + dy * dy)
            if dist > d[1]:
                d[1] = dist
            if dist <= conc_tol * min(circle[a, 2], circle[b, 2]):
                conc = True
        if conc:
            d[18] += 1.0
            d[19] += offsets[a + 1] - offsets[a]


@njit(cache=True)
def descriptor_vector(n_points, labels, cls, offsets, line, circle, large_radius, par_tol, conc_tol):
    """The 20 descriptors of one characterized scan (see the module docstring), (20,) float64."""
    d = np.zeros(N_DESCRIPTORS)
    _count_descriptors(d, n_points, labels, cls, offsets)
    _line_descriptors(d, cls, offsets, line, par_tol)
    _arc_descriptors(d, cls, offsets, circle, large_radius, conc_tol)
    return d


def validate_scan(xy, name: str = "scan") -> np.ndarray:
    """Return ``xy`` as a C-contiguous float64 (N, 2) array, or raise :class:`~slamfd.core.errors.InputError`.

    An empty sequence is an empty scan (0, 2). NaN or infinite coordinates are rejected, naming the first one.
    """
    try:
        arr = np.asarray(xy, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name}: points must be a numeric (N, 2) array: {err}") from None
    if arr.size == 0:
        return np.empty((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name}: points must have shape (N, 2), but had shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = ~np.isfinite(arr).all(axis=1)
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"{name}: {int(bad.sum())} point(s) are NaN or infinite; "
            f"the first is point {i} = {arr[i].tolist()}"
        )
    return np.ascontiguousarray(arr)


def _sensor_arrays(n: int, sensor, origins, name: str) -> tuple[np.ndarray, np.ndarray]:
    if origins is None:
        return np.zeros(n, np.int64), np.zeros((1, 2))
    # contiguous: a strided view (the mounts' x, y columns) would compile windows() a second time
    orig = np.ascontiguousarray(np.asarray(origins, dtype=np.float64).reshape(-1, 2))
    if not np.isfinite(orig).all():
        raise InputError(f"{name}: sensor origins must be finite, but were {orig.tolist()}")
    if sensor is None:
        if orig.shape[0] != 1:
            raise InputError(f"{name}: {orig.shape[0]} sensor origins given, but no sensor ids")
        return np.zeros(n, np.int64), orig
    sid = np.asarray(sensor).astype(np.int64, copy=False).reshape(-1)
    if sid.shape[0] != n:
        raise InputError(f"{name}: {sid.shape[0]} sensor ids for {n} points")
    if n and (sid.min() < 0 or sid.max() >= orig.shape[0]):
        raise InputError(
            f"{name}: sensor ids must be in 0..{orig.shape[0] - 1}, but ranged {sid.min()}..{sid.max()}"
        )
    return np.ascontiguousarray(sid), orig


@dataclass(frozen=True)
class SceneAnalysis:
    """Everything the detector extracted from one scan.

    Attributes
    ----------
    xy : ndarray of shape (N, 2)
        The scan, vehicle frame, m.
    labels : ndarray of shape (N,), int64
        Element index per point, -1 for isolated points.
    elements : Elements
        Per-element classes, fits and deltas.
    descriptors : ndarray of shape (20,)
        ``d1`` .. ``d20``.
    """

    xy: np.ndarray
    labels: np.ndarray
    elements: Elements
    descriptors: np.ndarray

    @property
    def decision(self) -> int:
        """The paper's inference rules on these descriptors: +1 favorable, -1 failure."""
        from .rules import apply_rules

        return int(apply_rules(np.asarray(self.descriptors, dtype=np.float64).reshape(1, -1))[0])


def extract(xy, sensor=None, origins=None, config: DetectorConfig | None = None) -> SceneAnalysis:
    """Cluster, characterize and describe one scan.

    Parameters
    ----------
    xy : array-like of shape (N, 2)
        Points, vehicle frame, m. Must be finite.
    sensor : array-like of shape (N,), int, optional
        Sensor id of every point (index into ``origins``).
    origins : array-like of shape (S, 2), optional
        Sensor centres in the vehicle frame (m), from which ``rho`` of eq. 1 is measured. Default: the vehicle
        origin for every point.
    config : DetectorConfig, optional
        Thresholds; default ``DetectorConfig()``.

    Returns
    -------
    SceneAnalysis
    """
    cfg = config or DetectorConfig()
    pts = validate_scan(xy)
    sid, orig = _sensor_arrays(pts.shape[0], sensor, origins, "scan")
    w = windows(pts, sid, orig, cfg.c, cfg.min_range)
    labels, n_el = cluster_points(pts, w, cfg.max_isolated)
    cls, offsets, index, line, circle, delta, curve = characterize_elements(
        pts, labels, n_el, pack_params(cfg)
    )
    d = descriptor_vector(
        pts.shape[0], labels, cls, offsets, line, circle,
        cfg.large_radius, cfg.parallel_tolerance, cfg.concentric_tolerance,
    )  # fmt: skip
    return SceneAnalysis(pts, labels, Elements(cls, offsets, index, line, circle, delta, curve), d)


def describe(xy, sensor=None, origins=None, config: DetectorConfig | None = None) -> np.ndarray:
    """The 20 descriptors of one scan, (20,) float64 (see :func:`extract` for the parameters)."""
    return extract(xy, sensor, origins, config).descriptors


def _is_matrix(X) -> bool:
    """True for a numeric array-like (range rows, validated as such), False for a list of scans."""
    if sp.issparse(X):
        return True
    if isinstance(X, (list, tuple)):
        # a list of (N, 2) scans, unless every item is a non-empty flat row: then rows of ranges
        return len(X) > 0 and all(np.ndim(x) == 1 and len(x) > 0 for x in X)
    if isinstance(X, np.ndarray):
        return not (X.dtype == object and X.ndim == 1)
    return hasattr(X, "__array__") or hasattr(X, "__array_interface__")


class SceneDescriptors(TransformerMixin, BaseEstimator):
    """Scans to the paper's 20 scene descriptors, as a stateless scikit-learn transformer.

    Parameters
    ----------
    config : DetectorConfig or dict, optional
        Detector thresholds; default ``DetectorConfig()``.
    sensor_origins : array-like of shape (S, 2), optional
        Sensor centres in the vehicle frame (m); used with the ``sensor`` argument of :meth:`transform`.
    range_fov : float, default 2 pi
        Field of view (rad) of range rows (see Notes).

    Notes
    -----
    Input ``X`` is a list of scans, each an array-like of shape (N_i, 2) (vehicle frame, m); scans have
    different sizes, so ``X`` is not a 2D feature matrix. A 2D array of shape (n, k) is also accepted, as n
    fixed-size range scans (a laser scan's usual form): row ``i`` holds the ranges (m, >= 0) of ``k`` beams
    evenly spread over ``range_fov`` centred on the x axis, beam ``j`` at bearing ``-fov/2 + fov * (j + 0.5) /
    k``, from the vehicle origin. This is also what scikit-learn's estimator checks feed. Output: ndarray of
    shape (n, 20), columns ``d1`` .. ``d20``. ``fit`` learns nothing. One (N, 2) array passed to
    ``transform`` is refused (InputError: a list of (N, 2) scans is expected, pass one scan as ``[scan]``):
    it would otherwise read as N range rows of 2 beams; range rows of 2 beams are taken only after ``fit``
    saw that width.

    It passes every check of ``sklearn.utils.estimator_checks.check_estimator`` (scikit-learn 1.9), which
    exercise the range-row form; ``check_array_api_input`` is skipped unless ``SCIPY_ARRAY_API=1``.
    """

    def __init__(self, config=None, sensor_origins=None, range_fov=2 * np.pi):
        self.config = config
        self.sensor_origins = sensor_origins
        self.range_fov = range_fov

    def _config(self) -> DetectorConfig:
        if self.config is None:
            return DetectorConfig()
        if isinstance(self.config, DetectorConfig):
            return self.config
        if isinstance(self.config, dict):
            return DetectorConfig.from_dict(self.config)
        raise InputError(
            f"SceneDescriptors: config must be a DetectorConfig or a dict, but was {self.config!r}"
        )

    def _scans(self, X, reset: bool) -> list:
        fitted_two = getattr(self, "n_features_in_", None) == 2
        shape = tuple(getattr(X, "shape", ()))
        if _is_matrix(X) and len(shape) == 2 and shape[1] == 2 and not (reset or fitted_two):
            # one (N, 2) scan, or N range rows of 2 beams: refused, unless fit() took 2-beam rows first
            raise InputError(
                f"SceneDescriptors: got one array of shape {shape}; a list of (N, 2) scans is expected "
                f"(a single scan is passed as [scan]), or range rows of at least 3 beams"
            )
        if _is_matrix(X):
            # range rows: scikit-learn's own validation (finite, numeric, non-empty, dense, n_features_in_)
            R = validate_data(self, X, reset=reset, dtype=np.float64)
            if (R < 0).any():
                raise InputError("Negative values in data passed to SceneDescriptors: ranges must be >= 0")
            fov = float(self.range_fov)
            k = R.shape[1]
            bearing = -fov / 2 + fov * (np.arange(k) + 0.5) / k
            u = np.c_[np.cos(bearing), np.sin(bearing)]
            return [r[:, None] * u for r in R]
        if isinstance(X, (str, bytes)) or not hasattr(X, "__len__"):
            raise InputError(f"SceneDescriptors: expected a list of (N, 2) scans, but got {type(X).__name__}")
        return list(X)

    def fit(self, X, y=None):
        """Validate the config and the input, and return ``self`` (nothing is learned).

        For range rows this records ``n_features_in_`` (their width), which :meth:`transform` checks.
        """
        self._config()
        self._scans(X, reset=True)
        return self

    def transform(self, X, sensor=None) -> np.ndarray:
        """Descriptors of every scan.

        Parameters
        ----------
        X : list of array-like of shape (N_i, 2), or array-like of shape (n, k)
            Scans as points (vehicle frame, m), or as range rows (see the class Notes).
        sensor : list of array-like of shape (N_i,), optional
            Sensor ids per scan, indexing ``sensor_origins``.

        Returns
        -------
        ndarray of shape (n, 20), float64
        """
        cfg = self._config()
        scans = self._scans(X, reset=False)
        if sensor is not None and len(sensor) != len(scans):
            raise InputError(f"SceneDescriptors: {len(sensor)} sensor arrays for {len(scans)} scans")
        out = np.empty((len(scans), N_DESCRIPTORS))
        for i, scan in enumerate(scans):
            pts = validate_scan(scan, name=f"scan {i}")
            out[i] = describe(pts, None if sensor is None else sensor[i], self.sensor_origins, cfg)
        return out

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        """``array(['d1', ..., 'd20'], dtype=object)``."""
        return np.asarray(DESCRIPTOR_NAMES, dtype=object)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.positive_only = True  # range rows
        return tags
