"""Gating by direction (slam.directional) on analytic cases: a corridor takes its along-axis component from
the odometry and the rest from the scan; a fully constrained scene gives the scan's estimate; an
unconstrained one the odometry's; the weighted rule is the information-weighted fusion."""

from __future__ import annotations

import numpy as np
import pytest

from slam.directional import (
    DirectionConfig,
    direction_weights,
    fuse,
    fuse_trajectory,
    odometry_covariance,
    scan_information,
)
from slamfd.core.errors import InputError
from slamfd.core.poses import compose, relative

COV = np.diag([1e-4, 1e-4, 1e-6])  # odometry: 1 cm per axis, 1 mrad


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _corridor_info(axis_deg, strength=1e8):
    """Information of a corridor whose axis makes ``axis_deg`` with x: none along it, much across, yaw."""
    u = _rot(np.radians(axis_deg)) @ np.array([0.0, 1.0])  # across the corridor
    info = np.zeros((3, 3))
    info[:2, :2] = strength * np.outer(u, u)
    info[2, 2] = strength
    return info


@pytest.mark.parametrize("axis_deg", [0.0, 30.0, 90.0, -125.0])
def test_corridor_takes_the_along_axis_component_from_the_odometry(axis_deg):
    axis = _rot(np.radians(axis_deg)) @ np.array([1.0, 0.0])
    across = np.array([-axis[1], axis[0]])
    d_o = np.array([0.9, -0.1, 0.02])
    # the scan's correction, in frame k: 0.4 m along the axis (a corridor slide), 3 cm across, 5 mrad
    corr = np.r_[0.4 * axis + 0.03 * across, 0.005]
    d_s = compose(d_o, corr)
    fused = fuse(d_s, d_o, _corridor_info(axis_deg), COV, ratio=100.0)
    kept = relative(d_o, fused)
    assert kept[:2] @ axis == pytest.approx(0.0, abs=1e-9)  # along: the odometry's
    assert kept[:2] @ across == pytest.approx(0.03, abs=1e-9)  # across: the scan's
    assert kept[2] == pytest.approx(0.005, abs=1e-12)  # yaw: the scan's


def test_fully_constrained_scene_gives_the_scan_estimate_unchanged():
    d_o, d_s = np.array([1.0, 0.0, 0.0]), np.array([1.21, -0.07, 0.013])
    info = np.diag([1e8, 1e8, 1e9]) + 1e6 * np.ones((3, 3))
    np.testing.assert_allclose(fuse(d_s, d_o, info, COV, ratio=100.0), d_s, atol=1e-12)


def test_unconstrained_scene_gives_the_odometry_increment():
    d_o, d_s = np.array([1.0, 0.05, -0.01]), np.array([1.5, 0.2, 0.1])
    for rule in ("threshold", "weighted"):
        np.testing.assert_allclose(fuse(d_s, d_o, np.zeros((3, 3)), COV, 100.0, rule), d_o, atol=1e-12)


def test_threshold_is_on_the_information_relative_to_the_odometry():
    # y known 50 times better than the odometry knows it: below a ratio of 100, above one of 10
    info = np.diag([1e8, 50.0 / COV[1, 1], 1e9])
    d_o, d_s = np.zeros(3), np.array([0.0, 0.02, 0.0])
    assert fuse(d_s, d_o, info, COV, ratio=100.0)[1] == pytest.approx(0.0, abs=1e-12)
    assert fuse(d_s, d_o, info, COV, ratio=10.0)[1] == pytest.approx(0.02, abs=1e-12)
    _, lam = direction_weights(info, COV, 100.0)
    np.testing.assert_allclose(np.sort(lam), np.sort([1e8 * 1e-4, 50.0, 1e9 * 1e-6]), rtol=1e-9)


def test_weighted_rule_is_the_information_weighted_fusion():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(3, 3))
    info = A @ A.T * np.array([1e4, 1e4, 1e6])[:, None] ** 0.5 * np.array([1e4, 1e4, 1e6]) ** 0.5
    d_o = np.zeros(3)
    d_s = np.array([0.01, -0.02, 0.003])  # small: the first-order fusion is exact at d_o = 0
    expected = np.linalg.solve(info + np.linalg.inv(COV), info @ d_s)
    np.testing.assert_allclose(fuse(d_s, d_o, info, COV, ratio=1.0, rule="weighted"), expected, atol=1e-6)


def test_odometry_covariance_grows_with_distance_and_keeps_its_floors():
    c = DirectionConfig(odom_noise=0.01, odom_yaw_noise=0.001, odom_turn_noise=0.1)
    np.testing.assert_allclose(np.diag(odometry_covariance([3.0, 4.0, 0.2], c)), [0.05**2, 0.05**2, 0.025**2])
    np.testing.assert_allclose(np.diag(odometry_covariance([0.0, 0.0, 0.0], c)), [0.005**2] * 2 + [0.0005**2])


def test_trajectory_through_a_corridor_follows_the_odometry_along_it():
    # truth: 1 m a frame along x; the backend slides 30 cm too far on frames 2-3, sees y and yaw right;
    # odometry exact. Frames 2-3 are a corridor along x, the others fully constrained.
    F = 6
    truth = np.c_[np.arange(F, dtype=float), np.zeros(F), np.zeros(F)]
    est = truth.copy()
    est[2:, 0] += 0.3
    est[3:, 0] += 0.3
    infos = np.tile(np.diag([1e8, 1e8, 1e8]), (F, 1, 1))
    infos[2:4] = _corridor_info(0.0)
    first = np.zeros(F, dtype=bool)
    first[0] = True
    fused, from_scan = fuse_trajectory(est, truth, first, infos)
    np.testing.assert_allclose(fused, truth, atol=1e-12)
    assert np.isnan(from_scan[0]) and from_scan[1:].tolist() == [3, 2, 2, 3, 3]
    # fused only where asked: frame 3 keeps the backend's slide
    fused, from_scan = fuse_trajectory(est, truth, first, infos, where=np.arange(F) != 3)
    np.testing.assert_allclose(fused[:, 0], truth[:, 0] + np.r_[0, 0, 0, 0.3, 0.3, 0.3], atol=1e-12)
    assert from_scan[3] == 3


def test_each_sequence_keeps_its_first_pose():
    est = np.array([[0, 0, 0], [1, 0, 0], [5, 5, 1], [6, 5, 1.0]])
    first = np.array([True, False, True, False])
    fused, _ = fuse_trajectory(est, est, first, np.zeros((4, 3, 3)))
    np.testing.assert_allclose(fused, est, atol=1e-12)


def test_scan_information_of_a_wall_constrains_across_it_only():
    x = np.linspace(-10, 10, 400)
    info = scan_information(np.c_[x, np.full_like(x, 4.0)])
    lam, vec = np.linalg.eigh(info[:2, :2])
    assert lam[1] > 1e5 and lam[0] < 1e-3 * lam[1]
    assert abs(vec[0, 0]) == pytest.approx(1.0, abs=1e-3)  # the weak direction is along the wall (x)
    np.testing.assert_array_equal(scan_information(np.zeros((0, 2))), np.zeros((3, 3)))


def test_bad_settings_and_shapes_are_refused():
    with pytest.raises(InputError, match="rule"):
        DirectionConfig(rule="median")
    with pytest.raises(InputError, match="ratio"):
        DirectionConfig(ratio=0.0)
    with pytest.raises(InputError, match="one each a frame"):
        fuse_trajectory(np.zeros((3, 3)), np.zeros((3, 3)), np.ones(3, bool), np.zeros((2, 3, 3)))


def test_consistency_gate_drops_a_direction_that_contradicts_the_odometry():
    # fully constrained; the odometry knows y to 1 cm: a 2 cm correction in y is kept, a 5 cm one is not
    info = np.diag([1e8, 1e8, 1e9])
    d_o = np.array([1.0, 0.0, 0.0])
    kept = fuse([1.01, 0.02, 0.001], d_o, info, COV, ratio=10.0, max_sigmas=3.0)
    np.testing.assert_allclose(kept, [1.01, 0.02, 0.001], atol=1e-12)
    cut = fuse([1.01, 0.05, 0.001], d_o, info, COV, ratio=10.0, max_sigmas=3.0)
    np.testing.assert_allclose(cut, [1.01, 0.0, 0.001], atol=1e-12)  # x and yaw kept, y from the odometry
    np.testing.assert_allclose(fuse([1.01, 0.05, 0.001], d_o, info, COV, 10.0), [1.01, 0.05, 0.001])
    with pytest.raises(InputError, match="max_sigmas"):
        DirectionConfig(max_sigmas=0.0)
