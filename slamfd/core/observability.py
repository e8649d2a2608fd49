"""Local observability of a scan: the Fisher information and Cramér-Rao bound of its returns about the pose.

For a return at p with unit surface normal n, seen at incidence beta (Censi 2007)::

    J = [n_x, n_y, p_x n_y - p_y n_x],   I = sum J^T J / (sigma_r^2 cos^2 beta),  |beta| clipped at 85 deg

The bound is the regularised inverse of I; the ``crb`` label signal is its worst translational standard
deviation and its yaw standard deviation. Simulated frames take the true normals (:mod:`simulator.labels`);
real scans take normals estimated on the scan (:mod:`realdata.labels`). Both use the functions here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .clustering import cluster_points, windows

__all__ = [
    "MAX_INCIDENCE_DEG",
    "NormalConfig",
    "estimate_normals",
    "estimated_crb",
    "debiased_crb",
    "SIGMA_CAP",
    "bound_of",
    "crb_covariance",
    "crb_sigmas",
    "fisher_information",
    "sigmas_of",
]

#: Weak prior information added to every eigenvalue of the Fisher information (1/m^2 and 1/rad^2), so
#: that a singular information (a corridor, no static return at all) gives a huge but finite sigma:
#: at most ``SIGMA_CAP`` = 1 / sqrt(1e-6) = 1000 m (or rad).
_PRIOR_INFORMATION = 1e-6
SIGMA_CAP = 1.0 / math.sqrt(_PRIOR_INFORMATION)


def fisher_information(xy, normal, incidence, sigma_r: float = 0.04, max_incidence_deg: float = 85.0):
    """Fisher information (3, 3) of range returns about the pose (x, y, yaw) of their frame.

    Parameters
    ----------
    xy : array of shape (N, 2), metres, vehicle frame: the return positions p.
    normal : array of shape (N, 2), unit surface normals at the returns, same frame as ``xy``.
    incidence : array of shape (N,), radians, angle between the beam and the normal.
    sigma_r : float, range noise standard deviation, metres.
    max_incidence_deg : float, ``|incidence|`` is clipped to this, degrees (a grazing return would
        otherwise have unbounded weight).

    Returns with a non-finite position, normal or incidence (the simulator gives NaN normals for
    volumes) are left out.

    Returns
    -------
    array of shape (3, 3): ``sum_i J_i^T J_i / (sigma_r^2 cos^2 beta_i)`` with
    ``J_i = [n_x, n_y, p_x n_y - p_y n_x]``; units 1/m^2 (translation), 1/(m rad), 1/rad^2 (yaw).
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    n = np.asarray(normal, dtype=np.float64).reshape(-1, 2)
    beta = np.abs(np.asarray(incidence, dtype=np.float64).reshape(-1))
    ok = np.isfinite(xy).all(axis=1) & np.isfinite(n).all(axis=1) & np.isfinite(beta)
    xy, n, beta = xy[ok], n[ok], np.minimum(beta[ok], np.deg2rad(max_incidence_deg))
    J = np.empty((len(xy), 3))
    J[:, :2] = n
    J[:, 2] = xy[:, 0] * n[:, 1] - xy[:, 1] * n[:, 0]
    w = 1.0 / (sigma_r**2 * np.cos(beta) ** 2)
    return (J * w[:, None]).T @ J


def crb_covariance(xy, normal, incidence, sigma_r: float = 0.04, max_incidence_deg: float = 85.0):
    """Cramer-Rao bound (3, 3): the regularised inverse of :func:`fisher_information`.

    Every eigenvalue of the information gets a weak prior of 1e-6 before inversion, so a singular
    information (along a corridor, around concentric arcs, or no return at all) gives variances of up to
    ``SIGMA_CAP**2`` (1e6 m^2 or rad^2) instead of infinity. Units m^2, m rad, rad^2; order x, y, yaw.
    """
    return bound_of(fisher_information(xy, normal, incidence, sigma_r, max_incidence_deg))


def bound_of(info) -> np.ndarray:
    """The regularised inverse (3, 3) of a Fisher information (3, 3): negative eigenvalues count as 0 and
    every eigenvalue gets the weak prior of :func:`crb_covariance`."""
    lam, vec = np.linalg.eigh(np.asarray(info, dtype=np.float64))
    lam = np.maximum(lam, 0.0) + _PRIOR_INFORMATION
    return (vec / lam) @ vec.T


def sigmas_of(cov) -> tuple[float, float]:
    """``(sigma_xy, sigma_yaw)`` of a bound (3, 3): the worst translational and the yaw standard deviation."""
    cov = np.asarray(cov, dtype=np.float64)
    sigma_xy = math.sqrt(max(float(np.linalg.eigvalsh(cov[:2, :2])[-1]), 0.0))
    return sigma_xy, math.sqrt(max(float(cov[2, 2]), 0.0))


def crb_sigmas(xy, normal, incidence, sigma_r: float = 0.04, max_incidence_deg: float = 85.0):
    """The ``crb`` label signal: Cramer-Rao standard deviations of the pose from static returns.

    Parameters
    ----------
    xy, normal, incidence, sigma_r, max_incidence_deg : see :func:`fisher_information`. Pass only
        the static returns (:func:`static_mask`); mobile objects and vegetation carry no information
        about the pose.

    Returns
    -------
    sigma_xy : float, metres: the worst translational standard deviation, ``sqrt`` of the largest
        eigenvalue of the translation block of the bound (:func:`crb_covariance`).
    sigma_yaw : float, radians: ``sqrt`` of its yaw variance.

    Notes
    -----
    A singular information gives sigmas of up to :data:`SIGMA_CAP` = 1000 (see :func:`crb_covariance`),
    and so does an empty set of returns.

    Examples
    --------
    Returns on one wall y = 4 (normals along -y) constrain y and yaw but not x:

    >>> x = np.linspace(-20, 20, 200); xy = np.c_[x, np.full_like(x, 4.0)]
    >>> n = np.tile([0.0, -1.0], (200, 1)); beta = np.arctan2(np.abs(x), 4.0)
    >>> sxy, syaw = crb_sigmas(xy, n, beta)
    >>> bool(sxy > 100.0), bool(syaw < 0.01)
    (True, True)
    """
    return sigmas_of(crb_covariance(xy, normal, incidence, sigma_r, max_incidence_deg))


# ---------------------------------------------------------------------------------- estimated normals

#: Incidence angles are clipped to this, degrees, as in :func:`fisher_information`.
MAX_INCIDENCE_DEG = 85.0


@dataclass(frozen=True)
class NormalConfig:
    """Settings of the normals estimated on a real scan (:func:`estimate_normals`). Lengths in metres.

    The defaults are those of ``realdata.labels.RealLabelConfig``, which documents each field and can be
    passed wherever a ``NormalConfig`` is expected.
    """

    sigma_r: float = 0.03
    normal_radius: float = 2.0
    neighbours: int = 96
    min_neighbours: int = 5
    small_radius: float = 0.3
    link_max: float = 0.6
    normal_voxel: float = 0.1
    max_flatness: float = 0.05


def estimate_normals(xy, origin=(0.0, 0.0), config=None):
    """Unit normals and beam incidence of scan returns, from their neighbourhoods.

    Parameters
    ----------
    xy : array of shape (N, 2), metres, the sensor's (or robot's) frame.
    origin : (2,) the sensor centre in that frame, for the incidence angles.
    config : :class:`NormalConfig`, or any object with its fields (``realdata.labels.RealLabelConfig``).

    Returns
    -------
    normal : array (N, 2), unit normals, NaN where none could be estimated.
    incidence : array (N,), radians in [0, pi/2], the angle between the beam and the normal (NaN likewise).
    angle_var : array (N,), rad^2, the variance of each normal's angle (that of the slope of a line fitted
        to its neighbourhood; NaN likewise).

    Examples
    --------
    Returns on the wall y = 3 have normals along y:

    >>> x = np.linspace(-5, 5, 101); n, b, _ = estimate_normals(np.c_[x, np.full_like(x, 3.0)])
    >>> bool(np.allclose(np.abs(n[:, 1]), 1.0)), round(float(b[50]), 6)
    (True, 0.0)
    """
    cfg = config or NormalConfig()
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    n = len(xy)
    normal = np.full((n, 2), np.nan)
    incidence = np.full(n, np.nan)
    angle_var = np.full(n, np.nan)
    if n < 3:
        return normal, incidence, angle_var
    # normals are estimated on the scan thinned to one return per `normal_voxel` cell, so that a
    # neighbourhood spans its radius even where returns are millimetres apart (near the sensor) and range
    # noise and quantization would otherwise steer the principal axes; every return takes its cell's normal
    # here, not at the top: the simulator's labels import this module and never estimate normals, and
    # scipy.spatial costs a dataset generation 0.3 s of serial start-up before its workers fork
    from scipy.spatial import cKDTree

    cells = np.floor(xy / cfg.normal_voxel).astype(np.int64)
    _, first, cell_of = np.unique(cells, axis=0, return_index=True, return_inverse=True)
    thin = xy[first]
    tree = cKDTree(thin)
    surface = _surfaces(thin, origin, cfg.link_max)
    nrm, ok, var = _pca_normals(
        thin, tree, surface, cfg.normal_radius, int(cfg.neighbours), int(cfg.min_neighbours), cfg.max_flatness
    )
    if not ok.all():  # small or curved objects (poles, corners, clutter): a normal from a close neighbourhood
        rest = np.flatnonzero(~ok)
        n2, ok2, var2 = _pca_normals(thin, tree, surface, cfg.small_radius, 8, 3, cfg.max_flatness, rows=rest)
        nrm[rest[ok2]] = n2[ok2]
        var[rest[ok2]] = var2[ok2]
        ok[rest[ok2]] = True
    cell_of = cell_of.reshape(-1)
    nrm, ok, var = nrm[cell_of], ok[cell_of], var[cell_of]
    beam = xy - np.asarray(origin, dtype=np.float64)
    beam /= np.maximum(np.hypot(beam[:, 0], beam[:, 1]), 1e-12)[:, None]
    cos = np.abs(np.sum(nrm * beam, axis=1))
    normal[ok] = nrm[ok]
    incidence[ok] = np.arccos(np.clip(cos[ok], 0.0, 1.0))
    angle_var[ok] = var[ok]
    return normal, incidence, angle_var


def estimated_crb(xy, origin=(0.0, 0.0), config=None) -> tuple[float, float]:
    """The ``crb`` signal of a real scan: ``(sigma_xy, sigma_yaw)`` from estimated normals.

    The Fisher information of :func:`slamfd.core.observability.fisher_information` is built from the estimated
    normals and then **debiased** for their error: a normal off by a random angle ``e`` (variance
    ``angle_var``) adds ``e^2 K K^T`` on average to the point's ``J J^T``, with ``K = [t, p x t]`` for the
    tangent ``t``, information along the surface that the surface does not give. Summed over a thousand
    returns of a straight wall seen at grazing incidence it would fake observability along the wall, so
    each point's expected share is subtracted (negative eigenvalues then count as 0). The bound and the
    sigmas are those of :func:`slamfd.core.observability.crb_sigmas` (cap
    :data:`slamfd.core.observability.SIGMA_CAP`).
    """
    cfg = config or NormalConfig()
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return debiased_crb(xy, *estimate_normals(xy, origin, cfg), sigma_r=cfg.sigma_r)


def debiased_crb(xy, normal, incidence, angle_var, sigma_r: float = 0.03) -> tuple[float, float]:
    """:func:`estimated_crb` of normals already estimated: ``(sigma_xy, sigma_yaw)`` (m, rad).

    Parameters
    ----------
    xy : array of shape (N, 2), metres: the returns.
    normal, incidence, angle_var : arrays (N, 2), (N,), (N,): the output of :func:`estimate_normals` on
        ``xy`` (NaN where no normal was estimated; those returns are left out).
    sigma_r : float, range noise standard deviation, metres.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    beta = incidence
    ok = np.isfinite(beta)
    if not ok.any():
        return SIGMA_CAP, SIGMA_CAP
    p, n, var = xy[ok], normal[ok], angle_var[ok]
    t = np.c_[-n[:, 1], n[:, 0]]
    info = fisher_information(p, n, beta[ok], sigma_r=sigma_r)
    w = 1.0 / (sigma_r**2 * np.cos(np.minimum(beta[ok], np.deg2rad(MAX_INCIDENCE_DEG))) ** 2)
    K = np.c_[t, p[:, 0] * t[:, 1] - p[:, 1] * t[:, 0]]
    info -= (K * (w * var)[:, None]).T @ K
    return sigmas_of(bound_of(info))


def _surfaces(xy: np.ndarray, origin, link_max: float) -> np.ndarray:
    """Connected components (N,) of the returns, linked within the eq. 1 window capped at ``link_max``."""
    w = windows(xy, np.zeros(len(xy), np.int64), np.asarray([origin], dtype=np.float64), 0.3, 0.3)
    return cluster_points(xy, np.minimum(w, link_max), 0)[0]


def _pca_normals(xy, tree, surface, radius: float, k: int, min_count: int, max_flatness: float, rows=None):
    """Minor principal axes of the neighbourhoods of ``xy[rows]``: the returns of the same ``surface``
    within ``radius`` (at most the ``k`` nearest)."""
    rows = np.arange(len(xy)) if rows is None else rows
    q = xy[rows]
    k = min(k, len(xy))
    # the k nearest within a hair over the radius (a pruned search; those beyond it are never nearer than
    # the ones inside, so the neighbourhood is that of the k nearest overall); a missing one has index N
    dist, idx = tree.query(q, k=k, distance_upper_bound=radius * (1.0 + 1e-9))
    dist, idx = dist.reshape(len(q), k), idx.reshape(len(q), k)
    count, cov = _neighbourhood_moments(xy, idx, dist, surface, np.asarray(rows, np.int64), float(radius))
    lam, vec = np.linalg.eigh(cov)  # ascending: vec[:, :, 0] is the minor axis, the normal
    ok = (count >= min_count) & (lam[:, 0] <= max_flatness * lam[:, 1]) & (lam[:, 1] > 0)
    # variance of the normal's angle: that of the slope of a line fitted to `count` points
    var = lam[:, 0] / (np.maximum(count, 1.0) * np.maximum(lam[:, 1], 1e-300))
    return vec[:, :, 0].copy(), ok, var


@njit(cache=True)
def _neighbourhood_moments(xy, idx, dist, surface, rows, radius):  # pragma: no cover - numba
    """Count (n,) and covariance (n, 2, 2) of each query's neighbours ``idx[r]`` (n, k) that lie within
    ``radius`` and on the surface of ``rows[r]`` (an index of ``len(xy)`` is no neighbour)."""
    n, k = idx.shape
    count = np.zeros(n)
    cov = np.zeros((n, 2, 2))
    for r in range(n):
        use = np.zeros(k, np.bool_)
        c, mx, my = 0.0, 0.0, 0.0
        for j in range(k):
            i = idx[r, j]
            if i < len(xy) and dist[r, j] <= radius and surface[i] == surface[rows[r]]:
                use[j] = True
                c += 1.0
                mx += xy[i, 0]
                my += xy[i, 1]
        d = max(c, 1.0)
        mx, my = mx / d, my / d
        sxx, sxy, syy = 0.0, 0.0, 0.0
        for j in range(k):
            if use[j]:
                dx, dy = xy[idx[r, j], 0] - mx, xy[idx[r, j], 1] - my
                sxx += dx * dx
                sxy += dx * dy
                syy += dy * dy
        count[r] = c
        cov[r, 0, 0], cov[r, 0, 1], cov[r, 1, 0], cov[r, 1, 1] = sxx / d, sxy / d, sxy / d, syy / d
    return count, cov
