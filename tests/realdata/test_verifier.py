"""The CorAl-style post-registration verifier (issue 17 item 7) on synthetic pairs of known alignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from realdata.verifier import (
    BASE_FEATURES,
    NO_OVERLAP,
    Verifier,
    VerifierConfig,
    injected_pairs,
    pair_features,
)
from slamfd.core.errors import InputError
from slamfd.core.poses import transform

ROOM = np.array([[-4.0, -2.5], [4.0, -2.5], [4.0, 2.5], [-4.0, 2.5]])


def room_scan(rng, spacing=0.05, noise=0.01) -> np.ndarray:
    """Returns (N, 2) on the walls of an 8 x 5 m room and a 0.6 m box in it, sampled with a random phase
    and ``noise`` m of Gaussian noise, in the room's frame."""
    out = []
    corners = [ROOM, np.array([[1.0, 0.0], [1.6, 0.0], [1.6, 0.6], [1.0, 0.6]])]
    for poly in corners:
        for p, q in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            length = float(np.hypot(*(q - p)))
            s = np.arange(rng.uniform(0, spacing), length, spacing) / length
            out.append(p + s[:, None] * (q - p))
    xy = np.vstack(out)
    return xy + rng.normal(0.0, noise, xy.shape)


@pytest.fixture(scope="module")
def trained():
    rng = np.random.default_rng(1)
    scans = [room_scan(rng) for _ in range(240)]
    X, y, offsets = injected_pairs(scans, np.zeros((len(scans), 3)), seed=2)
    return Verifier().fit(X, y), (X, y, offsets)


@pytest.mark.slow
def test_a_perfectly_aligned_pair_scores_aligned_and_an_offset_pair_misaligned(trained):
    verifier, _ = trained
    rng = np.random.default_rng(7)
    a, b = room_scan(rng), room_scan(rng)
    assert verifier.verify(a, b) < 0.5
    assert verifier.verify(a, transform([0.3, 0.0, 0.0], b)) > 0.5
    assert verifier.verify(a, transform([0.0, -0.25, 0.0], b)) > 0.5
    assert verifier.verify(a, transform([0.0, 0.0, math.radians(3.0)], b)) > 0.5
    # aligned below the 0.15 m threshold, misaligned well above it
    for d in (0.0, 0.05):
        assert verifier.verify(a, transform([0.0, d, 0.0], b)) < 0.5
    for d in (0.2, 0.3, 0.4):
        assert verifier.verify(a, transform([0.0, d, 0.0], b)) > 0.5


def test_the_entropy_gain_is_small_when_aligned_and_grows_with_the_offset():
    rng = np.random.default_rng(3)
    a, b = room_scan(rng), room_scan(rng)
    gain = [pair_features(a, transform([d, 0.0, 0.0], b))[0] for d in (0.0, 0.05, 0.1, 0.2)]
    assert gain == sorted(gain) and gain[-1] > gain[0] + 0.5
    # the same scan twice: the joint neighbourhoods are the separate ones doubled, the gain about 0
    f = pair_features(a, a)
    assert abs(f[0]) < 1e-9 and f[BASE_FEATURES.index("overlap")] == 1.0


@pytest.mark.slow
def test_the_labels_are_exactly_the_injected_offsets_against_the_thresholds(trained):
    _, (X, y, offsets) = trained
    cfg = VerifierConfig()
    t = np.hypot(offsets[:, 0], offsets[:, 1])
    expected = np.where((t > cfg.max_translation) | (np.abs(offsets[:, 2]) > cfg.max_rotation), 1, -1)
    np.testing.assert_array_equal(y, expected)
    assert 0.4 < (y == 1).mean() < 0.6  # half the draws within the aligned box
    assert t.max() <= cfg.offset_translation and np.abs(offsets[:, 2]).max() <= cfg.offset_rotation
    # same scans and seed, same features
    rng = np.random.default_rng(1)
    scans = [room_scan(rng) for _ in range(240)]
    X2, y2, _ = injected_pairs(scans, np.zeros((len(scans), 3)), seed=2)
    np.testing.assert_array_equal(X, X2)
    np.testing.assert_array_equal(y, y2)


def test_pairs_are_placed_by_the_corrected_relative_pose():
    rng = np.random.default_rng(5)
    world = [room_scan(rng) for _ in range(3)]
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.2, 0.3], [1.0, -0.3, -0.4]])
    # each scan in its robot frame: the world points seen from its pose
    from slamfd.core.poses import inverse_transform

    scans = [inverse_transform(p, w) for p, w in zip(poses, world, strict=True)]
    zero = VerifierConfig(
        max_translation=1e-13, max_rotation=1e-13, offset_translation=1e-12, offset_rotation=1e-12
    )
    X, y, _ = injected_pairs(scans, poses, zero, seed=0)
    # with a (near) zero offset, every pair is the room placed onto itself
    for k in range(1, 3):
        np.testing.assert_allclose(X[k - 1], pair_features(world[k - 1], world[k], zero), atol=1e-6)


def test_no_overlap_bad_labels_and_offsets_that_cannot_misalign():
    a = np.array([[0.0, 0.0], [0.05, 0.0], [0.1, 0.0]])
    np.testing.assert_array_equal(pair_features(a, a + 10.0), np.tile(NO_OVERLAP, 2))
    np.testing.assert_array_equal(pair_features(a, np.zeros((0, 2))), np.tile(NO_OVERLAP, 2))
    with pytest.raises(InputError, match="both present"):
        Verifier().fit(np.zeros((3, 10)), [1, 1, 1])
    with pytest.raises(InputError, match="offset_translation"):
        injected_pairs([a, a], np.zeros((2, 3)), VerifierConfig(offset_translation=0.1, offset_rotation=0.01))


def test_registered_pairs_judge_the_pair_as_small_gicp_placed_it():
    from realdata.verifier import registered_pairs
    from slamfd.core.poses import compose, inverse, relative

    rng = np.random.default_rng(11)
    truth = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.05], [0.6, 0.15, 0.1]])
    scans = [transform(inverse(p), room_scan(rng)) for p in truth]  # each in its robot frame
    odom = truth.copy()
    odom[1] = compose(truth[1], np.array([0.12, -0.08, math.radians(2.0)]))  # the prior errs
    X = registered_pairs(scans, odom, sequence=np.array([0, 0, 1]))
    np.testing.assert_array_equal(X[0], np.tile(NO_OVERLAP, 2))  # no previous scan
    np.testing.assert_array_equal(X[2], np.tile(NO_OVERLAP, 2))  # a new sequence: no pair
    at_truth = pair_features(scans[0], transform(relative(truth[0], truth[1]), scans[1]))
    at_prior = pair_features(scans[0], transform(relative(odom[0], odom[1]), scans[1]))
    mean_gain = BASE_FEATURES.index("mean_gain")
    assert at_prior[mean_gain] > at_truth[mean_gain] + 0.3  # the prior alone would look misaligned
    np.testing.assert_allclose(X[1], at_truth, atol=0.05)  # registered: judged at the true placement
    with pytest.raises(InputError, match="odometry poses"):
        registered_pairs(scans, odom[:2])
