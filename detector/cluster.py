"""Laser observation clustering (paper section IV-B).

Connected-component labeling with a circular neighbouring window of variable size, eq. 1:
``w(rho) = c * sqrt(rho)``, where ``rho`` is the point's range from its sensor centre.

Linking rule
------------
Points ``i`` and ``j`` are linked iff ``|z_i - z_j| <= max(w_i, w_j)``, i.e. iff either lies in the other's
window. Clusters are the connected components of that (symmetric) graph. Why ``max`` and not ``min``: the gap
between consecutive returns of one surface grows with range, so the link between a near and a far return of
the
same surface must tolerate the larger gap; ``min`` would cut every receding surface (a wall at a grazing
angle) at
the first point where its spacing exceeds the near point's window. ``max`` also equals "the window of one
point,
drawn as a circle, contains the other", which is how eq. 1's circular window reads.

Implementation: a uniform grid hash (cells of side ``w`` at the median range, an open-addressing table from
cell
key to the cell's run in a key-sorted order), each point scanning the cells its own window covers, and a
union-find with path halving; one compiled pass, no Python loop per point.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Label of an isolated point (a member of I_t).
ISOLATED = -1


@njit(cache=True)
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True)
def _hash_slot(gx, gy, mask):
    return ((gx * np.int64(73856093)) ^ (gy * np.int64(19349663))) & mask


@njit(cache=True)
def cluster_points(xy, window, max_isolated):
    """Label the connected components of the window graph.

    Parameters
    ----------
    xy : ndarray of shape (N, 2), float64
        Points, vehicle frame, m.
    window : ndarray of shape (N,), float64
        Window radius ``w_i`` of every point, m (eq. 1).
    max_isolated : int
        Components of at most this many points get the label :data:`ISOLATED`.

    Returns
    -------
    labels : ndarray of shape (N,), int64
        Element index in ``0..J-1`` (numbered in order of each element's first point), or -1 for isolated
        points.
    n_elements : int
        ``J``.
    """
    n = xy.shape[0]
    labels = np.full(n, -1, np.int64)
    if n == 0:
        return labels, 0
    cell = np.median(window)
    if cell <= 0.0:
        cell = 1.0
    inv = 1.0 / cell
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    keys = np.empty(n, np.int64)
    off = np.int64(1) << np.int64(31)
    for i in range(n):
        cx[i] = np.int64(np.floor(xy[i, 0] * inv))
        cy[i] = np.int64(np.floor(xy[i, 1] * inv))
        keys[i] = (cx[i] + off) * (np.int64(1) << np.int64(32)) + (cy[i] + off)
    order = np.argsort(keys)
    # open-addressing table: cell key -> (start, count) in ``order``
    size = 1
    while size < 2 * n:
        size *= 2
    mask = np.int64(size - 1)
    tkey = np.empty(size, np.int64)
    tstart = np.full(size, -1, np.int64)
    tcount = np.zeros(size, np.int64)
    k = 0
    while k < n:
        key = keys[order[k]]
        e = k + 1
        while e < n and keys[order[e]] == key:
            e += 1
        s = _hash_slot(cx[order[k]], cy[order[k]], mask)
        while tstart[s] != -1:
            s = (s + 1) & mask
        tkey[s] = key
        tstart[s] = k
        tcount[s] = e - k
        k = e
    parent = np.arange(n)
    for i in range(n):
        wi = window[i]
        w2 = wi * wi
        r = np.int64(np.ceil(wi * inv))
        xi = xy[i, 0]
        yi = xy[i, 1]
        for gx in range(cx[i] - r, cx[i] + r + 1):
            for gy in range(cy[i] - r, cy[i] + r + 1):
                key = (gx + off) * (np.int64(1) << np.int64(32)) + (gy + off)
                s = _hash_slot(gx, gy, mask)
                while tstart[s] != -1 and tkey[s] != key:
                    s = (s + 1) & mask
                if tstart[s] == -1:
                    continue
                st = tstart[s]
                for q in range(st, st + tcount[s]):
                    j = order[q]
                    # j already scanned a window at least as large as ours: nothing new to find
                    if j == i or (j < i and window[j] >= wi):
                        continue
                    dx = xy[j, 0] - xi
                    dy = xy[j, 1] - yi
                    if dx * dx + dy * dy <= w2:
                        a = _find(parent, i)
                        b = _find(parent, j)
                        if a != b:
                            if a < b:
                                parent[b] = a
                            else:
                                parent[a] = b
    # every pair is tested against w_i (scan of i) or w_j (scan of j): linked iff d <= max(w_i, w_j)
    size_of = np.zeros(n, np.int64)
    for i in range(n):
        parent[i] = _find(parent, i)
        size_of[parent[i]] += 1
    remap = np.full(n, -1, np.int64)
    n_el = 0
    for i in range(n):
        root = parent[i]
        if size_of[root] <= max_isolated:
            continue
        if remap[root] == -1:
            remap[root] = n_el
            n_el += 1
        labels[i] = remap[root]
    return labels, n_el


@njit(cache=True)
def windows(xy, sensor, origins, c, min_range):
    """Window radius of eq. 1 for every point.

    Parameters
    ----------
    xy : ndarray of shape (N, 2), float64
        Points, vehicle frame, m.
    sensor : ndarray of shape (N,), int64
        Sensor index of every point into ``origins``.
    origins : ndarray of shape (S, 2), float64
        Sensor centres in the vehicle frame, m (one row ``(0, 0)`` when unknown: the vehicle origin).
    c, min_range : float
        Eq. 1 coefficient and the smallest range used.

    Returns
    -------
    ndarray of shape (N,), float64
        ``c * sqrt(max(rho, min_range))``, m.
    """
    n = xy.shape[0]
    out = np.empty(n)
    for i in range(n):
        s = sensor[i]
        dx = xy[i, 0] - origins[s, 0]
        dy = xy[i, 1] - origins[s, 1]
        rho = np.sqrt(dx * dx + dy * dy)
        if rho < min_range:
            rho = min_range
        out[i] = c * np.sqrt(rho)
    return out
