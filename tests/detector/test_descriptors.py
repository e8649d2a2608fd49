"""Descriptors (IV-D) on hand-built scans, properties, input errors and scikit-learn's estimator checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.utils.estimator_checks import parametrize_with_checks

from detector import DESCRIPTOR_NAMES, DetectorConfig, SceneDescriptors, describe, extract
from detector.characterize import CIRCLE
from slamfd.core.errors import InputError

from .shapes import noisy_line, raycast


def test_two_parallel_walls_give_two_parallel_line_segments():
    rng = np.random.default_rng(0)
    xy = raycast([(-20, 4, 20, 4), (-20, -4, 20, -4)], noise=0.04, rng=rng)
    d = describe(xy)
    assert d[6] == 2 and d[4] == 2  # d7 = 2 line-segments, the only elements
    assert d[16] == 2 and d[17] == d[7] == xy.shape[0]  # d17 = 2 parallel, with all the points
    assert d[0] < np.radians(1.0)  # d1 ~ 0


def test_converging_walls_are_not_parallel_and_d1_is_their_angle():
    rng = np.random.default_rng(1)
    xy = raycast([(-20, 4, 20, 8), (-20, -4, 20, -4)], noise=0.02, rng=rng)
    d = describe(xy)
    assert d[6] == 2 and d[16] == 0
    assert abs(d[0] - np.arctan2(4, 40)) < np.radians(0.5)


def test_d1_handles_the_180_degree_wrap_around():
    rng = np.random.default_rng(2)
    xy = np.r_[
        noisy_line(rng, np.radians(1.0), center=(5, 8)), noisy_line(rng, np.radians(179.0), center=(5, -8))
    ]
    d = describe(xy)
    assert d[6] == 2
    assert abs(d[0] - np.radians(2.0)) < np.radians(0.5)  # 2 deg apart, not 178
    assert d[16] == 2  # parallel under the 5 deg tolerance


def test_roundabout_gives_concentric_arcs():
    rng = np.random.default_rng(3)
    xy = raycast(circles=[(0, 14, 10), (0, 14, 18)], noise=0.04, rng=rng, max_range=40)
    a = extract(xy)
    assert (a.elements.cls == CIRCLE).all() and len(a.elements) == 2
    np.testing.assert_allclose(np.sort(a.elements.circle[:, 2]), [10, 18], atol=0.1)
    d = a.descriptors
    assert d[8] == 2 and d[18] == 2 and d[19] == xy.shape[0]  # d9, d19, d20
    assert d[1] < 0.2  # d2: the centres nearly coincide


def test_row_of_poles_gives_circle_arcs_that_are_not_concentric():
    rng = np.random.default_rng(4)
    poles = [(x, 5.0, 0.15) for x in range(-20, 24, 4)]
    a = extract(raycast(circles=poles, noise=0.04, rng=rng))  # Lux range noise
    el = a.elements
    assert len(el) == len(poles) - 2  # the two farthest poles give 3 or fewer returns: isolated
    assert (el.cls == CIRCLE).all()
    np.testing.assert_allclose(el.circle[:, 2], 0.15, atol=0.07)  # 4 points of 4 cm noise on a 15 cm pole
    assert a.descriptors[18] == 0  # small arcs are not large-circle-arcs: no concentricity


def test_empty_cases_are_documented_zeros():
    assert np.array_equal(describe(np.empty((0, 2))), np.zeros(20))
    d = describe([[1.0, 2.0]])
    assert d[2] == 1 and d[3] == 1 and d[4] == 0 and d[0] == 0 and d[1] == 0
    one_line = describe(noisy_line(np.random.default_rng(0), 0.5))
    assert one_line[6] == 1 and one_line[0] == 0 and one_line[16] == 0


def _check_invariants(d, n):
    assert np.isfinite(d).all() and d.shape == (20,)
    assert d[2] == n and d[3] + d[5] == n
    assert d[4] == d[6] + d[8] + d[10] + d[12] + d[14]
    assert d[5] == d[7] + d[9] + d[11] + d[13] + d[15]
    assert 0 <= d[16] <= d[6] and 0 <= d[18] <= d[8]
    assert 0 <= d[0] < np.pi and d[1] >= 0


coords = st.floats(-60.0, 60.0, allow_nan=False, width=64)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 80), st.just(2)), elements=coords))
def test_any_finite_scan_gives_finite_consistent_descriptors(xy):
    _check_invariants(describe(xy), xy.shape[0])


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 40), st.floats(-50, 50), st.floats(-50, 50))
def test_duplicate_points_give_finite_descriptors(k, x, y):
    xy = np.tile([x, y], (k, 1))
    d = describe(xy)
    _check_invariants(d, k)
    assert d[4] == (1 if k > 3 else 0)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_descriptors_do_not_depend_on_point_order(seed):
    rng = np.random.default_rng(seed)
    xy = np.r_[noisy_line(rng, rng.uniform(0, np.pi)), rng.uniform(-20, 20, (60, 2))]
    perm = rng.permutation(xy.shape[0])
    np.testing.assert_allclose(describe(xy[perm]), describe(xy), atol=1e-9)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_points_are_rejected_by_name(bad):
    xy = np.zeros((5, 2))
    xy[3, 1] = bad
    with pytest.raises(InputError, match="NaN or infinite.*point 3"):
        describe(xy)
    with pytest.raises(InputError, match="scan 1"):
        SceneDescriptors().transform([np.zeros((2, 2)), xy])


def test_wrong_shape_is_rejected():
    with pytest.raises(InputError, match=r"shape \(N, 2\)"):
        describe(np.zeros((4, 3)))


def test_transformer_contract():
    rng = np.random.default_rng(0)
    scans = [noisy_line(rng, 0.2), np.empty((0, 2)), rng.uniform(-5, 5, (30, 2))]
    t = SceneDescriptors()
    out = t.fit(scans).transform(scans)
    assert out.shape == (3, 20) and out.dtype == np.float64
    np.testing.assert_array_equal(out[0], describe(scans[0]))
    assert list(t.get_feature_names_out()) == list(DESCRIPTOR_NAMES) == [f"d{i}" for i in range(1, 21)]
    np.testing.assert_array_equal(SceneDescriptors().fit_transform(scans), out)


def test_range_rows_are_scans_seen_from_the_origin():
    r = np.full((1, 720), 10.0)  # a full circle of radius 10 around the sensor
    d = SceneDescriptors().transform(r)
    assert d[0, 8] == 1 and d[0, 9] == 720


def test_sensor_origins_set_the_window_range():
    # two points 1.0 m apart at 20 m from the vehicle origin, but 1 m from their sensor: linked only from the
    # vehicle origin (w = 0.3 sqrt(20) = 1.34 m), not from the sensor (w = 0.3 m)
    xy = np.array([[20.0, 0.0], [20.0, 1.0], [20.0, 2.0], [20.0, 3.0]])
    assert describe(xy)[4] == 1
    d = describe(xy, sensor=np.zeros(4, int), origins=[[19.0, 1.5]])
    assert d[4] == 0 and d[3] == 4


@parametrize_with_checks([SceneDescriptors()])
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 30), st.just(2)), elements=st.floats(-1e8, 1e8)))
def test_far_flung_finite_points_give_finite_descriptors(xy):
    _check_invariants(describe(xy), xy.shape[0])


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 12), st.just(2)), elements=st.floats(-3, 3)))
def test_every_cluster_size_is_handled_when_nothing_is_isolated(xy):
    # max_isolated = 0 makes elements of 1, 2 and 3 points (duplicates included)
    _check_invariants(describe(xy, config=DetectorConfig(max_isolated=0)), xy.shape[0])
