"""The two-mode SLAM detector (detector.slamdetect): causal window, labels, calibration, odometry model."""

from __future__ import annotations

import numpy as np
import pytest

from detector.slamdetect import (
    ModeDetector,
    aberrance_columns,
    aberrance_labels,
    aberrance_probability,
    aberrant,
    calibrate,
    causal_window,
    intel_like_odometry,
    kept_shares,
    mode_matrix,
    roc_auc,
    soft_target_rows,
)
from slamfd.core.errors import InputError


def test_causal_window_is_the_rolling_max_and_mean_of_past_frames():
    X = np.array([[1.0], [3.0], [2.0], [5.0], [4.0]])
    first = np.array([True, False, False, True, False])
    W = causal_window(X, first, window=2)
    # the second sequence starts at frame 3: its window never reaches frame 2
    assert W[:, 0].tolist() == [1.0, 3.0, 3.0, 5.0, 5.0]
    assert W[:, 1].tolist() == [1.0, 2.0, 2.5, 5.0, 4.5]


def test_permuting_future_frames_leaves_past_features_unchanged():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(40, 4))
    X[7, 2] = np.nan
    first = np.zeros(40, dtype=bool)
    first[[0, 25]] = True
    W = causal_window(X, first, window=5)
    for k in (0, 6, 17, 30):
        Y = X.copy()
        Y[k + 1 :] = Y[k + 1 :][rng.permutation(len(Y) - k - 1)]
        Y[k + 1 :] *= 100.0
        np.testing.assert_array_equal(causal_window(Y, first, window=5)[: k + 1], W[: k + 1])
    sc = rng.normal(size=(40, 3))
    diag = rng.uniform(0.1, 1.0, size=(40, 6))
    M = mode_matrix("backend", sc, diag, first)
    sc2, diag2 = sc.copy(), diag.copy()
    sc2[20:], diag2[20:] = sc2[20:][::-1], diag2[20:][::-1]
    np.testing.assert_array_equal(mode_matrix("backend", sc2, diag2, first)[:20], M[:20])


def test_causal_window_checks_its_inputs():
    with pytest.raises(InputError, match="window must be >= 1"):
        causal_window(np.zeros((3, 1)), np.zeros(3, bool), window=0)
    with pytest.raises(InputError, match="3 frames but 2"):
        causal_window(np.zeros((3, 1)), np.zeros(2, bool))
    with pytest.raises(InputError, match="unknown detector mode"):
        mode_matrix("both", np.zeros((3, 1)), None, np.zeros(3, bool))


def test_aberrance_labels_follow_the_named_rule_with_snap_backs_favorable():
    true = np.c_[np.arange(6.0), np.zeros(6), np.zeros(6)]
    est = true.copy()
    est[3, 0] += 0.4  # frame 3 overshoots; frame 4 is back on the truth (a snap-back)
    ab = aberrance_columns(est, true, np.r_[True, np.zeros(5, bool)])
    assert np.isnan(ab[0]).all() and np.isnan(ab[1, 2:]).all()
    assert (
        ab[3, 0] == pytest.approx(0.4) and ab[4, 0] == pytest.approx(0.4) and ab[4, 2] == pytest.approx(0.0)
    )
    y = aberrance_labels(ab, "kiss-icp")
    assert y.tolist() == [0, 0, 0, 1, 0, 0]


def test_a_snap_back_frame_is_labeled_as_the_snap_back_option_says():
    # straight 1 m steps; frame 3 jumps 0.4 m sideways and stays (frames 4-5 go on well from it), frame 7
    # jumps 0.3 m ahead and frame 8 brings it back: frame 8 is the snap-back (own error 0.3, two-frame 0)
    true = np.c_[np.arange(10.0), np.zeros(10), np.zeros(10)]
    est = true.copy()
    est[3:, 1] += 0.4
    est[7, 0] += 0.3
    ab = aberrance_columns(est, true, np.r_[True, np.zeros(9, bool)])
    assert ab[8, 0] == pytest.approx(0.3) and ab[8, 2] == pytest.approx(0.0, abs=1e-12)
    assert ab[4, 0] == pytest.approx(0.0, abs=1e-12) and ab[4, 2] == pytest.approx(0.4)
    favorable = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0]
    assert aberrance_labels(ab, "small-gicp").tolist() == favorable
    assert aberrance_labels(ab, "small-gicp", snap_back="favorable").tolist() == favorable
    # aberrant: the frame's own error alone, Table IV's count (frame 4, whose two-frame error carries
    # frame 3's jump, stays favorable under both)
    y = aberrance_labels(ab, "small-gicp", snap_back="aberrant")
    assert y.tolist() == [0, 0, 0, 1, 0, 0, 0, 1, 1, 0]
    np.testing.assert_array_equal(y, aberrant(ab))
    # a margin: at 0.35 m the 0.3 m jump and its snap-back are favorable, the 0.4 m jump is not
    assert aberrance_labels(ab, "small-gicp", 0.35, "aberrant").tolist() == [0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    # the probability over runs follows the option
    np.testing.assert_array_equal(aberrance_probability(ab[None], "small-gicp", snap_back="aberrant"), y)
    with pytest.raises(InputError, match="snap-back frames: 'both' is not one of favorable, aberrant"):
        aberrance_labels(ab, "small-gicp", snap_back="both")


def test_calibration_keeps_at_most_the_target_share_of_aberrant_frames():
    rng = np.random.default_rng(0)
    F = 2000
    err = np.c_[rng.uniform(0, 0.3, F), np.zeros(F)]
    err[0] = np.nan
    first = np.zeros(F, bool)
    first[0] = True
    score = err[:, 0] + rng.normal(0, 0.05, F)
    th = calibrate(score, err, first, 0.03)
    ab_kept, good_kept = kept_shares(score, th, err, first)
    assert ab_kept <= 0.03
    # the next larger score would break the target: the threshold is the largest that holds it
    nxt = np.min(score[score > th])
    assert kept_shares(score, nxt, err, first)[0] > 0.03
    assert 0.0 < good_kept < 1.0
    assert roc_auc(err[:, 0], err) == 1.0 and roc_auc(-err[:, 0], err) == 0.0


def test_a_mode_detector_learns_a_separable_case():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(400, 3))
    y = (X[:, 1] > 0.5).astype(int)
    det = ModeDetector("scan", "kiss-icp").fit(X, y)
    assert roc_auc(det.score(X), np.c_[np.where(y, 1.0, 0.0), np.zeros(400)]) > 0.99
    with pytest.raises(InputError, match="one class"):
        ModeDetector("scan", "kiss-icp").fit(X, np.zeros(400))


def test_intel_like_odometry_has_the_stated_step_error_and_slips_in_turns():
    F = 4000
    yaw = np.cumsum(np.r_[0.0, np.where(np.arange(1, F) % 400 < 200, 0.0, 0.2)])
    pose = np.c_[np.cumsum(np.cos(yaw)), np.cumsum(np.sin(yaw)), np.angle(np.exp(1j * yaw))]
    first = np.zeros(F, bool)
    first[0] = True
    odom = intel_like_odometry(pose, first, seed=2, slip=0.0)
    from slam.backend import odometry_increments

    e = odometry_increments(odom)[1:] - odometry_increments(pose)[1:]
    assert np.std(e[:, 0]) == pytest.approx(0.05, rel=0.15)
    assert np.degrees(np.std(e[:, 2])) == pytest.approx(2.6, rel=0.15)
    assert np.corrcoef(e[1:, 0], e[:-1, 0])[0, 1] == pytest.approx(0.7, abs=0.08)  # not white
    slipped = intel_like_odometry(pose, first, seed=2, slip=0.15)
    es = odometry_increments(slipped)[1:, 2] - odometry_increments(pose)[1:, 2]
    turning = odometry_increments(pose)[1:, 2] > 0.1
    assert np.mean(es[turning] - e[turning, 2]) == pytest.approx(-0.15 * 0.2, abs=1e-9)
    assert np.all(odom[0] == pose[0])


def test_the_aberrance_probability_is_the_share_of_runs_so_labeled():
    # three runs of 4 frames: frame 1 aberrant in two runs, frame 2 in all, frame 3 a snap-back in run 0
    A = np.zeros((3, 4, 4))
    A[:, 0] = np.nan  # no displacement
    A[[0, 2], 1, 0] = A[[0, 2], 1, 2] = 0.3
    A[:, 2, 0] = A[:, 2, 2] = 0.5
    A[0, 3, 0], A[0, 3, 2] = 0.5, 0.01  # undoes frame 2's error: favorable
    p = aberrance_probability(A, "kiss-icp")
    np.testing.assert_array_equal(p, [0.0, 2 / 3, 1.0, 0.0])
    np.testing.assert_array_equal(
        aberrance_probability(A[:1], "kiss-icp"), aberrance_labels(A[0], "kiss-icp")
    )
    with pytest.raises(InputError, match=r"\(K, F, 4\)"):
        aberrance_probability(A[0], "kiss-icp")


def test_soft_target_rows_give_the_cross_entropy_against_the_probability():
    from sklearn.metrics import log_loss

    X = np.arange(10.0).reshape(5, 2)
    p = np.array([0.0, 1.0, 0.25, 0.5, 1.0])
    Xr, yr, w = soft_target_rows(X, p)
    assert len(Xr) == 7 and yr.tolist() == [0, 1, 1, 1, 1, 0, 0]
    np.testing.assert_array_equal(Xr[5:], X[2:4])  # the two fractional frames, once more as favorable
    np.testing.assert_allclose(w, [1.0, 1.0, 0.25, 0.5, 1.0, 0.75, 0.5])
    q = np.array([0.1, 0.8, 0.3, 0.6, 0.9])  # any scores: the rows' weighted log loss is the cross-entropy
    rows_q = np.r_[q, q[2:4]]
    cross = -np.sum(p * np.log(q) + (1 - p) * np.log(1 - q))
    assert log_loss(yr, rows_q, sample_weight=w, normalize=False) == pytest.approx(cross)
    X0, y0, w0 = soft_target_rows(X, [0, 1, 1, 0, 1])  # 0/1: the labels themselves, unweighted
    assert w0 is None and X0.shape == X.shape and y0.tolist() == [0, 1, 1, 0, 1]
    with pytest.raises(InputError, match=r"in \[0, 1\]"):
        soft_target_rows(X, [0, 1, 1.5, 0, np.nan])
    with pytest.raises(InputError, match="5 frames but 2"):
        soft_target_rows(X, [0, 1])


def test_a_detector_fitted_on_probabilities_learns_them_and_on_0_1_the_labels():
    rng = np.random.default_rng(4)
    X = rng.uniform(0, 1, size=(600, 2))
    y = (X[:, 0] > 0.5).astype(int)
    hard = ModeDetector("scan", "kiss-icp").fit(X, y)
    same = ModeDetector("scan", "kiss-icp").fit(X, y.astype(float))
    np.testing.assert_array_equal(hard.score(X), same.score(X))
    assert hard.target == same.target == "draw"
    # the world's probability rises in steps of x0: 0.1, 0.3, 0.6, 0.9 (no frame is sure)
    p = np.array([0.1, 0.3, 0.6, 0.9])[np.minimum((X[:, 0] * 4).astype(int), 3)]
    soft = ModeDetector("scan", "kiss-icp").fit(X, p)
    assert soft.target == "probability"
    centres = np.c_[[0.125, 0.375, 0.625, 0.875], [0.5] * 4]
    np.testing.assert_allclose(soft.score(centres), [0.1, 0.3, 0.6, 0.9], atol=0.05)  # not 0/1 labels


def test_mode_rows_name_a_detector_fitted_on_the_probability():
    from detector.slamdetect import mode_rows

    rng = np.random.default_rng(5)
    X = rng.uniform(0, 1, size=(300, 3))
    first = np.zeros(300, bool)
    first[0] = True
    p = np.clip(X[:, 0], 0.05, 0.95)
    M = mode_matrix("scan", X, None, first)
    draw = ModeDetector("scan", "kiss-icp").fit(M, (X[:, 0] > 0.5).astype(int))
    prob = ModeDetector("scan", "small-gicp").fit(M, p)
    err = np.c_[np.where(X[:, 0] > 0.5, 0.3, 0.01), np.zeros(300)]
    rows = mode_rows([draw, prob], X, {"kiss-icp": (err, None), "small-gicp": (err, None)}, first)
    assert [(r["backend"], r["mode"]) for r in rows] == [
        ("kiss-icp", "scan"),
        ("small-gicp", "scan (probability)"),
    ]
    assert rows[1]["roc_auc"] > 0.9  # the probability follows x0, as the aberrance does
