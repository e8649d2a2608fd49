"""Compiled geometric approximations of one element (paper section IV-C) and their dist() functions.

All kernels are ``@njit(cache=True)`` and take contiguous float64 arrays of one element's points (vehicle
frame, m):

- :func:`fit_line`: total least squares (orthogonal regression, the principal axis of the point covariance),
  so a vertical line is as well conditioned as a horizontal one. The slope is reported as the incline angle in
  [0, pi).
- :func:`fit_circle`: Taubin's algebraic circle fit (Taubin 1991), solved by Newton's method on its
  characteristic polynomial from 0, as in Chernov's reference implementation.
- :func:`smoothing_spline`: Reinsch's penalized cubic smoothing spline (Green & Silverman 1994, ch. 2):
  minimizes ``sum_i (y_i - g(t_i))^2 + lam * int g''(t)^2 dt`` (scipy's ``make_smoothing_spline`` objective
  with unit weights) by one O(n) banded LDL^T solve of ``(R + lam Q^T Q) gamma = Q^T y``.
- :func:`spline_polyline` and :func:`polyline_distances`: dist() to a spline is the distance to a dense
  polyline sampling of it, searched in a window of knots around each point's own knot.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def fit_line(p):
    """Total-least-squares line through points ``p`` (n, 2).

    Returns
    -------
    cx, cy, theta : float
        Centroid (m) and incline angle in [0, pi) (rad) of the line's direction.
    """
    n = p.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += p[i, 0]
        cy += p[i, 1]
    cx /= n
    cy /= n
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for i in range(n):
        dx = p[i, 0] - cx
        dy = p[i, 1] - cy
        sxx += dx * dx
        syy += dy * dy
        sxy += dx * dy
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    if theta < 0.0:
        theta += np.pi
    if theta >= np.pi:
        theta -= np.pi
    return cx, cy, theta


@njit(cache=True)
def line_distances(p, cx, cy, theta, out):
    """Orthogonal distances (m) of points ``p`` (n, 2) to the line through ``(cx, cy)`` at angle ``theta``."""
    nx = -np.sin(theta)
    ny = np.cos(theta)
    for i in range(p.shape[0]):
        out[i] = abs((p[i, 0] - cx) * nx + (p[i, 1] - cy) * ny)


@njit(cache=True)
def fit_circle(p):
    """Taubin's algebraic circle fit of points ``p`` (n, 2).

    Returns
    -------
    xc, yc, r : float
        Centre (m) and radius (m); all NaN when the fit is degenerate (fewer than 3 distinct points, or
        collinear).
    """
    n = p.shape[0]
    mx = 0.0
    my = 0.0
    for i in range(n):
        mx += p[i, 0]
        my += p[i, 1]
    mx /= n
    my /= n
    mxx = 0.0
    myy = 0.0
    mxy = 0.0
    mxz = 0.0
    myz = 0.0
    mzz = 0.0
    for i in range(n):
        xi = p[i, 0] - mx
        yi = p[i, 1] - my
        zi = xi * xi + yi * yi
        mxy += xi * yi
        mxx += xi * xi
        myy += yi * yi
        mxz += xi * zi
        myz += yi * zi
        mzz += zi * zi
    mxx /= n
    myy /= n
    mxy /= n
    mxz /= n
    myz /= n
    mzz /= n
    mz = mxx + myy
    cov_xy = mxx * myy - mxy * mxy
    var_z = mzz - mz * mz
    a3 = 4.0 * mz
    a2 = -3.0 * mz * mz - mzz
    a1 = var_z * mz + 4.0 * cov_xy * mz - mxz * mxz - myz * myz
    a0 = mxz * (mxz * myy - myz * mxy) + myz * (myz * mxx - mxz * mxy) - var_z * cov_xy
    a22 = a2 + a2
    a33 = a3 + a3 + a3
    x = 0.0
    y = a0
    for _ in range(99):
        dy = a1 + x * (a22 + a33 * x)
        if dy == 0.0:
            break
        xnew = x - y / dy
        if xnew == x or not np.isfinite(xnew):
            break
        ynew = a0 + xnew * (a1 + xnew * (a2 + xnew * a3))
        if abs(ynew) >= abs(y):
            break
        x = xnew
        y = ynew
    det = x * x - x * mz + cov_xy
    if det == 0.0 or mz <= 0.0:
        return np.nan, np.nan, np.nan
    ux = (mxz * (myy - x) - myz * mxy) / det / 2.0
    uy = (myz * (mxx - x) - mxz * mxy) / det / 2.0
    r = np.sqrt(ux * ux + uy * uy + mz)
    if not (np.isfinite(ux) and np.isfinite(uy) and np.isfinite(r)):
        return np.nan, np.nan, np.nan
    return ux + mx, uy + my, r


@njit(cache=True)
def circle_distances(p, xc, yc, r, out):
    """Distances (m) of points ``p`` (n, 2) to the circle of centre ``(xc, yc)`` and radius ``r``."""
    for i in range(p.shape[0]):
        dx = p[i, 0] - xc
        dy = p[i, 1] - yc
        out[i] = abs(np.sqrt(dx * dx + dy * dy) - r)


@njit(cache=True)
def _reinsch_bands(t, ih, lam):
    """The diagonals ``a0`` (m,), ``a1``, ``a2`` (m,, zero-padded) of Reinsch's banded matrix
    ``R + lam Q^T Q``, m = n - 2, for knots ``t`` (n,) and inverse knot steps ``ih`` (n - 1,)."""
    m = t.shape[0] - 2
    a0 = np.empty(m)
    a1 = np.zeros(m)
    a2 = np.zeros(m)
    for j in range(m):
        h0 = t[j + 1] - t[j]
        h1 = t[j + 2] - t[j + 1]
        a0[j] = (h0 + h1) / 3.0 + lam * (ih[j] ** 2 + (ih[j] + ih[j + 1]) ** 2 + ih[j + 1] ** 2)
        if j + 1 < m:
            a1[j] = h1 / 6.0 + lam * (-(ih[j] + ih[j + 1]) * ih[j + 1] - ih[j + 1] * (ih[j + 1] + ih[j + 2]))
        if j + 2 < m:
            a2[j] = lam * ih[j + 1] * ih[j + 2]
    return a0, a1, a2


@njit(cache=True)
def _ldl_pentadiagonal(a0, a1, a2):
    """LDL^T of the symmetric pentadiagonal matrix of diagonals ``a0``, ``a1``, ``a2`` (m,): ``d`` and the
    sub-diagonals ``l1``, ``l2`` of L (m,, zero-padded)."""
    m = a0.shape[0]
    d = np.empty(m)
    l1 = np.zeros(m)
    l2 = np.zeros(m)
    for i in range(m):
        di = a0[i]
        if i >= 1:
            di -= l1[i - 1] * l1[i - 1] * d[i - 1]
        if i >= 2:
            di -= l2[i - 2] * l2[i - 2] * d[i - 2]
        d[i] = di
        if i + 1 < m:
            v = a1[i]
            if i >= 1:
                v -= l2[i - 1] * l1[i - 1] * d[i - 1]
            l1[i] = v / di
        if i + 2 < m:
            l2[i] = a2[i] / di
    return d, l1, l2


@njit(cache=True)
def _qt_times(y, c, ih, z):
    """``z`` (m,) <- ``Q^T y[:, c]``, the second divided differences of series ``c``."""
    for j in range(z.shape[0]):
        z[j] = y[j, c] * ih[j] - (ih[j] + ih[j + 1]) * y[j + 1, c] + y[j + 2, c] * ih[j + 1]


@njit(cache=True)
def _solve_ldl(d, l1, l2, z):
    """Solve ``L D L^T x = z`` in place (:func:`_ldl_pentadiagonal`'s factors)."""
    m = z.shape[0]
    for i in range(m):  # forward: L u = b
        if i >= 1:
            z[i] -= l1[i - 1] * z[i - 1]
        if i >= 2:
            z[i] -= l2[i - 2] * z[i - 2]
    for i in range(m):
        z[i] /= d[i]
    for i in range(m - 1, -1, -1):  # backward: L^T x = u / d
        if i + 1 < m:
            z[i] -= l1[i] * z[i + 1]
        if i + 2 < m:
            z[i] -= l2[i] * z[i + 2]


@njit(cache=True)
def _subtract_lam_q(y, c, ih, z, lam, g):
    """``g[:, c]`` <- ``y[:, c] - lam Q gamma``, gamma's inner values being ``z`` (m,)."""
    m = z.shape[0]
    for r in range(y.shape[0]):
        qg = 0.0
        if r < m:
            qg += ih[r] * z[r]
        if 1 <= r <= m:
            qg += -(ih[r - 1] + ih[r]) * z[r - 1]
        if r >= 2:
            qg += ih[r - 1] * z[r - 2]
        g[r, c] = y[r, c] - lam * qg


@njit(cache=True)
def smoothing_spline(t, y, lam):
    """Reinsch smoothing spline of several series over one strictly increasing parameter.

    Parameters
    ----------
    t : ndarray of shape (n,)
        Knots, strictly increasing (here: arc length, m).
    y : ndarray of shape (n, k)
        ``k`` series sampled at ``t`` (here: x and y coordinates, m).
    lam : float
        Smoothing parameter of ``sum (y_i - g(t_i))^2 + lam * int g''^2``.

    Returns
    -------
    g : ndarray of shape (n, k)
        Values of the natural cubic smoothing spline at the knots.
    gamma : ndarray of shape (n, k)
        Its second derivatives at the knots (0 at both ends: natural spline).
    """
    n = t.shape[0]
    k = y.shape[1]
    g = y.copy()
    gamma = np.zeros((n, k))
    if n < 3:
        return g, gamma
    m = n - 2
    ih = np.empty(n - 1)  # 1 / knot spacing (a loop: numba's np.diff costs about 3 s of compile)
    for i in range(n - 1):
        ih[i] = 1.0 / (t[i + 1] - t[i])
    d, l1, l2 = _ldl_pentadiagonal(*_reinsch_bands(t, ih, lam))
    z = np.empty(m)
    for c in range(k):
        _qt_times(y, c, ih, z)
        _solve_ldl(d, l1, l2, z)
        for j in range(m):
            gamma[j + 1, c] = z[j]
        _subtract_lam_q(y, c, ih, z, lam, g)
    return g, gamma


@njit(cache=True)
def spline_polyline(t, g, gamma, samples):
    """Sample a natural cubic spline (knots ``t``, values ``g`` (n, k), second derivatives ``gamma``).

    Returns
    -------
    ndarray of shape ((n - 1) * samples + 1, k)
        Vertex ``i * samples + u`` is the spline at ``t_i + u / samples * (t_{i+1} - t_i)``.
    """
    n = t.shape[0]
    k = g.shape[1]
    if n == 1:
        return g.copy()
    out = np.empty(((n - 1) * samples + 1, k))
    for i in range(n - 1):
        hi = t[i + 1] - t[i]
        for u in range(samples):
            a = hi * u / samples  # t - t_i
            b = hi - a  # t_{i+1} - t
            for c in range(k):
                out[i * samples + u, c] = (a * g[i + 1, c] + b * g[i, c]) / hi - a * b / 6.0 * (
                    (1.0 + a / hi) * gamma[i + 1, c] + (1.0 + b / hi) * gamma[i, c]
                )
    for c in range(k):
        out[(n - 1) * samples, c] = g[n - 1, c]
    return out


@njit(cache=True)
def polyline_distances(p, poly, samples, window, out):
    """Distance of point ``p[i]`` to the polyline ``poly`` near knot ``i``.

    Point ``i`` is searched over the segments of knot intervals ``i - window .. i + window - 1``, i.e.
    vertices ``(i - window) * samples .. (i + window) * samples``: the exact distance to the sampled spline
    whenever the nearest point lies in that window, an upper bound otherwise.
    """
    n = p.shape[0]
    nv = poly.shape[0]
    for i in range(n):
        lo = (i - window) * samples
        hi = (i + window) * samples
        if lo < 0:
            lo = 0
        if hi > nv - 1:
            hi = nv - 1
        px = p[i, 0]
        py = p[i, 1]
        best = np.inf
        if hi <= lo:
            dx = poly[lo, 0] - px
            dy = poly[lo, 1] - py
            best = dx * dx + dy * dy
        for v in range(lo, hi):
            ax = poly[v, 0]
            ay = poly[v, 1]
            ex = poly[v + 1, 0] - ax
            ey = poly[v + 1, 1] - ay
            ll = ex * ex + ey * ey
            u = 0.0
            if ll > 0.0:
                u = ((px - ax) * ex + (py - ay) * ey) / ll
                if u < 0.0:
                    u = 0.0
                elif u > 1.0:
                    u = 1.0
            dx = ax + u * ex - px
            dy = ay + u * ey - py
            dd = dx * dx + dy * dy
            if dd < best:
                best = dd
        out[i] = np.sqrt(best)
