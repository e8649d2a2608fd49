"""Laser observation clustering (paper section IV-B).

Connected-component labeling with a circular neighbouring window of variable size, eq. 1: ``w(rho) = c *
sqrt(rho)``, where ``rho`` is the point's range from its sensor centre.

Linking rule
------------
Points ``i`` and ``j`` are linked iff ``|z_i - z_j| <= max(w_i, w_j)``, i.e. iff either lies in the other's
window. Clusters are the connected components of that (symmetric) graph. Why ``max`` and not ``min``: the gap
between consecutive returns of one surface grows with range, so the link between a near and a far return of
the same surface must tolerate the larger gap; ``min`` would cut every receding surface (a wall at a grazing
angle) at the first point where its spacing exceeds the near point's window. ``max`` also equals "the window
of one point, drawn as a circle, contains the other", which is how eq. 1's circular window reads.

Implementation: a uniform grid (an open-addressing hash from cell to its run of points in cell order), cells
that are cliques united at once, cell pairs within reach tested once with early exits, and a union-find with
path halving; one compiled pass, no Python loop per point.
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
def _union(parent, a, b):
    a = _find(parent, a)
    b = _find(parent, b)
    if a != b:
        if a < b:
            parent[b] = a
        else:
            parent[a] = b


@njit(cache=True)
def _lookup(tkey, tcell, mask, gx, gy, key):
    s = _hash_slot(gx, gy, mask)
    while tcell[s] != -1:
        if tkey[s] == key:
            return tcell[s]
        s = (s + 1) & mask
    return -1


@njit(cache=True, inline="always")
def _link_cells(parent, pts, cstart, a, b, ca, cb):
    """Union every linked pair between cells ``a`` and ``b``, exploiting cliques (one link suffices).

    ``pts`` is ``(xs, ys, ws)``, the points in cell order; ``ca``, ``cb`` whether the cells are cliques.
    """
    xs, ys, ws = pts
    if not ca and cb:  # iterate over the non-clique cell, stop at the first link into the clique
        a, b = b, a
        ca, cb = cb, ca
    rb = cstart[b]
    if ca and cb and _find(parent, cstart[a]) == _find(parent, rb):
        return
    for q in range(cstart[a], cstart[a + 1]):
        if cb and _find(parent, q) == _find(parent, rb):
            if ca:
                return
            continue
        for r in range(cstart[b], cstart[b + 1]):
            dx = xs[r] - xs[q]
            dy = ys[r] - ys[q]
            wm = max(ws[q], ws[r])
            if dx * dx + dy * dy <= wm * wm:
                _union(parent, q, r)
                if cb:
                    break
        if ca and cb and _find(parent, cstart[a]) == _find(parent, rb):
            return


@njit(cache=True, inline="always")
def _pair_in_reach(cmax, box, a, b):
    """Whether cells ``a`` and ``b`` are tested, from ``a``: each pair once, from the cell with the larger
    window (ties: the lower id), and only when their boxes (:func:`_cell_bounds`) lie within that window."""
    if cmax[b] > cmax[a] or (cmax[b] == cmax[a] and b < a):
        return False
    ex = max(box[b, 0] - box[a, 1], box[a, 0] - box[b, 1], 0.0)
    ey = max(box[b, 2] - box[a, 3], box[a, 2] - box[b, 3], 0.0)
    return ex * ex + ey * ey <= cmax[a] * cmax[a]


# cell keys: (gx + _OFF) * _BIG + (gy + _OFF), one int64 per cell of integer coordinates (gx, gy)
_OFF = np.int64(1) << np.int64(31)
_BIG = np.int64(1) << np.int64(32)


@njit(cache=True)
def _cell_side(xy, window):
    """Side of the grid cells, m: the median window over sqrt 2, kept so that cell indices fit int32.

    The side sets only how the pairs are searched, never which points link (the labels are the same at any
    side), so ``np.median`` serves: numba compiles it in a fraction of ``np.quantile``'s time (about 8 s
    less of a cold cache's compile).
    """
    side = np.median(window) / np.sqrt(2.0)
    if not side > 0.0:
        side = 1.0
    # keep cell indices far inside int32, whatever the coordinates
    return max(side, np.abs(xy).max() / 2.0**29)


@njit(cache=True)
def _sort_into_cells(xy, window, inv):
    """Bucket the points into cells of side ``1 / inv``.

    Returns ``keys`` (every point's cell key), ``order`` (the points by cell key), ``pts`` ``(xs, ys,
    ws)`` in that order, and ``cstart`` of shape (C + 1,): cell ``c`` holds the sorted points ``cstart[c]``
    to ``cstart[c + 1] - 1``.
    """
    n = xy.shape[0]
    keys = np.empty(n, np.int64)
    for i in range(n):
        gx = np.int64(np.floor(xy[i, 0] * inv))
        gy = np.int64(np.floor(xy[i, 1] * inv))
        keys[i] = (gx + _OFF) * _BIG + (gy + _OFF)
    order = np.argsort(keys)
    xs = np.empty(n)
    ys = np.empty(n)
    ws = np.empty(n)
    for q in range(n):
        xs[q] = xy[order[q], 0]
        ys[q] = xy[order[q], 1]
        ws[q] = window[order[q]]
    # occupied cells, in key order
    n_cells = 0
    cstart = np.empty(n + 1, np.int64)
    for q in range(n):
        if q == 0 or keys[order[q]] != keys[order[q - 1]]:
            cstart[n_cells] = q
            n_cells += 1
    cstart[n_cells] = n
    return keys, order, (xs, ys, ws), cstart[: n_cells + 1]


@njit(cache=True)
def _hash_cells(keys, order, cstart):
    """The grid of occupied cells: ``(cgx, cgy, tkey, tcell, mask)``.

    ``cgx``, ``cgy`` are every cell's integer coordinates; ``tkey``, ``tcell`` an open-addressing hash
    table (linear probing, ``mask + 1`` slots) from cell key to cell index (-1: empty slot), read by
    :func:`_lookup`.
    """
    n_cells = cstart.shape[0] - 1
    cgx = np.empty(n_cells, np.int64)
    cgy = np.empty(n_cells, np.int64)
    size = 1
    while size < 8 * n_cells:  # at most one slot in 8 taken: most lookups of an empty cell end at once
        size *= 2
    mask = np.int64(size - 1)
    tkey = np.empty(size, np.int64)
    tcell = np.full(size, -1, np.int64)
    for c in range(n_cells):
        k = keys[order[cstart[c]]]
        cgx[c] = k // _BIG - _OFF
        cgy[c] = k % _BIG - _OFF
        s = _hash_slot(cgx[c], cgy[c], mask)
        while tcell[s] != -1:
            s = (s + 1) & mask
        tkey[s] = k
        tcell[s] = c
    return cgx, cgy, tkey, tcell, mask


@njit(cache=True)
def _cell_bounds(pts, cstart):
    """Every cell's smallest and largest window ``cmin``, ``cmax`` (C,) and bounding box (C, 4) of its points,
    ``x0, x1, y0, y1``, m."""
    xs, ys, ws = pts
    n_cells = cstart.shape[0] - 1
    cmin = np.empty(n_cells)
    cmax = np.empty(n_cells)
    box = np.empty((n_cells, 4))
    for c in range(n_cells):
        lo = np.inf
        hi = 0.0
        x0 = np.inf
        x1 = -np.inf
        y0 = np.inf
        y1 = -np.inf
        for q in range(cstart[c], cstart[c + 1]):
            lo = min(lo, ws[q])
            hi = max(hi, ws[q])
            x0 = min(x0, xs[q])
            x1 = max(x1, xs[q])
            y0 = min(y0, ys[q])
            y1 = max(y1, ys[q])
        cmin[c] = lo
        cmax[c] = hi
        box[c, 0] = x0
        box[c, 1] = x1
        box[c, 2] = y0
        box[c, 3] = y1
    return cmin, cmax, box


@njit(cache=True)
def _link_within_cells(parent, pts, cstart, cmin, box):
    """Union the linked pairs inside every cell; return which cells are cliques, (C,) bool.

    A cell whose points' bounding box has a diagonal of at most their smallest window is a clique: every
    pair is linked, and its points are united at once; other cells test their pairs.
    """
    xs, ys, ws = pts
    n_cells = cstart.shape[0] - 1
    clique = np.zeros(n_cells, np.bool_)
    for c in range(n_cells):
        if (box[c, 1] - box[c, 0]) ** 2 + (box[c, 3] - box[c, 2]) ** 2 <= cmin[c] * cmin[c]:
            clique[c] = True
            for q in range(cstart[c] + 1, cstart[c + 1]):
                parent[q] = cstart[c]
        else:
            for q in range(cstart[c], cstart[c + 1]):
                for r in range(q + 1, cstart[c + 1]):
                    dx = xs[r] - xs[q]
                    dy = ys[r] - ys[q]
                    wm = max(ws[q], ws[r])
                    if dx * dx + dy * dy <= wm * wm:
                        _union(parent, q, r)
    return clique


@njit(cache=True)
def _link_between_cells(parent, pts, cells, grid, inv):
    """Link every pair of cells within reach, tested once (:func:`_pair_in_reach`, :func:`_link_cells`).

    ``cells`` is ``(cstart, cmax, box, clique)``, ``grid`` is :func:`_hash_cells`'s, ``inv`` the inverse cell
    side, 1/m.
    """
    cstart, cmax, box, clique = cells
    cgx, cgy, tkey, tcell, mask = grid
    n_cells = cstart.shape[0] - 1
    for a in range(n_cells):
        reach = np.int64(np.ceil(cmax[a] * inv))
        if (2 * reach + 1) ** 2 > 16 * n_cells + 1024:  # a window far wider than the scan: visit all cells
            for b in range(n_cells):
                if b != a and _pair_in_reach(cmax, box, a, b):
                    _link_cells(parent, pts, cstart, a, b, clique[a], clique[b])
            continue
        for gx in range(cgx[a] - reach, cgx[a] + reach + 1):
            for gy in range(cgy[a] - reach, cgy[a] + reach + 1):
                if gx == cgx[a] and gy == cgy[a]:
                    continue
                b = _lookup(tkey, tcell, mask, gx, gy, (gx + _OFF) * _BIG + (gy + _OFF))
                if b >= 0 and _pair_in_reach(cmax, box, a, b):
                    _link_cells(parent, pts, cstart, a, b, clique[a], clique[b])


@njit(cache=True)
def _component_labels(parent, order, max_isolated):
    """Labels of the points (input order) from the union-find over the sorted points: elements numbered in
    order of their first point, -1 for components of at most ``max_isolated`` points; and their count."""
    n = order.shape[0]
    root = np.empty(n, np.int64)
    for q in range(n):
        root[order[q]] = order[_find(parent, q)]
    size_of = np.zeros(n, np.int64)
    for i in range(n):
        size_of[root[i]] += 1
    labels = np.full(n, -1, np.int64)
    remap = np.full(n, -1, np.int64)
    n_el = 0
    for i in range(n):
        r0 = root[i]
        if size_of[r0] <= max_isolated:
            continue
        if remap[r0] == -1:
            remap[r0] = n_el
            n_el += 1
        labels[i] = remap[r0]
    return labels, n_el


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

    Notes
    -----
    Points are bucketed into square cells of side ``s`` (the median window over sqrt 2). A cell whose points'
    bounding box has a diagonal of at most their smallest window is a clique (all its points are linked) and
    is united at once; other cells test their pairs. Every pair of cells within reach is then tested once,
    from the cell with the larger window, skipped when the bounding boxes are farther apart than that window;
    a point already in a clique's component skips that clique, and the test stops at the first link between
    two cliques.
    """
    n = xy.shape[0]
    if n == 0:
        return np.full(0, -1, np.int64), 0
    inv = 1.0 / _cell_side(xy, window)
    keys, order, pts, cstart = _sort_into_cells(xy, window, inv)
    grid = _hash_cells(keys, order, cstart)
    cmin, cmax, box = _cell_bounds(pts, cstart)
    parent = np.arange(n)
    clique = _link_within_cells(parent, pts, cstart, cmin, box)
    # every pair is tested against max(w_i, w_j): linked iff d <= max(w_i, w_j)
    _link_between_cells(parent, pts, (cstart, cmax, box, clique), grid, inv)
    return _component_labels(parent, order, max_isolated)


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


# ------------------------------------------------------------------------------------ nearest neighbour


def cell_grid(xy: np.ndarray, side: float) -> tuple:
    """The cell grid of eq. 1's clustering (:func:`cluster_points`), for nearest-neighbour queries: the
    points ``xy`` (N, 2), m, bucketed into square cells of side slightly above ``side`` (1 + 1e-9 times, so
    that every point closer than ``side`` to a query lies in the query's cell or one of its 8 neighbours
    whatever the rounding), as :func:`nearest_in_cells` reads it: ``(xs, ys, cstart, tkey, tcell, mask,
    inv)``. The cells' integer coordinates must fit int32 (coordinates within about 2e8 side of 0)."""
    xy = np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2)
    inv = 1.0 / (float(side) * (1.0 + 1e-9))
    keys, order, (xs, ys, _), cstart = _sort_into_cells(xy, np.zeros(len(xy)), inv)
    _, _, tkey, tcell, mask = _hash_cells(keys, order, cstart)
    return xs, ys, cstart, tkey, tcell, mask, inv


@njit(cache=True)
def nearest_in_cells(qx, qy, xs, ys, cstart, tkey, tcell, mask, inv):
    """Distance (m) from every query point ``(qx[k], qy[k])`` to its nearest point of a
    :func:`cell_grid`: exact where it is below the grid's ``side``, at least ``side`` (or inf) elsewhere.
    It is what ``cKDTree(xy).query(q, distance_upper_bound=side)`` gives after ``np.minimum(d, side)``,
    float for float (the squared distance summed x then y, then its square root, as the tree computes)."""
    out = np.empty(qx.shape[0])
    for k in range(qx.shape[0]):
        gx = np.int64(np.floor(qx[k] * inv))
        gy = np.int64(np.floor(qy[k] * inv))
        best = np.inf
        for ix in range(gx - 1, gx + 2):
            for iy in range(gy - 1, gy + 2):
                c = _lookup(tkey, tcell, mask, ix, iy, (ix + _OFF) * _BIG + (iy + _OFF))
                if c < 0:
                    continue
                for q in range(cstart[c], cstart[c + 1]):
                    dx = qx[k] - xs[q]
                    dy = qy[k] - ys[q]
                    d2 = dx * dx + dy * dy
                    if d2 < best:
                        best = d2
        out[k] = np.sqrt(best)
    return out
