"""Geometric characterization of the elements (paper section IV-C), all elements in one compiled pass.

Each element gets exactly one approximation, tried in the paper's order:

1. **line-segment**: total-least-squares line; accepted iff ``delta1 <= tau1``, ``delta2 >= tau2`` and the
   element's extent along the line is at least ``min_line_length``.
2. **circle-arc**: Taubin circle; accepted iff the fit is not degenerate, ``r <= circle_max_radius``, ``delta1
   <= tau1`` and ``delta2 >= tau2``.
3. **cubic spline**: a smoothing cubic spline ``(x(s), y(s))`` over the chord-length parameter ``s`` of the
   points ordered by bearing (see below); the element is then

   - **smooth-curve** iff ``delta1 <= smooth_tau1`` and ``delta2 >= smooth_tau2`` (the silhouette is as
     consistent as the sensor noise allows: an open polygon, a building corner, a parked car),
   - else **noisy-curve** iff ``delta1 <= noisy_tau1`` and ``delta2 >= noisy_tau2`` (a silhouette exists, but
     is dispersed well beyond sensor noise: hedges, bushes, dust),
   - else **non-qualified** (no consistent silhouette at all).

   The paper leaves these criteria open; the spline's smoothing is what makes them meaningful: its equivalent
   kernel spans at least ``spline_min_neighbours`` points (and at least ``spline_bandwidth`` m), so the spline
   cannot interpolate point-to-point scatter, and its residuals measure the dispersion of the silhouette about
   a smooth curve. ``delta1``/``delta2`` are eqs. 2 and 3 with ``dist`` the distance to the spline (a dense
   polyline sampling of it, :func:`detector.fit.polyline_distances`).

Point order for the spline: by bearing seen from the vehicle origin, measured relative to the bearing of the
element's centroid (so an element behind the vehicle is not cut at +-pi). A surface seen from one viewpoint is
a function of bearing, so this is the order of the returns along it.

Element results are struct-of-arrays (:class:`Elements`); ``Elements.element(j)`` gives one as a small frozen
:class:`Element`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from slamfd.core.jitcache import cache_keyed_to

from . import fit
from .fit import (
    circle_distances,
    fit_circle,
    fit_line,
    line_distances,
    polyline_distances,
    smoothing_spline,
    spline_polyline,
)

#: Element class codes: the index into :data:`CLASS_NAMES`.
LINE, CIRCLE, SMOOTH, NOISY, NON_QUALIFIED = 1, 2, 3, 4, 5
#: Class names by code; code 0 is unused for elements (it marks isolated points in per-point class arrays).
CLASS_NAMES = ("isolated", "line-segment", "circle-arc", "smooth-curve", "noisy-curve", "non-qualified")

#: Which approximation the rows of :attr:`Elements.delta` belong to.
FIT_LINE, FIT_CIRCLE, FIT_SPLINE = 0, 1, 2

_MIN_STEP = 1e-3  # m; duplicate points still get distinct spline knots


class CharacterizeParams(NamedTuple):
    """The thresholds of :func:`characterize_elements`, the one home of their order in its ``params`` array.

    Each field is the :class:`~detector.config.DetectorConfig` attribute of the same name (see there for
    units and meaning); :func:`pack_params` packs them by name in this order, and the kernel reads the array
    back through :func:`_read_params` (element ``k`` is field ``k``).
    """

    sigma: float
    tau1: float
    tau2: float
    circle_max_radius: float
    spline_bandwidth: float
    spline_min_neighbours: float
    smooth_tau1: float
    smooth_tau2: float
    noisy_tau1: float
    noisy_tau2: float
    spline_samples: float
    spline_window: float
    min_line_length: float


@njit(cache=True, inline="always")
def _read_params(params):
    """The kernel's view of a :func:`pack_params` array, as a :class:`CharacterizeParams`."""
    return CharacterizeParams(
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
        params[11],
        params[12],
    )


@njit(cache=True)
def _deltas(dist, sigma):
    n = dist.shape[0]
    s = 0.0
    good = 0
    for i in range(n):
        s += dist[i]
        if dist[i] < sigma:
            good += 1
    return s / n, good / n


@njit(cache=True)
def _diamond(x, y):
    """A pseudo-angle of (x, y) in [0, 4): monotone in atan2(y, x) taken in [0, 2 pi), and cheaper."""
    if x == 0.0 and y == 0.0:
        return 0.0
    if y >= 0.0:
        return y / (x + y) if x >= 0.0 else 1.0 - x / (-x + y)
    return 2.0 - y / (-x - y) if x < 0.0 else 3.0 + x / (x - y)


@njit(cache=True)
def _extent(p, theta):
    ux = np.cos(theta)
    uy = np.sin(theta)
    lo = np.inf
    hi = -np.inf
    for i in range(p.shape[0]):
        s = p[i, 0] * ux + p[i, 1] * uy
        lo = min(lo, s)
        hi = max(hi, s)
    return hi - lo


@njit(cache=True)
def _group_by_element(labels, n_el):
    """The points of every element, contiguous: ``offsets`` (J + 1,) and ``index`` (M,), int64.

    Element ``j``'s points are ``index[offsets[j]:offsets[j + 1]]``, in input order; isolated points
    (label -1) are in no element.
    """
    n = labels.shape[0]
    sizes = np.zeros(n_el, np.int64)
    for i in range(n):
        if labels[i] >= 0:
            sizes[labels[i]] += 1
    offsets = np.zeros(n_el + 1, np.int64)
    for j in range(n_el):
        offsets[j + 1] = offsets[j] + sizes[j]
    index = np.empty(offsets[n_el], np.int64)
    fill = offsets[:-1].copy()
    for i in range(n):
        lab = labels[i]
        if lab >= 0:
            index[fill[lab]] = i
            fill[lab] += 1
    return offsets, index


@njit(cache=True)
def _gather(xy, index):
    """The rows ``index`` (K,) of the points ``xy`` (N, 2), as a new (K, 2) array."""
    k = index.shape[0]
    p = np.empty((k, 2))
    for q in range(k):
        p[q, 0] = xy[index[q], 0]
        p[q, 1] = xy[index[q], 1]
    return p


@cache_keyed_to(fit)  # it calls fit's kernels, whose edits numba's cache would not see
@njit(cache=True)
def _line_stage(p, prm, dist, line_j, delta_j):
    """Step 1: the total-least-squares line of the points ``p`` (K, 2), m.

    Writes the line (centre x, y in m, incline in rad) into ``line_j`` (3,) and its ``delta1, delta2`` into
    ``delta_j`` (2,); ``dist`` (K,) is scratch. Returns whether the element is a line-segment under the
    thresholds ``prm`` (:class:`CharacterizeParams`).
    """
    cx, cy, th = fit_line(p)
    line_j[0] = cx
    line_j[1] = cy
    line_j[2] = th
    line_distances(p, cx, cy, th, dist)
    d1, d2 = _deltas(dist, prm.sigma)
    delta_j[0] = d1
    delta_j[1] = d2
    return d1 <= prm.tau1 and d2 >= prm.tau2 and _extent(p, th) >= prm.min_line_length


@cache_keyed_to(fit)  # it calls fit's kernels, whose edits numba's cache would not see
@njit(cache=True)
def _circle_stage(p, prm, dist, circle_j, delta_j):
    """Step 2: the Taubin circle of the points ``p`` (K, 2), m.

    A circle that is not degenerate and within ``circle_max_radius`` is written into ``circle_j`` (3,:
    centre x, y and radius, m) and its ``delta1, delta2`` into ``delta_j`` (2,); ``dist`` (K,) is scratch.
    Returns whether the element is a circle-arc.
    """
    xc, yc, r = fit_circle(p)
    if not (np.isfinite(r) and r <= prm.circle_max_radius):
        return False
    circle_j[0] = xc
    circle_j[1] = yc
    circle_j[2] = r
    circle_distances(p, xc, yc, r, dist)
    d1, d2 = _deltas(dist, prm.sigma)
    delta_j[0] = d1
    delta_j[1] = d2
    return d1 <= prm.tau1 and d2 >= prm.tau2


@njit(cache=True)
def _bearing_order(p, cx, cy):
    """The order (K,) of the points ``p`` (K, 2) by bearing from the vehicle origin, measured relative to
    the bearing of the centroid ``(cx, cy)`` and cut opposite to it (see the module docstring)."""
    ux = cx
    uy = cy
    nrm = np.sqrt(ux * ux + uy * uy)
    if nrm > 0.0:
        ux /= nrm
        uy /= nrm
    else:
        ux = 1.0
        uy = 0.0
    k = p.shape[0]
    bear = np.empty(k)
    for q in range(k):
        # pseudo-angle of the bearing relative to the centroid's, cut opposite to it
        bear[q] = _diamond(-(ux * p[q, 0] + uy * p[q, 1]), -(ux * p[q, 1] - uy * p[q, 0]))
    return np.argsort(bear)


@njit(cache=True)
def _chord_lengths(ps):
    """The chord-length parameter ``t`` (K,) of the ordered points ``ps`` (K, 2), m, from 0, and its steps
    (max(K - 1, 1),), each at least :data:`_MIN_STEP`."""
    k = ps.shape[0]
    t = np.empty(k)
    steps = np.empty(max(k - 1, 1))
    t[0] = 0.0
    for q in range(1, k):
        dx = ps[q, 0] - ps[q - 1, 0]
        dy = ps[q, 1] - ps[q - 1, 1]
        st = np.sqrt(dx * dx + dy * dy)
        if st < _MIN_STEP:
            st = _MIN_STEP
        steps[q - 1] = st
        t[q] = t[q - 1] + st
    return t, steps


@njit(cache=True)
def _smoothing(t, steps, prm):
    """The spline's smoothing weight: an equivalent kernel of at least ``spline_min_neighbours`` median
    steps and ``spline_bandwidth`` m, over the chord length ``t`` (K,) and its ``steps``."""
    k = t.shape[0]
    if k < 2:
        return 0.0  # a single point (max_isolated = 0): nothing to smooth
    h_eff = max(prm.spline_bandwidth, prm.spline_min_neighbours * np.median(steps[: k - 1]))
    return h_eff**4 * k / t[k - 1]


@njit(cache=True)
def _curve_class(d1, d2, prm):
    """Step 3's decision on the spline's ``delta1, delta2``: SMOOTH, NOISY or NON_QUALIFIED."""
    if d1 <= prm.smooth_tau1 and d2 >= prm.smooth_tau2:
        return SMOOTH
    if d1 <= prm.noisy_tau1 and d2 >= prm.noisy_tau2:
        return NOISY
    return NON_QUALIFIED


@cache_keyed_to(fit)  # it calls fit's kernels, whose edits numba's cache would not see
@njit(cache=True)
def _spline_stage(ps, prm, dist, delta_j, curve_j):
    """Step 3: the smoothing cubic spline of the points ``ps`` (K, 2) in bearing order, m.

    Writes its ``delta1, delta2`` into ``delta_j`` (2,) and its value at every point into ``curve_j``
    (K, 2), m; ``dist`` (K,) is scratch. Returns the element's class (:func:`_curve_class`).
    """
    t, steps = _chord_lengths(ps)
    g, gam = smoothing_spline(t, ps, _smoothing(t, steps, prm))
    samples = np.int64(prm.spline_samples)
    poly = spline_polyline(t, g, gam, samples)
    polyline_distances(ps, poly, samples, np.int64(prm.spline_window), dist)
    d1, d2 = _deltas(dist, prm.sigma)
    delta_j[0] = d1
    delta_j[1] = d2
    for q in range(ps.shape[0]):
        curve_j[q, 0] = g[q, 0]
        curve_j[q, 1] = g[q, 1]
    return _curve_class(d1, d2, prm)


@cache_keyed_to(fit)  # it calls fit's kernels, whose edits numba's cache would not see
@njit(cache=True)
def characterize_elements(xy, labels, n_el, params):
    """Characterize every element of a clustered scan.

    Parameters
    ----------
    xy : ndarray of shape (N, 2), float64
        Points, vehicle frame, m.
    labels : ndarray of shape (N,), int64
        Element index per point, -1 for isolated points (:func:`slamfd.core.clustering.cluster_points`).
    n_el : int
        Number of elements J.
    params : ndarray of shape (13,), float64
        The fields of :class:`CharacterizeParams` in its order (:func:`pack_params`).

    Returns
    -------
    cls, offsets, index, line, circle, delta, curve
        See :class:`Elements`.
    """
    prm = _read_params(params)
    offsets, index = _group_by_element(labels, n_el)
    cls = np.zeros(n_el, np.int8)
    line = np.full((n_el, 3), np.nan)
    circle = np.full((n_el, 3), np.nan)
    delta = np.full((n_el, 3, 2), np.nan)
    curve = np.full((index.shape[0], 2), np.nan)
    for j in range(n_el):
        a = offsets[j]
        b = offsets[j + 1]
        p = _gather(xy, index[a:b])
        dist = np.empty(b - a)  # scratch: every stage's point distances
        if _line_stage(p, prm, dist, line[j], delta[j, FIT_LINE]):
            cls[j] = LINE
            continue
        if _circle_stage(p, prm, dist, circle[j], delta[j, FIT_CIRCLE]):
            cls[j] = CIRCLE
            continue
        # spline: the points, and the element's index with them, in bearing order
        o = _bearing_order(p, line[j, 0], line[j, 1])
        index[a:b] = index[a:b][o]
        cls[j] = _spline_stage(_gather(p, o), prm, dist, delta[j, FIT_SPLINE], curve[a:b])
    return cls, offsets, index, line, circle, delta, curve


def pack_params(config) -> np.ndarray:
    """The characterization thresholds of a :class:`~detector.config.DetectorConfig` as the kernel's array.

    Returns
    -------
    ndarray of shape (13,), float64
        Each field of :class:`CharacterizeParams`, from the config attribute of its name, in field order.
    """
    return np.array([getattr(config, name) for name in CharacterizeParams._fields], dtype=np.float64)


@dataclass(frozen=True)
class Element:
    """One characterized element, for inspection.

    Attributes
    ----------
    index : ndarray of shape (k,), int64
        Indices of its points in the scan (in bearing order if it reached the spline).
    cls : str
        One of ``line-segment``, ``circle-arc``, ``smooth-curve``, ``noisy-curve``, ``non-qualified``.
    params : dict
        The accepted approximation: ``{"centroid": (x, y), "incline": theta}`` for a line (m, rad in [0, pi)),
        ``{"center": (x, y), "radius": r}`` for a circle (m), ``{"curve": (k, 2) array}`` (the smoothing
        spline's values at the knots, m) for a curve.
    delta1, delta2 : float
        Eq. 2 (m) and eq. 3 (fraction) against the accepted approximation.
    """

    index: np.ndarray
    cls: str
    params: dict
    delta1: float
    delta2: float


@dataclass(frozen=True)
class Elements:
    """All elements of a scan, struct-of-arrays (J elements over M clustered points).

    Attributes
    ----------
    cls : ndarray of shape (J,), int8
        Class code, :data:`CLASS_NAMES` index (1..5).
    offsets : ndarray of shape (J + 1,), int64
        Element ``j`` owns ``index[offsets[j]:offsets[j+1]]``.
    index : ndarray of shape (M,), int64
        Scan point indices grouped by element.
    line : ndarray of shape (J, 3)
        TLS line of every element: centroid x, y (m) and incline angle (rad, [0, pi)).
    circle : ndarray of shape (J, 3)
        Taubin circle of elements that got past the line test: centre x, y and radius (m); NaN otherwise or
        when degenerate.
    delta : ndarray of shape (J, 3, 2)
        ``delta[j, f] = (delta1, delta2)`` of approximation ``f`` (:data:`FIT_LINE`, :data:`FIT_CIRCLE`,
        :data:`FIT_SPLINE`); NaN where not tried.
    curve : ndarray of shape (M, 2)
        Smoothing-spline values at the knots, aligned with ``index`` (m); NaN for elements that did not reach
        it.
    """

    cls: np.ndarray
    offsets: np.ndarray
    index: np.ndarray
    line: np.ndarray
    circle: np.ndarray
    delta: np.ndarray
    curve: np.ndarray

    def __len__(self) -> int:
        return int(self.cls.shape[0])

    @property
    def size(self) -> np.ndarray:
        """Number of points of every element, (J,) int64."""
        return np.diff(self.offsets)

    @property
    def accepted(self) -> np.ndarray:
        """(J, 2) delta1, delta2 of every element's accepted approximation."""
        fit = np.minimum(self.cls.astype(np.int64) - 1, FIT_SPLINE)
        return self.delta[np.arange(len(self)), fit]

    def element(self, j: int) -> Element:
        """Element ``j`` as a frozen :class:`Element`."""
        a, b = int(self.offsets[j]), int(self.offsets[j + 1])
        code = int(self.cls[j])
        if code == LINE:
            params = {"centroid": tuple(self.line[j, :2]), "incline": float(self.line[j, 2])}
        elif code == CIRCLE:
            params = {"center": tuple(self.circle[j, :2]), "radius": float(self.circle[j, 2])}
        else:
            params = {"curve": self.curve[a:b].copy()}
        d1, d2 = self.accepted[j]
        return Element(self.index[a:b].copy(), CLASS_NAMES[code], params, float(d1), float(d2))

    def point_class(self, n_points: int) -> np.ndarray:
        """Class code of every scan point, (n_points,) int8; 0 for isolated points."""
        out = np.zeros(n_points, np.int8)
        out[self.index] = np.repeat(self.cls, self.size)
        return out
