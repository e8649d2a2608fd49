"""Clustering (IV-B): eq. 1 windows, the max(w_i, w_j) linking rule, isolated points."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import cdist

from detector import DetectorConfig, extract
from slamfd.core.clustering import cluster_points, windows


def _reference_labels(xy, w, max_isolated):
    d = cdist(xy, xy)
    adj = d <= np.maximum(w[:, None], w[None, :])
    _, lab = connected_components(adj, directed=False)
    sizes = np.bincount(lab)
    return np.where(sizes[lab] <= max_isolated, -1, lab)


def _numbered_by_first_point(lab):
    # the documented numbering: elements 0..J-1 in order of their first point, -1 kept
    out = np.full(lab.shape, -1, np.int64)
    ids: dict[int, int] = {}
    for i, v in enumerate(lab.tolist()):
        if v >= 0:
            out[i] = ids.setdefault(v, len(ids))
    return out


def _same_partition(a, b):
    # equal up to renaming of the element ids
    pairs = {(x, y) for x, y in zip(a, b, strict=True)}
    return (
        len(pairs) == len({x for x, _ in pairs}) == len({y for _, y in pairs}) and ((a < 0) == (b < 0)).all()
    )


def test_windows_follow_eq1_from_each_sensor_origin():
    xy = np.array([[4.0, 0.0], [0.0, 9.0], [0.1, 0.0]])
    sensor = np.array([0, 1, 0])
    origins = np.array([[0.0, 0.0], [0.0, 5.0]])
    w = windows(xy, sensor, origins, 0.5, 0.3)
    np.testing.assert_allclose(w, [0.5 * 2.0, 0.5 * 2.0, 0.5 * np.sqrt(0.3)])


@pytest.mark.parametrize("seed", range(5))
def test_components_match_a_brute_force_graph(seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-30, 30, (400, 2))
    w = 0.3 * np.sqrt(np.maximum(np.hypot(xy[:, 0], xy[:, 1]), 0.3)) * rng.uniform(0.5, 3.0, 400)
    labels, n_el = cluster_points(xy, w, 3)
    ref = _reference_labels(xy, w, 3)
    assert _same_partition(labels, ref)
    assert n_el == len(set(ref[ref >= 0]))


@st.composite
def _scans(draw):
    # clumps of points (cliques, cells split between clumps), duplicates, windows spanning 1e-3 to 10 m,
    # a few far outliers and one window wider than the whole scan
    n = draw(st.integers(0, 120))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-20, 20, (max(1, n // 8), 2))
    xy = centres[rng.integers(0, len(centres), n)] + rng.normal(
        0, draw(st.sampled_from([0.01, 0.3, 2.0])), (n, 2)
    )
    if n and draw(st.booleans()):
        xy[rng.integers(0, n, n // 4)] = xy[0]  # exact duplicates
    if n and draw(st.booleans()):
        xy[rng.integers(0, n)] = rng.choice([-1.0, 1.0], 2) * 1e7
    w = 10.0 ** rng.uniform(-3, 1, n)
    if n and draw(st.booleans()):
        w[rng.integers(0, n)] = 1e3
    return xy, w, draw(st.integers(0, 4))


@settings(max_examples=150, deadline=None)
@given(_scans())
def test_labels_equal_the_brute_force_graph_exactly(scan):
    # the whole output, numbering included: connected components of d <= max(w_i, w_j) over all pairs
    xy, w, max_isolated = scan
    labels, n_el = cluster_points(xy, w, max_isolated)
    ref = _numbered_by_first_point(_reference_labels(xy, w, max_isolated))
    np.testing.assert_array_equal(labels, ref)
    assert n_el == (ref.max() + 1 if ref.size else 0)


def test_link_uses_the_larger_window():
    # d = 1.0; w_a = 0.5 < d <= w_b = 1.2: linked under max(w_i, w_j), not under min
    xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    labels, n_el = cluster_points(xy, np.array([0.5, 1.2]), 0)
    assert n_el == 1 and labels.tolist() == [0, 0]
    labels, n_el = cluster_points(xy, np.array([0.5, 0.9]), 0)
    assert n_el == 2


def test_three_points_are_isolated_four_are_an_element():
    three = np.array([[5.0, 0.0], [5.05, 0.0], [5.1, 0.0]])
    a = extract(three)
    assert (a.labels == -1).all() and len(a.elements) == 0 and a.descriptors[3] == 3
    four = np.r_[three, [[5.15, 0.0]]]
    b = extract(four)
    assert (b.labels == 0).all() and len(b.elements) == 1 and b.descriptors[3] == 0


def test_gap_larger_than_window_splits_a_wall():
    cfg = DetectorConfig(c=0.3)
    x = np.r_[np.arange(5, 8, 0.05), np.arange(10, 13, 0.05)]  # 2 m gap at ~9 m range, w ~ 0.9 m
    a = extract(np.c_[x, np.full(x.size, 1.0)], config=cfg)
    assert len(a.elements) == 2


def test_extreme_coordinates_stay_correct_and_fast():
    # one return a million km away must neither overflow the grid nor make its window scan ~1e10 cells
    xy = np.array([[1e9, 0.0], [0.0, 1.0], [0.0, 1.1], [0.0, 1.2], [0.0, 1.3], [-1e9, 5.0]])
    w = windows(xy, np.zeros(6, np.int64), np.zeros((1, 2)), 0.3, 0.3)
    labels, n_el = cluster_points(xy, w, 3)
    assert _same_partition(labels, _reference_labels(xy, w, 3)) and n_el == 1
